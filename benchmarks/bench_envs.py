"""Environment steps per second: one env through gym.make, the raw env, and the native vector env
(N = 64, 1024, 16 384), motor level. Baseline in the same run: Gymnasium's CartPole-v1 through gym.make.
Medians of repeats; run with OPENBLAS_NUM_THREADS=1."""

from __future__ import annotations

import statistics
import sys
import time

import gymnasium as gym
import numpy as np

import hoverlab.rl  # noqa: F401  (registers the ids)
from hoverlab.rl import HoverVectorEnv


def single_rate(env, steps, repeats=5):
    samples = []
    action = np.zeros(env.action_space.shape, dtype=env.action_space.dtype) if hasattr(env.action_space, "shape") \
        and env.action_space.shape else 0
    for _ in range(repeats):
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        samples.append(steps / (time.perf_counter() - t0))
    return statistics.median(samples)


def vector_rate(n, steps, repeats=3):
    env = HoverVectorEnv(n)
    actions = np.zeros((n, 2))
    samples = []
    for _ in range(repeats):
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(actions)
        samples.append(n * steps / (time.perf_counter() - t0))
    return statistics.median(samples)


def main(quick: bool = False):
    k = 0.2 if quick else 1.0
    cartpole = single_rate(gym.make("CartPole-v1"), int(20000 * k))
    rows = [("CartPole-v1 via gym.make (baseline)", cartpole),
            ("hoverlab/PlanarHover-v0 via gym.make", single_rate(gym.make("hoverlab/PlanarHover-v0"), int(20000 * k))),
            ("PlanarHoverEnv, no wrappers", single_rate(gym.make("hoverlab/PlanarHover-v0").unwrapped, int(20000 * k))),
            ("hoverlab/QuadHover-v0 via gym.make", single_rate(gym.make("hoverlab/QuadHover-v0"), int(2000 * k)))]
    for n in (64, 1024, 16384):
        rows.append((f"HoverVectorEnv N={n}", vector_rate(n, max(5, int(20000 * k / max(1, n // 64))))))
    print(f"{'environment':40s} {'steps/s':>14s} {'us/step':>9s} {'x CartPole':>11s}")
    for name, rate in rows:
        print(f"{name:40s} {rate:14,.0f} {1e6 / rate:9.2f} {rate / cartpole:11.2f}")
    return rows


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
