"""Where each fix of LQR wins: the region of attraction by sampling, single-point LQR with saturation vs
tilt gain scheduling vs MPC with thrust (and tilt) limits, planar and 3D."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import HoverlabError, positive
from ..analysis import linearize
from ..control import MPC, GainScheduled, LQRHover, lqr
from ..models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams
from ._common import bryson_weights, claim, cost, fly, peak_command_ratio, pyplot, recovered, save

CONTROLLERS = ("lqr", "scheduled", "mpc")
LABELS = {"lqr": "LQR + bão hòa", "scheduled": "gain scheduling", "mpc": "MPC (ràng buộc lực + góc nghiêng)"}


@dataclass(frozen=True)
class ROAConfig:
    """The sampled grid and the controllers' settings. Defaults are the lecture's 7 × 5 grid
    (``python -m hoverlab.studies``); the Lec05 demo (so the tour) and the tests pass smaller ones."""

    tilts: tuple = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)  #: initial tilt, rad (planar theta; 3D roll)
    offsets: tuple = (0.0, 2.0, 4.0, 6.0, 8.0)  #: initial lateral offset, m (planar y; 3D y)
    T: float = 4.0  #: flight time, s
    rate_hz: float = 100.0  #: controller rate, Hz (MPC step 10 ms: 20 steps span 0.2 s)
    horizon: int = 20  #: MPC horizon, steps
    mpc_tilt_max: float = 0.6  #: MPC's bound on the predicted tilt, rad
    schedule_tilts: tuple = tuple(np.round(np.linspace(-1.5, 1.5, 13), 6))  #: grid of the gain schedule, rad

    def __post_init__(self):
        positive("T", self.T, unit="s")
        positive("rate_hz", self.rate_hz, unit="Hz")
        if len(self.tilts) < 1 or len(self.offsets) < 1:
            raise HoverlabError("tilts and offsets must each hold at least one value")


@dataclass(frozen=True)
class ROAResult:
    """Per controller: ``recovered[name]`` (tilts x offsets, bool), ``cost[name]`` (same shape, the quadratic
    Bryson cost over ``T``), ``peak[name]`` (largest commanded rotor thrust / f_max); ``mpc_stats``."""

    vehicle: str
    seed: int
    tilts: np.ndarray
    offsets: np.ndarray
    recovered: dict
    cost: dict
    peak: dict
    mpc_stats: dict
    aggressive: dict = field(default_factory=dict)  #: a start where saturated LQR fails and a fix recovers

    def fraction(self, name: str) -> float:
        return float(np.mean(self.recovered[name]))

    def common_cost(self, name: str) -> float:
        """Median cost over the starts every controller recovers from (comparable across controllers)."""
        mask = np.logical_and.reduce([self.recovered[c] for c in CONTROLLERS])
        return float(np.median(self.cost[name][mask])) if np.any(mask) else float("nan")

    def as_dict(self) -> dict:
        return {"vehicle": self.vehicle, "seed": self.seed, "tilts_rad": self.tilts.tolist(),
                "offsets_m": self.offsets.tolist(),
                "fraction_recovered": {c: self.fraction(c) for c in CONTROLLERS},
                "median_cost_common": {c: self.common_cost(c) for c in CONTROLLERS},
                "peak_command_over_limit": {c: float(np.max(self.peak[c])) for c in CONTROLLERS},
                "recovered": {c: self.recovered[c].astype(int).tolist() for c in CONTROLLERS},
                "mpc_stats": self.mpc_stats, "aggressive": self.aggressive}

    def figure(self, path):
        """Recovered / not per start for each controller (a map), and the peak thrust command (PNG)."""
        plt = pyplot()
        fig, axes = plt.subplots(1, len(CONTROLLERS) + 1, figsize=(15.5, 3.4))
        for ax, c in zip(axes, CONTROLLERS):
            ax.imshow(self.recovered[c].T.astype(float), origin="lower", cmap="RdYlGn", vmin=0, vmax=1,
                      aspect="auto", extent=_extent(self.tilts, self.offsets))
            ax.set_xlabel("góc nghiêng ban đầu [rad]")
            ax.set_ylabel("lệch ngang ban đầu [m]")
            ax.set_title(f"{LABELS[c]}: {100 * self.fraction(c):.0f} % về hover", fontsize=9)
            ax.grid(False)
        ax = axes[-1]
        for c in CONTROLLERS:
            ax.semilogy(self.tilts, np.max(self.peak[c], axis=1), "o-", label=LABELS[c])
        ax.axhline(1.0, color="k", ls="--", lw=0.8, label="f_max")
        ax.set_xlabel("góc nghiêng ban đầu [rad]")
        ax.set_ylabel("lực rotor lệnh lớn nhất / f_max")
        ax.set_title("lệnh lớn nhất trên mọi lệch ngang ban đầu", fontsize=9)
        # beside the panel: inside it, the legend would hide part of the gain-scheduling curve
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
        name = {"planar": "phẳng", "3d": "3D"}.get(self.vehicle, self.vehicle)
        fig.suptitle(f"Miền hút (xe {name}): xanh = về hover (cuối chuyến < 0.1 m, < 0.1 rad; không lúc nào tụt quá "
                     "1 m), đỏ = không về (rơi, lật hoặc chưa tới khi hết giờ bay)", fontsize=10)
        return save(fig, path)

    def claims(self) -> list[dict]:
        f = {c: self.fraction(c) for c in CONTROLLERS}
        best = max(("scheduled", "mpc"), key=lambda c: f[c])
        peak = {c: float(np.max(self.peak[c])) for c in CONTROLLERS}
        rows = [claim(5, "LQR chỉ tối ưu/đúng quanh điểm tuyến tính hóa; không xử lý ràng buộc cứng (thrust)",
                      f"{self.vehicle}, {self.recovered['lqr'].size} starts (tilt {self.tilts.min():.1f}-"
                      f"{self.tilts.max():.1f} rad x offset {self.offsets.min():.0f}-{self.offsets.max():.0f} m): "
                      f"recovered LQR+saturation {100 * f['lqr']:.0f} %, gain scheduling {100 * f['scheduled']:.0f} %, "
                      f"MPC {100 * f['mpc']:.0f} %; peak rotor command / f_max: LQR {peak['lqr']:.3g}, "
                      f"scheduled {peak['scheduled']:.3g}, MPC {peak['mpc']:.3g}",
                      "holds" if f[best] > f["lqr"] else "partly",
                      "LQR asks for thrusts far beyond the motors and the clipped command loses far starts; MPC "
                      "keeps every command within [0, f_max], and its tilt bound whenever its QP is feasible; the "
                      "tilt schedule knows that a tilted thrust also pushes sideways. MPC fell back to saturated "
                      f"LQR on {self.mpc_stats['fallbacks']} of {self.mpc_stats['steps']} steps (infeasible tilt "
                      "bound from a start already past it), counted, never silent.")]
        if self.aggressive:
            a = self.aggressive
            fixes = [c for c in ("scheduled", "mpc") if a["recovered"][c]]
            rows.append(claim(5, "MPC sinh ra để vá chỗ này (ràng buộc cứng)",
                              f"start tilt {a['tilt_rad']:.2g} rad, offset {a['offset_m']:.2g} m: saturated LQR "
                              f"{'recovers' if a['recovered']['lqr'] else 'fails'}; "
                              + ", ".join(f"{c} {'recovers' if a['recovered'][c] else 'fails'}" for c in
                                          ("scheduled", "mpc")),
                              "holds" if fixes else "fails"))
        return rows


def _extent(tilts, offsets):
    def edges(v):
        v = np.asarray(v, float)
        d = (v[1] - v[0]) / 2 if v.size > 1 else 0.5
        return v[0] - d, v[-1] + d
    return (*edges(tilts), *edges(offsets))


def _starts(model, tilts, offsets):
    TH, OFF = np.meshgrid(tilts, offsets, indexing="ij")
    if isinstance(model, Quadrotor):
        e = np.zeros((TH.size, 12))
        e[:, 6], e[:, 1] = TH.ravel(), OFF.ravel()
        return model.from_error_state(e)
    x0 = np.zeros((TH.size, 6))
    x0[:, 2], x0[:, 0] = TH.ravel(), OFF.ravel()
    return x0


def region_of_attraction(vehicle: str = "planar", seed: int = 0, config: ROAConfig | None = None) -> ROAResult:
    """Fly the grid ``tilts x offsets`` (planar quadrotor or 3D, Crazyflie numbers) with each controller.

    The flights are deterministic (perfect sensing, no wind); ``seed`` is recorded and seeds the loop's
    generator, for the studies' uniform signature.
    """
    cfg = config or ROAConfig()
    if vehicle not in ("planar", "3d"):
        raise HoverlabError(f"vehicle must be 'planar' or '3d', got {vehicle!r}")
    model = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()) if vehicle == "planar" else \
        Quadrotor(QuadrotorParams.crazyflie())
    Q, R = bryson_weights(model)
    tilts, offsets = np.asarray(cfg.tilts, float), np.asarray(cfg.offsets, float)
    x0 = _starts(model, tilts, offsets)
    K = lqr(*linearize(model, error_state=vehicle == "3d"), Q, R, dt=1.0 / cfg.rate_hz).K
    mpc = MPC(model, Q, R, rate_hz=cfg.rate_hz, horizon=cfg.horizon, tilt_max=cfg.mpc_tilt_max)
    ctrls = {"lqr": LQRHover(model, K, rate_hz=cfg.rate_hz),
             "scheduled": GainScheduled.tilt(model, Q, R, cfg.schedule_tilts, rate_hz=cfg.rate_hz), "mpc": mpc}
    shape = (tilts.size, offsets.size)
    rec, costs, peaks = {}, {}, {}
    for name, c in ctrls.items():
        log = fly(model, c, x0, cfg.T, seed=seed)
        rec[name] = recovered(model, log).reshape(shape)
        costs[name] = cost(model, log, Q, R).reshape(shape)
        peaks[name] = peak_command_ratio(model, log).reshape(shape)
    aggressive = {}
    wins = np.argwhere(~rec["lqr"] & (rec["mpc"] | rec["scheduled"]))
    if len(wins):
        i, j = wins[np.argmin(tilts[wins[:, 0]] + offsets[wins[:, 1]] / 10.0)]
        aggressive = {"tilt_rad": float(tilts[i]), "offset_m": float(offsets[j]),
                      "recovered": {c: bool(rec[c][i, j]) for c in CONTROLLERS},
                      "peak_command_over_limit": {c: float(peaks[c][i, j]) for c in CONTROLLERS}}
    return ROAResult(vehicle, seed, tilts, offsets, rec, costs, peaks, mpc.stats.as_dict(), aggressive)
