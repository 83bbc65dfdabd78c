"""Lecture 5 demo — LQR for the planar quadrotor: the seed's gain, why its simulation blows up, the Q/R
trade-off, x'Px as the value function, Bryson's rule against what the motors can give, controllability and
pole placement, LQR's guaranteed margins, and the Kalman filter + LQR = LQG.

Run it:  python Lectures/Lec05_LQR/demo.py   (or: hoverlab lecture 5)

Only hoverlab's public API is used (plus SciPy and python-control for the textbook tools).
"""

import pathlib
import warnings

import control
import numpy as np
import scipy.linalg
import scipy.signal

from hoverlab import DivergenceError
from hoverlab.analysis import controllability, linearize, observability
from hoverlab.control import StateFeedback, actuator_demand, bryson, lqr, quadratic_cost, scale_input_weight
from hoverlab.lectures import Claim, LectureResult, Verdict, format_result, pyplot, save_figure, seed_code
from hoverlab.models import LinearModel, PlanarQuadrotor, PlanarQuadrotorParams
from hoverlab.sim import StepStabilityWarning, c2d, check_step_stability, simulate, simulate_adaptive, simulate_linear
from hoverlab.studies import RealityGapConfig, ROAConfig, reality_gap, region_of_attraction

TITLE = "LQR — gain tối ưu từ mô hình"
HERE = pathlib.Path(__file__).resolve().parent
X0 = np.array([1.0, -0.5, 0.0, 0.0, 0.0, 0.0])
SEED_Q = np.diag([10, 10, 1, 1, 1, 0.1])
SEED_R = np.diag([1.0, 0.1])
#: largest acceptable deviations for Bryson's rule: 0.5 m, 0.5 m, 0.3 rad, 1 m/s, 1 m/s, 3 rad/s
X_MAX = np.array([0.5, 0.5, 0.3, 1.0, 1.0, 3.0])
#: units of K's entries: row dF [N per state unit], row M [N*m per state unit]
STATE_UNITS = ["m", "m", "rad", "m/s", "m/s", "rad/s"]


def wrench_plant(model):
    """The course's coordinates: input [dF, M] about hover, through the mixer."""
    A, B = linearize(model)
    return A, B @ np.linalg.inv(model.mixer_matrix)


