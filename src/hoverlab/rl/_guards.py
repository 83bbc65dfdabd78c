"""Gymnasium episode semantics, written once: ``step`` after ``terminated`` or ``truncated`` raises.

hoverlab's rule (documented in the envs): once an episode has ended (``terminated`` or ``truncated`` is
True), calling ``step`` again raises :class:`gymnasium.error.ResetNeeded` until ``reset`` is called. This
is the behaviour Gymnasium's own ``OrderEnforcing`` wrapper has for ``step`` before the first ``reset``;
stepping a finished episode would otherwise integrate a crashed vehicle or run past the time limit and
return rewards that belong to no episode. Vector envs autoreset instead (Gymnasium's documented
``autoreset_mode``), so the guard is for single envs.

Use: create one ``EpisodeGuard`` per env; call ``guard.reset()`` in ``reset``, ``guard.before_step()`` at
the top of ``step`` and ``guard.after_step(terminated, truncated)`` before returning.
"""

from __future__ import annotations

import numpy as np
from gymnasium.error import ResetNeeded


class EpisodeGuard:
    """Tracks whether an episode is running; refuses ``step`` before ``reset`` and after the episode ended."""

    def __init__(self, env_name: str = "env"):
        self.env_name = env_name
        self.started = False
        self.finished = False
        self.reason = ""

    def reset(self) -> None:
        """A new episode begins."""
        self.started = True
        self.finished = False
        self.reason = ""

    def before_step(self) -> None:
        """Raise :class:`gymnasium.error.ResetNeeded` when there is no running episode to step."""
        if not self.started:
            raise ResetNeeded(f"{self.env_name}: call reset() before step()")
        if self.finished:
            raise ResetNeeded(f"{self.env_name}: the episode ended ({self.reason}); call reset() before step() again")

    def after_step(self, terminated, truncated) -> None:
        """Record the step's outcome; ``terminated``/``truncated`` may be bools or arrays (any True ends it)."""
        term, trunc = bool(np.any(terminated)), bool(np.any(truncated))
        if term or trunc:
            self.finished = True
            self.reason = "terminated" if term else "truncated"
