"""Every lecture demo runs headless and its claims are checked against the numbers the seed prints."""

import json
import pathlib
import re

import numpy as np
import pytest

from hoverlab.cli import main as cli
from hoverlab.lectures import Verdict, run_lecture
from hoverlab.lectures import seed_code as _seed


@pytest.fixture(scope="module")
def tour_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("tour")
    assert cli(["tour", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def claims(tour_dir):
    doc = json.loads((tour_dir / "claims.json").read_text())
    return {r["lecture"]: r for r in doc["results"]}


def test_tour_writes_report_with_every_figure(tour_dir, claims):
    html = (tour_dir / "index.html").read_text()
    figures = [f for r in claims.values() for f in r["figures"]]
    assert len(figures) >= 12
    for f in figures:
        name = f.rsplit("/", 1)[-1]
        assert f"data-file='{name}'" in html
        assert (tour_dir / f.split(str(tour_dir) + "/")[-1]).exists() or pathlib.Path(f).exists()
    assert html.count("data:image/png;base64,") == len(figures)


def test_lec2_numbers_match_the_seed_print(claims):
    n = claims[2]["numbers"]
    seed = _seed.lec2_rollouts()
    # the engine's compiled step rounds differently from NumPy (its polynomial sin/cos and FMA)
    assert n["matches_seed_code"] < 1e-12
    assert n["free_fall_z_euler_m"] == pytest.approx(seed["off"][1]) and abs(n["free_fall_z_euler_m"] + 19.6) < 0.05
    assert n["hover_max_abs_state"] < 1e-12
    assert n["imbalance_turns"] > 2.5


def test_lec3_claims(claims):
    n = claims[3]["numbers"]
    assert n["matches_seed_code"] == 0.0  # the text: "trùng với code của bản tóm tắt tới từng bit"
    assert n["p_center_m"] == pytest.approx(1.075, abs=1e-3)
    assert abs(n["p_final_m"] - 1.075) > 0.5  # the printed final value is not the centre
    verdicts = {c["seed_says"][:20]: c["verdict"] for c in claims[3]["claims"]}
    assert "partly" in verdicts.values()


def test_lec4_claims(claims):
    n = claims[4]["numbers"]
    assert n["matches_seed_code"] == 0.0  # the text: "trùng tới từng bit" (the double integrator has no sin/cos)
    assert n["under"]["seed_print_overshoot"] == pytest.approx(0.443, abs=1e-3)
    assert n["under"]["overshoot_exact_pct"] == pytest.approx(n["under"]["formula_overshoot_pct"], rel=1e-3)
    assert n["critical"]["overshoot_exact_pct"] == 0.0
    assert n["over"]["seed_print_overshoot"] < 0 and n["over"]["overshoot_pct"] == 0.0
    assert 0.6 < n["fastest_settling_zeta"] < 0.9
    w = n["windup_overshoot_pct"]
    assert w["none"] > w["clamp"] and w["none"] > w["back_calculation"]
    # the damping table's p(6 s) column is the Euler trajectory's last sample (the exact response differs:
    # 1.0012 for "under", which would print 1.001)
    seed4 = _seed.lec4_sweep()
    assert all(n[c]["p_T"] == seed4[c][-1] for c in ("under", "critical", "over"))
    # the Lyapunov estimate {V < c} is the sublevel set with Vdot < 0 inside (a fine grid here, independent of
    # the demo's sampling); the coarse simulation grid's first point with Vdot >= 0 is only an upper bound
    from hoverlab.lectures import demo_module

    demo = demo_module(4)
    # the text: |u| <= 5 N·m < mgl (saturation: not every start is caught), and k_p > mgl (unsaturated, every
    # start is: the potential k_p φ²/2 + mgl cos φ of φ = θ − π has its only stationary point at φ = 0)
    mgl = demo.PEND.mass * demo.PEND.gravity * demo.PEND.length
    assert demo.PEND.u_limit < mgl < demo.PEND_KP
    assert n["roa_area_fraction_true"] < 1
    P, c = np.array(n["lyapunov_P"]), n["lyapunov_level_c"]
    assert 0 < c < n["lyapunov_level_c_grid"]
    th, om = np.meshgrid(np.linspace(-0.6, 0.6, 801), np.linspace(-2.0, 2.0, 801))
    dx = np.stack([th.ravel(), om.ravel()], axis=-1)
    x = dx + [np.pi, 0.0]
    u = np.clip(demo.pendulum_upright_pd(0, x), -demo.PEND.u_limit, demo.PEND.u_limit)
    V = np.einsum("ni,ij,nj->n", dx, P, dx)
    v_dot = 2 * np.einsum("ni,ij,nj->n", dx, P, demo.Pendulum(demo.PEND).f(x, u))
    edge = (np.abs(dx[:, 0]) == 0.6) | (np.abs(dx[:, 1]) == 2.0)
    assert np.all(V[edge] > n["lyapunov_level_c_grid"])  # the box holds both ellipses
    assert np.all(v_dot[(V < c) & (V > 0)] < 0)
    assert np.any(v_dot[V < n["lyapunov_level_c_grid"]] >= 0)  # the grid's bound is too large
    # the simulated region of attraction is the true one on the grid (the text's "12 s", "khoảng 74 %"): a
    # simulation twice as long catches the same fraction of starts
    from hoverlab.sim import simulate

    th, om = np.meshgrid(np.linspace(-np.pi, np.pi, 121) + np.pi, np.linspace(-8.0, 8.0, 121))  # the demo's grid
    grid = np.stack([th.ravel(), om.ravel()], axis=-1)
    end = simulate(demo.Pendulum(demo.PEND), grid, demo.pendulum_upright_pd, T=2 * demo.ROA_T, dt=0.01,
                   method="rk4").final
    caught = (np.abs(np.angle(np.exp(1j * (end[:, 0] - np.pi)))) < 0.05) & (np.abs(end[:, 1]) < 0.05)
    assert np.mean(caught) == n["roa_area_fraction_true"]
    readme = pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec04_Stability_PD" / "README.md"
    assert f"mô phỏng lưới 121 × 121 điểm, {demo.ROA_T:g} s" in readme.read_text()


def test_lec5_claims(claims):
    n = claims[5]["numbers"]
    seed = _seed.lec5_lqr()
    np.testing.assert_allclose(np.array(n["K_seed"]), seed["K"], rtol=1e-9, atol=1e-9)
    assert np.all(np.isnan(seed["final"]))  # the seed's own loop blows up
    assert n["hoverlab_warned"] and 0 < n["hoverlab_diverged_at_s"] < 0.1
    assert np.linalg.norm(n["exact_final"]) < 1e-3 and np.linalg.norm(n["dlqr_500hz_final"]) < 1e-3
    assert n["value_function_max_rel_error"] < 2e-3
    assert n["demand_ratio_seed"][1] > 100 and max(n["demand_ratio_bryson_fitted"]) <= 1.0 + 1e-9
    fails = [c for c in claims[5]["claims"] if c["verdict"] == "fails"]
    assert len(fails) == 1 and "4s" in fails[0]["seed_says"]


def test_lec1_claims(claims):
    n = claims[1]["numbers"]
    r = n["measured_rates_hz"]
    assert 500 <= r["attitude"] <= 1000 and 50 <= r["position"] <= 100 and 1 <= r["planner"] <= 10
    assert "flipped" in n["attitude_rate_sweep"]["10"]
    # the text's table: these rates fly (a number: the late error), 12.5 and 10 Hz flip
    sweep = n["attitude_rate_sweep"]
    assert all(isinstance(sweep[r], float) for r in ("500", "250", "100", "50", "25", "20"))
    assert all("flipped" in sweep[r] for r in ("12.5", "10"))
    assert n["attitude_kp"] == pytest.approx(n["attitude_wn_rad_s"] ** 2)
    assert n["attitude_kd"] == pytest.approx(2 * n["attitude_zeta"] * n["attitude_wn_rad_s"])
    assert all(v["final_error_m"] < 0.02 for v in n["plug_in_points"].values())
    # the text: the 4.93 mm of the PID levels is an overshoot (past the target) decaying with the pole s = -1
    for level in ("waypoint", "attitude"):
        assert all(d > 0 for d in n["plug_in_points"][level]["final_offset_m"]), level
    from hoverlab.engine import PositionGains

    g = PositionGains()
    poles = np.roots([1.0, g.kd, g.kp, g.ki])
    assert max(poles.real) == pytest.approx(-1.0, abs=1e-9)


def test_lec1_vision_row_latency_is_in_samples():
    """Lec01 §3.3: `MotionCapture(model, rate_hz=25, latency=2)` delays by 2 samples, i.e. 80 ms at 25 Hz."""
    from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
    from hoverlab.sensing import MotionCapture
    from hoverlab.stack import flight_stack

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec01_Robotics" / "README.md").read_text()
    assert "`MotionCapture(model, rate_hz=25, latency=2)` (`latency` đếm bằng mẫu: 2 mẫu ở 25 Hz = 80 ms)" in text
    model = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie())
    log = flight_stack(model, sensors=[MotionCapture(model, rate_hz=25, latency=2)],
                       waypoints=[(0.0, [0.5, 0.3])]).run(np.zeros(6), 0.5)
    t, x = log["x"]
    tm, z = log["pose_meas"]
    k = int(np.argmin(np.abs(tm - 0.4)))  # the sample published at 0.4 s is the pose of 0.32 s
    np.testing.assert_allclose(z[k, :2], x[int(np.argmin(np.abs(t - (tm[k] - 0.08)))), :2], atol=1e-12)


def test_lec1_gimbal_lock_is_at_pitch_90_for_hoverlab_euler_order():
    """Lec01 §3.1 puts the Euler singularity at pitch = ±90° for hoverlab's Z-Y-X order: there only roll − yaw
    (at +90°) or roll + yaw (at −90°) is seen by the attitude, so roll and yaw cannot be told apart."""
    from hoverlab.models import quat_from_euler

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec01_Robotics" / "README.md").read_text()
    assert "(gimbal lock; với thứ tự Z-Y-X mà hoverlab dùng:\npitch = ±90°)" in text
    for pitch, sign in ((np.pi / 2, -1.0), (-np.pi / 2, 1.0)):
        q1 = quat_from_euler(0.3, pitch, 0.1)
        q2 = quat_from_euler(0.5, pitch, 0.1 - sign * 0.2)  # same roll + sign * yaw
        assert min(np.abs(q1 - q2).max(), np.abs(q1 + q2).max()) < 1e-12
    q1, q2 = quat_from_euler(0.3, 0.2, 0.1), quat_from_euler(0.5, 0.2, -0.1)  # away from ±90°: distinct
    assert min(np.abs(q1 - q2).max(), np.abs(q1 + q2).max()) > 1e-3


def test_lec1_flip_message_is_quoted_as_printed():
    """Lec01 §5 quotes the 10 Hz DivergenceError as `… (it flipped); state […]`: the message goes on after
    "(it flipped)" with the state, so the quote marks that tail."""
    from hoverlab import DivergenceError
    from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
    from hoverlab.stack import flight_stack

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec01_Robotics" / "README.md").read_text()
    assert "(`DivergenceError: … (it flipped); state […]`)" in text
    x0 = np.zeros(6)
    x0[2] = 0.1
    with pytest.raises(DivergenceError) as info:
        flight_stack(PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()), rates={"attitude": 10.0}).run(x0, 4.0)
    assert re.search(r"\(it flipped\); state \[.+\]$", str(info.value), re.S)


