"""Lecture 2 demo — free fall vs exact hover vs a 1 % motor imbalance, and where the hover
linearization stops being true.

Run it:  python Lectures/Lec02_Dynamics/demo.py   (or: hoverlab lecture 2)

Only hoverlab's public API is used; the course's own listing runs beside it (``seed_code``) so that
every printed claim can be checked. Figures go to ``figures/`` (README.md embeds them).
"""

import pathlib

import numpy as np

from hoverlab.analysis import classify, linearize, validity_map
from hoverlab.control import StateFeedback, bryson, lqr
from hoverlab.lectures import Claim, LectureResult, Verdict, format_result, pyplot, save_figure, seed_code
from hoverlab.models import LinearModel, PlanarQuadrotor, PlanarQuadrotorParams
from hoverlab.sim import simulate

TITLE = "Dynamics — viết f(x, u)"
HERE = pathlib.Path(__file__).resolve().parent
T, DT = 2.0, 1e-3
#: largest acceptable deviation of each state [y, z, theta, vy, vz, omega] (m, m, rad, m/s, m/s, rad/s):
#: Bryson's weights, and the scale that makes the validity norm dimensionless
X_MAX = np.array([0.5, 0.5, 0.3, 1.0, 1.0, 3.0])
TILTS = np.array([0.05, 0.15, 0.3, 0.5, 0.7, 0.9, 1.1, 1.3])
OFFSETS = np.array([0.0, 0.5, 1.0, 2.0])
VALIDITY_T = 2.0  #: s, length of each closed-loop flight of the validity map


def open_loop_runs(model, method="euler"):
    """The three open-loop cases of the course's demo, through hoverlab's simulator."""
    h = model.params.hover_rotor_thrust
    cases = {"off": np.zeros(2), "hover": np.array([h, h]), "imbalance": np.array([1.01 * h, 0.99 * h])}
    return {k: simulate(model, np.zeros(6), u, T=T, dt=DT, method=method, clip=False) for k, u in cases.items()}


def jordan_block_sizes_at_zero(A, tol=1e-9):
    """Sizes of the Jordan blocks of a nilpotent ``A`` (all eigenvalues 0), largest first, from the ranks of
    its powers: ``rank(A^(k-1)) - rank(A^k)`` blocks have size >= k."""
    n = A.shape[0]
    ranks = [n] + [np.linalg.matrix_rank(np.linalg.matrix_power(A, k), tol=tol) for k in range(1, n + 1)]
    if ranks[-1] != 0:
        raise ValueError("A is not nilpotent")
    at_least = [ranks[k - 1] - ranks[k] for k in range(1, n + 1)] + [0]
    return [k for k in range(n, 0, -1) for _ in range(at_least[k - 1] - at_least[k])]


def unclipped_departure(model, A, B, K, dx0):
    """The validity map's metric for one start ``x* + dx0``, with the nonlinear loop's rotors not clipped
    (no ``[0, f_max]``): what is left of the departure without saturation."""
    x_eq, u_eq = model.equilibrium()
    ref = simulate(LinearModel(A, B), dx0, StateFeedback(K), T=VALIDITY_T, dt=2e-3, check_stability=False)
    nl = simulate(model, x_eq + dx0, StateFeedback(K, x_eq, u_eq), T=VALIDITY_T, dt=2e-3, clip=False,
                  check_stability=False)
    return float(np.max(np.linalg.norm((nl.x - x_eq - ref.x) / X_MAX, axis=-1))
                 / np.max(np.linalg.norm(ref.x / X_MAX, axis=-1)))


def draw_drone(ax, y, z, th, arm, color, scale=6.0):
    """The body as a bar of half-span ``arm`` (m, drawn ``scale`` times larger) with its thrust axis."""
    c, s = np.cos(th), np.sin(th)
    ax.plot([y - scale * arm * c, y + scale * arm * c], [z - scale * arm * s, z + scale * arm * s], color=color, lw=2)
    ax.plot([y, y - 0.25 * s], [z, z + 0.25 * c], color=color, lw=1)


