"""Lecture 1 demo — the Sense–Think–Act loop running at its rates, and the three RL plug-in points.

Run it:  python Lectures/Lec01_Robotics/demo.py   (or: hoverlab lecture 1)

It flies the full stack of the lecture (noisy motion capture and gyro, a Kalman filter, gusts), counts
how often each block ran, lowers the attitude loop's rate until the drone flips (and predicts where
from the eigenvalues of the sampled loop), flies one example policy at each of the three plug-in
points, and runs a reduced plug-in study (the same hover at each level, nominal vs realistic vehicles).
It rewrites three of the figures that README.md embeds (``lec01_loop_rates.png``,
``lec01_plug_in_points.png``, ``lec01_sampled_attitude.png``) and writes the reduced study's
``lec01_tour_plugin_levels.png`` beside them in ``figures/``; the README's ``lec01_plugin_levels.png`` is the
full study's (``python -m hoverlab.studies``). Only hoverlab's public API is used: edit anything and run
it again.
"""

import pathlib

import numpy as np
import scipy.optimize

from hoverlab import DivergenceError
from hoverlab.analysis import linearize
from hoverlab.control import PositionController, bryson, lqr
from hoverlab.lectures import Claim, LectureResult, Verdict, format_result, pyplot, save_figure
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor
from hoverlab.sensing import Gyro, KalmanFilter, MotionCapture
from hoverlab.sim import c2d
from hoverlab.stack import REPLACED_BLOCK, PolicyLevel, flight_stack
from hoverlab.studies import PluginConfig, plugin_levels
from hoverlab.world import Gusts

TITLE = "Robotics là gì — bản đồ stack Sense–Think–Act"
HERE = pathlib.Path(__file__).resolve().parent
#: gains of hoverlab's default attitude loop (AttitudeController): rate_sp = KP_ATT * e_theta,
#: angular acceleration = KP_RATE * (rate_sp - omega): a PD with wn^2 = KP_ATT * KP_RATE
KP_ATT, KP_RATE = 17.9, 35.0
ORDER = ["world", "mocap", "gyro", "estimator", "planner", "position", "attitude", "mixer", "actuator"]
RATES = (500.0, 250.0, 100.0, 50.0, 25.0, 20.0, 12.5, 10.0)  # each divides the 1 kHz plant rate


def running_stack(model):
    """The full stack of Lecture 1 with noisy sensors, a Kalman filter and gusts."""
    sensors = [MotionCapture(model, rate_hz=100.0, noise_std=[2e-3, 2e-3, 5e-3], latency=1),
               Gyro(model, rate_hz=500.0, noise_std=0.02)]
    kf = KalmanFilter(model, rate_hz=500.0, pose_std=[2e-3, 2e-3, 5e-3], gyro_std=0.02,
                      process_std=[0, 0, 0, 0.1, 0.1, 1.0])
    return flight_stack(model, sensors=sensors, estimator=kf, disturbances=[Gusts(std=[0.005, 0.002], tau=0.5)],
                        waypoints=[(0.0, [0.0, 0.0]), (0.4, [0.5, 0.3]), (2.2, [0.0, 0.5])])


def sampled_attitude_radius(rate_hz):
    """Spectral radius of the attitude loop when the controller runs at ``rate_hz`` and holds its output.

    Plant: theta_ddot = alpha (the moment divided by I), discretized exactly with a zero-order hold over
    one controller period; controller: alpha_k = -KP_RATE * (KP_ATT * theta_k + omega_k). The loop is
    asymptotically stable exactly when every eigenvalue of Ad - Bd K lies strictly inside the unit circle
    (spectral radius < 1)."""
    Ad, Bd = c2d(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 1.0 / rate_hz)
    K = np.array([[KP_RATE * KP_ATT, KP_RATE]])
    return float(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ K))))


def phase_lag_estimate():
    """The slowest rate by the phase argument, for comparison with the eigenvalues.

    Model the hold as a pure delay of half a period, T/2: it costs w*T/2 of phase at w. The continuous PD
    loop L(s) = (KP_RATE s + KP_RATE KP_ATT) / s^2 crosses |L| = 1 at w_c with phase margin PM, so it stays
    stable while T/2 < PM / w_c (the delay margin): f > w_c / (2 PM). Using w_n in place of w_c is the
    common slip; it is returned too. Returns (w_c rad/s, PM rad, delay margin s, f from w_c, f from w_n)."""
    kd, kp = KP_RATE, KP_RATE * KP_ATT

    def loop(w):
        return (kd * 1j * w + kp) / (1j * w) ** 2

    wc = float(scipy.optimize.brentq(lambda w: abs(loop(w)) - 1.0, 1.0, 1e3))
    pm = float(np.pi + np.angle(loop(wc)))
    return wc, pm, pm / wc, wc / (2 * pm), float(np.sqrt(kp)) / (2 * pm)


