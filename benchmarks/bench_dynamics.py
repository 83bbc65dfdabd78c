"""Batched planar-quadrotor steps per second (N = 1, 1024, 65 536; Euler and RK4).

Baseline, measured in the same run: the course's own Lecture 2 loop (one drone, a fresh
``np.array`` per call). Numbers are medians of repeats; run with OPENBLAS_NUM_THREADS=1.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np

from hoverlab.models import PlanarQuadrotor
from hoverlab.sim import step


def seed_f(x, u, m=0.03, I=1.4e-5, g=9.81, d=0.046):
    y, z, th, vy, vz, om = x
    F, M = u[0] + u[1], (u[1] - u[0]) * d
    return np.array([vy, vz, om, -F / m * np.sin(th), F / m * np.cos(th) - g, M / I])


def rate(fn, n_vehicles, steps, repeats=5):
    """Median vehicle-steps per second of ``steps`` calls of ``fn``."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            fn()
        samples.append(n_vehicles * steps / (time.perf_counter() - t0))
    return statistics.median(samples)


def main(quick: bool = False):
    model = PlanarQuadrotor()
    _, u_hover = model.equilibrium()
    x1 = np.zeros(6)
    seed_state = {"x": x1.copy()}

    def seed_step():
        seed_state["x"] = seed_state["x"] + 1e-3 * seed_f(seed_state["x"], u_hover)

    baseline = rate(seed_step, 1, 500 if quick else 5000)
    rows = []
    for method in ("euler", "rk4"):
        for n in (1, 1024, 65536):
            x = np.zeros((n, 6)) if n > 1 else np.zeros(6)
            u = np.broadcast_to(u_hover, x.shape[:-1] + (2,))
            state = {"x": x}

            def one():
                state["x"] = step(method, lambda z: model.f(z, u), state["x"], 1e-3)

            steps = max(3, int((2e5 if not quick else 2e4) / n))
            r = rate(one, n, steps)
            rows.append({"method": method, "N": n, "vehicle_steps_per_s": r, "vs_seed_loop": r / baseline})
    print(f"baseline (course's Lecture 2 loop, Euler, one drone): {baseline:,.0f} steps/s")
    print(f"{'method':6s} {'N':>6s} {'vehicle-steps/s':>16s} {'x seed loop':>12s}")
    for row in rows:
        print(f"{row['method']:6s} {row['N']:6d} {row['vehicle_steps_per_s']:16,.0f} {row['vs_seed_loop']:12.1f}")
    return {"baseline_steps_per_s": baseline, "rows": rows}


if __name__ == "__main__":
    result = main(quick="--quick" in sys.argv)
    if "--json" in sys.argv:
        print(json.dumps(result, indent=2))
