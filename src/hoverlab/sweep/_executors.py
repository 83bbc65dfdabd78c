"""Where chunks run: this machine's cores (a process pool, the default) or a Ray cluster (Ray's task API).

An executor's :meth:`run` calls ``fn(*shared, item)`` for every item and yields ``(item, result)`` as the
results come in, in any order; the sweep writes each result as it arrives, so the order does not matter
and nothing depends on how many workers there are.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
from typing import Callable, Iterable, Iterator

from .._validate import HoverlabError

#: single-threaded BLAS in the workers: the batch is the parallelism, and it keeps results bitwise equal
_WORKER_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1"}  # one core per worker: the engine's kernels run serial inside a chunk


def _ignore_sigint():  # Ctrl-C is the parent's to handle; workers are stopped by it
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalExecutor:
    """``workers`` processes on this machine (default: all cores); ``workers=1`` runs in this process.

    The worker processes start on the first :meth:`run` and stay up for later ones (a grid of sweeps pays
    their start-up, about one ``import hoverlab``, once) until :meth:`close` or the end of a ``with`` block.
    """

    def __init__(self, workers: int | None = None):
        n = (os.cpu_count() or 1) if workers is None else workers
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise HoverlabError(f"workers must be a positive integer, got {workers!r}")
        self.workers = n
        self._pool = None

    def describe(self) -> str:
        return f"local, {self.workers} worker{'s' if self.workers > 1 else ''}"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def run(self, fn: Callable, shared: tuple, items: Iterable) -> Iterator:
        items = list(items)
        if self.workers == 1 or (len(items) <= 1 and self._pool is None):
            for item in items:
                yield item, fn(*shared, item)
            return
        if self._pool is None:
            for k, v in _WORKER_ENV.items():  # inherited by the spawned workers
                os.environ.setdefault(k, v)
            # spawn, not fork: a forked child inherits the parent's threads (BLAS, progress bar) half-stopped
            self._pool = cf.ProcessPoolExecutor(self.workers, mp_context=multiprocessing.get_context("spawn"),
                                                initializer=_ignore_sigint)
        futures = {self._pool.submit(fn, *shared, item): item for item in items}
        try:
            for fut in cf.as_completed(futures):
                yield futures[fut], fut.result()
        except BaseException:  # Ctrl-C, a failed chunk: stop the rest; what was written stays written
            for fut in futures:
                fut.cancel()
            self.close()
            raise


class RayExecutor:
    """Chunks as Ray tasks, on the cluster at ``address`` (``"auto"``: the one this machine belongs to) or
    on a local Ray instance with ``num_cpus`` CPUs (default: all) when ``address`` is None.

    A task whose worker dies (killed, out of memory, node lost) is retried by Ray up to ``max_retries``
    times. If Ray is already initialized (``ray.init`` by the caller) that cluster is used and left running.
    """

    def __init__(self, address: str | None = None, num_cpus: int | None = None, max_retries: int = 3):
        self.address, self.num_cpus, self.max_retries = address, num_cpus, int(max_retries)

    def describe(self) -> str:
        return f"ray ({self.address or 'local'})"

    def run(self, fn: Callable, shared: tuple, items: Iterable) -> Iterator:
        try:
            import ray
        except ImportError:
            raise HoverlabError("--ray needs Ray: pip install 'hoverlab[sweep]'") from None
        started = not ray.is_initialized()
        if started:
            kw = {"address": self.address} if self.address else {"num_cpus": self.num_cpus}
            ray.init(**kw, include_dashboard=False, logging_level="warning")  # Ray sets OMP_NUM_THREADS=1 per task
        try:
            task = ray.remote(num_cpus=1, max_retries=self.max_retries,
                              runtime_env={"env_vars": dict(_WORKER_ENV)})(fn)
            refs = [ray.put(s) for s in shared]
            todo = list(items)[::-1]
            window = 2 * max(1, int(ray.cluster_resources().get("CPU", 1)))  # keep every CPU busy, memory bounded
            pending = {}
            try:
                while todo or pending:
                    while todo and len(pending) < window:
                        item = todo.pop()
                        pending[task.remote(*refs, item)] = item
                    ready, _ = ray.wait(list(pending), num_returns=1)
                    for ref in ready:
                        yield pending.pop(ref), ray.get(ref)
            except BaseException:
                for ref in pending:
                    ray.cancel(ref, force=True)
                raise
        finally:
            if started:
                ray.shutdown()
