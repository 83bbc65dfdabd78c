"""``hoverlab fly``: fly the cascaded PID stack to a waypoint."""

from __future__ import annotations

import numpy as np

from ._common import dump_json

HELP = "fly the cascaded PID stack to a waypoint and report the final state"


def add_arguments(p):
    p.add_argument("--model", default="planar_quadrotor", choices=["planar_quadrotor", "quadrotor"])
    p.add_argument("--to", default="1,0.5", help="target position, planar 'y,z' or 3D 'x,y,z' (m)")
    p.add_argument("--wind", default=None, help="constant wind force, N (e.g. '0.02,0')")
    p.add_argument("--attitude-rate", type=float, default=500.0, help="attitude loop rate, Hz")
    p.add_argument("--T", type=float, default=6.0, help="duration, s")
    p.add_argument("--plot", default=None, help="write a PNG of the flight here")
    p.add_argument("--csv", default=None, help="write the logs as CSV files into this folder")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args) -> int:
    from ..models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
    from ..stack import flight_stack, plot_flight
    from ..world import ConstantWind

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
