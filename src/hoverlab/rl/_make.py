"""Factories behind the registered ids (``hoverlab._registry`` names them as strings, so registering imports
nothing heavy). Each id is one task at one action level; asking an id for another level is an error that
names the right id, because the id's TimeLimit is set for its own level."""

from __future__ import annotations

from functools import partial

from .._registry import SPECS, env_id, factory_name
from .._validate import HoverlabError


def _check_level(env_id_: str, kwargs):
    task, level, _ = SPECS[env_id_]
    asked = kwargs.pop("action_level", level)
    asked = getattr(asked, "value", asked)
    if asked != level:
        try:
            other = env_id(task, asked)
        except ValueError:
            raise HoverlabError(f"unknown action_level {asked!r}; expected 'motors', 'attitude' or 'waypoint'") from None
        raise HoverlabError(f"{env_id_} is the {level!r} level (its TimeLimit is set for it); for action_level "
                            f"{asked!r} make {other!r} instead")
    return task, level


def make_env(env_id_: str, **kwargs):
    """The single environment of a registered id."""
    from ._envs import PlanarHoverEnv, PlanarTrackEnv, QuadHoverEnv

    task, level = _check_level(env_id_, kwargs)
    cls = {"planar_hover": PlanarHoverEnv, "planar_track": PlanarTrackEnv, "quad_hover": QuadHoverEnv}[task]
    return cls(action_level=level, **kwargs)


def make_vector_env(env_id_: str, num_envs: int = 1, **kwargs):
    """The native :class:`HoverVectorEnv` of a registered id."""
    from ._vector import HoverVectorEnv

    task, level = _check_level(env_id_, kwargs)
    return HoverVectorEnv(num_envs=num_envs, task=task, action_level=level, **kwargs)


for _id in SPECS:
    globals()[factory_name(_id)] = partial(make_env, _id)
    globals()[factory_name(_id) + "_vector"] = partial(make_vector_env, _id)
