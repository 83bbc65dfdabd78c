"""``hoverlab lecture N``: one lecture's demo (figures under ``--out/lecNN``, written atomically)."""

from __future__ import annotations

import pathlib

from ._common import dump_json
from ._staging import relocate, staged_folder
from ._table import claims_table

HELP = "run one lecture's demo (1-5)"


def add_arguments(p):
    p.add_argument("number", type=int, choices=range(1, 6))
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--width", type=int, default=80, help="terminal width of the claims table (default 80)")
    p.add_argument("--json", action="store_true", help="print the lecture's numbers as JSON")


def run(args) -> int:
    from .. import lectures

    out = pathlib.Path(args.out)
    with staged_folder(out) as stage:
        result = lectures.run_lecture(args.number, stage)
        doc = relocate(result.as_dict(), stage, out)
    if args.json:
        print(dump_json(doc))
        return 0
    print(f"Lecture {args.number} — {result.title}")
    print(claims_table([result], width=args.width))
    print("figures:", ", ".join(doc["figures"]))
    return 0
