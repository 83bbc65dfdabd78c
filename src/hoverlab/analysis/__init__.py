"""Linearization, trim, stability and modes, controllability, step metrics, linearization validity."""

from ..models import jacobian as jacobian, linearize as linearize, trim as trim  # defined with the models
from ._stability import Controllability as Controllability, Mode as Mode, StabilityClass as StabilityClass
from ._stability import classify as classify, controllability as controllability, modes as modes
from ._stability import observability as observability
from ._step import StepMetrics as StepMetrics, StepResponse as StepResponse, step_metrics as step_metrics
from ._step import step_response as step_response
from ._validity import ValidityMap as ValidityMap, validity_map as validity_map
