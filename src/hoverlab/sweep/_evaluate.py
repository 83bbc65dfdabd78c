"""One chunk of a sweep: its scenarios (drawn from the sweep seed and the chunk index only) and the batch
of episodes that evaluates a policy on them.

Every episode of a sweep goes through :func:`_evaluate_chunk`, on the public batched env
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``), so that a new physics engine
under that API is switched over in one place.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from .. import rl as _rl  # noqa: F401  (registers the hoverlab/ env ids)
from ._policies import make_policy
from ._spec import FACTORS, INITIAL_STATE, SCENARIO_PARAMS, PolicySpec, SweepSpec

#: result columns besides the scenario parameters: name -> (dtype, meaning)
RESULT_COLUMNS = {
    "cost": ("float64", "episode cost: minus the env's return (quadratic cost, plus its crash penalty)"),
    "steps": ("int32", "policy steps flown"),
    "crashed": ("bool", "the episode ended early (left the flight envelope)"),
    "final_error": ("float64", "distance to the target at the end, m"),
    "success": ("bool", "not crashed and final_error <= success_tolerance"),
}


@dataclass(frozen=True)
class Chunk:
    """Chunk ``index`` (a block of ``chunk_size`` scenarios) evaluated with policy number ``variant``."""

    variant: int
    index: int

    @property
    def name(self) -> str:
        return f"v{self.variant:03d}-c{self.index:07d}"


def chunk_streams(seed: int, index: int) -> tuple[np.random.Generator, int]:
    """The scenario generator and the env's reset seed of chunk ``index``: both from
    ``SeedSequence([seed, index])``, so a chunk is the same whichever worker runs it, and when."""
    scen, env = np.random.SeedSequence([int(seed), int(index)]).spawn(2)
    return np.random.default_rng(scen), int(env.generate_state(1, np.uint32)[0])


def draw_scenarios(spec: SweepSpec, index: int) -> tuple[dict[str, np.ndarray], int]:
    """Scenario parameters (name -> ``(n,)``, in :data:`SCENARIO_PARAMS` order) of chunk ``index``, and the
    seed for the env's own randomness (observation noise, autoreset) in that chunk."""
    rng, env_seed = chunk_streams(spec.seed, index)
    n = spec.chunk_episodes(index)
    return {name: spec.scenarios[name].sample(rng, n) for name in SCENARIO_PARAMS}, env_seed


def _evaluate_chunk(spec: SweepSpec, policy: PolicySpec, scenarios: dict[str, np.ndarray],
                    seed: int) -> dict[str, np.ndarray]:
    """Run one episode per scenario, all in one batched env; returns the result columns
    (:data:`RESULT_COLUMNS`), one entry per scenario.

    The scenarios go in through the vector env's reset options (declared vehicles, wind and initial states).
    """
    n = len(scenarios["mass"])
    env = gym.make_vec(spec.env, num_envs=n, vectorization_mode="vector_entry_point", **spec.env_kwargs)
    task = env.unwrapped.task
    x0 = np.stack([scenarios[k] for k in INITIAL_STATE], axis=1) + task.target(0.0)[:, :task.nx]
    obs, _ = env.reset(seed=seed, options={"vehicles": {k: scenarios[k] for k in FACTORS}, "x0": x0,
                                           "wind": np.stack([scenarios["wind_y"], scenarios["wind_z"]], axis=1)})
    act = make_policy(policy, env)

    cost = np.zeros(n)
    steps = np.zeros(n, np.int32)
    crashed = np.zeros(n, bool)
    final_obs = np.array(obs, float)
    alive = np.ones(n, bool)
    while alive.any():
        obs, reward, terminated, truncated, _ = env.step(act(obs))
        cost[alive] -= reward[alive]
        steps[alive] += 1
        ended = alive & (terminated | truncated)
        crashed |= alive & terminated
        final_obs[ended] = obs[ended]
        alive &= ~ended
    env.close()
    final_error = np.hypot(*(final_obs[:, :2] * task.x_max[:2]).T)
    success = ~crashed & (final_error <= spec.success_tolerance)
    return {"cost": cost, "steps": steps, "crashed": crashed, "final_error": final_error, "success": success}


def compute_chunk(spec: SweepSpec, policy: PolicySpec, chunk: Chunk) -> dict[str, np.ndarray]:
    """The full table of a chunk: episode index, scenario parameters and results (name -> column)."""
    scenarios, env_seed = draw_scenarios(spec, chunk.index)
    n = spec.chunk_episodes(chunk.index)
    episode = chunk.index * spec.chunk_size + np.arange(n, dtype=np.int64)
    return {"episode": episode, **scenarios, **_evaluate_chunk(spec, policy, scenarios, env_seed)}
