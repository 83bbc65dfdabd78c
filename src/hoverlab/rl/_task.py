"""The planar hover/tracking task shared by the single and the vectorized environments.

Everything is batched over ``N`` vehicles (arrays of shape ``(N, ...)``): the single environment is
``N = 1`` with a scalar fast path for the motor level that the tests check against this reference.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from .._validate import HoverlabError, as_vector, choice, positive
from ..control import AttitudeController, Mixer, PositionController, bryson
from ..control._cascade import Actuator
from ..models import PlanarQuadrotor, PlanarQuadrotorParams
from ..sensing import PerfectEstimator
from ..sim import step
from ..stack import FlightLoop
from .._block import Block
from ._randomization import DomainRandomization


class ActionLevel(str, Enum):
    """Where the policy sits in the stack (Lecture 1's three plug-in points)."""

    MOTORS = "motors"  #: rotor thrusts; replaces the attitude controller
    ATTITUDE = "attitude"  #: collective thrust + attitude setpoint; replaces the position controller
    WAYPOINT = "waypoint"  #: position setpoint; replaces the planner


#: default policy rates (Hz) per level
CONTROL_HZ = {ActionLevel.MOTORS: 100.0, ActionLevel.ATTITUDE: 50.0, ActionLevel.WAYPOINT: 10.0}
#: largest acceptable deviations of [y, z, theta, vy, vz, omega] (m, m, rad, m/s, m/s, rad/s): Bryson maxima
#: for the reward and the scale of the observation
X_MAX = np.array([0.5, 0.5, 0.3, 1.0, 1.0, 3.0])
TILT_MAX = 0.5  # rad, attitude-level setpoint range
#: observations are errors in units of x_max, clipped to +-OBS_BOUND (far beyond any recoverable state)
OBS_BOUND = 50.0
WAYPOINT_RANGE = 1.0  # m, waypoint-level offset range


class _Command(Block):
    """Publishes the environment's latest command on the bus, as the plug-in block of the stack."""

    def __init__(self, name, signal, rate_hz, size):
        self.name, self.signal, self.rate_hz, self.size = name, signal, rate_hz, size
        self.value = None
        self.outputs = {}

    def reset(self, bus, rng):
        return {}

    def update(self, t, bus):
        return {self.signal: self.value}


class PlanarTask:
    """Dynamics, action mapping, observation and reward of the planar hover/tracking task."""

    nx = 6
    action_dim = 2
    state_names = PlanarQuadrotor.state.names
    wind_dim = 2

    def __init__(self, num: int, action_level="motors", params: PlanarQuadrotorParams | None = None,
                 control_hz: float | None = None, physics_hz: float | None = None, x_max=None,
                 init_scale: float = 0.5, wind=None, obs_noise_std: float = 0.0,
                 randomization: DomainRandomization | None = None, mismatch: dict | None = None,
                 action_rate_penalty: float = 0.0, crash_penalty: float = 100.0, trim: str = "true",
                 position_limit: float = 2.0, reference=None):
        self.num = int(num)
        self.level = choice("action_level", action_level, ActionLevel)
        self.nominal = params or self._default_params()
        self.control_hz = positive("control_hz", control_hz or CONTROL_HZ[self.level], unit="Hz")
        default_physics = 200.0 if self.level is ActionLevel.MOTORS else 500.0
        self.physics_hz = positive("physics_hz", physics_hz or default_physics, unit="Hz")
        ratio = self.physics_hz / self.control_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise HoverlabError(f"physics_hz ({self.physics_hz:g}) must be a whole multiple of control_hz "
                                f"({self.control_hz:g})")
        self.substeps = int(round(ratio))
        self.dt = 1.0 / self.control_hz
        self.x_max = self._default_x_max() if x_max is None else as_vector("x_max", x_max, self._default_x_max().size)
        self.init_scale = positive("init_scale", init_scale, allow_zero=True)
        self.wind = np.zeros(self.wind_dim) if wind is None else as_vector("wind", wind, self.wind_dim)
        self.obs_noise_std = positive("obs_noise_std", obs_noise_std, allow_zero=True)
        self.randomization = randomization
        unknown = set(mismatch or {}) - {"mass", "inertia", "arm", "motor"}
        if unknown:
            raise HoverlabError(f"unknown mismatch keys {sorted(unknown)}; expected some of mass, inertia, arm, motor")
        self.mismatch = dict(mismatch or {})
        self.action_rate_penalty = positive("action_rate_penalty", action_rate_penalty, allow_zero=True)
        self.crash_penalty = positive("crash_penalty", crash_penalty, allow_zero=True)
        if trim not in ("true", "nominal"):
            raise HoverlabError(f"trim must be 'true' (action 0 hovers the actual vehicle) or 'nominal', got {trim!r}")
        self.trim = trim
        self.position_limit = positive("position_limit", position_limit, unit="m")
        self.reference = reference  # callable t -> (pos (2,), vel (2,)) or None for hover at the origin
        self.nominal_model = self._nominal_model()
        self._stack = None
        h = self.nominal.hover_rotor_thrust
        self.u_scale_nominal = min(h, self.nominal.rotor_thrust_max - h)
        _, self.R = bryson(self.x_max, [self.u_scale_nominal] * self.nominal_model.nu)
        self.Q = np.diag(1.0 / self.x_max**2)
        self.set_vehicles(np.ones(self.num), np.ones(self.num), np.ones(self.num), np.ones(self.num),
                          np.zeros((self.num, self.wind_dim)))

    # -- vehicles -------------------------------------------------------------------------------
    def set_vehicles(self, mass, inertia, arm, motor, wind):
        """Per-vehicle scale factors on the nominal parameters (times ``mismatch``) and wind forces (N)."""
        self.factors = {"mass": np.asarray(mass, float), "inertia": np.asarray(inertia, float),
                        "arm": np.asarray(arm, float), "motor": np.asarray(motor, float),
                        "wind": np.asarray(wind, float)}
        scale = {k: self.factors[k] * self.mismatch.get(k, 1.0) for k in ("mass", "inertia", "arm", "motor")}
        self.true = self._true_params(scale)
        self.motor = scale["motor"]
        self.model = type(self.nominal_model)(self.true)
        self.f_ext = self.factors["wind"] + self.wind
        # command (before the motor gain) that hovers each vehicle, and the half-range of the action
        vehicle = self.true if self.trim == "true" else self.nominal
        gain = self.motor if self.trim == "true" else np.ones(self.num)
        self.u_hover_cmd = np.broadcast_to(np.asarray(vehicle.hover_rotor_thrust, float) / gain, (self.num,)).copy()
        self.u_scale = np.minimum(self.u_hover_cmd, self.nominal.rotor_thrust_max - self.u_hover_cmd)
        self.u_hover_true = np.asarray(self.true.hover_rotor_thrust, float) * np.ones(self.num)
        if self._stack is not None:  # keep the controllers' state, swap the vehicles under them
            self._stack.plant = self.model
            for b in self._stack.blocks:
                if isinstance(b, Actuator):
                    b.plant, b.gain = self.model, np.asarray(self.motor, float)

    def _true_params(self, scale):
        p = self.nominal
        return p.replace(mass=p.mass * scale["mass"], inertia=p.inertia * scale["inertia"], arm=p.arm * scale["arm"])

    def sample_vehicles(self, rng, idx=None):
        """Draw new vehicles (all, or those in ``idx``) from the domain randomization."""
        dr = self.randomization or DomainRandomization.off()
        n = self.num if idx is None else len(idx)
        draw = dr.sample(rng, n, self.wind_dim)
        factors = {k: v.copy() for k, v in self.factors.items()}
        for k, v in draw.items():
            if idx is None:
                factors[k] = v
            else:
                factors[k][idx] = v
        self.set_vehicles(**factors)

    # -- reference --------------------------------------------------------------------------------
    def target(self, t):
        """Reference state [y, z, 0, vy, vz, 0] at time t (s) for each vehicle."""
        ref = np.zeros((self.num, 6))
        if self.reference is not None:
            pos, vel = self.reference(np.broadcast_to(np.asarray(t, float), (self.num,)))
            ref[:, 0:2] = np.asarray(pos).T
            ref[:, 3:5] = np.asarray(vel).T
        return ref

    def _default_x_max(self):
        return X_MAX.copy()

    def _default_params(self):
        return PlanarQuadrotorParams.crazyflie()

    def _nominal_model(self):
        return PlanarQuadrotor(self.nominal)

    def initial_states(self, rng, n):
        return rng.uniform(-1.0, 1.0, size=(n, self.x_max.size)) * self.x_max * self.init_scale

    def lift(self, x):
        """States as the plant holds them (identity here; the 3D task maps error states to quaternions)."""
        return np.asarray(x, float)

    # -- observation and reward --------------------------------------------------------------------
    def observe(self, x, t, rng=None):
        err = x - self.target(t)
        err[:, 2] = (err[:, 2] + np.pi) % (2 * np.pi) - np.pi
        obs = err / self.x_max
        if self.obs_noise_std > 0 and rng is not None:
            obs = obs + self.obs_noise_std * rng.standard_normal(obs.shape)
        if self.reference is not None:
            obs = np.concatenate([obs, self.target(t)[:, 3:5] / self.x_max[3:5]], axis=1)
        return np.clip(np.nan_to_num(obs, nan=0.0), -OBS_BOUND, OBS_BOUND).astype(np.float32)

    @property
    def obs_dim(self):
        return 6 + (2 if self.reference is not None else 0)

    def cost_rate(self, x, u_true, t):
        """Instantaneous quadratic cost e'Qe + du'R du (per second), du about the true hover thrust."""
        err = x - self.target(t)
        err[:, 2] = (err[:, 2] + np.pi) % (2 * np.pi) - np.pi
        du = u_true - self.u_hover_true[:, None]
        return np.einsum("ni,ij,nj->n", err, self.Q, err) + np.einsum("ni,ij,nj->n", du, self.R, du)

    def crashed(self, x, t):
        err = x - self.target(t)
        return (np.abs(err[:, 0]) > self.position_limit) | (np.abs(err[:, 1]) > self.position_limit) | \
            (np.abs(x[:, 2]) > np.pi / 2) | ~np.all(np.isfinite(x), axis=1)

    # -- actions -----------------------------------------------------------------------------------
    def rotor_command(self, a):
        """Motor level: normalized actions -> commanded rotor thrusts (N), clipped to the limits."""
        cmd = self.u_hover_cmd[:, None] + a * self.u_scale[:, None]
        return np.clip(cmd, 0.0, self.nominal.rotor_thrust_max)

    def setpoint(self, a, t):
        """Attitude level -> [F, theta]; waypoint level -> [y, z] (relative to the reference)."""
        if self.level is ActionLevel.ATTITUDE:
            h_total = 2 * self.u_hover_cmd * (self.motor if self.trim == "true" else 1.0)
            spread = np.minimum(h_total, 2 * self.nominal.rotor_thrust_max - h_total)
            return np.stack([h_total + a[:, 0] * spread, a[:, 1] * TILT_MAX], axis=1)
        return self.target(t)[:, 0:2] + a * WAYPOINT_RANGE

    # -- the inner stack for the attitude and waypoint levels --------------------------------------
    def stack(self):
        if self._stack is None:
            nominal = self.nominal_model
            blocks = [PerfectEstimator(nominal, rate_hz=self.physics_hz)]
            if self.level is ActionLevel.WAYPOINT:
                self._command = _Command("planner", "waypoint", self.control_hz, 2)
                blocks += [self._command, PositionController(nominal, rate_hz=min(100.0, self.physics_hz))]
            else:
                self._command = _Command("position", "attitude_sp", self.control_hz, 2)
                blocks.append(self._command)
            att_rate = min(500.0, self.physics_hz)
            blocks += [AttitudeController(nominal, rate_hz=att_rate), Mixer(nominal, rate_hz=att_rate),
                       Actuator(self.model, rate_hz=self.physics_hz, gain=self.motor)]
            self._stack = FlightLoop(self.model, blocks, plant_rate_hz=self.physics_hz, divergence_bound=1e6)
        return self._stack

    def advance(self, x, a, t, rng):
        """One environment step from states ``x`` (N, 6) with actions ``a`` (N, 2). Returns
        ``(x_next, u_true_mean, cost)`` with the cost integrated over the step (trapezoid on substeps)."""
        dt_phys = 1.0 / self.physics_hz
        if self.level is ActionLevel.MOTORS:
            u_true = np.clip(self.motor[:, None] * self.rotor_command(a), 0.0, self.model.u_max)
            cost = 0.5 * self.cost_rate(x, u_true, t) * dt_phys
            for k in range(self.substeps):
                x = self.model.project(step("rk4", lambda z: self.model.f(z, u_true, self.f_ext), x, dt_phys))
                w = 0.5 if k == self.substeps - 1 else 1.0
                cost = cost + w * self.cost_rate(x, u_true, np.asarray(t) + (k + 1) * dt_phys) * dt_phys
            return x, u_true, cost
        loop = self.stack()
        loop.bus["x"] = x
        loop.bus["f_ext"] = self.f_ext
        self._command.value = self.setpoint(a, t)
        cost = 0.0
        for k in range(self.substeps):
            loop.advance(1)
            cost = cost + self.cost_rate(loop.bus["x"], loop.bus["u"], np.asarray(t) + (k + 1) * dt_phys) * dt_phys
        return loop.bus["x"].copy(), loop.bus["u"].copy(), cost

    def start_stack(self, x, rng, idx=None):
        """(Re)start the inner loops: all vehicles, or only those in ``idx`` (the others keep flying)."""
        if self.level is ActionLevel.MOTORS:
            return
        if idx is None or self._stack is None:
            self._stack = None
            self.stack().start(x, rng, log=False)
            return
        for b in self._stack.blocks:
            if hasattr(b, "reset_indices"):
                b.reset_indices(idx)
