"""One timing procedure for both sides of ``bench_anchors.py`` (standard library only: the crazyflow side
imports it in the anchors venv, the hoverlab side in the project's)."""

from __future__ import annotations

import os
import statistics
import time


def cpu_seconds() -> float:
    """User + system CPU seconds of this process, all its threads together."""
    t = os.times()
    return t.user + t.system


class Timer:
    """Calls per wall second of ``step()``, in timed blocks of about ``seconds`` each.

    :meth:`warm_up` makes the first call alone (JIT compilation on both sides: reported as ``first_call_s``,
    never counted in a rate) and three more to size the blocks. :meth:`block` times one block; ``sync()``
    waits for asynchronous work (JAX's dispatch) at its end. ``cpu_per_wall`` is the process's CPU seconds
    per wall second over a block: how many cores the step kept busy (under load it also drops when the
    scheduler gives the process less than it asks for).
    """

    def __init__(self, step, sync=lambda: None, seconds: float = 1.5):
        self.step, self.sync, self.seconds = step, sync, float(seconds)
        self.first_call_s, self.calls_per_block = None, None
        self.rates, self.cores = [], []

    def warm_up(self) -> float:
        t0 = time.perf_counter()
        self.step()
        self.sync()
        self.first_call_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(3):
            self.step()
        self.sync()
        per_call = (time.perf_counter() - t0) / 3
        self.calls_per_block = max(3, int(self.seconds / max(per_call, 1e-7)))
        return self.first_call_s

    def block(self) -> float:
        k = self.calls_per_block
        c0, t0 = cpu_seconds(), time.perf_counter()
        for _ in range(k):
            self.step()
        self.sync()
        wall = time.perf_counter() - t0
        self.rates.append(k / wall)
        self.cores.append((cpu_seconds() - c0) / wall)
        return self.rates[-1]

    def summary(self) -> dict:
        return {"first_call_s": self.first_call_s, "calls_per_block": self.calls_per_block,
                "calls_per_s": list(self.rates), "calls_per_s_median": statistics.median(self.rates),
                "cpu_per_wall": list(self.cores), "cpu_per_wall_median": statistics.median(self.cores)}