def test_lec1_sampled_attitude_title_says_unstable_not_flips():
    """Lec01 figure lec01_sampled_attitude: ρ > 1 makes the sampled attitude loop alone unstable, but it does not
    always flip the stack: at 1000/58 = 17.24 Hz ρ = 1.06, yet the stack (its position loop feeding the attitude
    setpoint) flies and the alternating mode dies out. So the title reads "ρ > 1 ⇒ không ổn định", not "⇒ lật"."""
    import importlib.util

    from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams
    from hoverlab.stack import flight_stack

    path = pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec01_Robotics" / "demo.py"
    assert "ρ > 1 ⇒ không ổn định" in path.read_text() and "⇒ lật" not in path.read_text()
    spec = importlib.util.spec_from_file_location("lec01_demo", path)
    demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(demo)
    rate = 1000.0 / 58
    assert demo.sampled_attitude_radius(rate) > 1.05
    readme = (path.parent / "README.md").read_text()
    assert f"1000/58 ≈ {rate:.2f} Hz, `ρ = {demo.sampled_attitude_radius(rate):.2f}`" in readme
    x0 = np.zeros(6)
    x0[2] = 0.1
    t, x = flight_stack(PlanarQuadrotor(PlanarQuadrotorParams.crazyflie()), rates={"attitude": rate}).run(x0, 4.0)["x"]
    assert np.max(np.abs(x[t > 3.0, 2])) < 0.01


