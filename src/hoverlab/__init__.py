"""hoverlab: robot dynamics and feedback control for learning RL on drones.

The package follows the Sense-Think-Act loop of Lecture 1: ``models`` (the plant), ``world``
(disturbances), ``sensing`` (sensors and estimators), ``control`` (P/PD/PID, LQR, cascades), ``sim``
(integrators and the simulation loop), ``stack`` (blocks at their own rates), ``analysis``
(linearization, stability, step metrics) and ``rl`` (Gymnasium environments and baselines).
"""

from ._validate import DivergenceError as DivergenceError, HoverlabError as HoverlabError, ShapeError as ShapeError

__version__ = "0.2.0"

# Register the Gymnasium ids (cheap: the environments are imported only when one is made).
from ._registry import register_all as _register_all  # noqa: E402

_register_all()
