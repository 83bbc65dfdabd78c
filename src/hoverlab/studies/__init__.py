"""Studies that measure the course's claims: where LQR's fixes win (region of attraction), Lab 1's reality
gap, and Lecture 1's plug-in levels. Each takes a seed, returns a frozen result with its numbers, writes its
figure (``result.figure(path)``, PNG) and lists its ``claims()`` in the tour's shape."""

from ._plugin_levels import PluginConfig as PluginConfig, PluginResult as PluginResult, plugin_levels as plugin_levels
from ._reality_gap import RealityGapConfig as RealityGapConfig, RealityGapResult as RealityGapResult
from ._reality_gap import export_gain as export_gain, reality_gap as reality_gap
from ._roa import ROAConfig as ROAConfig, ROAResult as ROAResult, region_of_attraction as region_of_attraction
from ._vehicle import FirmwareMotors as FirmwareMotors, ImperfectState as ImperfectState
from ._vehicle import RealisticVehicle as RealisticVehicle, pwm_to_thrust as pwm_to_thrust
from ._vehicle import thrust_to_pwm as thrust_to_pwm
