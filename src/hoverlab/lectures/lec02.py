"""Lecture 2 demo: free fall vs exact hover vs a 1 % motor imbalance, and where the hover
linearization stops being true."""

from __future__ import annotations

import numpy as np

from ..analysis import linearize, validity_map
from ..control import bryson, lqr
from ..models import PlanarQuadrotor, PlanarQuadrotorParams
from ..sim import simulate
from . import _seed
from ._common import Claim, LectureResult, Verdict, figure_path, pyplot, save

TITLE = "Dynamics — viết f(x, u)"


def open_loop_runs(model, T=2.0, dt=1e-3, method="euler"):
    """The three open-loop cases of the course's demo, through hoverlab's simulator."""
    h = model.params.hover_rotor_thrust
    cases = {"off": np.zeros(2), "hover": np.array([h, h]), "imbalance": np.array([1.01 * h, 0.99 * h])}
    return {k: simulate(model, np.zeros(6), u, T=T, dt=dt, method=method, clip=False) for k, u in cases.items()}


def _draw_drone(ax, y, z, th, arm, color):
    # the body as a bar of half-span `arm` (scaled up to be visible) with the thrust axis
    scale = 6.0
    c, s = np.cos(th), np.sin(th)
    ax.plot([y - scale * arm * c, y + scale * arm * c], [z - scale * arm * s, z + scale * arm * s], color=color, lw=2)
    ax.plot([y, y - 0.25 * s], [z, z + 0.25 * c], color=color, lw=1)


