"""``hoverlab tour``: all five lecture demos, the claims table and the HTML report."""

from __future__ import annotations

HELP = "run all five lecture demos, print the claims table, write an HTML report"


def add_arguments(p):
    p.add_argument("--out", default="hoverlab-out", help="output folder (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print the claims table as JSON")


def run(args) -> int:
    from .. import lectures

    return lectures.tour(args.out, as_json=args.json)
