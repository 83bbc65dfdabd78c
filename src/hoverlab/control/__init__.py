"""Controllers: open loop, P/PID, linear state feedback, LQR, MPC, gain scheduling, actuator-realism checks."""

from ._actuator import ActuatorDemand as ActuatorDemand, ActuatorLimitWarning as ActuatorLimitWarning
from ._actuator import actuator_demand as actuator_demand, scale_input_weight as scale_input_weight
from ._feedback import OpenLoop as OpenLoop, StateFeedback as StateFeedback
from ._lqr import LQRResult as LQRResult, bryson as bryson, lqr as lqr, quadratic_cost as quadratic_cost
from ._lqr import sampled_data_weights as sampled_data_weights
from ._pid import PID as PID, AntiWindup as AntiWindup, DerivativeOn as DerivativeOn
from ._cascade import Actuator as Actuator, AttitudeController as AttitudeController, LQRHover as LQRHover
from ._cascade import Mixer as Mixer, PositionController as PositionController
from ._mpc import MPC as MPC, LinearMPC as LinearMPC, MPCStats as MPCStats
from ._schedule import GainScheduled as GainScheduled, error_state_jacobians as error_state_jacobians
from ._schedule import error_state_rate as error_state_rate
