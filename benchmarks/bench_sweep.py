"""Sweep throughput: episodes/s on 1 and 2 local workers, and Ray's local overhead against the plain
process pool, for chunks of >= 1 s (LQR on the planar hover, 5 s episodes, no baseline).

Baselines in the same run: 1 local worker (in-process) for the 2-worker speed-up (goal >= 1.8x), the
2-worker process pool for Ray on a local 2-CPU instance (goal: overhead <= 10 %). Ray's start-up is
timed separately, and so is the start of the pool's worker processes (both are paid once per session,
not per sweep: an executor keeps its workers). Medians of repeats; the machine's load
average is printed beside the numbers, since on a shared machine it bounds what 2 workers can reach.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import shutil  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from hoverlab.sweep import LocalExecutor, RayExecutor, SweepSpec, run_sweep  # noqa: E402
from hoverlab.sweep._evaluate import Chunk, compute_chunk  # noqa: E402


def _timed(spec, executor) -> float:
    out = tempfile.mkdtemp(prefix="bench_sweep_")
    try:
        t0 = time.perf_counter()
        run_sweep(spec, out, executor, progress=False)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)


def main(quick: bool = False):
    from hoverlab.engine import set_num_threads

    set_num_threads(1)  # the 1-worker baseline is one core, like each pool or Ray worker (NUMBA_NUM_THREADS=1 there)
    repeats = 1 if quick else 3
    chunk = 1000 if quick else 4000  # about 1 s of work per chunk on one core
    n_chunks = 4 if quick else 8
    spec = SweepSpec(policy="lqr", baseline=None, episodes=chunk * n_chunks, chunk_size=chunk,
                     scenarios={"mass": {"uniform": [0.8, 1.2]}, "wind_y": {"normal": [0.0, 0.01]}})
    t0 = time.perf_counter()
    compute_chunk(spec, spec.policy, Chunk(0, 0))
    t_chunk = time.perf_counter() - t0
    print(f"{n_chunks} chunks of {chunk} episodes (one chunk: {t_chunk:.2f} s), {repeats} repeat(s); "
          f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    rows = {"local, 1 worker": statistics.median(_timed(spec, LocalExecutor(1)) for _ in range(repeats))}
    warmup = SweepSpec(policy="lqr", baseline=None, episodes=4, chunk_size=2)
    with LocalExecutor(2) as pool:
        t0 = time.perf_counter()
        _timed(warmup, pool)  # start the worker processes (once per session)
        t_pool = time.perf_counter() - t0
        rows["local, 2 workers"] = statistics.median(_timed(spec, pool) for _ in range(repeats))
    try:
        import ray
    except ImportError:
        ray = None
        print("(Ray not installed: pip install 'hoverlab[sweep]'; Ray rows skipped)")
    if ray is not None:
        t0 = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, logging_level="error", log_to_driver=False)
        t_init = time.perf_counter() - t0
        _timed(warmup, RayExecutor())  # workers up
        rows["ray local, 2 CPUs"] = statistics.median(_timed(spec, RayExecutor()) for _ in range(repeats))
        ray.shutdown()

    episodes = spec.episodes
    print(f"\n{'executor':20s} {'wall s':>8s} {'episodes/s':>11s} {'vs 1 worker':>12s}")
    for name, t in rows.items():
        print(f"{name:20s} {t:8.2f} {episodes / t:11.0f} {rows['local, 1 worker'] / t:11.2f}x")
    print(f"\n2 workers: {rows['local, 1 worker'] / rows['local, 2 workers']:.2f}x the episodes/s of 1 (goal >= 1.8x); "
          f"starting the 2 worker processes took {t_pool:.1f} s once")
    if ray is not None:
        print(f"Ray local vs the local pool: {100 * (rows['ray local, 2 CPUs'] / rows['local, 2 workers'] - 1):+.1f} % "
              f"wall time (goal <= +10 %); ray.init took {t_init:.1f} s once")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return rows


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
