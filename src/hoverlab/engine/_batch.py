"""``VehicleBatch``: N vehicles, each with its own parameters, flown by the compiled kernels."""

from __future__ import annotations

import numpy as np

from .._validate import (HoverlabError, all_finite, InputTypeError, ShapeError, as_array, as_vector,
                         choice, describe, integer, positive)
from . import _layout as L
from ._actuation import ActionRanges, Actuation
from ._gains import AttitudeGains, PositionGains
from ._integrate import METHOD_CODE, Method
from ._kernels import planar_batch_step, quad_batch_step
from ._levels import LEVEL_CODE, ActionLevel

_PLANAR_FIELDS = ("mass", "inertia", "arm", "gravity", "rotor_thrust_max")
_QUAD_FIELDS = ("mass", "ixx", "iyy", "izz", "arm", "torque_per_thrust", "gravity", "rotor_thrust_max")


def _rates(physics_hz, control_hz, attitude_hz, position_hz, level):
    """Whole-number ratios between the loop rates (Hz), or a clear error."""
    def every(name, rate):
        ratio = physics_hz / rate
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise HoverlabError(f"{name} ({rate:g} Hz) must divide physics_hz ({physics_hz:g} Hz) a whole number of "
                                f"times")
        return int(round(ratio))

    n_sub = every("control_hz", control_hz)
    att = every("attitude_hz", attitude_hz) if level is not ActionLevel.MOTORS else 1
    pos = every("position_hz", position_hz) if level is ActionLevel.WAYPOINT else 1
    for name, k in (("attitude_hz", att), ("position_hz", pos)):
        if n_sub % k:
            raise HoverlabError(f"{name} must be a whole multiple of control_hz ({control_hz:g} Hz) so every policy step "
                                f"starts on an inner-loop tick")
    return n_sub, att, pos


#: the largest batch (the buffers hold about 60 numbers per vehicle)
MAX_VEHICLES = 50_000_000


