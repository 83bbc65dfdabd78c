"""The hover and tracking tasks: observation, reward, termination and action mapping on the engine's state.

A task owns no physics: it configures a :class:`hoverlab.engine.VehicleBatch` (nominal vehicle, randomized
true vehicles, wind, action level, loop rates, cost weights) and reads observations and crashes off its
buffer with the scalar-style functions of ``_task_kernels``. Everything is batched over ``num`` vehicles;
the single environments are ``num = 1``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._validate import HoverlabError, as_vector, choice, positive
from ..control import bryson
from ..engine import ActionLevel, ActionRanges, VehicleBatch
from ..engine import _layout as L
from ..engine._levels import LEVEL_CODE
from ..models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
from . import _task_kernels as K
from ._randomization import DomainRandomization

OBS_BOUND = K.OBS_BOUND
#: default policy rates (Hz) per level
CONTROL_HZ = {ActionLevel.MOTORS: 100.0, ActionLevel.ATTITUDE: 50.0, ActionLevel.WAYPOINT: 10.0}
#: default physics rates (Hz): the motor level needs no inner loop; the others run it at 500 Hz
PHYSICS_HZ = {ActionLevel.MOTORS: 200.0, ActionLevel.ATTITUDE: 500.0, ActionLevel.WAYPOINT: 500.0}
#: Bryson maxima of the planar error [y, z, theta, vy, vz, omega] (m, m, rad, m/s, m/s, rad/s): the reward's
#: Q and the observation's scale
X_MAX = np.array([0.5, 0.5, 0.3, 1.0, 1.0, 3.0])
#: Bryson maxima of the 12-D error state [p, v, r, w] (m, m/s, rad, rad/s)
X_MAX_3D = np.array([0.5] * 3 + [1.0] * 3 + [0.3, 0.3, 0.5] + [3.0] * 3)
RANGES = ActionRanges()
TILT_MAX = RANGES.tilt  # rad, attitude-level setpoint range
WAYPOINT_RANGE = RANGES.waypoint  # m, waypoint-level offset range
_MISMATCH_KEYS = ("mass", "inertia", "arm", "motor")


@dataclass(frozen=True)
class VehicleSpec:
    """What the planar and the 3D problems differ by (the tasks and their linear-quadratic twins): the default
    nominal parameters, the model class, the Bryson maxima of the error state, and whether the error state is
    the 12-D rotation-vector form."""

    default_params: Callable
    model: type
    x_max: np.ndarray
    error_state: bool


PLANAR = VehicleSpec(PlanarQuadrotorParams.crazyflie, PlanarQuadrotor, X_MAX, False)
QUADROTOR = VehicleSpec(QuadrotorParams.crazyflie, Quadrotor, X_MAX_3D, True)


def episode_steps(level, episode_seconds: float, control_hz: float | None = None) -> int:
    """Policy steps in an episode of ``episode_seconds`` (s) at ``level``: the one source of episode length."""
    level = choice("action_level", level, ActionLevel)
    positive("episode_seconds", episode_seconds, unit="s")
    hz = CONTROL_HZ[level] if control_hz is None else control_hz
    steps = int(round(episode_seconds * hz))
    if steps < 1:
        raise HoverlabError(f"episode_seconds = {episode_seconds:g} s is shorter than one policy step at {hz:g} Hz")
    return steps


class _HoverTask:
    """What the planar and 3D tasks share; subclasses set the vehicle."""

    vehicle: str
    nx: int
    n_err: int
    wind_dim: int

    def __init__(self, num: int, action_level="motors", params=None, control_hz: float | None = None,
                 physics_hz: float | None = None, x_max=None, init_scale: float = 0.5, wind=None,
                 obs_noise_std: float = 0.0, randomization: DomainRandomization | None = None,
                 mismatch: dict | None = None, action_rate_penalty: float = 0.0, crash_penalty: float = 100.0,
                 trim: str = "true", position_limit: float = 2.0, reference=None, motor_tau: float = 0.0,
                 method: str = "rk4", dtype=np.float64):
        self.num = int(num)
        self.level = choice("action_level", action_level, ActionLevel)
        self.nominal = params if params is not None else self.spec.default_params()
        self.nominal_model = self.spec.model(self.nominal)
        self.control_hz = float(positive("control_hz", CONTROL_HZ[self.level] if control_hz is None else control_hz,
                                         unit="Hz"))
        self.physics_hz = float(positive("physics_hz", PHYSICS_HZ[self.level] if physics_hz is None else physics_hz,
                                         unit="Hz"))
        self.dt = 1.0 / self.control_hz
        self.x_max = self.spec.x_max.copy() if x_max is None else as_vector("x_max", x_max, self.n_err)
        if np.any(self.x_max <= 0):
            raise HoverlabError(f"x_max must be > 0 in every entry (m, rad, m/s, rad/s), got {self.x_max}")
        self.init_scale = positive("init_scale", init_scale, allow_zero=True)
        self.wind = np.zeros(self.wind_dim) if wind is None else as_vector("wind", wind, self.wind_dim,
                                                                          what=" (world force, N)")
        self.obs_noise_std = positive("obs_noise_std", obs_noise_std, allow_zero=True)
        if randomization is not None and not isinstance(randomization, DomainRandomization):
            raise HoverlabError(f"randomization must be a hoverlab.rl.DomainRandomization or None, got "
                                f"{type(randomization).__name__} {randomization!r}")
        self.randomization = randomization
        if mismatch is not None and not isinstance(mismatch, dict):
            raise HoverlabError(f"mismatch must be a dict of scale factors ({', '.join(_MISMATCH_KEYS)}), got "
                                f"{type(mismatch).__name__}")
        unknown = set(mismatch or {}) - set(_MISMATCH_KEYS)
        if unknown:
            raise HoverlabError(f"unknown mismatch keys {sorted(unknown)}; expected some of {', '.join(_MISMATCH_KEYS)}")
        self.mismatch = {k: float(positive(f"mismatch[{k!r}]", v)) for k, v in (mismatch or {}).items()}
        self.action_rate_penalty = positive("action_rate_penalty", action_rate_penalty, allow_zero=True)
        self.crash_penalty = positive("crash_penalty", crash_penalty, allow_zero=True)
        if trim not in ("true", "nominal"):
            raise HoverlabError(f"trim must be 'true' (action 0 hovers the actual vehicle) or 'nominal', got {trim!r}")
        self.trim = trim
        self.position_limit = float(positive("position_limit", position_limit, unit="m"))
        if reference is not None and not callable(reference):
            raise HoverlabError("reference must be a callable t -> (position, velocity) or None")
        self.reference = reference
        h = float(self.nominal.hover_rotor_thrust)
        self.u_scale_nominal = min(h, float(self.nominal.rotor_thrust_max) - h)
        _, self.R = bryson(self.x_max, [self.u_scale_nominal] * self.nominal_model.nu)
        self.Q = np.diag(1.0 / self.x_max**2)
        self.batch = VehicleBatch(self.vehicle, self.num, self.nominal, self.level, physics_hz=self.physics_hz,
                                  control_hz=self.control_hz, method=method, motor_tau=motor_tau,
                                  cost_q=np.diag(self.Q), cost_r=np.diag(self.R), ranges=RANGES, trim=trim,
                                  dtype=dtype)
        self.substeps = self.batch.n_sub
        self._xinv = 1.0 / self.x_max
        self._obs = np.zeros((self.obs_dim, self.num), np.float32 if dtype == np.float32 else np.float64)
        self._crashed = np.zeros(self.num, bool)
        self._stack = None  # kept for callers of the 0.1 API: the inner loops now live in the engine
        self.set_vehicles(np.ones(self.num), np.ones(self.num), np.ones(self.num), np.ones(self.num),
                          np.zeros((self.num, self.wind_dim)))

    # -- vehicles -----------------------------------------------------------------------------------------
    def set_vehicles(self, mass, inertia, arm, motor, wind, idx=None):
        """Per-vehicle scale factors on the nominal parameters (times ``mismatch``) and wind forces (N)."""
        f = {"mass": mass, "inertia": inertia, "arm": arm, "motor": motor}
        scale = {k: np.asarray(v, float) * self.mismatch.get(k, 1.0) for k, v in f.items()}
        f_ext = np.asarray(wind, float) + self.wind
        self.batch.set_vehicles(self._true_params(scale), motor_gain=scale["motor"], f_ext=f_ext, idx=idx)
        if idx is None:
            self.factors = {**{k: np.asarray(v, float).copy() for k, v in f.items()}, "wind": np.asarray(wind, float)}
        else:
            for k, v in f.items():
                self.factors[k][idx] = v
            self.factors["wind"][idx] = wind

    def sample_vehicles(self, rng, idx=None):
        """Draw new vehicles (all, or those in ``idx``) from the domain randomization."""
        dr = self.randomization or DomainRandomization.off()
        n = self.num if idx is None else len(idx)
        draw = dr.sample(rng, n, self.wind_dim)
        self.set_vehicles(draw["mass"], draw["inertia"], draw["arm"], draw["motor"], draw["wind"], idx=idx)

    @property
    def true(self):
        """The true vehicles' parameters (fields are arrays over the batch)."""
        b, p = self.batch, self.nominal
        from ..engine._batch import _PLANAR_FIELDS, _QUAD_FIELDS

        rows = ((L.P_MASS, L.P_INERTIA, L.P_ARM, L.P_GRAV, L.P_FMAX) if b.planar else
                (L.Q_MASS, L.Q_IXX, L.Q_IYY, L.Q_IZZ, L.Q_ARM, L.Q_KT, L.Q_GRAV, L.Q_FMAX))
        fields = _PLANAR_FIELDS if b.planar else _QUAD_FIELDS
        return p.replace(**{f: b.B[r].astype(float) for f, r in zip(fields, rows)})

    @property
    def actuation(self):
        """The owner of trim and action scaling (:class:`hoverlab.engine.Actuation`)."""
        return self.batch.actuation

    @property
    def motor(self) -> np.ndarray:
        return self.batch.actuation.motor_gain

    @property
    def u_hover_cmd(self) -> np.ndarray:
        """Per-rotor command (N) that hovers each vehicle (before the motor gain)."""
        return self.batch.actuation.hover_rotor_cmd

    @property
    def u_scale(self) -> np.ndarray:
        """Motor level: half-range of the normalized action per rotor (N)."""
        return self.batch.actuation.rotor_scale

    @property
    def u_hover_true(self) -> np.ndarray:
        return self.batch.actuation.hover_rotor_true

    @property
    def obs_dim(self) -> int:
        return self.n_err + (2 if self.reference is not None else 0)

    @property
    def action_dim(self) -> int:
        return self.batch.action_dim

    # -- reference --------------------------------------------------------------------------------------
    def _fill_reference(self, t):
        """Reference positions/velocities at each physics step of the policy step starting at ``t`` (s)."""
        if self.reference is None:
            return
        t = np.broadcast_to(np.asarray(t, float), (self.num,))
        times = t[None, :] + np.arange(self.substeps + 1)[:, None] / self.physics_hz
        pos, vel = self.reference(times)
        d = self.wind_dim
        self.batch.T[:, 0:d] = np.moveaxis(np.asarray(pos, float), 0, 1)
        self.batch.T[:, d:2 * d] = np.moveaxis(np.asarray(vel, float), 0, 1)

    def target(self, t):
        """Reference state (planar ``[y, z, 0, vy, vz, 0]``, 3D hover ``[0.., q = 1, 0..]``) at ``t`` (s)."""
        ref = np.zeros((self.num, self.nx))
        if self.vehicle == "quadrotor":
            ref[:, 6] = 1.0
        if self.reference is not None:
            pos, vel = self.reference(np.broadcast_to(np.asarray(t, float), (self.num,)))
            d = self.wind_dim
            ref[:, 0:d] = np.asarray(pos).T
            ref[:, self.nx // 2:self.nx // 2 + d] = np.asarray(vel).T if self.vehicle == "planar" else 0.0
        return ref

    # -- states -----------------------------------------------------------------------------------------
    def initial_states(self, rng, n):
        """Uniform in ``+-init_scale * x_max`` (the error-state box; the 3D task lifts it to a quaternion)."""
        # uniform(-1, 1) drawn as 2 u - 1 (the same numbers; Generator.uniform is slow for one vehicle)
        return (2.0 * rng.random((n, self.n_err)) - 1.0) * (self.x_max * self.init_scale)

    def lift(self, x):
        return np.asarray(x, float)

    def start(self, x, idx=None):
        """Put vehicles at states ``x`` with the inner loops at hover."""
        self.batch.reset(self.lift(x), idx)

    def start_stack(self, x, rng=None, idx=None):
        """0.1 name of :meth:`start`: ``x`` holds every vehicle's state, ``idx`` the ones to restart."""
        self.start(x if idx is None else np.asarray(x)[idx], idx)

    # -- stepping and reading the state ----------------------------------------------------------------
    def step(self, a, t):
        """One policy step of every vehicle from the buffer's state with normalized actions ``a`` (num, m);
        returns ``(cost, crashed)`` arrays. Observations are then in :meth:`observation`."""
        self._fill_reference(t)
        self.batch.set_action(a)
        b = self.batch
        K.step_all(b.planar, b.B, b.G, b.T, self._obs, self._crashed, LEVEL_CODE[self.level], b.n_sub, b.att_every,
                   b.pos_every, b.method, b.dt, self._xinv, self.reference is not None, self.position_limit)
        return self.batch.cost, self._crashed.copy()

    def observation(self, rng=None) -> np.ndarray:
        """Observations ``(num, obs_dim)`` (float32) of the last :meth:`step` or :meth:`refresh`."""
        obs = self._obs.T.astype(np.float32)
        if self.obs_noise_std > 0 and rng is not None:
            obs = np.clip(obs + self.obs_noise_std * rng.standard_normal(obs.shape), -OBS_BOUND, OBS_BOUND
                          ).astype(np.float32)
        return obs

    def refresh(self, t):
        """Recompute observations and crash flags from the buffer's state at time ``t`` (after a reset)."""
        self._fill_reference(t)
        b = self.batch
        K.observe_all(b.planar, b.B, b.T, self._obs, self._crashed, 0, self._xinv, self.reference is not None,
                      self.position_limit)
        return self._crashed.copy()

    # -- the functional API of 0.1 (states passed in and out) -----------------------------------------------
    def advance(self, x, a, t, rng=None):
        """From states ``x`` (num, nx) with actions ``a``: ``(x_next, u_true, cost)``; the inner loops keep
        their memory between calls (start them with :meth:`start`)."""
        self.batch.B[:self.nx] = np.asarray(x, float).T
        cost, _ = self.step(a, t)
        return self.batch.x, self.batch.u, cost

    def observe(self, x, t, rng=None):
        """Observations of states ``x`` (num, nx) at time ``t`` (s)."""
        saved = self.batch.B[:self.nx].copy()
        self.batch.B[:self.nx] = np.asarray(x, float).T
        status = L.P_STATUS if self.vehicle == "planar" else L.Q_STATUS
        st = self.batch.B[status].copy()
        self.batch.B[status] = 0.0
        self.refresh(t)
        self.batch.B[:self.nx], self.batch.B[status] = saved, st
        return self.observation(rng)

    def crashed(self, x, t):
        """Crash flags of states ``x`` at time ``t`` (s): off the position box, flipped, or not finite."""
        saved = self.batch.B[:self.nx].copy()
        self.batch.B[:self.nx] = np.asarray(x, float).T
        flags = self.refresh(t) | ~np.all(np.isfinite(np.asarray(x, float)), axis=1)
        self.batch.B[:self.nx] = saved
        return flags


class PlanarTask(_HoverTask):
    """Planar hover/tracking: observation ``[y, z, theta, vy, vz, omega] - reference`` over ``x_max`` (plus the
    reference velocity when tracking), actions at the three levels, Bryson's quadratic cost."""

    vehicle, nx, n_err, wind_dim = "planar", 6, 6, 2
    state_names = PlanarQuadrotor.state.names

    spec = PLANAR

    def _true_params(self, s):
        p = self.nominal
        return p.replace(mass=p.mass * s["mass"], inertia=p.inertia * s["inertia"], arm=p.arm * s["arm"])


class QuadTask(_HoverTask):
    """3D hover: observation the 12-D error state ``[p, v, r, w] / x_max``; actions 4 rotor thrusts,
    ``[F, roll, pitch, yaw]`` setpoints, or an ``[x, y, z]`` waypoint."""

    vehicle, nx, n_err, wind_dim = "quadrotor", 13, 12, 3
    state_names = Quadrotor.state.names

    spec = QUADROTOR

    def _true_params(self, s):
        p, si = self.nominal, s["inertia"]
        return p.replace(mass=p.mass * s["mass"], ixx=p.ixx * si, iyy=p.iyy * si, izz=p.izz * si, arm=p.arm * s["arm"])

    def lift(self, e):
        e = np.asarray(e, float)
        return e if e.shape[-1] == 13 else self.nominal_model.from_error_state(e)
