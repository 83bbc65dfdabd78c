"""``hoverlab tour``: all five lecture demos, the claims table and the HTML report.

The demos write into a staging folder under ``--out``; only when all five and the report succeed do
their folders, ``claims.json`` and ``index.html`` move into place, so a failing tour leaves no partial
report (and an earlier complete one stays as it was).
"""

from __future__ import annotations

import pathlib
import sys
import time

from ._common import dump_json
from ._staging import relocate, staged_folder
from ._table import claims_table

HELP = "run all five lecture demos, print the claims table, write an HTML report"


def add_arguments(p):
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--width", type=int, default=80, help="terminal width of the claims table (default 80)")
    p.add_argument("--workers", type=int, default=None,
                   help="lectures run at once in separate processes (default: one per core, at most 2)")
    p.add_argument("--json", action="store_true", help="print the claims table as JSON")


def run(args) -> int:
    from .. import lectures
    from ..lectures import Verdict, write_html

    out = pathlib.Path(args.out)
    stream = sys.stderr if args.json else sys.stdout
    start = time.perf_counter()
    with staged_folder(out) as stage:
        def show(number, seconds, result):
            print(f"lecture {number}: {seconds:.1f} s, {len(result.figures)} figures", flush=True, file=stream)

        results = lectures.run_lectures(stage, workers=args.workers, progress=show)
        write_html(results, stage)
        doc = {"results": [r.as_dict() for r in results], "report": str(out / "index.html"),
               "seconds": time.perf_counter() - start}
        doc = relocate(doc, stage, out)
        (stage / "claims.json").write_text(dump_json(doc), encoding="utf-8")
    if args.json:
        print(dump_json(doc))
        return 0
    print()
    print(claims_table(results, width=args.width))
    counts = {v: sum(c.verdict is v for r in results for c in r.claims) for v in Verdict}
    print(f"\n{counts[Verdict.HOLDS]} claims hold, {counts[Verdict.PARTLY]} partly, {counts[Verdict.FAILS]} fail "
          f"(full text, explanations and corrected versions in the report).")
    print(f"report: {(out / 'index.html').resolve()}  ({doc['seconds']:.1f} s)")
    return 0
