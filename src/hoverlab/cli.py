"""hoverlab: dynamics, feedback control and RL for drones. Every subcommand has --help and --json."""

from __future__ import annotations

import argparse
import os
import sys
import warnings

import numpy as np

from . import __version__
from ._cli_common import dump_json, parse_weights, plant
from ._validate import DivergenceError, HoverlabError


def _cmd_lqr(args):
    from .control import actuator_demand, bryson, lqr

    model, A, B, names, inputs, u_lo, u_hi = plant(args)
    n, m = B.shape
    if args.Q == "bryson" or args.R == "bryson":
        x_max = np.array([float(v) for v in args.x_max.split(",")])
        Q, R = bryson(x_max, np.minimum(-u_lo, u_hi))
        Q = parse_weights(args.Q, n, "Q") if args.Q != "bryson" else Q
        R = parse_weights(args.R, m, "R") if args.R != "bryson" else R
    else:
        Q, R = parse_weights(args.Q, n, "Q"), parse_weights(args.R, m, "R")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = lqr(A, B, Q, R, dt=args.dt)
        region = np.array([float(v) for v in args.x_max.split(",")]) if args.x_max else None
        demand = None
        if region is not None:
            demand = actuator_demand(res.K, region, np.zeros(m), u_lo, u_hi, inputs)
    doc = {"model": model.name, "states": names, "inputs": inputs, "Q": Q, "R": R, "dt": args.dt,
           "K": res.K, "P": res.P, "closed_loop_eigenvalues": res.closed_loop_eigenvalues,
           "continuous_eigenvalues": res.continuous_eigenvalues,
           "actuator_demand": demand.as_dict() if demand else None, "warnings": [str(w.message) for w in caught]}
    if args.json:
        print(dump_json(doc))
        return 0
    np.set_printoptions(precision=4, suppress=False, linewidth=120)
    print(f"LQR for {model.name} ({'continuous' if args.dt is None else f'discrete, dt = {args.dt} s'})")
    print(f"states: {', '.join(names)}\ninputs: {', '.join(inputs)}")
    print("K =\n", res.K)
    print("closed-loop eigenvalues (1/s):", np.round(res.continuous_eigenvalues, 3))
    if demand:
        for name, d, h, r in zip(inputs, demand.demand, demand.headroom, demand.ratio):
            print(f"  {name}: worst-case demand {d:.4g} vs headroom {h:.4g} ({r:.3g}x)")
    for w in caught:
        print("warning:", w.message)
    return 0


def _closed_loop(args, model, A, B):
    """Closed-loop matrices and the reference input for a step in state ``args.output``."""
    from .control import lqr

    n, m = B.shape
    out = args.output
    if args.controller == "pd":
        if n != 2 or m != 1:
            raise HoverlabError("--controller pd needs a 2-state, 1-input model (double_integrator, pendulum)")
        K = np.array([[args.kp, args.kd]])
    else:
        K = lqr(A, B, parse_weights(args.Q, n, "Q"), parse_weights(args.R, m, "R")).K
    Acl = A - B @ K
    Br = B @ K[:, [out]]  # u = -K (x - r e_out)
    return K, Acl, Br


def _cmd_analyze(args):
    from .analysis import classify, controllability, modes, step_response

    model, A, B, names, inputs, *_ = plant(args)
    if not 0 <= args.output < A.shape[0]:
        raise HoverlabError(f"--output must be a state index in 0..{A.shape[0] - 1}, got {args.output}")
    K, Acl, Br = _closed_loop(args, model, A, B)
    cls = classify(Acl)
    resp = step_response(Acl, Br, output_index=args.output)
    doc = {"model": model.name, "controller": args.controller, "K": K, "stability": cls.value,
           "open_loop_stability": classify(A).value, "controllable": controllability(A, B).controllable,
           "modes": [md.as_dict() for md in modes(Acl)], "step_output": names[args.output],
           "step_metrics": resp.metrics.as_dict()}
    if args.json:
        print(dump_json(doc))
        return 0
    print(f"{model.name} + {args.controller}: closed loop is {cls.value} (open loop {doc['open_loop_stability']})")
    print(f"{'eigenvalue (1/s)':>28s} {'wn (rad/s)':>11s} {'zeta':>7s} {'tau (s)':>9s}")
    for md in modes(Acl):
        print(f"{md.eigenvalue.real:13.4g} {md.eigenvalue.imag:+13.4g}j {md.natural_frequency:11.4g} "
              f"{md.damping_ratio:7.3f} {md.time_constant:9.4g}")
    m = resp.metrics
    print(f"unit step in {names[args.output]}: overshoot {m.overshoot:.2f} %, rise {m.rise_time:.4g} s, "
          f"settling (2 %) {m.settling_time:.4g} s, peak {m.peak:.4g} at {m.peak_time:.4g} s, "
          f"steady-state error {m.steady_state_error:.3g}")
    return 0


