"""``hoverlab export``: Lab 1, the LQR hover gain for an out-of-tree Crazyflie controller."""

from __future__ import annotations

import numpy as np

from ._common import CLIError, dump_json, finite_float, parse_vector, parse_weights

HELP = "Lab 1: LQR hover gain for an out-of-tree Crazyflie controller (.h + .json)"
OPTION_OF = {"rate_hz": "--rate", "x_max": "--x-max", "Q": "--Q", "R": "--R", "path_stem": "--out"}


def add_arguments(p):
    p.add_argument("--out", default="hoverlab-out/crazyflie_lqr", help="path stem of the files (default %(default)s)")
    p.add_argument("--x-max", default="0.3,0.3,0.3,1,1,1,0.3,0.3,0.5,3,3,3",
                   help="Bryson maxima of the 12 error states (m, m/s, rad, rad/s)")
    p.add_argument("--Q", default="bryson", help="state weight: 'bryson' (default), a diagonal or a JSON matrix")
    p.add_argument("--R", default="bryson", help="input weight: 'bryson' (default), a diagonal or a JSON matrix")
    p.add_argument("--rate", type=finite_float("rate", low=0.0, low_open=True, unit="Hz"), default=500.0,
                   help="controller rate in Hz, a divisor of the firmware's 1000 Hz loop; the gain is the "
                        "sampled-data LQR for that period (default %(default)s)")
    p.add_argument("--force", action="store_true",
                   help="export even if the motors cannot deliver the gain or the sampled loop is unstable")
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
    x_max = parse_vector(args.x_max, "--x-max", 12, names=model.error_state.names, unit="m, m/s, rad, rad/s",
                         positive=True)
    if not args.out:
        raise CLIError("--out must be a path stem like hoverlab-out/crazyflie_lqr, got an empty value", "--out")
    rate = args.rate
    if rate != round(rate) or 1000 % round(rate):
        raise CLIError(f"--rate must be a whole number of Hz dividing the firmware's 1000 Hz main loop (1000, 500, 250, "
                       f"200, 125, 100, 50, ...), got {rate:g}", "--rate")
    _, u_eq = model.equilibrium()
    headroom = np.minimum(model.u_max - u_eq, u_eq - model.u_min)
    Q_b, R_b = bryson(x_max, headroom)
    Q = Q_b if args.Q == "bryson" else parse_weights(args.Q, 12, "Q")
    R = R_b if args.R == "bryson" else parse_weights(args.R, 4, "R")
    rho = 1.0
    dt = 1.0 / rate  # the firmware holds the command for one period: design for that (sampled-data LQR)
    if args.fit_motors and not args.force:
        res, rho, _ = scale_input_weight(A, B, Q, R, x_max, u_eq, model.u_min, model.u_max, dt=dt)
    else:
        res = lqr(A, B, Q, R, dt=dt)
    header, js = export_lqr(args.out, model, res.K, rate_hz=args.rate, x_max=x_max, force=args.force,
                            pid_gains=cascade_gains())
    doc = {"header": str(header), "json": str(js), "R_scale": rho, "dt_s": dt, "K": res.K,
           "sampled_loop_eigenvalues": res.closed_loop_eigenvalues}
    note = f" (R scaled by {rho:.3g} so the motors can deliver the gain over x_max)" if rho > 1 else ""
    print(dump_json(doc) if args.json else f"wrote {header} and {js}{note}")
    return 0