def main(out_dir=HERE / "figures") -> LectureResult:
    plt = pyplot()
    res = LectureResult(5, TITLE)
    params = PlanarQuadrotorParams.seed()
    model = PlanarQuadrotor(params)
    A, Bw = wrench_plant(model)
    seed = seed_code.lec5_lqr()
    seed_lqr = lqr(A, Bw, SEED_Q, SEED_R)
    eig = seed_lqr.closed_loop_eigenvalues
    fastest = eig[np.argmax(np.abs(eig.real))]
    plant = LinearModel(A, Bw)
    # 1. the seed's own loop: forward Euler, dt = 2 ms
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            simulate(plant, X0, StateFeedback(seed_lqr.K), T=4.0, dt=0.002, method="euler")
            diverged_at = None
        except DivergenceError as exc:
            diverged_at = exc.t
    stab = check_step_stability(A - Bw @ seed_lqr.K, 0.002, "euler", warn=False)
    warned = any(issubclass(w.category, StepStabilityWarning) for w in caught)
    # 2. correct continuous simulation (stiff solver) and a sampled design at 500 Hz
    t_eval = np.linspace(0, 4, 401)
    exact = simulate_adaptive(plant, X0, StateFeedback(seed_lqr.K), T=4.0, t_eval=t_eval, method="Radau",
                              rtol=1e-7, atol=1e-10)
    zoh = check_step_stability(A - Bw @ seed_lqr.K, 0.002, "rk4", warn=False)
    # the continuous gain in a real 500 Hz controller: the ZOH sampled loop x[k+1] = (Ad - Bd K) x[k]
    Ad, Bd = c2d(A, Bw, 0.002)
    zoh_rho = float(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ seed_lqr.K))))
    dlqr = lqr(A, Bw, SEED_Q, SEED_R, dt=0.002)
    sampled = simulate(plant, X0, StateFeedback(dlqr.K), T=4.0, dt=0.0005, control_dt=0.002, check_stability=False)
    # 3. actuators: what the seed's weights and Bryson's ask of the motors
    lo, hi = model.wrench_limits()
    headroom = np.minimum(-lo, hi)
    demand_seed = actuator_demand(seed_lqr.K, X_MAX, np.zeros(2), lo, hi, ("dF", "M"), warn=False)
    Qb, Rb = bryson(X_MAX, headroom)
    bryson_lqr = lqr(A, Bw, Qb, Rb)
    demand_bryson = actuator_demand(bryson_lqr.K, X_MAX, np.zeros(2), lo, hi, ("dF", "M"), warn=False)
    fitted_lqr, rho, demand_fitted = scale_input_weight(A, Bw, Qb, Rb, X_MAX, np.zeros(2), lo, hi)
    # each channel's headroom holds with the other at hover; dF and M share the two rotors, so check the rotors too
    _, u_hover = model.equilibrium()
    demand_fitted_rotor = actuator_demand(np.linalg.inv(model.mixer_matrix) @ fitted_lqr.K, X_MAX, u_hover,
                                          model.u_min, model.u_max, warn=False)
    # 4. x'Px as the value function (P is its matrix)
    rng = np.random.default_rng(5)
    starts = rng.uniform(-1, 1, size=(12, 6)) * X_MAX
    predicted = np.array([bryson_lqr.cost_to_go(x) for x in starts])
    simulated = np.array([quadratic_cost(simulate_linear(plant, x, bryson_lqr.K, T=30.0, dt=1e-3), Qb, Rb)
                          for x in starts])
    # 5. the nonlinear vehicle with the Bryson gain on rotor thrusts (clipped to [0, f_max])
    A_r, B_r = linearize(model)
    x_eq, u_eq = model.equilibrium()
    Qr, Rr = bryson(X_MAX, np.minimum(model.u_max - u_eq, u_eq - model.u_min))
    K_rotor = lqr(A_r, B_r, Qr, Rr).K
    nonlinear = simulate(model, x_eq + X0, StateFeedback(K_rotor, x_eq, u_eq), T=6.0, dt=1e-3)
    linear_r = simulate(LinearModel(A_r, B_r), X0, StateFeedback(K_rotor), T=6.0, dt=1e-3)
    off = np.max(np.abs(nonlinear.x[:, :2] - x_eq[:2]), axis=1)  # the larger of |y|, |z| about hover [m]
    settle_2cm = float(nonlinear.t[np.nonzero(off > 0.02)[0][-1] + 1])  # |y| and |z| within 2 cm from then on
    # the seed's Euler loop, step by step: after how many steps does it stop being a number?
    x, nonfinite_step = X0.copy(), None
    with np.errstate(all="ignore"):
        for k in range(1, round(4.0 / 0.002) + 1):
            x = x + 0.002 * (A @ x - Bw @ (seed_lqr.K @ x))
            if not np.all(np.isfinite(x)):
                nonfinite_step = k
                break

    K = seed_lqr.K
    res.numbers = {
        "K_seed": K.tolist(), "K_matches_scipy": float(np.max(np.abs(K - seed["K"]))),
        "closed_loop_eigenvalues": [[z.real, z.imag] for z in eig], "fastest_eigenvalue": fastest.real,
        "seed_euler_final": seed["final"].tolist(), "hoverlab_diverged_at_s": diverged_at, "hoverlab_warned": warned,
        "euler_amplification": stab.amplification, "euler_max_stable_dt_s": stab.max_stable_dt,
        "rk4_max_stable_dt_s": zoh.max_stable_dt, "continuous_K_500hz_spectral_radius": zoh_rho,
        "exact_final": exact.final.tolist(), "dlqr_500hz_final": sampled.final.tolist(),
        "demand_ratio_seed": demand_seed.ratio.tolist(), "demand_ratio_bryson": demand_bryson.ratio.tolist(),
        "bryson_R_scale_to_fit": rho, "demand_ratio_bryson_fitted": demand_fitted.ratio.tolist(),
        "demand_ratio_bryson_fitted_rotor": demand_fitted_rotor.ratio.tolist(),
        "K_bryson": bryson_lqr.K.tolist(),
        "value_function_max_rel_error": float(np.max(np.abs(simulated - predicted) / predicted)),
        "nonlinear_final": nonlinear.final.tolist(),
        "headroom_dF_N": float(headroom[0]), "headroom_M_Nm": float(headroom[1]),
        "seed_moment_demand_Nm": float(demand_seed.ratio[1] * headroom[1]),
        "fastest_time_constant_us": float(-1e6 / fastest.real),
        "seed_euler_nonfinite_step": nonfinite_step,
        "bryson_closed_loop_eigenvalues": [[z.real, z.imag] for z in np.sort_complex(bryson_lqr.closed_loop_eigenvalues)],
        "nonlinear_settle_2cm_s": settle_2cm,
        # the height loop (z, vz) is decoupled at hover: its two poles, the others are lateral / attitude
        "bryson_height_poles": sorted(np.linalg.eigvals((A - Bw @ bryson_lqr.K)[np.ix_([1, 4], [1, 4])]).real.tolist()),
    }
    res.numbers.update(theory_sections(plt, out_dir, model, A, Bw, bryson_lqr, Qb, Rb, res.figures))
    res.claims = [
        Claim(5, "Gain K = R⁻¹BᵀP (bài in ra bằng SciPy)",
              f"hoverlab.control.lqr K = {(np.round(K, 3) + 0.0).tolist()} "
              f"(max diff to SciPy {res.numbers['K_matches_scipy']:.1e})",
              Verdict.HOLDS),
        Claim(5, "Eig hệ kín: đều Re<0", f"all Re < 0; the fastest is {fastest.real:.4g} 1/s "
              f"(time constant {-1 / fastest.real * 1e6:.0f} µs)", Verdict.HOLDS,
              "Stable, but stiff: R = 0.1 on M (N*m) is almost free, so the attitude-rate mode has λ = "
              + f"{fastest.real:,.0f}".replace(",", " ") + " 1/s."),
        Claim(5, "Sau 4s: → về gần 0 hết",
              f"the seed's loop prints {np.array2string(seed['final'], precision=3)}; hoverlab warns "
              f"(|1 + λ dt| = {stab.amplification:.0f} > 1) and stops at t = {diverged_at} s; the seed's loop "
              f"overflows at step {nonfinite_step} (t = {nonfinite_step * 0.002:.3f} s)",
              Verdict.FAILS,
              f"Forward Euler is stable here only for dt <= 2/|λ| = {stab.max_stable_dt * 1e6:.0f} µs (RK4: "
              f"{zoh.max_stable_dt * 1e6:.0f} µs), far below the seed's 2 ms. Correct versions: a stiff solver "
              f"(Radau) gives |x(4 s)| = "
              f"{np.linalg.norm(exact.final):.2e}; a discrete LQR designed for a 500 Hz controller gives "
              f"{np.linalg.norm(sampled.final):.2e}; with Bryson weights the fastest pole is "
              f"{bryson_lqr.closed_loop_eigenvalues.real.min():.0f} 1/s, slow enough for Euler at 2 ms "
              f"(|1 + λ dt| = {abs(1 + bryson_lqr.closed_loop_eigenvalues.real.min() * 0.002):.2f})."),
        Claim(5, "Kênh M (mô-men) tự động “nhìn” cả y và vy",
              f"K[M, y] = {K[1, 0]:.3f}, K[M, vy] = {K[1, 3]:.3f}; K[dF, y] = {K[0, 0]:.1e}", Verdict.HOLDS),
        Claim(5, "x0ᵀ P x0 chính là cost-to-go tối ưu (P là value function)",
              f"12 random starts: max |J_sim - x0ᵀPx0| / x0ᵀPx0 = {res.numbers['value_function_max_rel_error']:.1e}",
              Verdict.HOLDS),
        Claim(5, "Q, R tùy hứng không gắn giới hạn vật lý (lỗi thường gặp)",
              f"worst case over |x| <= x_max: the seed's weights ask {demand_seed.ratio[1]:.0f}x the available "
              f"moment; Bryson's {demand_bryson.ratio.max():.2f}x; Bryson's with R x {rho:.3g}: "
              f"{demand_fitted.ratio.max():.2f}x", Verdict.HOLDS,
              "The printed gain would saturate the motors at once on a Crazyflie-sized vehicle (this model). "
              "Bryson's rule ties the "
              "weights to units and limits, but per channel: every state at its maximum together still asks "
              "too much, so hoverlab.control.scale_input_weight raises R until the worst corner fits "
              "(each input on its own, the other at hover: dF and M share the rotors, so at the worst corner a rotor still "
              f"asks {demand_fitted_rotor.ratio.max():.2f}x its headroom)."),
    ]

    # figure: the blow-up and the fixes
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    x = X0.copy()
    norms = [np.linalg.norm(x / X_MAX)]
    with np.errstate(all="ignore"):
        for _ in range(12):
            x = x + 0.002 * (A @ x - Bw @ (K @ x))
            norms.append(np.linalg.norm(x / X_MAX))
    a1.semilogy(np.arange(len(norms)) * 2, norms, "o-", color="C3", label="Euler hiện, K của bản tóm tắt")
    a1.legend(fontsize=7)
    a1.set_xlabel("t [ms]")
    a1.set_ylabel("‖x / x_max‖ [–]")
    a1.set_title(f"Code của bản tóm tắt: Euler dt = 2 ms, |1+λdt| = {stab.amplification:.0f} mỗi bước")
    a2.plot(exact.t, exact.state("x0"), label="y, Radau (K liên tục)")
    a2.plot(exact.t, exact.state("x1"), label="z, Radau (K liên tục)")
    a2.plot(sampled.t, sampled.state("x0"), "--", label="y, LQR rời rạc 500 Hz")
    a2.plot(sampled.t, sampled.state("x1"), "--", label="z, LQR rời rạc 500 Hz")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("vị trí y, z [m]")
    a2.set_title("Phiên bản đúng (mô hình tuyến tính, x0 = [1, −0.5, 0, …]): về 0")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec05_stiff.png"))

    # figure: nonlinear response with Bryson LQR
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    for name, style in (("y", "-"), ("z", "-"), ("theta", "-")):
        a1.plot(nonlinear.t, nonlinear.state(name), style, label=f"{name} phi tuyến")
        a1.plot(linear_r.t, linear_r.x[:, model.state.index(name)], ":", color=a1.lines[-1].get_color(),
                label=f"{name} tuyến tính")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("y, z [m]; θ [rad]")
    a1.set_title("LQR (Bryson) trên lực rotor, x0 = [1 m, −0.5 m, 0, …], RK4 dt = 1 ms", fontsize=8)
    a1.legend(fontsize=7, ncol=2)
    a2.plot(nonlinear.t[:-1], nonlinear.input("F1"), label="F1")
    a2.plot(nonlinear.t[:-1], nonlinear.input("F2"), label="F2")
    a2.axhline(params.rotor_thrust_max, color="k", ls="--", lw=0.8, label="f_max")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("lực đẩy rotor [N]")
    a2.set_title("Lực đẩy rotor, mô hình phi tuyến (đã cắt theo [0, f_max])")
    a2.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec05_lqr_response.png"))

    # figure: Q/R trade-off
    rhos = np.logspace(-3, 3, 13)
    effort, tracking, peak = [], [], []
    for scale in rhos:
        r = lqr(A, Bw, Qb, Rb * scale)
        tr = simulate_linear(plant, X0 * 0.5, r.K, T=20.0, dt=2e-3)
        effort.append(quadratic_cost(tr, np.zeros((6, 6)), Rb))
        tracking.append(quadratic_cost(tr, Qb, np.zeros((2, 2))))
        peak.append(float(np.max(np.abs(tr.u[:, 1])) / headroom[1]))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    a1.semilogx(effort, tracking, "o-", label="LQR với R_b × hệ số, x0/2, 20 s")
    a1.legend(fontsize=7)
    for scale, e, tk in zip(rhos[::3], effort[::3], tracking[::3]):
        a1.annotate(f"R×{scale:.3g}", (e, tk), fontsize=7, textcoords="offset points", xytext=(4, 4))
    a1.set_xlabel("năng lượng ∫uᵀR_b u dt [s]")
    a1.set_ylabel("bám ∫xᵀQ_b x dt [s]")
    a1.set_title("Đánh đổi Q/R: R lớn → êm nhưng bám kém")
    a2.semilogx(rhos, peak, "o-", label="|M| lớn nhất khi bay từ x0/2")
    a2.axhline(1.0, color="C3", ls="--", label="giới hạn mô-men")
    a2.set_xlabel("hệ số nhân R [–]")
    a2.set_ylabel("|M| lớn nhất / khả năng mô-men [–]")
    a2.legend()
    a2.set_title("R nhỏ → chạm giới hạn motor")
    res.figures.append(save_figure(fig, out_dir, "lec05_tradeoff.png"))

    # figure: gain heat maps
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.2))
    for ax, gain, title in ((axes[0], K, "K của bản tóm tắt (Q, R chọn tùy hứng)"),
                            (axes[1], bryson_lqr.K, "K theo Bryson")):
        gain = np.where(np.abs(gain) < 1e-9 * np.abs(gain).max(), 0.0, gain)  # round-off of exact zeros
        scaled = np.abs(gain) * X_MAX / headroom[:, None]  # input used by each state at its maximum
        im = ax.imshow(np.log10(scaled + 1e-12), cmap="viridis", vmin=-4, vmax=3, aspect="auto")
        ax.set_xticks(range(6), [f"{n}\n[{u}]" for n, u in zip(model.state.names, STATE_UNITS)])
        ax.set_yticks(range(2), ["ΔF [N]", "M [N·m]"])
        ax.grid(False)
        for (i, j), v in np.ndenumerate(gain):
            ax.text(j, i, f"{v:.3g}", ha="center", va="center", color="w", fontsize=8)
        ax.set_title(title + ": số = K, đơn vị [input]/[state]", fontsize=8)
        fig.colorbar(im, ax=ax, label="màu: log10(|K_ji|·x_max,i / khả năng_j) [–]")
    res.figures.append(save_figure(fig, out_dir, "lec05_gain_heatmap.png"))

    # figure: value function and Bryson vs arbitrary weights
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
    a1.plot(predicted, simulated, "o", label="12 điểm xuất phát ngẫu nhiên")
    lim = [0, max(predicted.max(), simulated.max()) * 1.05]
    a1.plot(lim, lim, "k--", lw=0.8, label="y = x")
    a1.legend(fontsize=7)
    a1.set_xlabel("x0ᵀ P x0 (dự đoán) [s]")
    a1.set_ylabel("cost mô phỏng ∫(xᵀQx + uᵀRu) dt [s]")
    a1.set_title("V(x) = xᵀPx là value function")
    idx = np.arange(2)
    a2.bar(idx - 0.27, demand_seed.ratio, 0.27, label="Q, R của bản tóm tắt")
    a2.bar(idx, demand_bryson.ratio, 0.27, label="Bryson")
    a2.bar(idx + 0.27, demand_fitted.ratio, 0.27, label=f"Bryson, R×{rho:.2g}")
    a2.set_yscale("log")
    a2.axhline(1.0, color="C3", ls="--", label="đúng bằng khả năng")
    a2.set_xticks(idx, ["ΔF", "M"])
    a2.set_ylabel("yêu cầu xấu nhất / khả năng motor [–]")
    a2.set_title("Gain đòi motor bao nhiêu (|x| ≤ x_max)\nmỗi input riêng, input kia ở hover", fontsize=10)
    a2.legend()
    res.figures.append(save_figure(fig, out_dir, "lec05_bryson.png"))
    res.claims += lqr_limits(out_dir, res)
    return res


