"""``hoverlab lqr``: LQR gain, Riccati solution, closed-loop eigenvalues, actuator check."""

from __future__ import annotations

import warnings

import numpy as np

from ._common import CLIError, add_plant_args, dump_json, finite_float, parse_vector, parse_weights, plant

HELP = "LQR gain, Riccati solution, closed-loop eigenvalues, actuator check"
#: library parameter -> the option that sets it (for the --json error document)
OPTION_OF = {"Q": "--Q", "R": "--R", "dt": "--dt", "x_max": "--x-max", "u_max": "--x-max", "A": "--model",
             "B": "--inputs"}


def add_arguments(p):
    add_plant_args(p, "planar_quadrotor")
    p.add_argument("--Q", default="bryson", help="diagonal 'a,b,..', a JSON matrix, or 'bryson' (default)")
    p.add_argument("--R", default="bryson", help="diagonal, JSON matrix, or 'bryson' (default)")
    p.add_argument("--x-max", default=None,
                   help="largest acceptable state deviations for Bryson's rule and the actuator check")
    p.add_argument("--dt", type=finite_float("step", low=0.0, low_open=True, unit="s"), default=None,
                   help="sample period in s for a discrete LQR (ZOH)")


def run(args) -> int:
    from ..control import actuator_demand, bryson, lqr

    model, A, B, names, inputs, u_lo, u_hi = plant(args)
    n, m = B.shape
    region = None
    if args.x_max is not None:
        region = parse_vector(args.x_max, "--x-max", n, names=names, unit="largest deviation of each state, "
                              "in its unit; inf for none", positive=True, allow_inf=True, broadcast=True)
    if (args.Q == "bryson" or args.R == "bryson") and region is None:
        raise CLIError(f"lqr with Bryson's rule (the default --Q/--R) needs --x-max: {n} largest acceptable "
                       f"deviations '{','.join(names)}', or give --Q and --R", "--x-max")
    if args.Q == "bryson" or args.R == "bryson":
        headroom = np.minimum(-u_lo, u_hi)
        if not np.all(np.isfinite(headroom)):
            raise CLIError(f"Bryson's rule for --R needs finite actuator limits, and {model.name} has none; give --R",
                           "--R")
        Q, R = bryson(region, headroom)
        Q = parse_weights(args.Q, n, "Q") if args.Q != "bryson" else Q
        R = parse_weights(args.R, m, "R") if args.R != "bryson" else R
    else:
        Q, R = parse_weights(args.Q, n, "Q"), parse_weights(args.R, m, "R")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = lqr(A, B, Q, R, dt=args.dt)
        demand = None
        if region is not None and np.all(np.isfinite(region)):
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
