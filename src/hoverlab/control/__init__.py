"""Controllers: open loop, P/PD/PID, linear state feedback, LQR, and actuator-realism checks."""

from ._actuator import ActuatorDemand as ActuatorDemand, ActuatorLimitWarning as ActuatorLimitWarning
from ._actuator import actuator_demand as actuator_demand, scale_input_weight as scale_input_weight
from ._feedback import OpenLoop as OpenLoop, StateFeedback as StateFeedback
from ._lqr import LQRResult as LQRResult, bryson as bryson, lqr as lqr, quadratic_cost as quadratic_cost
from ._lqr import sampled_data_weights as sampled_data_weights
from ._pid import PID as PID, AntiWindup as AntiWindup, DerivativeOn as DerivativeOn
from ._cascade import Actuator as Actuator, AttitudeController as AttitudeController, LQRHover as LQRHover
from ._cascade import Mixer as Mixer, PositionController as PositionController