#: the tour's grids for LQR's limits (``python -m hoverlab.studies`` runs the full ones of the lecture's text)
ROA_TOUR = ROAConfig(tilts=(0.0, 1.5, 3.0), offsets=(0.0, 3.0, 6.0), T=2.5)
GAP_TOUR = RealityGapConfig(vehicles=2, T=1.5, R_scales=(1.0, 0.1), position_scales=(1.0, 0.5))


def lqr_limits(out_dir, res):
    """Section "Vá giới hạn của LQR", small enough for the tour: saturated LQR vs gain scheduling vs MPC over
    initial tilt x offset, and Lab 1's exported gain on realistic vehicles with a retune."""
    roa = region_of_attraction("planar", seed=0, config=ROA_TOUR)
    res.figures.append(roa.figure(pathlib.Path(out_dir) / "lec05_tour_roa.png"))
    gap = reality_gap(seed=0, config=GAP_TOUR)
    res.figures.append(gap.figure(pathlib.Path(out_dir) / "lec05_tour_reality_gap.png"))
    res.numbers["roa_recovered"] = {c: roa.fraction(c) for c in ("lqr", "scheduled", "mpc")}
    res.numbers["reality_gap"] = gap.as_dict()
    return [Claim(c["lecture"], c["seed_says"], c["measured"], Verdict(c["verdict"]), c["why"])
            for c in roa.claims() + gap.claims()]


