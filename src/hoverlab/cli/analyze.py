"""``hoverlab analyze``: closed-loop stability class, modes and step metrics."""

from __future__ import annotations

import numpy as np

from ._common import CLIError, add_plant_args, bounded_int, dump_json, finite_float, parse_weights, plant

HELP = "closed-loop stability class, modes and step metrics"
OPTION_OF = {"Q": "--Q", "R": "--R"}
#: largest |gain| accepted: beyond it the closed loop's eigenvalues lose all precision in float64
MAX_GAIN = 1e12


def add_arguments(p):
    add_plant_args(p, "double_integrator")
    p.add_argument("--controller", default="pd", choices=["pd", "lqr"])
    p.add_argument("--kp", type=finite_float("gain", low=-MAX_GAIN, high=MAX_GAIN), default=9.0,
                   help="PD proportional gain (per unit of state 0), |kp| <= 1e12")
    p.add_argument("--kd", type=finite_float("gain", low=-MAX_GAIN, high=MAX_GAIN), default=6.0,
                   help="PD derivative gain (per unit of state 1), |kd| <= 1e12")
    p.add_argument("--Q", default="1", help="LQR state weight (diagonal or JSON)")
    p.add_argument("--R", default="1", help="LQR input weight (diagonal or JSON)")
    p.add_argument("--output", type=bounded_int(low=0), default=0, help="index of the state to step (default 0)")


def _closed_loop(args, model, A, B):
    """Closed-loop matrices and the reference input for a step in state ``args.output``."""
    from ..control import lqr

    n, m = B.shape
    out = args.output
    if args.controller == "pd":
        if n != 2 or m != 1:
            raise CLIError(f"--controller pd needs a 2-state, 1-input model (double_integrator, pendulum), got "
                           f"{model.name} with {n} states and {m} inputs; use --controller lqr", "--controller")
        K = np.array([[args.kp, args.kd]])
    else:
        K = lqr(A, B, parse_weights(args.Q, n, "Q"), parse_weights(args.R, m, "R")).K
    Acl = A - B @ K
    Br = B @ K[:, [out]]  # u = -K (x - r e_out)
    return K, Acl, Br


def run(args) -> int:
    from ..analysis import classify, controllability, modes, step_response

    model, A, B, names, inputs, *_ = plant(args)
    if not 0 <= args.output < A.shape[0]:
        raise CLIError(f"--output must be a state index in 0..{A.shape[0] - 1} ({', '.join(names)}), got "
                       f"{args.output}", "--output")
    K, Acl, Br = _closed_loop(args, model, A, B)
    eig = np.linalg.eigvals(Acl)
    if not np.all(np.isfinite(eig)):
        raise CLIError("the gains make the closed loop numerically meaningless (its eigenvalues are not finite in "
                       "float64); use smaller --kp/--kd", "--kp")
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
