"""Integrators (Euler, semi-implicit Euler, RK4, exact ZOH, SciPy adaptive) and the simulation loop."""

from ._integrators import ORDER as ORDER, Method as Method, c2d as c2d, stability_polynomial as stability_polynomial
from ._integrators import step as step, step_matrix as step_matrix
from ._simulate import AdaptiveMethod as AdaptiveMethod, Trajectory as Trajectory, simulate as simulate
from ._simulate import simulate_adaptive as simulate_adaptive, simulate_linear as simulate_linear
from ._simulate import time_grid as time_grid
from ._stability_region import StepStability as StepStability, StepStabilityWarning as StepStabilityWarning
from ._stability_region import check_step_stability as check_step_stability