def theory_sections(plt, out_dir, model, A, Bw, bryson_lqr, Qb, Rb, figures):
    """The three sections beyond the seed: each returns its numbers and appends its figure."""
    numbers = {}
    numbers.update(pole_placement(plt, out_dir, A, Bw, bryson_lqr, figures))
    numbers.update(lqr_margins(plt, out_dir, A, Bw, bryson_lqr, figures))
    numbers.update(kalman_lqg(plt, out_dir, A, Bw, Qb, Rb, figures))
    return numbers


def pole_placement(plt, out_dir, A, Bw, bryson_lqr, figures):
    """Controllability (PBH test), then place the closed-loop poles with SciPy and compare with LQR."""
    full = controllability(A, Bw)
    moment_only = controllability(A, Bw[:, [1]])  # without the thrust the height cannot be moved
    poles = np.array([-2.0, -2.5, -3.0, -3.5, -4.0, -4.5])  # 1/s
    placed = scipy.signal.place_poles(A, Bw, poles)
    K_place = placed.gain_matrix
    plant = LinearModel(A, Bw)
    tr_place = simulate_linear(plant, X0, K_place, T=6.0, dt=1e-3)
    tr_lqr = simulate_linear(plant, X0, bryson_lqr.K, T=6.0, dt=1e-3)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    for tr, name in ((tr_place, "đặt cực −2…−4.5 1/s"), (tr_lqr, "LQR (Bryson)")):
        a1.plot(tr.t, tr.x[:, 0], label=f"y, {name}")
        a1.plot(tr.t, tr.x[:, 1], "--", color=a1.lines[-1].get_color(), label=f"z, {name}")
        a2.plot(tr.t[: len(tr.u)], tr.u[:, 1] * 1e3, label=f"M, {name}")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("vị trí y, z [m]")
    a1.set_title("Mô hình tuyến tính hóa, x0 = [1 m, −0.5 m, 0, …]")
    a1.legend(fontsize=7)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("mô-men M [mN·m]")
    fastest = float(np.min(bryson_lqr.closed_loop_eigenvalues.real))
    a2.set_title(f"Mô-men: LQR có thêm cực nhanh (tới −{-fastest:.0f} 1/s) → nhiều mô-men hơn",
                 fontsize=9)
    a2.legend(fontsize=7)
    figures.append(save_figure(fig, out_dir, "lec05_pole_placement.png"))
    return {"controllable": full.controllable, "controllability_rank": full.rank,
            "moment_only_uncontrollable_eigenvalues": [[z.real, z.imag] for z in moment_only.uncontrollable_eigenvalues],
            "placed_poles": sorted(np.linalg.eigvals(A - Bw @ K_place).real.tolist()),
            "pole_placement_peak_M_Nm": float(np.max(np.abs(tr_place.u[:, 1]))),
            "lqr_peak_M_Nm": float(np.max(np.abs(tr_lqr.u[:, 1])))}


