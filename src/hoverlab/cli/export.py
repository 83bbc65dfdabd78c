"""``hoverlab export``: Lab 1, the LQR hover gain for an out-of-tree Crazyflie controller."""

from __future__ import annotations

import numpy as np

from ._common import dump_json, parse_weights

HELP = "Lab 1: LQR hover gain for an out-of-tree Crazyflie controller (.h + .json)"


def add_arguments(p):
    p.add_argument("--out", default="hoverlab-out/crazyflie_lqr", help="path stem of the files (default %(default)s)")
    p.add_argument("--x-max", default="0.3,0.3,0.3,1,1,1,0.3,0.3,0.5,3,3,3",
                   help="Bryson maxima of the 12 error states (m, m/s, rad, rad/s)")
    p.add_argument("--Q", default="bryson", help="state weight: 'bryson' (default), a diagonal or a JSON matrix")
    p.add_argument("--R", default="bryson", help="input weight: 'bryson' (default), a diagonal or a JSON matrix")
    p.add_argument("--rate", type=float, default=500.0, help="controller rate in Hz (default %(default)s)")
    p.add_argument("--force", action="store_true", help="export even if the motors cannot deliver the gain")
    p.add_argument("--no-fit-motors", dest="fit_motors", action="store_false",
                   help="do not raise R until the worst-case demand over x_max fits the motors")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args) -> int:
    from ..analysis import linearize
    from ..control import bryson, lqr, scale_input_weight
    from ..crazyflie import cascade_gains, export_lqr
    from ..models import Quadrotor, QuadrotorParams

    model = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(model, error_state=True)
    x_max = np.array([float(v) for v in args.x_max.split(",")])
    if x_max.size != 12:
        raise ValueError(f"--x-max needs 12 entries (error state {', '.join(model.error_state.names)}), got {x_max.size}")
    _, u_eq = model.equilibrium()
    headroom = np.minimum(model.u_max - u_eq, u_eq - model.u_min)
    Q_b, R_b = bryson(x_max, headroom)
    Q = Q_b if args.Q == "bryson" else parse_weights(args.Q, 12, "Q")
    R = R_b if args.R == "bryson" else parse_weights(args.R, 4, "R")
    rho = 1.0
    if args.fit_motors and not args.force:
        res, rho, _ = scale_input_weight(A, B, Q, R, x_max, u_eq, model.u_min, model.u_max)
    else:
        res = lqr(A, B, Q, R)
    header, js = export_lqr(args.out, model, res.K, rate_hz=args.rate, x_max=x_max, force=args.force,
                            pid_gains=cascade_gains())
    doc = {"header": str(header), "json": str(js), "R_scale": rho, "K": res.K,
           "closed_loop_eigenvalues": res.closed_loop_eigenvalues}
    note = f" (R scaled by {rho:.3g} so the motors can deliver the gain over x_max)" if rho > 1 else ""
    print(dump_json(doc) if args.json else f"wrote {header} and {js}{note}")
    return 0
