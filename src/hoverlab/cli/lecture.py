"""``hoverlab lecture N``: one lecture's demo."""

from __future__ import annotations

HELP = "run one lecture's demo (1-5)"


def add_arguments(p):
    p.add_argument("number", type=int, choices=range(1, 6))
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print the lecture's numbers as JSON")


def run(args) -> int:
    from .. import lectures

    return lectures.run_one(args.number, args.out, as_json=args.json)
