"""Lab 1's reality gap: the exported Crazyflie LQR gain, optimal on the nominal model, flown on realistic
vehicles (motor lag, latency, PWM quantization and curve, battery sag, sensor noise and bias, mass +-10 %),
and a retune chosen over randomized realistic vehicles that recovers most of the loss."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import HoverlabError, positive
from ..analysis import linearize
from ..control import Actuator, LQRHover, bryson, lqr, scale_input_weight
from ..crazyflie import DEFAULT_X_MAX
from ..models import Quadrotor, QuadrotorParams
from ..sensing import PerfectEstimator
from ._common import claim, cost, fly, pyplot, recovered, save
from ._vehicle import FirmwareMotors, ImperfectState, RealisticVehicle

#: the Bryson maxima of ``hoverlab export`` (m, m/s, rad, rad/s)
EXPORT_X_MAX = np.array(DEFAULT_X_MAX, float)
#: plant, sensing and motor rate, Hz
PLANT_HZ = 500.0
#: the start of every flight: 0.2 m off in x and y, 0.1 m low (error state, SI)
START = np.array([0.2, 0.2, -0.1] + [0.0] * 9)


def export_gain(model: Quadrotor, R_scale: float = 1.0, position_scale: float = 1.0,
                rate_hz: float = 500.0) -> tuple[np.ndarray, float]:
    """The gain ``hoverlab export`` writes (sampled-data LQR for a loop at ``rate_hz``, Bryson on
    :data:`EXPORT_X_MAX`, R raised until the motors can deliver it), with ``R`` times ``R_scale`` and the
    position maxima times ``position_scale``. Returns ``(K, rho)`` with ``rho`` the factor the motor fit
    applied."""
    A, B = linearize(model, error_state=True)
    _, u_eq = model.equilibrium()
    x_max = EXPORT_X_MAX.copy()
    x_max[0:3] *= position_scale
    Q, R = bryson(x_max, np.minimum(model.u_max - u_eq, u_eq - model.u_min))
    dt = 1.0 / positive("rate_hz", rate_hz, unit="Hz")
    res, rho, _ = scale_input_weight(A, B, Q, R, EXPORT_X_MAX, u_eq, model.u_min, model.u_max, dt=dt)
    if R_scale != 1.0:
        res = lqr(A, B, Q, R * rho * R_scale, dt=dt)
    return res.K, rho


@dataclass(frozen=True)
class RealityGapConfig:
    vehicles: int = 8  #: randomized realistic vehicles per evaluation
    T: float = 4.0  #: flight time, s
    rate_hz: float = 500.0  #: controller rate, Hz (the export's)
    R_scales: tuple = (1.0, 0.3, 0.1)  #: retune candidates: R (after the motor fit) times this
    position_scales: tuple = (1.0, 0.5, 0.25)  #: retune candidates: Bryson position maxima times this
    vehicle: RealisticVehicle = field(default_factory=RealisticVehicle)

    def __post_init__(self):
        positive("vehicles", self.vehicles)
        positive("T", self.T, unit="s")
        if not self.R_scales or not self.position_scales:
            raise HoverlabError("R_scales and position_scales must each hold at least one candidate")


@dataclass(frozen=True)
class RealityGapResult:
    """Costs (Bryson ``Q``, ``R`` of the export, integral over ``T``; mean over vehicles) and the RMS
    position error over the last half of the flight (m) of the exported gain on the nominal model, on the
    realistic vehicles, and of the retune on fresh realistic vehicles (a held-out draw)."""

    seed: int
    nominal_cost: float
    realistic_cost: float
    retuned_cost: float
    nominal_rms_m: float
    realistic_rms_m: float
    retuned_rms_m: float
    realistic_recovered: float  #: fraction of realistic vehicles back within 0.1 m and 0.1 rad
    retuned_recovered: float
    retune: dict  #: the chosen R_scale, position_scale, and the mean training cost of each candidate
    traces: dict = field(repr=False, default_factory=dict)  #: t (s) and z (m) per case, for the figure

    @property
    def degradation(self) -> float:
        """realistic cost / nominal cost."""
        return self.realistic_cost / self.nominal_cost

    @property
    def recovered_share(self) -> float:
        """Share of the lost cost the retune wins back: (realistic - retuned) / (realistic - nominal)."""
        return (self.realistic_cost - self.retuned_cost) / (self.realistic_cost - self.nominal_cost)

    def as_dict(self) -> dict:
        return {"seed": self.seed, "nominal_cost": self.nominal_cost, "realistic_cost": self.realistic_cost,
                "retuned_cost": self.retuned_cost, "degradation": self.degradation,
                "recovered_share": self.recovered_share, "nominal_rms_m": self.nominal_rms_m,
                "realistic_rms_m": self.realistic_rms_m, "retuned_rms_m": self.retuned_rms_m,
                "realistic_recovered": self.realistic_recovered, "retuned_recovered": self.retuned_recovered,
                "retune": self.retune}

    def figure(self, path):
        plt = pyplot()
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
        names = ["danh nghĩa", "thực tế", "thực tế, chỉnh lại"]
        a1.bar(names, [self.nominal_cost, self.realistic_cost, self.retuned_cost], color=["C2", "C3", "C0"])
        a1.set_ylabel("cost ∫(eᵀQe + ΔuᵀRΔu) dt, trung bình [s]")
        a1.set_title(f"Gain LQR xuất ra: cost ×{self.degradation:.2f} trên xe thực tế")
        for key, color, label in (("nominal", "C2", "danh nghĩa"), ("realistic", "C3", "thực tế (gain xuất ra)"),
                                  ("retuned", "C0", "thực tế, chỉnh lại")):
            t, z = self.traces[key]
            a2.plot(t, z, color=color, lw=0.8, alpha=0.6)
            a2.plot([], [], color=color, label=label)
        a2.set_xlabel("t [s]")
        a2.set_ylabel("sai lệch độ cao z [m]")
        a2.set_title("độ cao, vài xe (khối lượng ±10 %, pin sụt)")
        a2.legend(fontsize=7)
        return save(fig, path)

    def claims(self) -> list[dict]:
        return [claim(5, "Lab 1: gain tối ưu trong mô hình vẫn phải chỉnh lại trên drone thật",
                      f"exported gain: cost {self.nominal_cost:.3g} on the nominal model, {self.realistic_cost:.3g} "
                      f"(x{self.degradation:.2f}) on realistic vehicles, RMS position {1e3 * self.nominal_rms_m:.0f} "
                      f"-> {1e3 * self.realistic_rms_m:.0f} mm; retune (R x {self.retune['R_scale']:g}, position "
                      f"maxima x {self.retune['position_scale']:g}) on fresh vehicles: cost {self.retuned_cost:.3g}, "
                      f"RMS {1e3 * self.retuned_rms_m:.0f} mm ({100 * self.recovered_share:.0f} % of the loss won back)",
                      "holds" if self.degradation > 1.05 else "fails",
                      "The gain is optimal for a model without motor lag, latency, PWM curve and quantization, "
                      "battery sag, sensor bias and mass error; those cost real performance, and a retune over "
                      "randomized realistic vehicles (not on the nominal model) buys part of it back.")]


def _fly(model, K, x0, cfg, realistic, rng_seed, mass=None):
    v = cfg.vehicle
    if realistic:
        plant = Quadrotor(model.params.replace(mass=mass))
        est = [ImperfectState(model, v, rate_hz=PLANT_HZ)]
        act = FirmwareMotors(plant, v, rate_hz=PLANT_HZ)
    else:
        plant, est, act = model, [PerfectEstimator(model, rate_hz=PLANT_HZ)], Actuator(model, rate_hz=PLANT_HZ)
    ctrl = LQRHover(model, K, rate_hz=cfg.rate_hz)
    log = fly(plant, ctrl, x0, cfg.T, blocks_before=est, actuator=act, plant_rate_hz=PLANT_HZ, seed=rng_seed)
    return plant, log


def _score(model, plant, log, Q, R):
    t, xs = log["x"]
    half = t >= t[-1] / 2
    rms = float(np.sqrt(np.mean(np.sum(xs[half][..., 0:3] ** 2, axis=-1))))
    # the cost about the nominal hover thrust, the same yardstick for every vehicle
    c = cost(model, log, Q, R)
    return float(np.mean(c)), rms, float(np.mean(recovered(plant, log))), xs[:, :, 2]


def reality_gap(seed: int = 0, config: RealityGapConfig | None = None) -> RealityGapResult:
    """Fly the exported gain nominal vs realistic, retune over one randomized draw (``seed``) and report the
    retune on a fresh draw (``seed + 1``)."""
    cfg = config or RealityGapConfig()
    model = Quadrotor(QuadrotorParams.crazyflie())
    _, u_eq = model.equilibrium()
    Q, R = bryson(EXPORT_X_MAX, np.minimum(model.u_max - u_eq, u_eq - model.u_min))
    x0 = np.broadcast_to(model.from_error_state(START), (cfg.vehicles, 13)).copy()
    rng = np.random.default_rng(seed)
    train_mass = cfg.vehicle.sample_mass(model.params.mass, cfg.vehicles, rng)
    test_mass = cfg.vehicle.sample_mass(model.params.mass, cfg.vehicles, rng)
    K0, _ = export_gain(model, rate_hz=cfg.rate_hz)
    plant, log = _fly(model, K0, x0[:1], cfg, False, seed)
    nominal_cost, nominal_rms, _, z_nom = _score(model, plant, log, Q, R)
    t = log["x"][0]
    plant, log = _fly(model, K0, x0, cfg, True, seed + 1, test_mass)
    real_cost, real_rms, real_rec, z_real = _score(model, plant, log, Q, R)
    candidates = {}
    for rs in cfg.R_scales:
        for ps in cfg.position_scales:
            K, _ = export_gain(model, rs, ps, cfg.rate_hz)
            plant, log = _fly(model, K, x0, cfg, True, seed, train_mass)
            candidates[(rs, ps)] = (_score(model, plant, log, Q, R)[0], K)
    (rs, ps), (_, K_best) = min(candidates.items(), key=lambda kv: kv[1][0])
    plant, log = _fly(model, K_best, x0, cfg, True, seed + 1, test_mass)
    tuned_cost, tuned_rms, tuned_rec, z_tuned = _score(model, plant, log, Q, R)
    retune = {"R_scale": rs, "position_scale": ps,
              "train_costs": {f"R x {a:g}, position x {b:g}": float(v[0]) for (a, b), v in candidates.items()}}
    traces = {"nominal": (t, z_nom), "realistic": (t, z_real[:, :4]), "retuned": (t, z_tuned[:, :4])}
    return RealityGapResult(seed, nominal_cost, real_cost, tuned_cost, nominal_rms, real_rms, tuned_rms, real_rec,
                            tuned_rec, retune, traces)
