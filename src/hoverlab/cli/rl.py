"""``hoverlab rl envs|evaluate|certify``: the RL bridge's commands."""

from __future__ import annotations

import pathlib

import numpy as np

from .._validate import HoverlabError
from ._common import dump_json

HELP = "RL bridge: list environments, evaluate a policy, certify it against LQR"


def add_arguments(rl):
    rl_sub = rl.add_subparsers(dest="rl_command", required=True)
    p = rl_sub.add_parser("envs", help="the registered Gymnasium environments")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(rl_func=_cmd_envs)
    p = rl_sub.add_parser("certify", help="compare a motor-level policy with the exact LQR optimum (cost and local "
                                          "gain), planar or 3D")
    p.add_argument("--policy", default="lqr", help="lqr, zero, a hoverlab .npz or an SB3 .zip (default lqr)")
    p.add_argument("--env", default=None, choices=["hoverlab/PlanarHoverLQ-v0", "hoverlab/QuadHoverLQ-v0",
                                                   "hoverlab/PlanarHover-v0", "hoverlab/QuadHover-v0"],
                   help="the problem to judge on (a nonlinear id means its LQ twin); default: from the policy "
                        "file's spaces, planar for lqr/zero")
    p.add_argument("--cost-tol", type=float, default=0.05, help="cost tolerance for the verdict (default 5 %%)")
    p.add_argument("--gain-tol", type=float, default=0.1, help="gain tolerance for the verdict (default 10 %%)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(rl_func=_cmd_certify)
    p = rl_sub.add_parser("evaluate", help="mean cost of a policy on the standard evaluation states")
    p.add_argument("--env", default="hoverlab/PlanarHover-v0", help="a registered hoverlab id (hoverlab rl envs)")
    p.add_argument("--action-level", default=None, choices=["motors", "attitude", "waypoint"],
                   help="evaluate the same task at this level (its own registered id)")
    p.add_argument("--policy", default="lqr", help="lqr, pid, zero, or a .npz/.zip file")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(rl_func=_cmd_evaluate)


def _policy(spec: str, env):
    from ..rl import LinearPolicy, load_policy, lqr_policy, pid_policy

    if spec == "lqr":
        return lqr_policy(env)
    if spec == "pid":
        return pid_policy(env)
    if spec == "zero":
        return LinearPolicy(np.zeros((env.action_space.shape[0], env.observation_space.shape[0])))
    if pathlib.Path(spec).suffix in (".npz", ".zip"):
        return load_policy(spec, env)
    raise HoverlabError(f"--policy must be lqr, pid, zero or a .npz/.zip file, got {spec!r}")


def _cmd_envs(args):
    import gymnasium as gym

    from ..rl import ENV_IDS

    rows = []
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        rows.append({"id": env_id, "observation_shape": list(env.observation_space.shape),
                     "action_shape": list(env.action_space.shape), "max_episode_steps": env.spec.max_episode_steps,
                     "vectorized": env.spec.vector_entry_point is not None})
        env.close()
    if args.json:
        print(dump_json(rows))
    else:
        for r in rows:
            print(f"{r['id']:28s} obs {tuple(r['observation_shape'])!s:7s} act {tuple(r['action_shape'])!s:6s} "
                  f"steps {r['max_episode_steps']:5d}  {'vector' if r['vectorized'] else ''}")
    return 0


def _cmd_certify(args):
    from ..rl import certify, load_policy, lq_env_for

    for flag, value in (("--cost-tol", args.cost_tol), ("--gain-tol", args.gain_tol)):
        if not np.isfinite(value) or value <= 0:
            raise HoverlabError(f"{flag} must be a fraction > 0 (0.05 = 5 %), got {value}", option=flag)

    if pathlib.Path(args.policy).suffix in (".npz", ".zip"):
        policy = load_policy(args.policy)
        env = lq_env_for(policy, args.env)
        policy = load_policy(args.policy, env)  # checks the spaces against the chosen problem
    else:
        env = lq_env_for(None, args.env or "hoverlab/PlanarHoverLQ-v0")
        policy = _policy(args.policy, env)
    cert = certify(policy, env, cost_tol=args.cost_tol, gain_tol=args.gain_tol)
    if args.json:
        print(dump_json(cert.as_dict()))
    else:
        print(f"{cert.env_id}: {cert.verdict} — {cert.explanation}")
        print(f"cost / optimum: {cert.cost_ratio:.5f} (worst state {cert.worst_cost_ratio:.5f}); optimum "
              f"{cert.optimal_cost:.5f}, sum x0'Px0 {cert.value_function_cost:.5f}")
        print(f"local gain error |K_pi - K| / |K| = {cert.gain_error:.4f}; spectral radius {cert.spectral_radius:.5f}")
    return 0 if cert.verdict != "unstable" else 1


def _cmd_evaluate(args):
    import gymnasium as gym

    from ..rl import evaluate, lqr_policy, standard_evaluation_states

    from .._registry import SPECS, env_id

    if args.env not in SPECS:
        raise HoverlabError(f"--env must be one of {', '.join(SPECS)}, got {args.env!r}", option="--env")
    if args.action_level:  # the id of the same task at that level (each id has its own episode length)
        args.env = env_id(SPECS[args.env][0], args.action_level)
    env = gym.make(args.env)
    policy = _policy(args.policy, env.unwrapped)
    starts = standard_evaluation_states(env.unwrapped)
    res = evaluate(env, policy, starts)
    doc = {"env": args.env, "policy": args.policy, "mean_cost": res["mean_cost"], "mean_return": res["mean_return"],
           "crash_rate": res["crash_rate"], "episodes": len(starts)}
    if args.policy != "lqr" and env.unwrapped.level.value == "motors":
        doc["lqr_mean_cost"] = evaluate(env, lqr_policy(env.unwrapped), starts)["mean_cost"]
    print(dump_json(doc) if args.json else "\n".join(f"{k}: {v}" for k, v in doc.items()))
    return 0


def run(args) -> int:
    return args.rl_func(args)
