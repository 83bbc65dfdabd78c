"""The Sense-Think-Act loop of Lecture 1: blocks at their own rates, logs, and the standard stack."""

from .._block import Block as Block
from ._builder import DEFAULT_RATES as DEFAULT_RATES, flight_stack as flight_stack
from ._loop import FlightLog as FlightLog, FlightLoop as FlightLoop, Series as Series
from ._planning import LEVEL_OUTPUT as LEVEL_OUTPUT, PolicyBlock as PolicyBlock, PolicyLevel as PolicyLevel
from ._planning import REPLACED_BLOCK as REPLACED_BLOCK, circle_reference as circle_reference
from ._planning import Waypoints as Waypoints
from ._plot import plot_flight as plot_flight
