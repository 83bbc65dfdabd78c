"""The interface every block of the flight loop implements (see ``hoverlab.stack``)."""

from __future__ import annotations

import numpy as np


class Block:
    """One box of the Sense-Think-Act diagram.

    A block reads named signals from the bus and returns a dict of new values; between its updates
    the bus holds its last outputs (zero-order hold). ``outputs`` maps each output to its names and
    units, for the logs. ``rate_hz`` is how often it runs.
    """

    name: str = "block"
    rate_hz: float = 100.0
    #: signal -> (entry names, unit per entry)
    outputs: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {}

    def reset(self, bus: dict, rng: np.random.Generator) -> dict:
        """Initial outputs (called once before the first tick)."""
        return {}

    def update(self, t: float, bus: dict) -> dict:
        raise NotImplementedError
