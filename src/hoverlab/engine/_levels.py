"""Where a policy plugs into the stack: Lecture 1's three points, one enum for the stack and for RL."""

from __future__ import annotations

from enum import Enum


class ActionLevel(str, Enum):
    """The block a policy replaces, named by what the policy outputs.

    ``waypoint``: a position setpoint, flown by the position and attitude loops (replaces the planner;
    safest, lowest rate). ``attitude``: collective thrust + attitude setpoint for the attitude loop (replaces
    the position controller; the most common choice in RL-UAV work). ``motors``: rotor thrusts (replaces the
    attitude controller and mixer; hardest, needs a faithful simulator)."""

    MOTORS = "motors"
    ATTITUDE = "attitude"
    WAYPOINT = "waypoint"


#: kernel code of each level
LEVEL_CODE = {ActionLevel.MOTORS: 0, ActionLevel.ATTITUDE: 1, ActionLevel.WAYPOINT: 2}