def main(out_dir="hoverlab-out/lec02") -> LectureResult:
    plt = pyplot()
    params = PlanarQuadrotorParams.seed()
    model = PlanarQuadrotor(params)
    runs = open_loop_runs(model)
    rk4 = open_loop_runs(model, method="rk4")
    seed = _seed.lec2_rollouts()
    res = LectureResult(2, TITLE)
    T = 2.0
    z_fall, z_exact = runs["off"].final[1], -0.5 * params.gravity * T**2
    imb = runs["imbalance"].final
    res.numbers = {
        "free_fall_z_euler_m": z_fall, "free_fall_z_exact_m": z_exact, "free_fall_z_rk4_m": rk4["off"].final[1],
        "hover_max_abs_state": float(np.max(np.abs(runs["hover"].x))),
        "imbalance_final_y_z_theta": imb[:3].tolist(), "imbalance_turns": float(abs(imb[2]) / (2 * np.pi)),
        "matches_seed_code": float(max(np.max(np.abs(runs[k].final[:3] - seed[k])) for k in seed)),
    }
    res.claims = [
        Claim(2, "Tắt máy: rơi ~19.6m (sau 2 s)", f"z(2 s) = {z_fall:.3f} m (Euler, dt = 1 ms); exact -gT²/2 = "
              f"{z_exact:.3f} m", Verdict.HOLDS,
              f"Euler loses g*T*dt/2 = {0.5 * params.gravity * T * 1e-3 * 1000:.1f} mm: a first-order error, as its "
              f"declared order says; RK4 gives {rk4['off'].final[1]:.3f} m."),
        Claim(2, "Hover đúng: đứng yên", f"max |x| over 2 s = {res.numbers['hover_max_abs_state']:.2g}", Verdict.HOLDS,
              "Exact balance F = mg with theta = 0 is an equilibrium; it is unstable, so any error grows."),
        Claim(2, "Lệch 1%: drone xoay và văng đi",
              f"theta(2 s) = {imb[2]:.2f} rad ({res.numbers['imbalance_turns']:.1f} turns), y = {imb[0]:.2f} m, "
              f"z = {imb[1]:.2f} m", Verdict.HOLDS,
              f"A 1 % difference is M = {0.02 * params.hover_rotor_thrust * params.arm:.3g} N*m, i.e. theta_ddot = "
              f"{0.02 * params.hover_rotor_thrust * params.arm / params.inertia:.2f} rad/s^2."),
    ]

    # -- figure 1: trajectories ----------------------------------------------------------
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    labels = {"off": "tắt máy (u = 0)", "hover": "hover đúng", "imbalance": "lệch 1 %"}
    for k, tr in runs.items():
        for ax, name in zip(axes, ("y", "z", "theta")):
            ax.plot(tr.t, tr.state(name), label=labels[k])
    for ax, lab in zip(axes, ("y [m]", "z [m]", "theta [rad]")):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(lab)
    axes[0].legend()
    fig.suptitle("Open loop: rơi tự do, hover đúng, lệch lực 1 % (Euler, dt = 1 ms)")
    res.figures.append(save(fig, figure_path(out_dir, "lec02_open_loop.png")))

    # -- figure 2: filmstrip of the imbalanced drone ---------------------------------------
    fig, ax = plt.subplots(figsize=(6, 5))
    tr = runs["imbalance"]
    cmap = plt.get_cmap("viridis")
    for i, k in enumerate(np.linspace(0, len(tr.t) - 1, 21).astype(int)):
        y, z, th = tr.x[k, :3]
        _draw_drone(ax, y, z, th, params.arm, cmap(i / 20))
    ax.plot(tr.state("y"), tr.state("z"), "k:", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("Lệch 1 %: mỗi 0.1 s một khung (vàng = cuối)")
    res.figures.append(save(fig, figure_path(out_dir, "lec02_filmstrip.png")))

    # -- figure 3: validity of the linearization ------------------------------------------
    A, B = linearize(model)
    x_eq, u_eq = model.equilibrium()
    headroom = np.minimum(model.u_max - u_eq, u_eq)
    Q, R = bryson([0.5, 0.5, 0.3, 1.0, 1.0, 3.0], headroom)
    K = lqr(A, B, Q, R).K
    tilts = np.array([0.05, 0.15, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3])
    offsets = np.array([0.0, 0.5, 1.0, 2.0])
    vm = validity_map(model, K, tilts, offsets, T=2.0, dt=2e-3)
    # and the static one: how wrong is the linear f at a tilted state?
    static = []
    for th in tilts:
        x = x_eq.copy()
        x[2] = th
        exact = model.f(x, u_eq)
        approx = A @ (x - x_eq)
        static.append(np.linalg.norm(exact - approx) / np.linalg.norm(exact))
    res.numbers["validity_largest_tilt_10pct_rad"] = vm.largest_tilt_within(0.1)
    res.numbers["validity_error_by_tilt"] = dict(zip([f"{t:.2f}" for t in tilts], vm.error[:, 0].tolist()))
    res.claims.append(Claim(2, "Dùng mô hình tuyến tính khi θ lớn là ngoài miền hợp lệ",
                            f"closed-loop linear vs nonlinear error < 10 % up to tilt "
                            f"{res.numbers['validity_largest_tilt_10pct_rad']:.2f} rad; "
                            f"{vm.error[-1, 0] * 100:.0f} % at {tilts[-1]:.1f} rad", Verdict.HOLDS,
                            "Measured, not assumed: the approximation sin(theta) ~ theta breaks with saturation."))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    im = a1.imshow(np.nan_to_num(vm.error.T * 100, nan=100), origin="lower", aspect="auto", cmap="magma_r",
                   vmin=0, vmax=100)
    a1.set_xticks(np.arange(len(tilts)), [f"{t:g}" for t in tilts])
    a1.set_yticks(np.arange(len(offsets)), [f"{o:g}" for o in offsets])
    a1.grid(False)
    a1.set_xlabel("tilt ban đầu θ0 [rad]")
    a1.set_ylabel("lệch ngang ban đầu [m]")
    a1.set_title("Sai lệch tuyến tính vs phi tuyến (LQR, %)")
    fig.colorbar(im, ax=a1)
    a2.plot(tilts, vm.error[:, 0] * 100, "o-", label="vòng kín LQR, 2 s")
    a2.plot(tilts, np.array(static) * 100, "s--", label="f(x,u) vs A x tại θ0")
    a2.axhline(10, color="gray", ls=":")
    a2.set_xlabel("θ0 [rad]")
    a2.set_ylabel("sai lệch tương đối [%]")
    a2.legend()
    a2.set_title("Xấp xỉ gãy khi θ lớn")
    res.figures.append(save(fig, figure_path(out_dir, "lec02_validity.png")))
    return res