def plug_in_policies(model):
    """One example policy for each plug-in point, all built from hoverlab parts."""
    A, B = linearize(model)
    x_eq, u_eq = model.equilibrium()
    K = lqr(A, B, *bryson([0.5, 0.5, 0.3, 1.0, 1.0, 3.0], np.minimum(model.u_max - u_eq, u_eq))).K
    position = PositionController(model)
    started = {}

    def waypoint_policy(t, x_hat, waypoint):  # level "waypoint": replaces the 5 Hz planner, outputs [y, z]
        return np.array([0.5, 0.3])

    def attitude_sp_policy(t, x_hat, waypoint):  # level "attitude": replaces the 100 Hz position loop, outputs [F, theta]
        if not started:
            position.reset({"x": x_hat}, None)
            started["yes"] = True
        return position.update(t, {"x_hat": x_hat, "waypoint": np.array([0.5, 0.3])})["attitude_sp"]

    def motor_policy(t, x_hat, waypoint):  # level "motors": replaces the 500 Hz attitude loop and mixer, outputs [F1, F2]
        ref = x_eq.copy()
        ref[0:2] = [0.5, 0.3]
        return u_eq - (x_hat - ref) @ K.T

    return {"waypoint": waypoint_policy, "attitude": attitude_sp_policy, "motors": motor_policy}


