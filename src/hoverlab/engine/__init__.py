"""The engine: one compiled, batched definition of the physics and the inner loops.

* ``_physics``: each vehicle's right-hand side, written once in scalar style — ``hoverlab.models`` broadcasts
  it for the reference ``f(x, u)``, the kernels compile it.
* ``_inner``: the attitude and position controllers, the mixer and the actuator, the same way.
* ``_kernels``: per-vehicle steps of the inner loops at their own rates + the plant, over structure-of-arrays
  buffers (``B[row, vehicle]``), compiled by Numba (``HOVERLAB_JIT=0`` or no Numba: the same code broadcast by
  NumPy).
* :class:`VehicleBatch`: N vehicles with their own parameters, one owner of actuation, stepped by the kernels.
"""

from ._jit import ENABLED as JIT_ENABLED, set_num_threads as set_num_threads  # noqa: F401
from ._integrate import METHOD_CODE as METHOD_CODE
from ._levels import ActionLevel as ActionLevel
from ._gains import AttitudeGains as AttitudeGains, PositionGains as PositionGains
from ._actuation import ActionRanges as ActionRanges, Actuation as Actuation
from ._batch import VehicleBatch as VehicleBatch
from ._kernels import planar_feedback_rollout as planar_feedback_rollout