def test_tour_table_prints_every_claim(capsys, tmp_path):
    assert cli(["lecture", "3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "1.075" in out and re.search(r"partly", out)


def test_lecture_json(capsys, tmp_path):
    assert cli(["lecture", "4", "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["lecture"] == 4 and all(c["verdict"] in {v.value for v in Verdict} for c in doc["claims"])


def test_demo_files_are_the_code_the_tour_runs():
    from hoverlab.lectures import FOLDERS, demo_module

    root = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
    for number, folder in FOLDERS.items():
        script = root / folder / "demo.py"
        module = demo_module(number)
        assert pathlib.Path(module.__file__).resolve() == script.resolve()
        text = script.read_text()
        assert "def main" in text and '__name__ == "__main__"' in text
        # public API only: no private hoverlab module, no relative import
        assert not re.search(r"from hoverlab(\.\w+)*\._\w+ import|import hoverlab(\.\w+)*\._|^from \.", text, re.M)
        assert len(text.splitlines()) > 60  # the real code, not a shim
    with pytest.raises(ValueError):
        run_lecture(6, "unused")


def test_every_number_in_the_texts_comes_from_the_demos(claims):
    """Each quoted number in a lecture text is the demo's number, formatted as the text quotes it."""

    root = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
    n = {k: claims[k]["numbers"] for k in claims}
    quotes = {
        "Lec01_Robotics": [f"{n[1]['slowest_stable_attitude_rate_hz']:.1f} Hz",
                           f"ρ = {n[1]['sampled_spectral_radius']['10']:.2f}",
                           f"ρ = {n[1]['sampled_spectral_radius']['20']:.2f}",
                           f"{n[1]['plug_in_points']['waypoint']['final_error_m'] * 1000:.2f} mm"],
        "Lec02_Dynamics": [f"{n[2]['free_fall_z_euler_m']:.3f} m", f"{n[2]['imbalance_final_y_z_theta'][2]:.2f} rad",
                           f"{n[2]['imbalance_theta_ddot']:.2f} rad/s²",
                           f"{n[2]['validity_error_by_tilt']['0.50'] * 100:.0f} %",
                           f"độ lớn phần đứng bằng {n[2]['static_cos_share_at_0.5'] * 100:.0f} % chuẩn"],
        "Lec03_Feedback": [f"{n[3]['p_final_m']:.3f} m", f"{n[3]['openloop_final_m']:.3f} m",
                           f"{n[3]['amplitude_ratio_after_40s']['euler']:.2f}",
                           f"{n[3]['amplitude_ratio_after_40s']['rk4']:.2f}"],
        "Lec04_Stability_PD": [f"ζ ≈ {n[4]['fastest_settling_zeta']:.2f}", f"{n[4]['fastest_settling_s']:.2f} s",
                               f"{n[4]['pd_phase_margin_deg']:.1f}°", f"{n[4]['pd_delay_margin_s'] * 1000:.0f} ms",
                               f"{n[4]['unsaturated_overshoot_pct']:.0f} %",
                               f"{n[4]['windup_overshoot_pct']['none']:.0f} %"],
        "Lec05_LQR": [f"{n[5]['headroom_M_Nm'] * 100:.2f}·10⁻² N·m", f"{n[5]['demand_ratio_seed'][1]:.0f}×",
                      f"{n[5]['seed_moment_demand_Nm']:.1f} N·m", f"{n[5]['lqr_dF_phase_margin_deg']:.0f}°",
                      f"{n[5]['lqr_M_phase_margin_deg']:.0f}°", f"{n[5]['value_function_max_rel_error'] * 100:.2f} %"],
    }
    sweep = n[1]["attitude_rate_sweep"]
    quotes["Lec01_Robotics"] += [f"lật (nghiêng quá 90°) sau {sweep[r].rsplit('= ', 1)[1]}" for r in ("12.5", "10")]
    quotes["Lec01_Robotics"] += [f"ρ = {n[1]['sampled_spectral_radius']['12.5']:.2f}",
                                 f"{n[1]['plug_in_points']['motors']['final_error_m'] * 1000:.2f} mm"]
    one = n[1]
    est = one["phase_estimate"]
    quotes["Lec01_Robotics"] += [f"f = k_d/2 = {one['slowest_stable_rate_closed_form_hz']:.1f} Hz",
                                 f"dự trữ pha {est['phase_margin_deg']:.1f}° ở `ω_c = {est['crossover_rad_s']:.1f} rad/s`",
                                 f"dự trữ trễ {est['delay_margin_s'] * 1000:.2f} ms (",
                                 f"`T/2 < {est['delay_margin_s'] * 1000:.2f} ms`, tức `f > {est['slowest_rate_hz']:.1f} Hz`",
                                 f"thì ra `f > {est['slowest_rate_with_wn_hz']:.1f} Hz`"]
    # the closed form is the eigenvalue limit; the phase estimate at the crossover is close, at w_n it is not
    assert one["slowest_stable_attitude_rate_hz"] == pytest.approx(one["slowest_stable_rate_closed_form_hz"], rel=1e-9)
    # the text: at T = 2/k_d the other root, 1 - 2 k_p/k_d², is inside the unit circle because k_d² > k_p
    quotes["Lec01_Robotics"] += ["nghiệm kia lúc đó là `1 − 2k_p/k_d²`, nằm trong đường tròn đơn vị vì `k_d² > k_p`"]
    kp1, kd1 = one["attitude_kp"], one["attitude_kd"]
    assert kd1**2 > kp1 and abs(1 - 2 * kp1 / kd1**2) < 1
    T_lim = 2 / kd1
    closed = np.array([[1 - kp1 * T_lim**2 / 2, T_lim - kd1 * T_lim**2 / 2], [-kp1 * T_lim, 1 - kd1 * T_lim]])
    np.testing.assert_allclose(sorted(np.linalg.eigvals(closed).real), [-1.0, 1 - 2 * kp1 / kd1**2], atol=1e-12)
    assert abs(est["slowest_rate_hz"] / one["slowest_stable_attitude_rate_hz"] - 1) < 0.05
    # "T/2 < <margin> ms, tức f > <f> Hz": the quoted margin, as printed, gives the quoted rate
    assert f"{1 / (2 * round(est['delay_margin_s'], 5)):.1f}" == f"{est['slowest_rate_hz']:.1f}"
    assert est["slowest_rate_with_wn_hz"] < 12.5 < one["slowest_stable_attitude_rate_hz"]
    quotes["Lec01_Robotics"] += [f"`k_p = {one['attitude_kp']:.1f}` 1/s², `k_d = {one['attitude_kd']:.0f}` 1/s",
                                 f"ω_n = {one['attitude_wn_rad_s']:.0f} rad/s",
                                 f"{one['plug_in_points']['attitude']['final_error_m'] * 1000:.2f} mm"]
    quotes["Lec01_Robotics"] += [f"| {one['plug_in_points'][lv]['policy_calls']} |"
                                 for lv in ("waypoint", "attitude", "motors")]
    # the text: the overshoot tail of the PID levels dies out with the slowest pole of the position loop, s = −1 1/s
    assert one["position_slowest_pole_1_s"] < 0
    quotes["Lec01_Robotics"] += [f"`s = {one['position_slowest_pole_1_s']:.0f}` 1/s của vòng vị trí (như"]
    two = n[2]
    y_imb, z_imb, _ = two["imbalance_final_y_z_theta"]
    quotes["Lec02_Dynamics"] += [f"−gT²/2 = {two['free_fall_z_exact_m']:.3f} m", f"(RK4: {two['free_fall_z_rk4_m']:.3f})",
                                 f"Sai {two['euler_free_fall_error_m'] * 1000:.2f} mm",
                                 f"({two['imbalance_turns']:.1f} vòng), `y = {y_imb:.2f} m`, `z = {z_imb:.2f} m`",
                                 f"= {two['imbalance_moment_Nm'] * 1e4:.2f}·10⁻⁴ N·m",
                                 f"nhỏ (cỡ {two['imbalance_moment_over_max_moment'] * 100:.0f} % mô-men lớn nhất `f_max·d`",
                                 f"trả về `{two['hover_class']}`", f"trôi {two['position_offset_drift_m']:.0f} m",
                                 f"tới khoảng {two['validity_largest_tilt_10pct_rad']:.1f} rad",
                                 f"không lệch ngang, bay {two['validity_horizon_s']:g} s"]
    # the imbalance turns the drone the negative way: M = (F2 − F1) d < 0 with F1 = 1.01 mg/2
    assert two["imbalance_moment_Nm"] < 0 and two["imbalance_theta_ddot"] < 0 and two["imbalance_final_y_z_theta"][2] < 0
    # f_max d is the largest |M| = |F2 − F1| d with both rotors in [0, f_max]
    assert two["imbalance_moment_over_max_moment"] == pytest.approx(
        abs(two["imbalance_moment_Nm"]) / (0.046 * 0.294), rel=1e-12)
    assert 1e-16 < two["matches_seed_code"] < 1e-14  # the text: "cỡ 10⁻¹⁵ m"
    three = n[3]
    quotes["Lec03_Feedback"] += [f"w t²/2 = {three['openloop_formula_m']:.2f} m",
                                 f"tâm dao động `{three['p_center_m']:.4f} m`, biên độ `{three['p_amplitude_m']:.3f} m`",
                                 f"dừng ở `{three['pd_final_m']:.4f}`", f"`e_∞ = {1 - three['pd_final_m']:.3f}` m",
                                 f"PID (`k_i = 2`) dừng ở `{three['pid_final_m']:.4f}`",
                                 f"(như bản tóm tắt) | {three['amplitude_ratio_after_40s']['semi_implicit']:.3f} |",
                                 f"ζ = 1/√2 ≈ {three['position_only_lqr_zeta']['1']:.2f}",
                                 f"`w·T·dt/2 = {three['openloop_minus_formula_m'] * 1000:.0f} mm`",
                                 f"`σ = k_p τ/2 = {three['hold_delay_growth_rate_per_s']:.2f}` 1/s",
                                 f"`×e^{{0.36}} ≈ {three['hold_delay_growth_over_36s']:.2f}`"]
    # semi-implicit free drift: p_N = w dt² N(N+1)/2 = w T²/2 + w T dt/2; the hold's delay T/2 explains RK4's growth
    assert three["openloop_minus_formula_m"] == pytest.approx(0.3 * 8.0 * 0.01 / 2, rel=1e-6)
    assert three["hold_delay_growth_over_36s"] == pytest.approx(three["amplitude_ratio_after_40s"]["rk4"], rel=0.01)
    # a cost on the position alone is damped for every ρ > 0 (R = ρ; here ρ = 1 and 10⁻⁴), and ρ = 1 gives u = −p − √2 v
    assert all(z == pytest.approx(2 ** -0.5, rel=1e-9) for z in three["position_only_lqr_zeta"].values())
    assert three["position_only_lqr_K_r1"] == pytest.approx([1.0, 2 ** 0.5], rel=1e-9)
    validity = n[2]["validity_error_by_tilt"]
    quotes["Lec02_Dynamics"] += ["| sai lệch | " + " | ".join(f"{v * 100:.2f} %" if v < 0.01 else f"{v * 100:.0f} %"
                                                            for v in validity.values()) + " |"]
    demand = n[2]["initial_command_over_fmax_by_tilt"]
    quotes["Lec02_Dynamics"] += [f"{demand['0.30']:.2f} `f_max` ở 0.3 rad", f"{demand['0.50']:.2f} `f_max` ở 0.5 rad"]
    # the first command reaches f_max just below 0.3 rad; the y0 = 2 m row breaks only at small tilts
    onset = n[2]["saturation_onset_tilt_rad"]
    assert 0.15 < onset < 0.3 and demand["0.30"] > 1 > demand["0.15"]
    far = n[2]["validity_error_by_tilt_offset_2m"]
    tilted = [v for k, v in far.items() if float(k) >= 0.5]
    assert far["0.05"] > 0.1 > max(tilted)
    quotes["Lec02_Dynamics"] += [f"`θ0 ≈ {onset:.3f} rad`", f"({far['0.05'] * 100:.0f} % ở `θ0 = 0.05 rad`)",
                                 f"chỉ còn {min(tilted) * 100:.1f}–{max(tilted) * 100:.1f} % (hàng `y0 = 2 m`",
                                 "khối Jordan cỡ " + " và ".join(map(str, n[2]["hover_jordan_block_sizes"])) + ","]
    assert sum(n[2]["hover_jordan_block_sizes"]) == 6
    # the closed loop breaks by saturation: unclipped, the same loops stay close at every tilt, and the two
    # small tilts (no saturation) give the clipped numbers
    free = n[2]["validity_error_unclipped_by_tilt"]
    assert max(free.values()) == free["1.30"] < 0.05 and all(free[k] == pytest.approx(validity[k]) for k in ("0.05", "0.15"))
    assert np.all(np.diff([free[k] for k in sorted(free, key=float)]) > 0)  # "chỉ tăng dần tới … ở 1.3 rad"
    far_cmd = n[2]["initial_command_over_fmax_offset_2m_tilt_0.05"]
    far_free = n[2]["validity_error_unclipped_offset_2m_tilt_0.05"]
    assert far_cmd > 1 and far_free < 0.1 < far["0.05"]
    quotes["Lec02_Dynamics"] += [f"chỉ tăng dần tới {free['1.30'] * 100:.1f} % ở 1.3 rad",
                                 f"tới {far_cmd:.2f} `f_max` (không cắt lực: {far_free * 100:.1f} %)"]
    lam = sorted(n[5]["bryson_closed_loop_eigenvalues"])
    quotes["Lec05_LQR"] += [f"λ = {n[5]['fastest_eigenvalue']:,.0f} 1/s".replace(",", " ").replace("-", "−"),
                            f"{-1 / n[5]['fastest_eigenvalue'] * 1e6:.0f} µs",
                            f"bước thứ {n[5]['seed_euler_nonfinite_step']}",
                            f"t = {n[5]['seed_euler_nonfinite_step'] * 0.002:.3f} s",
                            f"{n[5]['euler_max_stable_dt_s'] * 1e6:.0f} µs`",
                            f"(RK4: {n[5]['rk4_max_stable_dt_s'] * 1e6:.0f} µs)",
                            f"`{lam[2][0]:.2f}`, `{lam[0][0]:.0f}` 1/s (vòng attitude) và `{lam[1][0]:.2f}` 1/s (kênh độ",
                            f"`{lam[3][0]:.2f} ± {abs(lam[3][1]):.2f}j`", f"`{lam[5][0]:.2f}`",
                            f"t = {n[5]['nonlinear_settle_2cm_s']:.2f} s",
                            f"{n[5]['lqr_peak_M_Nm'] * 1e3:.1f} mN·m", f"{n[5]['pole_placement_peak_M_Nm'] * 1e3:.3f} mN·m",
                            f"{n[5]['demand_ratio_seed'][0]:.1f}×", f"{n[5]['demand_ratio_bryson'][0]:.1f}×",
                            f"{n[5]['demand_ratio_bryson'][1]:.1f}×", f"R × {n[5]['bryson_R_scale_to_fit']:.0f}",
                            f"≈ {np.linalg.norm(n[5]['exact_final']) * 1e5:.0f}·10⁻⁵",
                            f"`ρ = {n[5]['continuous_K_500hz_spectral_radius']:.0f}`",
                            f"vọt tới\n{n[5]['lqg_peak_vy_hat_m_s']:.1f} m/s",
                            f"vượt xuống {n[5]['lqg_min_y_m']:.2f} m",
                            f"(thấp nhất {n[5]['lqr_full_state_min_y_m']:.3f} m)",
                            f"mocap nhiễu {n[5]['lqg_measurement_std'][0] * 1e3:g} mm "
                            f"(θ: {n[5]['lqg_measurement_std'][2] * 1e3:g} mrad)",
                            f"(σ = {n[5]['lqg_process_accel_std'][0]:g} m/s²\ncho `ÿ, z̈`, "
                            f"{n[5]['lqg_process_accel_std'][2]:g} rad/s² cho `θ̈`",
                            f"`|1 − {-n[5]['fastest_eigenvalue'] * 0.002:.1f}| = {n[5]['euler_amplification']:.0f}`",
                            f"`t = {n[5]['hoverlab_diverged_at_s'] * 1e3:.0f} ms`",
                            f"`K[M, y] = {n[5]['K_seed'][1][0]:.1f}`, `K[M, vy] = {n[5]['K_seed'][1][3]:.2f}`",
                            "| " + " | ".join(f"{v:.1f}×" for v in n[5]["demand_ratio_bryson_fitted"]) + " |"]
    # the Bryson poles the text names: −9.57 and −2.05 are the height loop's, −9.54 and −322 are not (attitude)
    height = n[5]["bryson_height_poles"]
    assert height == pytest.approx([lam[1][0], lam[5][0]], rel=1e-9) and lam[1][1] == lam[5][1] == 0
    # dF and M share the two rotors: at the corner where both rows peak, a rotor asks the sum of the two ratios
    fit, rotor = n[5]["demand_ratio_bryson_fitted"], n[5]["demand_ratio_bryson_fitted_rotor"]
    assert rotor == pytest.approx([fit[0] + fit[1]] * 2, rel=1e-9)
    quotes["Lec05_LQR"] += [f"{max(rotor):.2f}× (= {fit[0]:.2f} + {fit[1]:.2f})"]
    # the two sigmas of the LQG demo are the y and z accelerations (equal), the third the angular one
    assert n[5]["lqg_process_accel_std"][0] == n[5]["lqg_process_accel_std"][1]
    quotes["Lec04_Stability_PD"] += [f"`ω_c = {n[4]['pd_crossover_rad_s']:.2f} rad/s`",
                                     f"khoảng {n[4]['roa_area_fraction_lyapunov'] * 100:.0f} % so với khoảng "
                                     f"{n[4]['roa_area_fraction_true'] * 100:.0f} % diện tích"]
    # the fastest settling depends on the band: zeta = 0.7 leaves the 2 % band and settles later than critical
    quotes["Lec04_Stability_PD"] += [f"ζ = 0.7 có độ quá điều chỉnh {n[4]['zeta_0.7_overshoot_pct']:.1f} %",
                                     f"xác lập 2 % sau {n[4]['zeta_0.7_settling_2pct_s']:.2f} s",
                                     f"dải 5 % cho `ζ = {n[4]['fastest_settling_zeta_formula_5pct']:.3f}`"]
    assert n[4]["zeta_0.7_overshoot_pct"] > 2 and n[4]["zeta_0.7_settling_2pct_s"] > n[4]["critical"]["settling_2pct_s"]
    # the damping table (seed's printed number, settling, p(6 s)), the closed form and the windup rows
    four = n[4]
    quotes["Lec04_Stability_PD"] += [f"| {four[c]['settling_2pct_s']:.2f} s | {four[c]['p_T']:.3f} |"
                                     for c in ("under", "critical", "over")]
    quotes["Lec04_Stability_PD"] += [f"| {four['under']['seed_print_overshoot']:+.3f} | "
                                     f"{four['under']['overshoot_pct']:.1f} % (liên tục "
                                     f"{four['under']['overshoot_exact_pct']:.1f} %) | "
                                     f"{four['under']['formula_overshoot_pct']:.1f} % |",
                                     f"**{four['over']['seed_print_overshoot']:+.3f}**",
                                     f"`tr.max() − 1 = {four['over']['seed_print_overshoot']:.3f}`",
                                     f"= {four['fastest_settling_zeta_formula']:.3f}`",
                                     f"nhanh hơn critical ({four['critical']['settling_2pct_s']:.2f} s)",
                                     f"| clamp | {four['windup_overshoot_pct']['clamp']:.0f} % |",
                                     f"| back-calculation | {four['windup_overshoot_pct']['back_calculation']:.0f} % |"]
    # the other damping-table cells, the coarse grid's (wrong) optimum, the gain margin and the checklist's zetas
    quotes["Lec04_Stability_PD"] += [f"| {four['critical']['seed_print_overshoot']:+.3f} |",
                                     f"`k_d = {four['under']['kd']:g}`, ζ = {four['under']['zeta']:.2f} |",
                                     f"`k_d = {four['over']['kd']:g}`, ζ = {four['over']['zeta']:.2f} |",
                                     f"bước 0.025 cho {four['fastest_settling_zeta_coarse']:.1f}",
                                     f"dự trữ biên độ {'∞' if np.isinf(float(four['pd_gain_margin'])) else 'finite'}",
                                     f"ζ ≈ {four['fastest_settling_zeta']:.2f} cho thời gian xác lập 2 % ngắn nhất",
                                     f"dải 5 %: ζ ≈ {four['fastest_settling_zeta_formula_5pct']:.2f}"]
    if "trùng tới từng bit" in (root / "Lec04_Stability_PD" / "README.md").read_text():
        assert four["matches_seed_code"] == 0.0
    # the continuous gain in a 500 Hz controller is unstable, and the LQG estimator's transient is what
    # makes its y undershoot (full-state LQR barely does)
    assert n[5]["continuous_K_500hz_spectral_radius"] > 1
    assert n[5]["lqg_min_y_m"] < 10 * n[5]["lqr_full_state_min_y_m"] < 0
    assert n[4]["roa_estimate_all_converge"]
    assert np.linalg.norm(n[5]["exact_final"]) == pytest.approx(np.linalg.norm(n[5]["dlqr_500hz_final"]), rel=0.05)
    for folder, wanted in quotes.items():
        text = (root / folder / "README.md").read_text()
        for q in wanted:
            assert q in text or q.replace("-", "−") in text, f"{folder}/README.md should quote {q!r} (the demo's number)"
    # the kind of error a sign slip makes: at rest k_p e = −w (e = r − p), as the demo measures
    assert n[3]["pd_kp_times_error"] == pytest.approx(-0.3, abs=1e-6)
    lec3 = (root / "Lec03_Feedback" / "README.md").read_text()
    assert re.findall(r"k_p e = (−?)w", lec3) and set(re.findall(r"k_p e = (−?)w", lec3)) == {"−"}
    # "hệ (có) quán tính" reads as an inertial frame or the glossary's first-order lag: the plant is a frictionless
    # mass; the LQR input weight is ρ, not r (r is the target); certify's K_π is minus the policy's Jacobian;
    # one term for the unit circle, as in Lec01 ("đường tròn đơn vị")
    assert "quán tính" not in lec3 and "R = r`" not in lec3 and "K_π = −∂π/∂x" in lec3
    assert "vòng tròn đơn vị" not in lec3 and "đường tròn đơn vị" in lec3
    # one term for overshoot (GLOSSARY: "quá điều chỉnh"; colloquial words only inside quotes of the summary)
    assert "quá đà" not in lec3 and "quá điều chỉnh" in lec3
    # one word for the target r, as in the lecture and bài 3.2 ("đích"); "mục tiêu" is the learning objectives'
    assert "mục tiêu" not in (root / "Lec03_Feedback" / "exercises" / "README.md").read_text()
    # N/m is kg/s², not 1/s²: the two agree only on the exercise's 1 kg mass, as for w (N = m/s² trên 1 kg)
    assert "N/m = 1/s²" not in (root / "Lec03_Feedback" / "exercises" / "README.md").read_text()
    # s³ + k_p s + k_i is unstable only when k_i ≠ 0 (k_i = 0 is P: marginally stable); in the captions and claims
    # the method that grows the swing is forward Euler (semi-implicit Euler is also "Euler")
    assert "Thiếu `k_d` (`k_d = 0`, `k_i > 0`)" in (root / "Lec03_Feedback" / "exercises" / "README.md").read_text()
    from hoverlab.lectures._report import CAPTIONS
    assert "forward Euler grows it" in CAPTIONS["lec03_p_only.png"]
    assert "forward Euler {amp['euler']" in (root / "Lec03_Feedback" / "demo.py").read_text()
    # the kind of error an order-of-magnitude slip makes: no "10⁻³ N·m" for the moment headroom
    assert "10⁻³` N·m" not in (root / "Lec05_LQR" / "README.md").read_text()


def test_terminology_and_glossary():

    root = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
    texts = {p: p.read_text() for p in root.glob("Lec0*/README.md")}
    for path, text in texts.items():
        assert "bên trái mặt phẳng phức" not in text, path  # it is "nửa trái mặt phẳng phức"
        assert "bất ổn định" not in text, path  # one term for "unstable": "không ổn định"
        assert "miền tuyến tính hóa" not in text, path  # Lec02's term: "miền hợp lệ" (of the linearization)
        prose = re.sub(r"`[^`]*`", "", text)  # API names such as `linearize(model)` are code, not terminology
        assert "linearize" not in prose and "linearization" not in prose, path  # the glossary's "tuyến tính hóa"
        assert "tracking" not in prose, path  # the lectures' word for it is "bám" (bám tham chiếu, bám quỹ đạo)
    glossary = (root / "GLOSSARY.md").read_text()
    for term in ("trị riêng", "độ quá điều chỉnh", "sai số xác lập", "hàm truyền", "nửa trái mặt phẳng phức",
                 "không ổn định", "điều khiển được", "quan sát được", "dự trữ pha", "miền hút", "tần số cắt"):
        assert term in glossary, term
    # Lec05 names the MPC's horizon in Vietnamese, so the glossary has a row for it (its English-only *horizon* is
    # the length of a simulation, as in Lec04)
    assert "tầm dự báo" not in texts[root / "Lec05_LQR" / "README.md"] or "| tầm dự báo | (prediction) horizon |" in glossary
    # Lec05 keeps the glossary's split between "ổn định tiệm cận" and "ổn định biên": the stabilizing CARE solution
    # makes A − BK asymptotically stable (at a = q = 0, exercise 5.1, p = 0 leaves it marginal), and a spectral
    # radius of exactly 1 (what the export refuses, radius >= 1) is not asymptotically stable, maybe only marginal
    lec5 = texts[root / "Lec05_LQR" / "README.md"]
    assert "(nghiệm làm `A − BK` ổn định tiệm cận,\ntức mọi trị riêng có `Re λ < 0`;" in lec5
    assert "không ổn định tiệm cận (bán kính phổ ≥ 1)" in lec5
    # Lab 1: "§3.2" points at the sampled-data LQR the export designs, not at the firmware's 1000 Hz loop
    assert "LQR rời rạc (§3.2) cho đúng chu kỳ" in lec5 and "firmware; xem §3.2" not in lec5
    # place_poles refuses a pole repeated more than rank(B) times: the README says so next to "bất kỳ tập nào"
    assert "`scipy.signal.place_poles`; hàm này không nhận cực lặp quá `rank B` lần" in lec5
    # §3.7 names the measurement vector z, as the height z is named: the README says which z is meant
    assert "`z` ở đây là vector phép đo, không phải độ cao `z`" in lec5
    # a "|" inside a code span still splits a GitHub table cell unless it is escaped ("\|")
    for path in [root / "GLOSSARY.md", root / "README.md", *root.glob("Lec0*/README.md"),
                 *root.glob("Lec0*/exercises/README.md")]:
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if line.lstrip().startswith("|"):
                spans = re.findall(r"`[^`]*`", line)
                assert not any("|" in s.replace("\\|", "") for s in spans), f"{path}:{i}: escape | in the table cell"


def test_module_readme_has_the_flow():

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "README.md").read_text()
    assert "f(x,u) → open loop chết → feedback → PD → LQR (cầu sang RL)" in text
    assert "Tài liệu tham khảo" in text and "GLOSSARY.md" in text
    # Lec05's "độ cứng" is the stiffness of the simulated ODE (Lec05 §0), not a spring's (Lec04's k_p)
    assert "độ cứng (stiff) khi mô phỏng" in text


def test_lec05_exercise_quotes_the_lq_env_observation_clip():
    """Exercise 5.4 defines obs = x / x_max and says where the env clips it (its observation_space bounds)."""
    from hoverlab.rl import PlanarHoverLQEnv

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec05_LQR" / "exercises" / "README.md").read_text()
    bound = float(PlanarHoverLQEnv().observation_space.high[0])
    assert f"bị cắt theo `[−{bound:g}, {bound:g}]`, biên của `observation_space`" in text


def test_lec05_rl_section_quotes_the_env_defaults():
    """Lec05 §5 quotes the nonlinear envs' crash penalty and position limit and the residual wrapper's scale."""
    import inspect
    from hoverlab.rl import PlanarHoverEnv, ResidualWrapper

    text = (pathlib.Path(__file__).resolve().parents[1] / "Lectures" / "Lec05_LQR" / "README.md").read_text()
    env = PlanarHoverEnv()
    assert f"`crash_penalty = {env.task.crash_penalty:g}`" in text
    assert f"`position_limit` = {env.task.position_limit:g} m theo một trục" in text
    # the reward is on the error from the target (the hover point or the tracked reference), as the envs
    # document it, not on the state itself
    assert "``-integral(e'Qe + du'R du) dt``" in PlanarHoverEnv.__doc__
    assert "`−∫(eᵀQe + ΔuᵀRΔu) dt` trên mỗi bước (`e`: sai lệch\n  state khỏi đích" in text
    scale = inspect.signature(ResidualWrapper).parameters["scale"].default
    assert f"`clip(LQR(obs) + {scale:g}·a_agent, −1, 1)`" in text
    # §6: the cure for a continuous gain in a sampled loop is the sampled-data design, not "discretizing" the
    # gain (emulating a static gain leaves it unchanged; §4 measures that gain at 500 Hz as unstable)
    assert "mà không rời rạc hóa" not in text and "kế lại gain cho vòng lấy mẫu (LQR rời rạc, §3.2)" in text
