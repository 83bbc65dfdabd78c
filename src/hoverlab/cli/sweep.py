"""``hoverlab sweep``: evaluate a controller or policy over a declared scenario space, locally or on Ray."""

from __future__ import annotations

import dataclasses

from ._common import dump_json

HELP = "evaluate a controller or policy over many randomized scenarios (local cores or Ray), resumable"


def add_arguments(p):
    p.add_argument("spec", help="sweep spec file (.toml, .json or .yaml): policy, scenarios, episodes, grid")
    p.add_argument("--out", default="runs/sweep", help="results folder; rerunning completes what is missing "
                                                       "(default %(default)s)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: all cores)")
    p.add_argument("--ray", action="store_true", help="run the chunks as Ray tasks (local Ray unless --address)")
    p.add_argument("--address", default=None, help="Ray cluster address ('auto', 'ray://head:10001'); implies --ray")
    p.add_argument("--episodes", type=int, default=None, help="override the spec's episodes")
    p.add_argument("--chunk-size", type=int, default=None, help="override the spec's chunk_size")
    p.add_argument("--seed", type=int, default=None, help="override the spec's seed")
    p.add_argument("--overwrite", action="store_true", help="discard results already in --out")
    p.add_argument("--no-report", action="store_true", help="skip the HTML report")
    p.add_argument("--json", action="store_true", help="print one JSON document (the summary)")


def run(args) -> int:
    from ..sweep import LocalExecutor, RayExecutor, load_spec, run_sweep, summarize, write_report
    from ..sweep._report import summary_table

    spec = load_spec(args.spec)
    overrides = {k: v for k, v in (("episodes", args.episodes), ("chunk_size", args.chunk_size),
                                   ("seed", args.seed)) if v is not None}
    if overrides:
        spec = dataclasses.replace(spec, **overrides)
    if args.ray or args.address:
        executor = RayExecutor(address=args.address, num_cpus=args.workers)
    else:
        executor = LocalExecutor(args.workers)
    try:
        result = run_sweep(spec, args.out, executor, overwrite=args.overwrite, progress=not args.json)
    finally:
        if isinstance(executor, LocalExecutor):
            executor.close()
    summary = summarize(result)
    report = None if args.no_report else write_report(result)
    if args.json:
        print(dump_json({**summary, "out": str(result.root), "computed_chunks": result.computed,
                         "report": str(report) if report else None}))
    else:
        print(summary_table(summary))
        print(f"{result.computed} chunk(s) computed now, results in {result.root}"
              + (f", report {report}" if report else ""))
    return 0