def lqr_margins(plt, out_dir, A, Bw, bryson_lqr, figures):
    """Break the loop at one input (the other closed): L_j(s) = K_j (sI - A + B_o K_o)^-1 B_j."""
    K = bryson_lqr.K
    out = {}
    w = np.logspace(-2, 3, 2000)
    fig, ax = plt.subplots(figsize=(6, 5))
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 200))
    ax.plot(-1 + circle.real, circle.imag, "k:", label="|1 + L| = 1 (đường tròn tâm −1, bán kính 1)")
    for j, name in ((0, "dF"), (1, "M")):
        label = "ΔF" if name == "dF" else name
        o = 1 - j
        L = control.ss(A - Bw[:, [o]] @ K[[o]], Bw[:, [j]], K[[j]], 0.0)
        gm, pm, _, _ = control.margin(L)
        resp = control.frequency_response(L, w)
        Ljw = np.squeeze(resp.complex)
        out[f"lqr_{name}_lower_gain_margin"] = float(gm)  # the loop gain may shrink to this factor (upper: none)
        out[f"lqr_{name}_phase_margin_deg"] = float(pm)
        out[f"lqr_{name}_min_return_difference"] = float(np.min(np.abs(1 + Ljw)))
        ax.plot(Ljw.real, Ljw.imag, label=f"L(jω), cắt ở kênh {label}: dự trữ pha {pm:.0f}°")
        ax.plot(Ljw.real, -Ljw.imag, color=ax.lines[-1].get_color(), lw=0.6, alpha=0.5)
    ax.plot(-1, 0, "r+", ms=12, mew=2, label="điểm −1")
    ax.set_xlim(-3, 2)
    ax.set_ylim(-2.5, 2.5)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L(jω) [–]")
    ax.set_ylabel("Im L(jω) [–]")
    ax.set_title("Nyquist của LQR (Bryson), mô hình tuyến tính: không vào bên trong đường tròn tâm −1\n"
                 "(nét mờ: nhánh ω < 0)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    figures.append(save_figure(fig, out_dir, "lec05_margins.png"))
    return out


def kalman_lqg(plt, out_dir, A, Bw, Qb, Rb, figures, dt=0.002, T=4.0, seed=0):
    """Motion capture measures [y, z, theta] with noise; a Kalman filter estimates all six states and
    the discrete LQR (500 Hz) flies on the estimate: LQG. Noise: accelerations (process) and pose (measurement)."""
    C = np.hstack([np.eye(3), np.zeros((3, 3))])
    obs = observability(A, C)
    obs_z_only = observability(A, C[[1]])  # height alone says nothing about y or theta
    Ad, Bd = c2d(A, Bw, dt)
    sigma_acc = np.array([0.5, 0.5, 20.0])  # m/s^2, m/s^2, rad/s^2 (white, per sample)
    sigma_meas = np.array([2e-3, 2e-3, 5e-3])  # m, m, rad
    G = np.vstack([np.zeros((3, 3)), np.eye(3)]) * dt
    W = G @ np.diag(sigma_acc**2) @ G.T
    V = np.diag(sigma_meas**2)
    # steady-state Kalman gain: the dual of LQR (solve_discrete_are on (Ad', C'))
    S = scipy.linalg.solve_discrete_are(Ad.T, C.T, W, V)
    Lk = S @ C.T @ np.linalg.inv(C @ S @ C.T + V)
    K = lqr(A, Bw, Qb, Rb, dt=dt).K
    rng = np.random.default_rng(seed)
    n = round(T / dt)
    x, x_hat = X0.copy(), np.zeros(6)
    x_full = X0.copy()
    log = {"x": [], "z": [], "x_hat": [], "x_full": []}
    for _ in range(n):
        z = C @ x + sigma_meas * rng.standard_normal(3)
        x_hat = x_hat + Lk @ (z - C @ x_hat)  # update with the measurement
        noise = G @ (sigma_acc * rng.standard_normal(3))
        log["x"].append(x.copy()), log["z"].append(z), log["x_hat"].append(x_hat.copy()), log["x_full"].append(x_full)
        u = -K @ x_hat
        x = Ad @ x + Bd @ u + noise
        x_full = Ad @ x_full - Bd @ (K @ x_full) + noise  # same noise, the true state fed back
        x_hat = Ad @ x_hat + Bd @ u  # predict
    X, Z, XH, XF = (np.array(log[k]) for k in ("x", "z", "x_hat", "x_full"))
    t = np.arange(n) * dt
    late = t > 2.0
    err_vy = float(np.sqrt(np.mean((XH[late, 3] - X[late, 3]) ** 2)))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
    a1.plot(t, Z[:, 0], ".", ms=1.5, color="0.6", label="y đo (mocap, σ = 2 mm)")
    a1.plot(t, X[:, 0], label="y thật (LQG)")
    a1.plot(t, XH[:, 0], "--", label="ŷ (Kalman)")
    a1.plot(t, XF[:, 0], ":", label="y thật nếu biết đủ state (LQR)")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("vị trí y [m]")
    a1.set_title("LQG 500 Hz (Kalman + LQR rời rạc), mô hình tuyến tính, x0 = [1, −0.5, 0, …], x̂(0) = 0",
                 fontsize=8)
    a1.legend(fontsize=7)
    a2.plot(t, X[:, 3], label="vy thật")
    a2.plot(t, XH[:, 3], "--", label="v̂y (Kalman, không đo trực tiếp)")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("vận tốc vy [m/s]")
    a2.set_title(f"Ước lượng state không đo được: RMS sai số vy (t > 2 s) = {err_vy * 1000:.1f} mm/s", fontsize=9)
    a2.legend(fontsize=7)
    figures.append(save_figure(fig, out_dir, "lec05_lqg.png"))
    return {"lqg_process_accel_std": sigma_acc.tolist(), "lqg_measurement_std": sigma_meas.tolist(),
            "observable_pose": obs.controllable, "z_only_unobservable_count": len(obs_z_only.uncontrollable_eigenvalues),
            "kalman_gain": Lk.tolist(), "lqg_rms_vy_error_m_s": err_vy,
            "lqg_rms_y_error_m": float(np.sqrt(np.mean((XH[late, 0] - X[late, 0]) ** 2))),
            "lqg_final_norm": float(np.linalg.norm(X[-1] / X_MAX)),
            "lqg_min_y_m": float(np.min(X[:, 0])), "lqr_full_state_min_y_m": float(np.min(XF[:, 0])),
            "lqg_peak_vy_hat_m_s": float(np.max(np.abs(XH[:, 3]))),
            "lqr_full_state_final_norm": float(np.linalg.norm(XF[-1] / X_MAX))}


if __name__ == "__main__":
    print(format_result(main()))
