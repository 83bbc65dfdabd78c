"""``hoverlab grade LecNN solution.py``: check a student's exercise solutions."""

from __future__ import annotations

HELP = "grade a lecture's exercises: hoverlab grade Lec02 path/to/solution.py"


def add_arguments(p):
    p.add_argument("lecture", help="Lec01 … Lec05 (or 1 … 5)")
    p.add_argument("solution", help="path to your solution .py file")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def run(args) -> int:
    from ..grading import grade
    from ._common import dump_json

    report = grade(args.lecture, args.solution)
    print(dump_json(report.as_dict()) if args.json else report.text())
    return 0 if report.all_passed else 1
