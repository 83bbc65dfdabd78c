"""The course's five lectures as runnable demos, and ``hoverlab tour`` that runs them all.

Each ``lecNN.main(out_dir)`` prints nothing itself; it returns a :class:`LectureResult` with its
numbers, the seed's claims and verdicts, and the figures it wrote.
"""

from __future__ import annotations

import importlib
import pathlib
import sys
import time

from .._json import dump_json
from ._common import Claim as Claim, LectureResult as LectureResult, Verdict as Verdict
from ._report import claims_table, write_html

LECTURES = {1: "lec01", 2: "lec02", 3: "lec03", 4: "lec04", 5: "lec05"}


def run_lecture(number: int, out_dir) -> LectureResult:
    """Run one lecture's demo, writing its figures under ``out_dir/lecNN``."""
    if number not in LECTURES:
        raise ValueError(f"lecture must be one of {sorted(LECTURES)}, got {number}")
    module = importlib.import_module(f".{LECTURES[number]}", __name__)
    return module.main(pathlib.Path(out_dir) / LECTURES[number])


def demo(number: int, out_dir) -> LectureResult:
    """What each ``Lectures/LecNN_*/demo.py`` does: run lecture ``number``, write its figures straight into
    ``out_dir``, print its claims table, and return the result."""
    if number not in LECTURES:
        raise ValueError(f"lecture must be one of {sorted(LECTURES)}, got {number}")
    result = importlib.import_module(f".{LECTURES[number]}", __name__).main(pathlib.Path(out_dir))
    print(f"Lecture {number} — {result.title}")
    print(claims_table([result]))
    return result


def run_one(number: int, out: str = "hoverlab-out", as_json: bool = False) -> int:
    result = run_lecture(number, out)
    if as_json:
        print(dump_json(result.as_dict()))
        return 0
    print(f"Lecture {number} — {result.title}")
    print(claims_table([result]))
    print("figures:", ", ".join(str(f) for f in result.figures))
    return 0


def tour(out: str = "hoverlab-out", as_json: bool = False, stream=None) -> int:
    """Run all five demos; print the claims table; write figures, ``claims.json`` and ``index.html``."""
    stream = stream or (sys.stderr if as_json else sys.stdout)
    out_dir = pathlib.Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    start = time.perf_counter()
    for number in LECTURES:
        t0 = time.perf_counter()
        print(f"[{number}/5] lecture {number} ...", end="", flush=True, file=stream)
        results.append(run_lecture(number, out_dir))
        print(f" {time.perf_counter() - t0:.1f} s, {len(results[-1].figures)} figures", flush=True, file=stream)
    report = write_html(results, out_dir)
    doc = {"results": [r.as_dict() for r in results], "report": str(report),
           "seconds": time.perf_counter() - start}
    (out_dir / "claims.json").write_text(dump_json(doc), encoding="utf-8")
    if as_json:
        print(dump_json(doc))
        return 0
    print()
    print(claims_table(results))
    counts = {v: sum(c.verdict is v for r in results for c in r.claims) for v in Verdict}
    print(f"\n{counts[Verdict.HOLDS]} claims hold, {counts[Verdict.PARTLY]} partly, {counts[Verdict.FAILS]} fail "
          f"(explanations and corrected versions in the report).")
    print(f"report: {report.resolve()}  ({doc['seconds']:.1f} s)")
    return 0


__all__ = ["Claim", "LectureResult", "Verdict", "claims_table", "demo", "run_lecture", "run_one", "tour"]