def main(out_dir=HERE / "figures") -> LectureResult:
    plt = pyplot()
    res = LectureResult(1, TITLE)
    model = PlanarQuadrotor(PlanarQuadrotorParams.crazyflie())

    # 1. the running stack: which block ran how often
    T = 4.0
    log = running_stack(model).run(np.zeros(6), T, seed=1)
    rates = {k: len(v) / T for k, v in log.ticks.items()}

    # 2. how slow may the attitude loop be? Fly it, and predict it from the sampled loop's eigenvalues
    x0 = np.zeros(6)
    x0[2] = 0.1
    survived = {}
    for rate in RATES:
        try:
            tr = flight_stack(model, rates={"attitude": rate}).run(x0, 4.0)
            survived[rate] = float(np.max(np.abs(tr["x"][1][-500:, 0:3])))
        except DivergenceError as exc:
            survived[rate] = f"flipped at t = {exc.t:.2f} s"
    radius = {rate: sampled_attitude_radius(rate) for rate in RATES}
    # the slowest stable rate: where the spectral radius crosses 1 (between 10 and 20 Hz)
    rate_limit = float(scipy.optimize.brentq(lambda r: sampled_attitude_radius(r) - 1.0, 10.0, 20.0))
    wn = float(np.sqrt(KP_ATT * KP_RATE))
    wc, pm, delay_margin, f_phase, f_phase_wn = phase_lag_estimate()

    # 3. the three plug-in points fly the same mission
    plugged = {}
    for level, policy in plug_in_policies(model).items():
        tr = flight_stack(model, policy=policy, policy_level=level).run(np.zeros(6), 5.0)
        offset = tr["x"][1][-1, 0:2] - [0.5, 0.3]  # > 0: past the target, which is up and to the right of the start
        plugged[level] = {"final_error_m": float(np.linalg.norm(offset)), "final_offset_m": offset.tolist(),
                          "policy_calls": len(tr.ticks[REPLACED_BLOCK[PolicyLevel(level)]])}
    # the stack's position PID (derivative on the measured velocity) about the double integrator: poles of
    # s^3 + kd s^2 + kp s + ki; the slowest one sets how fast the overshoot of the PID levels dies out
    kp_pos, ki_pos, kd_pos = (float(g[0]) for g in PositionController(model).gains)
    position_poles = np.roots([1.0, kd_pos, kp_pos, ki_pos])
    quad = Quadrotor()
    res.numbers = {"measured_rates_hz": rates, "attitude_rate_sweep": {f"{k:g}": v for k, v in survived.items()},
                   "sampled_spectral_radius": {f"{k:g}": v for k, v in radius.items()},
                   "slowest_stable_attitude_rate_hz": rate_limit, "attitude_wn_rad_s": wn,
                   # the PD on theta_ddot = alpha: k_p (1/s^2) and k_d (1/s)
                   "attitude_kp": KP_RATE * KP_ATT, "attitude_kd": KP_RATE,
                   "attitude_zeta": KP_RATE / (2 * wn),
                   # the closed form of the limit: a real eigenvalue crosses -1 at T = 2 / k_d (the other one,
                   # 1 - 2 k_p / k_d^2, is then inside the unit circle because k_d^2 > k_p)
                   "slowest_stable_rate_closed_form_hz": KP_RATE / 2,
                   "phase_estimate": {"crossover_rad_s": wc, "phase_margin_deg": float(np.degrees(pm)),
                                      "delay_margin_s": delay_margin, "slowest_rate_hz": f_phase,
                                      "slowest_rate_with_wn_hz": f_phase_wn},
                   "position_slowest_pole_1_s": float(np.max(position_poles.real)),
                   "plug_in_points": plugged, "quadrotor_state_dim": quad.nx, "error_state_dim": len(quad.error_state)}
    res.claims = [
        Claim(1, "attitude ~500Hz–1kHz, position ~50–100Hz, planning ~1–10Hz, chạy đồng thời",
              ", ".join(f"{k} {rates[k]:g} Hz" for k in ("attitude", "position", "planner", "mocap", "estimator")),
              Verdict.HOLDS, "Counted from the ticks at which each block of the running stack updated."),
        Claim(1, "policy 10 Hz không thay được attitude 500 Hz một cách ngây thơ",
              "attitude loop at " + "; ".join(f"{k:g} Hz: {v if isinstance(v, str) else f'ok (|e| {v:.1e})'}"
                                              for k, v in survived.items()), Verdict.HOLDS,
              f"The sampled loop (exact ZOH model of theta_ddot = alpha with the PD held for 1/rate) has spectral "
              f"radius {radius[20.0]:.2f} at 20 Hz, {radius[12.5]:.2f} at 12.5 Hz and {radius[10.0]:.2f} at 10 Hz; "
              f"it crosses 1 at {rate_limit:.1f} Hz (= k_d/2). So the stack flies at 20 Hz and flips at 12.5 and "
              f"10 Hz. The phase argument (the hold as a T/2 delay) gives {f_phase:.1f} Hz only when taken at the "
              f"loop's crossover ({wc:.1f} rad/s, phase margin {np.degrees(pm):.1f}°); dividing that margin by w_n "
              f"instead of w_c gives {f_phase_wn:.1f} Hz and wrongly clears 12.5 Hz."),
        Claim(1, "State quadrotor đầy đủ: 12–13 chiều", f"Quadrotor.nx = {quad.nx} (quaternion), error state "
              f"{len(quad.error_state)} (rotation vector)", Verdict.HOLDS),
        Claim(1, "Ba mức cắm policy RL: waypoint / attitude setpoint / lực motor",
              "; ".join(f"{k}: {v['policy_calls']} calls, final error {v['final_error_m'] * 1000:.2f} mm"
                        for k, v in plugged.items()), Verdict.HOLDS,
              "Same stack, one argument (policy_level) moves the policy between the three places."),
    ]

    # figure 1: which block ran when (first 30 ms) and the signals
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [1.1, 1]})
    names = [n for n in ORDER if n in log.ticks]
    window = 0.03
    for i, n in enumerate(names):
        t = np.array(log.ticks[n]) * log.dt
        t = t[t < window]
        a1.eventplot([t * 1000], lineoffsets=i, linelengths=0.7, colors=f"C{i % 10}")
    a1.set_yticks(range(len(names)), [f"{n} ({rates[n]:g} Hz)" for n in names])
    a1.set_xlabel("t [ms]")
    a1.set_ylabel("khối (tần số cập nhật)")
    a1.set_title("Khối nào chạy lúc nào (30 ms đầu, plant 1 kHz)")
    t, x = log["x"]
    th, xh = log["x_hat"]
    tm, zm = log["pose_meas"]
    tw, w = log["waypoint"]
    a2.plot(tm, zm[:, 0], ".", ms=2, color="0.6", label="mocap y (nhiễu)")
    a2.plot(t, x[:, 0], label="y thật")
    a2.plot(th, xh[:, 0], "--", label="ŷ (Kalman)")
    a2.step(tw, w[:, 0], where="post", color="k", lw=0.8, label="waypoint y")
    a2.plot(t, x[:, 1], label="z thật")
    a2.step(tw, w[:, 1], where="post", color="k", lw=0.8, ls=":", label="waypoint z")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("vị trí y, z [m]")
    a2.legend(fontsize=7)
    a2.set_title("Vòng kín chạy thật: gió giật, cảm biến nhiễu, ước lượng")
    res.figures.append(save_figure(fig, out_dir, "lec01_loop_rates.png"))

    # figure 2: the stack with its three plug-in points (a diagram: no axes)
    fig, ax = plt.subplots(figsize=(11, 3.6))
    ax.set_axis_off()
    boxes = [("THẾ GIỚI\n+ gió", 0.02), ("CẢM BIẾN\nmocap 100 Hz\ngyro 500 Hz", 0.14), ("ESTIMATOR\nKalman 500 Hz", 0.28),
             ("PLANNER\n5 Hz", 0.42), ("POSITION\n100 Hz", 0.55), ("ATTITUDE\n500 Hz", 0.68), ("MIXER", 0.80),
             ("MOTOR\n1 kHz", 0.90)]
    for label, xpos in boxes:
        ax.text(xpos + 0.04, 0.5, label, ha="center", va="center", fontsize=8,
                bbox=dict(boxstyle="round", fc="#eef3fb", ec="#4a6fa5"))
    for (_, a), (_, b) in zip(boxes[:-1], boxes[1:]):
        ax.annotate("", (b + 0.005, 0.5), (a + 0.083, 0.5), arrowprops=dict(arrowstyle="->"))
    plug = [("thay planner → waypoint\n(an toàn nhất, tần số thấp)", 0.46, "C2"),
            ("thay position → F + θ setpoint\n(phổ biến nhất)", 0.59, "C1"),
            ("thay attitude + mixer → lực rotor\n(khó nhất, sim phải rất thật)", 0.72, "C3")]
    for (text, xpos, color), height in zip(plug, (0.93, 0.76, 0.93)):
        ax.annotate(text, (xpos, 0.62), (xpos, height), ha="center", fontsize=8, color=color,
                    arrowprops=dict(arrowstyle="-|>", color=color, lw=2))
    ax.annotate("", (0.06, 0.4), (0.94, 0.4), arrowprops=dict(arrowstyle="->", color="0.4",
                                                              connectionstyle="arc3,rad=-0.1"))
    ax.text(0.5, 0.2, "u → thế giới thay đổi → cảm nhận lại", ha="center", fontsize=8, color="0.4")
    for lvl, (text, xpos, color) in zip(("waypoint", "attitude", "motors"), plug):
        ax.text(xpos, 0.08, f"policy_level='{lvl}'\nsai số cuối {plugged[lvl]['final_error_m'] * 1000:.2f} mm",
                ha="center", fontsize=7, color=color)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    # the errors are those of the plug-in flights above: nominal model, no wind, perfect sensing (x_hat = x)
    ax.set_title("Ba chỗ cắm policy RL vào stack (cùng một vòng lặp, đổi một tham số); sai số cuối sau 5 s bay tới "
                 "(0.5, 0.3) m\n(mô hình danh nghĩa, không gió, cảm biến hoàn hảo: x̂ = x)")
    res.figures.append(save_figure(fig, out_dir, "lec01_plug_in_points.png"))

    # figure 3: the sampled attitude loop — spectral radius against the rate, and what the stack did
    fig, ax = plt.subplots(figsize=(7, 3.6))
    grid = np.geomspace(5.0, 500.0, 200)
    ax.semilogx(grid, [sampled_attitude_radius(r) for r in grid], label="bán kính phổ ρ(A_d − B_d K)")
    for rate, outcome in survived.items():
        flipped = isinstance(outcome, str)
        ax.plot(rate, radius[rate], "x" if flipped else "o", color="C3" if flipped else "C2", ms=8,
                label=("stack lật" if flipped else "stack bay được") if rate in (10.0, 500.0) else None)
    ax.axhline(1.0, color="k", ls="--", lw=0.8, label="ρ = 1 (biên ổn định)")
    ax.axvline(rate_limit, color="C3", ls=":", label=f"tần số tối thiểu ≈ {rate_limit:.1f} Hz")
    ax.set_xlabel("tần số vòng attitude [Hz]")
    ax.set_ylabel("bán kính phổ ρ [–]")
    ax.set_title("Vòng attitude lấy mẫu (PD, ωn = 25 rad/s, giữ bậc 0): ρ > 1 ⇒ không ổn định")
    ax.legend(fontsize=7)
    res.figures.append(save_figure(fig, out_dir, "lec01_sampled_attitude.png"))

    # 4. which plug-in point is riskiest? The same hover at each level, nominal vs realistic vehicle
    levels = plugin_levels(seed=0, config=PLUGIN_TOUR)
    res.figures.append(levels.figure(pathlib.Path(out_dir) / "lec01_tour_plugin_levels.png"))
    res.numbers["plugin_levels_rms_m"] = {lv: list(v) for lv, v in levels.rms["hover"].items()}
    res.claims += [Claim(c["lecture"], c["seed_says"], c["measured"], Verdict(c["verdict"]), c["why"])
                   for c in levels.claims()]
    return res


#: the tour's size of the plug-in study (``python -m hoverlab.studies`` runs the full one of the lecture's text)
PLUGIN_TOUR = PluginConfig(vehicles=2, T=2.0, settle=0.5, tasks=("hover",))


if __name__ == "__main__":
    print(format_result(main()))