def main(out_dir=HERE / "figures") -> LectureResult:
    plt = pyplot()
    params = PlanarQuadrotorParams.seed()
    model = PlanarQuadrotor(params)
    runs = open_loop_runs(model)
    rk4 = open_loop_runs(model, method="rk4")
    seed = seed_code.lec2_rollouts()
    res = LectureResult(2, TITLE)
    z_fall, z_exact = runs["off"].final[1], -0.5 * params.gravity * T**2
    imb = runs["imbalance"].final
    A, B = linearize(model)
    x_eq, u_eq = model.equilibrium()
    # M = (F2 - F1) d with F1 = 1.01 h, F2 = 0.99 h: negative, so theta turns negative
    u_imb = np.array([1.01, 0.99]) * params.hover_rotor_thrust
    moment = float((u_imb[1] - u_imb[0]) * params.arm)
    # a pure position offset is another equilibrium: it stays where it is
    offset_run = simulate(model, x_eq + np.array([0.3, 0.2, 0, 0, 0, 0]), u_eq, T=T, dt=DT, clip=False)
    jordan = jordan_block_sizes_at_zero(A)
    res.numbers = {
        "free_fall_z_euler_m": z_fall, "free_fall_z_exact_m": z_exact, "free_fall_z_rk4_m": rk4["off"].final[1],
        "euler_free_fall_error_m": z_fall - z_exact, "euler_error_formula_m": params.gravity * T * DT / 2,
        "hover_max_abs_state": float(np.max(np.abs(runs["hover"].x))),
        "hover_class": classify(A).value, "hover_jordan_block_sizes": jordan,
        "position_offset_drift_m": float(np.max(np.abs(offset_run.x[:, :2] - offset_run.x[0, :2]))),
        "imbalance_final_y_z_theta": imb[:3].tolist(), "imbalance_turns": float(abs(imb[2]) / (2 * np.pi)),
        "imbalance_moment_Nm": moment, "imbalance_theta_ddot": moment / params.inertia,
        # against the largest moment f_max d (one rotor full, the other off)
        "imbalance_moment_over_max_moment": float(abs(moment) / params.max_moment),
        "matches_seed_code": float(max(np.max(np.abs(runs[k].final[:3] - seed[k])) for k in seed)),
    }
    res.claims = [
        Claim(2, "Tắt máy: rơi ~19.6m (sau 2 s)", f"z(2 s) = {z_fall:.3f} m (Euler, dt = 1 ms); exact -gT²/2 = "
              f"{z_exact:.3f} m", Verdict.HOLDS,
              f"Euler loses g*T*dt/2 = {params.gravity * T * DT / 2 * 1000:.2f} mm: a first-order error, as its "
              f"declared order says; RK4 gives {rk4['off'].final[1]:.3f} m."),
        Claim(2, "Hover đúng: đứng yên", f"max |x| over 2 s = {res.numbers['hover_max_abs_state']:.2g}", Verdict.HOLDS,
              "Exact balance F = mg with theta = 0 is an equilibrium, and an unstable one: a small velocity or "
              "tilt error makes the state drift away on the nonlinear model itself (a sideways velocity v0 at "
              "theta = 0 gives y = v0 t). The linearization agrees (eigenvalue 0 of multiplicity 6, in Jordan "
              f"blocks of size {' and '.join(map(str, jordan))}), but when the rightmost eigenvalue is on the "
              "imaginary axis (here all six are 0) the "
              "eigenvalues alone decide nothing for the nonlinear system. A "
              "pure position offset does not drift: "
              f"every position is an equilibrium (drift {res.numbers['position_offset_drift_m']:.1g} m in 2 s)."),
        Claim(2, "Lệch 1%: drone xoay và văng đi",
              f"theta(2 s) = {imb[2]:.2f} rad ({res.numbers['imbalance_turns']:.1f} turns), y = {imb[0]:.2f} m, "
              f"z = {imb[1]:.2f} m", Verdict.HOLDS,
              f"A +-1 % imbalance (F1 = 1.01 mg/2, F2 = 0.99 mg/2) is M = {moment:.3g} N*m, i.e. theta_ddot = "
              f"{moment / params.inertia:.2f} rad/s^2."),
    ]

    # -- figure 1: trajectories ----------------------------------------------------------
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    labels = {"off": "tắt máy (u = 0)", "hover": "hover đúng", "imbalance": "lệch 1 %"}
    for k, tr in runs.items():
        for ax, name in zip(axes, ("y", "z", "theta")):
            ax.plot(tr.t, tr.state(name), label=labels[k])
    for ax, lab in zip(axes, ("y [m]", "z [m]", "θ [rad]")):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(lab)
    axes[0].legend()
    fig.suptitle("Open loop, mô hình phi tuyến: rơi tự do, hover đúng, lệch lực 1 % (Euler, dt = 1 ms, 2 s)")
    res.figures.append(save_figure(fig, out_dir, "lec02_open_loop.png"))

    # -- figure 2: filmstrip of the imbalanced drone ---------------------------------------
    fig, ax = plt.subplots(figsize=(6, 5))
    tr = runs["imbalance"]
    cmap = plt.get_cmap("viridis")
    for i, k in enumerate(np.linspace(0, len(tr.t) - 1, 21).astype(int)):
        y, z, th = tr.x[k, :3]
        draw_drone(ax, y, z, th, params.arm, cmap(i / 20))
    ax.plot(tr.state("y"), tr.state("z"), "k:", lw=0.8, label="quỹ đạo tâm")
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.legend(fontsize=7)
    ax.set_title("Lệch 1 %: mỗi 0.1 s một khung (tím = đầu, vàng = cuối; thân vẽ to ×6)")
    res.figures.append(save_figure(fig, out_dir, "lec02_filmstrip.png"))

    # -- figure 3: validity of the linearization ------------------------------------------
    Q, R = bryson(X_MAX, np.minimum(model.u_max - u_eq, u_eq))
    K = lqr(A, B, Q, R).K
    vm = validity_map(model, K, TILTS, OFFSETS, T=VALIDITY_T, dt=2e-3, scale=X_MAX)
    # and the static one: how wrong is the linear f at a tilted state? Split it into its two terms.
    static, static_cos, static_sin, demand = [], [], [], []
    for th in TILTS:
        x = x_eq.copy()
        x[2] = th
        demand.append(float(np.max(u_eq - K @ (x - x_eq)) / model.params.rotor_thrust_max))  # first command / f_max
        exact = model.f(x, u_eq)
        gap = exact - A @ (x - x_eq)
        static.append(np.linalg.norm(gap) / np.linalg.norm(exact))
        static_sin.append(abs(gap[3]) / np.linalg.norm(exact))  # g (theta - sin theta), horizontal
        static_cos.append(abs(gap[4]) / np.linalg.norm(exact))  # g (1 - cos theta), vertical
    res.numbers["validity_horizon_s"] = VALIDITY_T
    res.numbers["validity_largest_tilt_10pct_rad"] = vm.largest_tilt_within(0.1)
    res.numbers["validity_error_by_tilt"] = dict(zip([f"{t:.2f}" for t in TILTS], vm.error[:, 0].tolist()))
    res.numbers["static_error_by_tilt"] = dict(zip([f"{t:.2f}" for t in TILTS], static))
    res.numbers["static_cos_share_at_0.5"] = float(static_cos[3] / static[3])
    res.numbers["initial_command_over_fmax_by_tilt"] = dict(zip([f"{t:.2f}" for t in TILTS], demand))
    # the first command is linear in the tilt: the tilt at which the rotor pushed up reaches f_max
    up = K[:, 2] < 0
    res.numbers["saturation_onset_tilt_rad"] = float(np.min((model.params.rotor_thrust_max - u_eq[up]) / -K[up, 2]))
    res.numbers["validity_error_by_tilt_offset_2m"] = dict(zip([f"{t:.2f}" for t in TILTS],
                                                               vm.error[:, list(OFFSETS).index(2.0)].tolist()))
    # how much of the departure is saturation? The same two loops, the nonlinear one with its rotors unclipped
    unclipped = [unclipped_departure(model, A, B, K, np.array([0, 0, th, 0, 0, 0])) for th in TILTS]
    res.numbers["validity_error_unclipped_by_tilt"] = dict(zip([f"{t:.2f}" for t in TILTS], unclipped))
    # 2 m to the side, barely tilted: the first command, and the departure with the rotors unclipped
    far = np.array([2.0, 0, TILTS[0], 0, 0, 0])
    res.numbers["initial_command_over_fmax_offset_2m_tilt_0.05"] = float(
        np.max(u_eq - K @ far) / model.params.rotor_thrust_max)
    res.numbers["validity_error_unclipped_offset_2m_tilt_0.05"] = unclipped_departure(model, A, B, K, far)
    res.claims.append(Claim(2, "Dùng mô hình tuyến tính khi θ lớn là ngoài miền hợp lệ",
                            f"closed-loop linear vs nonlinear error (no lateral offset, {VALIDITY_T:g} s) < 10 % "
                            f"up to tilt {res.numbers['validity_largest_tilt_10pct_rad']:.2f} rad; "
                            f"{vm.error[-1, 0] * 100:.0f} % at {TILTS[-1]:.1f} rad", Verdict.HOLDS,
                            "Measured, not assumed: the closed loop departs where the rotors saturate (the first "
                            f"rotor command is {demand[2]:.2f} f_max at 0.3 rad, {demand[3]:.2f} f_max at 0.5 rad). "
                            "The linear f misses g(1 - cos theta) of vertical acceleration, yet with the rotors "
                            f"unclipped the departure stays at {max(unclipped) * 100:.1f} % or less up to "
                            f"{TILTS[-1]:.1f} rad."))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    im = a1.imshow(np.nan_to_num(vm.error.T * 100, nan=100), origin="lower", aspect="auto", cmap="magma_r",
                   vmin=0, vmax=100)
    a1.set_xticks(np.arange(len(TILTS)), [f"{t:g}" for t in TILTS])
    a1.set_yticks(np.arange(len(OFFSETS)), [f"{o:g}" for o in OFFSETS])
    a1.grid(False)
    a1.set_xlabel("góc nghiêng ban đầu θ0 [rad]")
    a1.set_ylabel("lệch ngang ban đầu y0 [m]")
    a1.set_title(f"Vòng kín LQR {VALIDITY_T:g} s: phi tuyến vs tuyến tính")
    fig.colorbar(im, ax=a1, label="max‖(x_nl − x_lin)/x_max‖ / max‖x_lin/x_max‖ [%]")
    a2.plot(TILTS, vm.error[:, 0] * 100, "o-", label=f"vòng kín LQR, {VALIDITY_T:g} s (y0 = 0)")
    a2.plot(TILTS, np.array(static) * 100, "s--", label="sai số tuyến tính hóa của f: ‖f(x,u*) − A x‖/‖f‖ tại θ0")
    a2.plot(TILTS, np.array(static_cos) * 100, "^:", label="phần đứng g(1 − cos θ0)")
    a2.plot(TILTS, np.array(static_sin) * 100, "v:", label="phần ngang g(θ0 − sin θ0)")
    a2.axhline(10, color="gray", ls=":", label="ngưỡng 10 %")
    a2.set_xlabel("θ0 [rad]")
    a2.set_ylabel("sai lệch tương đối [%]")
    a2.legend(fontsize=7)
    a2.set_title("Xấp xỉ gãy khi θ lớn (vòng kín: chuẩn chia theo x_max)")
    res.figures.append(save_figure(fig, out_dir, "lec02_validity.png"))
    return res


if __name__ == "__main__":
    print(format_result(main()))