def _add_plant_args(p, default_model):
    p.add_argument("--model", default=default_model,
                   help="double_integrator, pendulum, planar_quadrotor or quadrotor (default %(default)s)")
    p.add_argument("--preset", default=None, help="parameter preset: crazyflie or seed (quadrotors)")
    p.add_argument("--inputs", default="rotors", choices=["rotors", "wrench"],
                   help="planar quadrotor input coordinates: rotor thrusts [F1, F2] or [dF, M]")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="hoverlab", description=__doc__)
    parser.add_argument("--version", action="version", version=f"hoverlab {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("tour", help="run all five lecture demos, print the claims table, write an HTML report")
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print the claims table as JSON")
    p.set_defaults(func=lambda a: _lectures().tour(a.out, as_json=a.json))

    p = sub.add_parser("lecture", help="run one lecture's demo (1-5)")
    p.add_argument("number", type=int, choices=range(1, 6))
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print the lecture's numbers as JSON")
    p.set_defaults(func=lambda a: _lectures().run_one(a.number, a.out, as_json=a.json))

    p = sub.add_parser("lqr", help="LQR gain, Riccati solution, closed-loop eigenvalues, actuator check")
    _add_plant_args(p, "planar_quadrotor")
    p.add_argument("--Q", default="bryson", help="diagonal 'a,b,..', a JSON matrix, or 'bryson' (default)")
    p.add_argument("--R", default="bryson", help="diagonal, JSON matrix, or 'bryson' (default)")
    p.add_argument("--x-max", default=None,
                   help="largest acceptable state deviations for Bryson's rule and the actuator check")
    p.add_argument("--dt", type=float, default=None, help="sample period in s for a discrete LQR (ZOH)")
    p.set_defaults(func=_cmd_lqr)

    p = sub.add_parser("analyze", help="closed-loop stability class, modes and step metrics")
    _add_plant_args(p, "double_integrator")
    p.add_argument("--controller", default="pd", choices=["pd", "lqr"])
    p.add_argument("--kp", type=float, default=9.0, help="PD proportional gain (per unit of state 0)")
    p.add_argument("--kd", type=float, default=6.0, help="PD derivative gain (per unit of state 1)")
    p.add_argument("--Q", default="1", help="LQR state weight (diagonal or JSON)")
    p.add_argument("--R", default="1", help="LQR input weight (diagonal or JSON)")
    p.add_argument("--output", type=int, default=0, help="index of the state to step (default 0)")
    p.set_defaults(func=_cmd_analyze)

    from ._cli_extra import add_extra_commands
    add_extra_commands(sub)
    return parser


def _lectures():
    from . import lectures
    return lectures


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command == "lqr" and (args.Q == "bryson" or args.R == "bryson") and not args.x_max:
        parser.error("lqr with Bryson's rule needs --x-max (largest acceptable deviation of each state)")
    try:
        return int(args.func(args) or 0)
    except (HoverlabError, DivergenceError, ValueError, KeyError) as exc:
        print(f"hoverlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hoverlab {args.command}: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        print(f"hoverlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug in hoverlab: say so in one line, keep the traceback for HOVERLAB_DEBUG
        if os.environ.get("HOVERLAB_DEBUG"):
            raise
        print(f"hoverlab {args.command}: internal error: {type(exc).__name__}: {exc} (set HOVERLAB_DEBUG=1 for "
              f"the traceback, and please report it)", file=sys.stderr)
        return 3


if __name__ == "__main__":
    sys.exit(main())
