"""``hoverlab tune``: an interactive PID/LQR tuner for the planar quadrotor in the browser (Bokeh server).

The computations live in :mod:`hoverlab.tune._model` (no web code, unit-tested on their own); the page in
``_app`` and the server in ``_server`` import Bokeh only when the tuner runs (the ``tune`` extra).
"""

from ._model import LIMITS as LIMITS, ClosedLoop as ClosedLoop, ControllerKind as ControllerKind
from ._model import StepAxis as StepAxis, TuneParams as TuneParams, TuneResult as TuneResult
from ._model import RootLocus as RootLocus, closed_loop as closed_loop, evaluate as evaluate
from ._model import parse_value as parse_value, root_locus as root_locus
from ._model import sim_horizon as sim_horizon, simulate_nonlinear as simulate_nonlinear

__all__ = ["LIMITS", "ClosedLoop", "ControllerKind", "RootLocus", "StepAxis", "TuneParams", "TuneResult", "closed_loop",
           "evaluate", "parse_value", "root_locus", "sim_horizon", "simulate_nonlinear"]