class VehicleBatch:
    """``num`` planar or 3D quadrotors stepped together, one policy step at a time.

    ``vehicle`` is ``"planar"`` or ``"quadrotor"``; ``nominal`` the parameter dataclass the controllers
    believe (``PlanarQuadrotorParams`` / ``QuadrotorParams``, scalar fields). The true vehicles are set by
    :meth:`set_vehicles` (per-vehicle parameters, motor gain, wind). At ``level`` the policy's normalized action
    goes through :class:`Actuation`; the inner loops run at ``attitude_hz`` / ``position_hz`` and the plant at
    ``physics_hz`` with ``method`` (``euler``, ``semi_implicit``, ``rk4``). ``cost_q`` / ``cost_r`` are the
    diagonals of the quadratic cost (state error; rotor thrust about the true hover thrust, 1/N^2).
    The state lives in a structure-of-arrays buffer, vehicle index innermost; :attr:`x` is ``(num, nx)``.
    """

    def __init__(self, vehicle: str, num: int, nominal, level=ActionLevel.MOTORS, *, physics_hz: float = 500.0,
                 control_hz: float = 100.0, attitude_hz: float = 500.0, position_hz: float = 100.0,
                 method: str = "rk4", motor_tau: float = 0.0, cost_q=None, cost_r=None,
                 attitude_gains: AttitudeGains = AttitudeGains(), position_gains: PositionGains = PositionGains(),
                 ranges: ActionRanges = ActionRanges(), trim: str = "true", divergence_bound: float = 1e6,
                 dtype=np.float64):
        if vehicle not in ("planar", "quadrotor"):
            raise HoverlabError(f"vehicle must be 'planar' or 'quadrotor', got {vehicle!r}", "vehicle")
        num = integer("num", num, low=1, high=MAX_VEHICLES, what=" (vehicles in the batch)")
        fields = _PLANAR_FIELDS if vehicle == "planar" else _QUAD_FIELDS
        if nominal is None or not all(hasattr(nominal, f) for f in fields):
            kind = "PlanarQuadrotorParams" if vehicle == "planar" else "QuadrotorParams"
            raise InputTypeError(f"nominal must be a {kind} (vehicle {vehicle!r}), got {describe(nominal)}", "nominal")
        self.vehicle, self.num, self.nominal = vehicle, num, nominal
        self.planar = vehicle == "planar"
        self.level = choice("level", level, ActionLevel)
        self.physics_hz = float(positive("physics_hz", physics_hz, unit="Hz"))
        self.control_hz = float(positive("control_hz", control_hz, unit="Hz"))
        self.n_sub, self.att_every, self.pos_every = _rates(self.physics_hz, self.control_hz,
                                                            positive("attitude_hz", attitude_hz, unit="Hz"),
                                                            positive("position_hz", position_hz, unit="Hz"), self.level)
        self.dt = 1.0 / self.physics_hz
        self.method = METHOD_CODE[choice("method", method, Method).value]
        self.trim, self.ranges = trim, ranges
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float64, np.float32):
            raise HoverlabError(f"dtype must be float64 or float32, got {self.dtype}")
        self.nx = 6 if self.planar else 13
        self.nu = 2 if self.planar else 4
        self.action_dim = {ActionLevel.MOTORS: self.nu, ActionLevel.ATTITUDE: self.nu,
                           ActionLevel.WAYPOINT: 2 if self.planar else 3}[self.level]
        rows = L.P_ROWS if self.planar else L.Q_ROWS
        self.B = np.zeros((rows, self.num), self.dtype)
        self.G = np.zeros(L.PG_ROWS if self.planar else L.QG_ROWS)
        nref = L.P_NREF if self.planar else L.Q_NREF
        self.T = np.zeros((self.n_sub + 1, nref, self.num), self.dtype)  # reference at each physics step
        tau = positive("motor_tau", motor_tau, unit="s", allow_zero=True)
        lag = 1.0 if tau == 0 else 1.0 - np.exp(-self.dt / tau)
        n_err = 6 if self.planar else 12
        q = np.ones(n_err) if cost_q is None else as_vector("cost_q", cost_q, n_err, what=" (diagonal of Q)")
        r = np.zeros(self.nu) if cost_r is None else as_array("cost_r", cost_r)
        if r.ndim == 0:
            r = np.full(self.nu, float(r))
        r = as_vector("cost_r", r, self.nu, what=" (diagonal of R, 1/N^2)")
        self._fill_shared(attitude_gains, position_gains, lag, q, r, positive("divergence_bound", divergence_bound))
        self.set_vehicles()

    # -- parameters -------------------------------------------------------------------------------------
    def _fill_shared(self, att, pos, lag, q, r, bound):
        p, G = self.nominal, self.G
        n_rot = self.nu
        g = float(p.gravity)
        a_lim = g * np.tan(pos.tilt_max)
        a_up = n_rot * float(p.rotor_thrust_max) / float(p.mass) - g
        if self.planar:
            kpa, kpr, kir = att.per_axis(1)
            G[[L.PG_KP_ATT, L.PG_KP_RATE, L.PG_KI_RATE]] = kpa[0], kpr[0], kir[0]
            G[[L.PG_INERTIA, L.PG_ARM, L.PG_FMAX]] = p.inertia, p.arm, p.rotor_thrust_max
            G[L.PG_KP:L.PG_KP + 2], G[L.PG_KI:L.PG_KI + 2], G[L.PG_KD:L.PG_KD + 2] = pos.kp, pos.ki, pos.kd
            G[L.PG_ACC_LO:L.PG_ACC_LO + 2] = -a_lim, -g
            G[L.PG_ACC_HI:L.PG_ACC_HI + 2] = a_lim, a_up
            G[[L.PG_TILT_MAX, L.PG_TILT_RANGE, L.PG_WP_RANGE]] = pos.tilt_max, self.ranges.tilt, self.ranges.waypoint
            G[[L.PG_LAG, L.PG_GRAV, L.PG_THRUST_MAX]] = lag, g, n_rot * p.rotor_thrust_max
            G[L.PG_Q:L.PG_Q + 6], G[L.PG_R:L.PG_R + 2], G[L.PG_DIV] = q, r, bound
        else:
            kpa, kpr, kir = att.per_axis(3)
            G[L.QG_KP_ATT:L.QG_KP_ATT + 3], G[L.QG_KP_RATE:L.QG_KP_RATE + 3] = kpa, kpr
            G[L.QG_KI_RATE:L.QG_KI_RATE + 3] = kir
            G[L.QG_INERTIA:L.QG_INERTIA + 3] = p.ixx, p.iyy, p.izz
            G[[L.QG_ARM, L.QG_KT, L.QG_FMAX]] = p.arm, p.torque_per_thrust, p.rotor_thrust_max
            G[L.QG_KP:L.QG_KP + 3], G[L.QG_KI:L.QG_KI + 3], G[L.QG_KD:L.QG_KD + 3] = pos.kp, pos.ki, pos.kd
            G[L.QG_ACC_LO:L.QG_ACC_LO + 3] = -a_lim, -a_lim, -g
            G[L.QG_ACC_HI:L.QG_ACC_HI + 3] = a_lim, a_lim, a_up
            G[[L.QG_TILT_MAX, L.QG_TILT_RANGE, L.QG_WP_RANGE, L.QG_YAW_RANGE]] = (
                pos.tilt_max, self.ranges.tilt, self.ranges.waypoint, self.ranges.yaw)
            G[[L.QG_LAG, L.QG_GRAV, L.QG_THRUST_MAX]] = lag, g, n_rot * p.rotor_thrust_max
            G[L.QG_Q:L.QG_Q + 12], G[L.QG_R:L.QG_R + 4], G[L.QG_DIV] = q, r, bound

    def set_vehicles(self, params=None, motor_gain=1.0, f_ext=None, idx=None):
        """Set the true vehicles: ``params`` a parameter dataclass whose fields are scalars or arrays of the
        batch's length (default: the nominal one), ``motor_gain`` true thrust per commanded thrust, ``f_ext`` a
        constant world force (N), ``(num, 2|3)``. With ``idx`` only those vehicles change (arrays then have
        ``len(idx)`` entries)."""
        sel, n = self._selection(idx)
        p = self.nominal if params is None else params
        fields = _PLANAR_FIELDS if self.planar else _QUAD_FIELDS
        if not all(hasattr(p, f) for f in fields):
            kind = "PlanarQuadrotorParams" if self.planar else "QuadrotorParams"
            raise InputTypeError(f"params must be a {kind} for this {self.vehicle} batch, got {describe(p)}", "params")
        rows = ((L.P_MASS, L.P_INERTIA, L.P_ARM, L.P_GRAV, L.P_FMAX) if self.planar else
                (L.Q_MASS, L.Q_IXX, L.Q_IYY, L.Q_IZZ, L.Q_ARM, L.Q_KT, L.Q_GRAV, L.Q_FMAX))
        for name, row in zip(fields, rows):
            self.B[row, sel] = self._per_vehicle(f"params.{name}", getattr(p, name), n)
        self.B[L.P_GAIN if self.planar else L.Q_GAIN, sel] = self._per_vehicle(
            "motor_gain", positive("motor_gain", motor_gain), n)
        wind_dim = 2 if self.planar else 3
        if f_ext is None:
            w = np.zeros((n, wind_dim))
        else:
            w = as_vector("f_ext", f_ext, wind_dim, batched=True, what=" (world force per vehicle, N)")
            if w.ndim > 2 or (w.ndim == 2 and w.shape[0] not in (1, n)):
                raise ShapeError(f"f_ext must be ({wind_dim},) or ({n}, {wind_dim}) (N), got shape {w.shape}", "f_ext")
            w = np.broadcast_to(w, (n, wind_dim))
        f0 = L.P_FEXT if self.planar else L.Q_FEXT
        self.B[f0:f0 + wind_dim, sel] = w.T
        self._update_actuation()

    def _selection(self, idx):
        """``(selector, count)`` of the vehicles ``idx`` (all when ``None``), checked against the batch."""
        if idx is None:
            return slice(None), self.num
        sel = np.asarray(idx)
        if sel.dtype.kind not in "iu" or sel.ndim != 1 or sel.size == 0 or sel.min() < 0 or sel.max() >= self.num:
            raise HoverlabError(f"idx must be vehicle indices in 0..{self.num - 1}, got {describe(idx)}", "idx")
        return sel, sel.size

    @staticmethod
    def _per_vehicle(name, value, n):
        """A scalar or one value per selected vehicle, as ``(n,)``."""
        arr = as_array(name, value)
        if arr.ndim == 0 or arr.shape == (1,):
            return np.full(n, float(arr.reshape(-1)[0]))
        if arr.shape != (n,):
            raise ShapeError(f"{name} must be a scalar or have {n} entries (one per vehicle), got shape {arr.shape}",
                             name)
        return arr

    def _update_actuation(self):
        p, planar = self.nominal, self.planar
        mass = self.B[L.P_MASS if planar else L.Q_MASS].astype(float)
        g = self.B[L.P_GRAV if planar else L.Q_GRAV].astype(float)
        gain = self.B[L.P_GAIN if planar else L.Q_GAIN].astype(float)
        hover_true = mass * g / self.nu
        self.actuation = Actuation(self.nu, hover_true, gain, float(p.rotor_thrust_max), float(p.gravity),
                                   float(p.mass * p.gravity / self.nu), trim=self.trim, ranges=self.ranges)
        a = self.actuation
        rows = ((L.P_UREF, L.P_HOVER_CMD, L.P_ROTOR_SCALE, L.P_F_HOVER, L.P_F_SPREAD, L.P_TPA) if planar else
                (L.Q_UREF, L.Q_HOVER_CMD, L.Q_ROTOR_SCALE, L.Q_F_HOVER, L.Q_F_SPREAD, L.Q_TPA))
        for row, v in zip(rows, (hover_true, a.hover_rotor_cmd, a.rotor_scale, a.thrust_hover, a.thrust_spread,
                                 a.thrust_per_accel)):
            self.B[row] = v
        # the inner loops' rows at hover (contiguous: true rotor thrusts, action, held setpoint, held rotor command,
        # integrators), copied by reset() in one assignment
        fmax = self.B[L.P_FMAX if planar else L.Q_FMAX].astype(float)
        true = np.clip(a.motor_gain * a.hover_rotor_cmd, 0.0, fmax)
        if planar:
            self._loop_rows = (L.P_U, L.P_RI + 1)
            rows = np.zeros((L.P_RI + 1 - L.P_U, self.num))
            rows[0:2] = true
            rows[L.P_RC - L.P_U:L.P_RC - L.P_U + 2] = a.hover_rotor_cmd
            rows[L.P_SP - L.P_U] = a.thrust_hover
        else:
            self._loop_rows = (L.Q_U, L.Q_RI + 3)
            rows = np.zeros((L.Q_RI + 3 - L.Q_U, self.num))
            rows[0:4] = true
            rows[L.Q_RC - L.Q_U:L.Q_RC - L.Q_U + 4] = a.hover_rotor_cmd
            rows[L.Q_SP - L.Q_U] = a.thrust_hover
        self._hover_rows = rows.astype(self.dtype)

    # -- state ------------------------------------------------------------------------------------------
    @property
    def x(self) -> np.ndarray:
        """States, ``(num, nx)`` (a copy)."""
        return self.B[:self.nx].T.astype(float)

    @property
    def u(self) -> np.ndarray:
        """True rotor thrusts of the last physics step, ``(num, nu)``, N."""
        u0 = L.P_U if self.planar else L.Q_U
        return self.B[u0:u0 + self.nu].T.astype(float)

    @property
    def cost(self) -> np.ndarray:
        return self.B[L.P_COST if self.planar else L.Q_COST].astype(float)

    @property
    def diverged(self) -> np.ndarray:
        return self.B[L.P_STATUS if self.planar else L.Q_STATUS] != 0

    def reset(self, x, idx=None):
        """Put vehicles (all, or ``idx``) at states ``x`` (``(n, nx)``) with the inner loops at hover: held
        setpoint = hover thrust and level attitude, integrators zero, rotors at the true hover thrust."""
        sel, n = self._selection(idx)
        x = np.asarray(x, float) if type(x) is np.ndarray and x.dtype == np.float64 else as_array("x", x)
        if x.shape != (n, self.nx):
            raise ShapeError(f"x must have shape ({n}, {self.nx}) (vehicles, state entries), got {x.shape}", "x")
        if not all_finite(x):
            raise HoverlabError("x must contain only finite numbers (the vehicles' states)", "x")
        self.B[:self.nx, sel] = x.T
        r0, r1 = self._loop_rows
        self.B[r0:r1, sel] = self._hover_rows[:, sel]
        c = L.P_COST if self.planar else L.Q_COST
        self.B[c:c + 2, sel] = 0.0  # cost and status

    # -- stepping ---------------------------------------------------------------------------------------
    def set_action(self, a) -> None:
        """Normalized actions ``(num, action_dim)``, finite; clipped to [-1, 1] inside the kernel."""
        a = np.asarray(a, float) if type(a) is np.ndarray and a.dtype.kind == "f" else as_array("a", a, finite=False)
        if a.shape != (self.num, self.action_dim):
            raise ShapeError(f"a must have shape ({self.num}, {self.action_dim}) (vehicles, action entries), got "
                             f"{a.shape}", "a")
        if not all_finite(a):
            raise HoverlabError("a must contain only finite numbers (normalized actions; out-of-range values are "
                                "clipped, NaN and inf are not)", "a")
        a0 = L.P_ACT if self.planar else L.Q_ACT
        self.B[a0:a0 + self.action_dim] = a.T

    def step(self, a=None) -> np.ndarray:
        """One policy step (``n_sub`` physics steps) with actions ``a`` (or those already set); returns the
        integrated cost per vehicle."""
        if a is not None:
            self.set_action(a)
        fn = planar_batch_step if self.planar else quad_batch_step
        fn(self.B, self.G, self.T, LEVEL_CODE[self.level], self.n_sub, self.att_every, self.pos_every, self.method,
           self.dt)
        return self.cost
