"""The registered Gymnasium ids: one per task and action level, each with the episode length that level has.

Registering is cheap (nothing heavy is imported until an environment is made), so ``import hoverlab``
registers them (``hoverlab/__init__``); ``gymnasium.make("hoverlab:hoverlab/PlanarHover-v0")`` imports it by itself.
"""

from __future__ import annotations

import gymnasium as gym

#: id -> (task, action level, episode seconds)
SPECS = {
    "hoverlab/PlanarHover-v0": ("planar_hover", "motors", 5.0),
    "hoverlab/PlanarHoverAttitude-v0": ("planar_hover", "attitude", 5.0),
    "hoverlab/PlanarHoverWaypoint-v0": ("planar_hover", "waypoint", 5.0),
    "hoverlab/PlanarTrack-v0": ("planar_track", "motors", 8.0),
    "hoverlab/PlanarTrackAttitude-v0": ("planar_track", "attitude", 8.0),
    "hoverlab/PlanarTrackWaypoint-v0": ("planar_track", "waypoint", 8.0),
    "hoverlab/QuadHover-v0": ("quad_hover", "motors", 5.0),
    "hoverlab/QuadHoverAttitude-v0": ("quad_hover", "attitude", 5.0),
    "hoverlab/QuadHoverWaypoint-v0": ("quad_hover", "waypoint", 5.0),
}
_LQ = {"hoverlab/PlanarHoverLQ-v0": ("hoverlab.rl._lq:PlanarHoverLQEnv", 1000),
       "hoverlab/QuadHoverLQ-v0": ("hoverlab.rl._lq:QuadHoverLQEnv", 1000)}


def env_id(task: str, level: str) -> str:
    """The registered id of a task at an action level."""
    for k, (t, lv, _) in SPECS.items():
        if t == task and lv == level:
            return k
    raise ValueError(f"no registered id for task {task!r} at level {level!r}")


def factory_name(env_id_: str) -> str:
    """Name of the factory of ``env_id_`` in ``hoverlab.rl._make`` (e.g. ``PlanarHoverAttitude_v0``)."""
    return env_id_.split("/", 1)[1].replace("-", "_")


def max_episode_steps(env_id_: str) -> int:
    """The registered ``max_episode_steps`` of an id (the env's own episode length at its level)."""
    return _LQ[env_id_][1] if env_id_ in _LQ else _STEPS[env_id_]


def register_all() -> None:
    for k in SPECS:
        if k not in gym.registry:
            name = factory_name(k)
            gym.register(k, entry_point=f"hoverlab.rl._make:{name}", vector_entry_point=f"hoverlab.rl._make:{name}_vector",
                         max_episode_steps=_STEPS[k])
    for k, (entry, steps) in _LQ.items():
        if k not in gym.registry:
            gym.register(k, entry_point=entry, max_episode_steps=steps)


# episode lengths without importing the task module (checked against episode_steps in the tests)
_STEPS = {k: int(round(s * {"motors": 100.0, "attitude": 50.0, "waypoint": 10.0}[lv])) for k, (_, lv, s) in SPECS.items()}
