"""``hoverlab train``: train a hover policy and certify it against LQR."""

from __future__ import annotations

import pathlib

from .._validate import HoverlabError
from ._common import dump_json

HELP = "train a planar hover policy and certify it against LQR"


def add_arguments(p):
    p.add_argument("--algo", default="lspi", choices=["lspi", "ars", "ppo"],
                   help="lspi: least-squares policy iteration (seconds); ars: augmented random search; "
                        "ppo: Stable-Baselines3 (optional extra)")
    p.add_argument("--out", default="runs/train", help="folder for checkpoints (default %(default)s)")
    p.add_argument("--iterations", type=int, default=None, help="iterations (lspi 12, ars 300)")
    p.add_argument("--timesteps", type=int, default=300_000, help="PPO timesteps")
    p.add_argument("--target", type=float, default=0.05, help="stop within this fraction of LQR's cost (0: never)")
    p.add_argument("--residual", action="store_true", help="ARS: learn a correction on top of LQR")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args) -> int:
    from ..rl import certify
    from ..rl._train import ARSConfig, LSPIConfig, train_ars, train_lspi, train_ppo

    out = pathlib.Path(args.out)
    if args.algo == "ppo":
        model, path, history = train_ppo("planar_hover", timesteps=args.timesteps, out_dir=out, seed=args.seed,
                                         progress=not args.json)
        from ..rl import PlanarHoverLQEnv, load_policy

        cert = certify(load_policy(path, PlanarHoverLQEnv()))
        last = history[-1] if history else (args.timesteps, None, None, None)
        doc = {"algo": "ppo", "policy_file": str(path), "env_steps": last[0], "seconds": last[1],
               "eval_cost": last[2], "ratio_to_lqr": last[3], "certificate": cert.as_dict()}
    else:
        target = None if args.target <= 0 else args.target
        if args.algo == "lspi":
            if args.residual:
                raise HoverlabError("--residual is for --algo ars (LSPI already starts from scratch in seconds)")
            result = train_lspi(config=LSPIConfig(iterations=args.iterations or 12, seed=args.seed, target=target),
                                out_dir=out, progress=not args.json)
        else:
            result = train_ars(config=ARSConfig(iterations=args.iterations or 300, seed=args.seed, target=target,
                                                residual=args.residual), out_dir=out, progress=not args.json)
        cert = certify(result.policy)
        doc = {"algo": args.algo, **result.summary(), "certificate": cert.as_dict()}
    if args.json:
        print(dump_json(doc))
    else:
        for k, v in doc.items():
            if k != "certificate":
                print(f"{k}: {v}")
        print(f"certificate: {cert.verdict} — {cert.explanation}")
    return 0
