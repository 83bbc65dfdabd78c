"""Subcommands of the later layers: ``export`` (Lab 1), ``fly`` (the flight stack), and ``rl``/``train``."""

from __future__ import annotations

import numpy as np

from ._cli_common import dump_json, parse_weights


def _cmd_export(args):
    from .analysis import linearize
    from .control import bryson, lqr, scale_input_weight
    from .crazyflie import cascade_gains, export_lqr
    from .models import Quadrotor, QuadrotorParams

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


def _cmd_fly(args):
    from .models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
    from .stack import flight_stack, plot_flight
    from .world import ConstantWind

    planar = args.model == "planar_quadrotor"
    plant = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()) if planar else Quadrotor(QuadrotorParams.crazyflie())
    target = [float(v) for v in args.to.split(",")]
    wind = [float(v) for v in args.wind.split(",")] if args.wind else None
    loop = flight_stack(plant, waypoints=[(0.0, np.zeros(len(target))), (0.5, target)],
                        disturbances=[ConstantWind(force=wind)] if wind else (),
                        rates={"attitude": args.attitude_rate})
    x0, _ = plant.equilibrium()
    log = loop.run(x0, args.T)
    t, x = log["x"]
    final = x[-1]
    if args.plot:
        plot_flight(log, args.plot, title=f"{plant.name} to {target}")
    if args.csv:
        log.to_csv(args.csv)
    doc = {"model": plant.name, "final_state": dict(zip(plant.state.names, final.tolist())),
           "block_updates": {k: len(v) for k, v in log.ticks.items()}}
    print(dump_json(doc) if args.json else "\n".join(f"{k:>6s} = {v:+.4f}" for k, v in doc["final_state"].items()))
    return 0


def add_extra_commands(sub):
    p = sub.add_parser("export", help="Lab 1: LQR hover gain for an out-of-tree Crazyflie controller (.h + .json)")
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
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("fly", help="fly the cascaded PID stack to a waypoint and report the final state")
    p.add_argument("--model", default="planar_quadrotor", choices=["planar_quadrotor", "quadrotor"])
    p.add_argument("--to", default="1,0.5", help="target position, planar 'y,z' or 3D 'x,y,z' (m)")
    p.add_argument("--wind", default=None, help="constant wind force, N (e.g. '0.02,0')")
    p.add_argument("--attitude-rate", type=float, default=500.0, help="attitude loop rate, Hz")
    p.add_argument("--T", type=float, default=6.0, help="duration, s")
    p.add_argument("--plot", default=None, help="write a PNG of the flight here")
    p.add_argument("--csv", default=None, help="write the logs as CSV files into this folder")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=_cmd_fly)

    try:
        from .rl._cli import add_rl_commands
    except ImportError:
        return
    add_rl_commands(sub)
