"""The course's five lectures as runnable demos, and ``hoverlab tour`` that runs them all.

The code of lecture N is ``Lectures/LecNN_*/demo.py`` in the repository: a script a student reads top to
bottom and edits, using only hoverlab's public API. The package ships the same files as
``hoverlab.lectures.demos.lecNN`` (symbolic links in the repository, copied into the wheel), so an
installed ``hoverlab tour`` runs exactly the code the lecture shows.

Each demo's ``main(out_dir)`` prints nothing itself; it returns a :class:`LectureResult` with its
numbers, the seed's claims and verdicts, and the figures it wrote.
"""

from __future__ import annotations

import importlib
import pathlib
import sys
import time

from .._json import dump_json
from . import seed_code as seed_code
from ._animate import animate_planar as animate_planar
from ._common import Claim as Claim, LectureResult as LectureResult, Verdict as Verdict
from ._common import format_result as format_result, pyplot as pyplot, save_figure as save_figure
from ._report import claims_table, write_html

LECTURES = {1: "lec01", 2: "lec02", 3: "lec03", 4: "lec04", 5: "lec05"}
#: lecture number -> folder under ``Lectures/``
FOLDERS = {1: "Lec01_Robotics", 2: "Lec02_Dynamics", 3: "Lec03_Feedback", 4: "Lec04_Stability_PD", 5: "Lec05_LQR"}


def _check(number) -> int:
    if number not in LECTURES:
        raise ValueError(f"lecture must be one of {sorted(LECTURES)}, got {number}")
    return number


def demo_module(number: int):
    """The module of lecture ``number``'s demo (the file ``Lectures/LecNN_*/demo.py``)."""
    return importlib.import_module(f".demos.{LECTURES[_check(number)]}", __name__)


def run_lecture(number: int, out_dir) -> LectureResult:
    """Run one lecture's demo, writing its figures under ``out_dir/lecNN``."""
    return demo_module(number).main(pathlib.Path(out_dir) / LECTURES[_check(number)])


def run_lectures(out_dir, numbers=None, workers: int | None = None, progress=None) -> list[LectureResult]:
    """Run lectures (default all five) into ``out_dir``, ``workers`` at a time in separate processes (default:
    one per core, at most 2; 1 runs them here, in order). ``progress(number, seconds, result)`` is called as each
    finishes. Returns the results in lecture order. The lectures share nothing, so the order they run in does
    not change their numbers or figures."""
    import concurrent.futures
    import multiprocessing
    import os

    numbers = list(LECTURES) if numbers is None else [_check(n) for n in numbers]
    workers = min(2, os.cpu_count() or 1) if workers is None else int(workers)
    results = {}
    if workers <= 1 or len(numbers) == 1:
        for n in numbers:
            t0 = time.perf_counter()
            results[n] = run_lecture(n, out_dir)
            if progress:
                progress(n, time.perf_counter() - t0, results[n])
        return [results[n] for n in numbers]
    # "spawn": a clean interpreter per worker (no inherited matplotlib or thread state)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        # longest first (measured: 5, 1, 4, 2, 3), so the two workers finish together
        order = sorted(numbers, key=lambda n: -_TYPICAL_SECONDS.get(n, 0.0))
        started = {pool.submit(_timed_lecture, n, str(out_dir)): n for n in order}
        for fut in concurrent.futures.as_completed(started):
            n = started[fut]
            seconds, results[n] = fut.result()
            if progress:
                progress(n, seconds, results[n])
    return [results[n] for n in numbers]


#: typical run time of each lecture (s, this project's 2-core machine), for the order of the parallel tour
_TYPICAL_SECONDS = {1: 9.7, 2: 7.2, 3: 4.2, 4: 9.0, 5: 14.6}


def _timed_lecture(number, out_dir):
    import matplotlib

    matplotlib.use("Agg")
    t0 = time.perf_counter()
    result = run_lecture(number, out_dir)
    return time.perf_counter() - t0, result


def run_one(number: int, out: str = "hoverlab-out", as_json: bool = False) -> int:
    result = run_lecture(number, out)
    if as_json:
        print(dump_json(result.as_dict()))
        return 0
    print(format_result(result))
    return 0


def tour(out: str = "hoverlab-out", as_json: bool = False, stream=None) -> int:
    """Run all five demos; print the claims table; write figures, ``claims.json`` and ``index.html``."""
    stream = stream or (sys.stderr if as_json else sys.stdout)
    out_dir = pathlib.Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()

    def show(number, seconds, result):
        print(f"lecture {number}: {seconds:.1f} s, {len(result.figures)} figures", flush=True, file=stream)

    results = run_lectures(out_dir, progress=show)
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
          f"(explanations and corrected versions in the report; `hoverlab lecture N` prints them in full).")
    print(f"report: {report.resolve()}  ({doc['seconds']:.1f} s)")
    return 0


__all__ = ["Claim", "FOLDERS", "LectureResult", "Verdict", "animate_planar", "claims_table", "demo_module",
           "format_result", "pyplot", "run_lecture", "run_one", "save_figure", "seed_code", "tour"]
