"""``hoverlab fly``: fly the cascaded PID stack to a waypoint.

Exit 0 when the vehicle ends within ``--tolerance`` of the target, 1 when the flight completed but
missed it or left the flight envelope (it flipped), 2 for bad input.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import tempfile

import numpy as np

from ._common import CLIError, dump_json, finite_float, parse_vector

HELP = "fly the cascaded PID stack to a waypoint and report the final state (exit 1 if it misses)"
OPTION_OF = {"waypoints": "--to", "disturbances": "--wind", "force": "--wind", "rates": "--attitude-rate",
             "attitude.rate_hz": "--attitude-rate"}
#: longest flight the command accepts, s (the stack logs every block's outputs)
MAX_T = 600.0


def add_arguments(p):
    p.add_argument("--model", default="planar_quadrotor", choices=["planar_quadrotor", "quadrotor"])
    p.add_argument("--to", default=None, help="target position (m): planar 'y,z' (default 1,0.5), 3D 'x,y,z' "
                                              "(default 1,0.5,1)")
    p.add_argument("--wind", default=None, help="constant wind force (N): planar 'Fy,Fz', 3D 'Fx,Fy,Fz'")
    p.add_argument("--attitude-rate", type=finite_float("rate", low=0.0, low_open=True, unit="Hz"), default=500.0,
                   help="attitude loop rate, Hz (must divide the 1000 Hz plant rate)")
    p.add_argument("--T", type=finite_float("duration", low=0.0, low_open=True, high=MAX_T, unit="s"), default=6.0,
                   help=f"duration, s (at most {MAX_T:g})")
    p.add_argument("--tolerance", type=finite_float("distance", low=0.0, low_open=True, unit="m"), default=0.05,
                   help="largest final distance to the target that counts as reaching it, m (default %(default)s)")
    p.add_argument("--plot", default=None, help="write a PNG of the flight to this file")
    p.add_argument("--csv", default=None, help="write the logs as CSV files into this folder")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def _save_plot(log, path: pathlib.Path, title: str) -> None:
    from ..stack import plot_flight

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix or ".png", dir=path.parent)
    os.close(fd)
    try:
        plot_flight(log, tmp, title=title)
        os.replace(tmp, path)
    finally:
        pathlib.Path(tmp).unlink(missing_ok=True)


def _save_csv(log, folder: pathlib.Path) -> None:
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        written = log.to_csv(tmp)
        folder.mkdir(exist_ok=True)
        for f in written:
            os.replace(f, folder / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def run(args) -> int:
    from .._validate import DivergenceError
    from ..models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
    from ..stack import flight_stack
    from ..world import ConstantWind

    planar = args.model == "planar_quadrotor"
    plant = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()) if planar else Quadrotor(QuadrotorParams.crazyflie())
    pos_names = ("y", "z") if planar else ("x", "y", "z")
    target = parse_vector(args.to or ("1,0.5" if planar else "1,0.5,1"), "--to", len(pos_names), names=pos_names,
                          unit=f"m, {plant.name}")
    wind = None
    if args.wind:
        wind = parse_vector(args.wind, "--wind", len(pos_names), names=tuple(f"F{n}" for n in pos_names),
                            unit=f"N, {plant.name}")
    ratio = 1000.0 / args.attitude_rate
    if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise CLIError(f"--attitude-rate must divide the 1000 Hz plant rate (e.g. 1000, 500, 250, 200, 100 Hz), got "
                       f"{args.attitude_rate:g}", "--attitude-rate")
    loop = flight_stack(plant, waypoints=[(0.0, np.zeros(len(target))), (0.5, target)],
                        disturbances=[ConstantWind(force=wind)] if wind is not None else (),
                        rates={"attitude": args.attitude_rate})
    x0, _ = plant.equilibrium()
    try:
        log = loop.run(x0, args.T)
    except DivergenceError as exc:  # the flight happened, and failed: the vehicle flipped or diverged
        doc = {"model": plant.name, "target": target, "reached": False, "failure": str(exc), "t": exc.t}
        print(dump_json(doc) if args.json else f"flight failed at t = {exc.t:.3g} s: {exc}")
        return 1
    t, x = log["x"]
    final = x[-1]
    idx = [plant.state.names.index(n) for n in (("y", "z") if planar else ("px", "py", "pz"))]
    miss = float(np.linalg.norm(final[idx] - target))
    reached = miss <= args.tolerance
    if args.plot:
        _save_plot(log, pathlib.Path(args.plot), f"{plant.name} to {target.tolist()}")
    if args.csv:
        _save_csv(log, pathlib.Path(args.csv))
    doc = {"model": plant.name, "target": target, "reached": reached, "final_distance_m": miss,
           "tolerance_m": args.tolerance, "final_state": dict(zip(plant.state.names, final.tolist())),
           "block_updates": {k: len(v) for k, v in log.ticks.items()}}
    if args.json:
        print(dump_json(doc))
    else:
        print("\n".join(f"{k:>6s} = {v:+.4f}" for k, v in doc["final_state"].items()))
        print(f"{'reached' if reached else 'MISSED'} the target {target.tolist()} m: final distance {miss:.3g} m "
              f"(tolerance {args.tolerance:g} m)")
    return 0 if reached else 1
