import json
import re

import numpy as np
import pytest

from hoverlab import DivergenceError, HoverlabError
from hoverlab.analysis import linearize
from hoverlab.control import lqr
from hoverlab.crazyflie import export_lqr
from hoverlab.models import PlanarQuadrotor, PlanarQuadrotorParams, Quadrotor, QuadrotorParams, quat_from_euler
from hoverlab.sensing import ComplementaryFilter, Gyro, KalmanFilter, MotionCapture
from hoverlab.sim import c2d
from hoverlab.stack import flight_stack, plot_flight
from hoverlab.world import ConstantWind, Gusts, Impulse

CF = PlanarQuadrotorParams.crazyflie()


def planar(**changes):
    return PlanarQuadrotor(CF.replace(**changes))


def test_each_block_runs_at_its_rate():
    loop = flight_stack(planar(), rates={"planner": 2.0, "position": 50.0, "attitude": 250.0})
    log = loop.run(np.zeros(6), 1.0)
    counts = {k: len(v) for k, v in log.ticks.items()}
    assert counts["planner"] == 2 and counts["position"] == 50 and counts["attitude"] == 250
    assert counts["actuator"] == 1000
    t_pos, _ = log["attitude_sp"]
    np.testing.assert_allclose(np.diff(t_pos), 0.02, atol=1e-12)  # integer ticks: no drift


def test_rates_must_divide_the_plant_rate():
    with pytest.raises(HoverlabError, match="does not divide the plant rate 1000 Hz"):
        flight_stack(planar(), rates={"position": 30.0})
    with pytest.raises(HoverlabError, match="unknown rate names"):
        flight_stack(planar(), rates={"vision": 30.0})


def test_pid_holds_position_under_wind_and_pd_shows_the_offset():
    wind = 0.03  # N sideways, about 11 % of the weight
    kp = 10.25
    common = dict(waypoints=[(0.0, [0.0, 0.0])], disturbances=[ConstantWind(force=[wind, 0.0])])
    with_i = flight_stack(planar(), **common).run(np.zeros(6), 8.0)
    pd = flight_stack(planar(), position_gains={"ki": 0.0, "kp": kp}, **common).run(np.zeros(6), 8.0)
    y_pid = with_i["x"][1][-1, 0]
    y_pd = pd["x"][1][-1, 0]
    assert abs(y_pid) < 2e-3
    # Lecture 3: a P(D) loop settles where kp * e balances the push: e = (F/m) / kp
    assert y_pd == pytest.approx(wind / CF.mass / kp, rel=0.05)


def test_heavier_drone_than_nominal():
    nominal = planar()
    heavy = planar(mass=CF.mass * 1.2)
    log = flight_stack(heavy, nominal).run(np.zeros(6), 8.0)
    assert abs(log["x"][1][-1, 1]) < 2e-3  # the integrator finds the missing thrust
    sag = flight_stack(heavy, nominal, position_gains={"ki": 0.0}).run(np.zeros(6), 8.0)["x"][1][-1, 1]
    # m kp e = (m_true - m) g: the P loop sags by 0.2 g / kp
    assert sag == pytest.approx(-0.2 * 9.81 / 10.25, rel=0.02)


def test_recovers_from_a_tilted_start_planar_and_3d():
    x0 = np.zeros(6)
    x0[2] = 0.6
    log = flight_stack(planar()).run(x0, 5.0)
    assert np.all(np.abs(log["x"][1][-1, :3]) < 5e-3)
    quad = Quadrotor(QuadrotorParams.crazyflie())
    x0, _ = quad.equilibrium()
    x0[6:10] = quat_from_euler(0.5, -0.4, 0.3)
    log = flight_stack(quad).run(x0, 6.0)
    final = log["x"][1][-1]
    assert np.all(np.abs(final[0:3]) < 1e-2) and abs(final[6]) > 0.999


def test_a_slow_attitude_loop_fails():
    # Lecture 1: a 10 Hz loop cannot naively replace the 500 Hz attitude loop
    x0 = np.zeros(6)
    x0[2] = 0.1
    with pytest.raises(DivergenceError, match="flipped") as err:
        flight_stack(planar(), rates={"attitude": 10.0}).run(x0, 20.0)
    # the message's two numbers must read as different, even when both round to 1.57
    tilt_s, limit_s = re.search(r"tilt (\S+) rad > max_tilt = (\S+) rad", str(err.value)).groups()
    assert float(tilt_s) > float(limit_s)
    ok = flight_stack(planar(), rates={"attitude": 500.0}).run(x0, 3.0)
    assert abs(ok["x"][1][-1, 2]) < 1e-3


def test_three_policy_levels_reproduce_the_stack():
    wp = [(0.0, [0.5, 0.2])]
    base = flight_stack(planar(), waypoints=wp).run(np.zeros(6), 2.0)["x"][1]
    planner = flight_stack(planar(), policy=lambda t, x, w: np.array([0.5, 0.2]), policy_level="waypoint")
    np.testing.assert_allclose(planner.run(np.zeros(6), 2.0)["x"][1], base, atol=1e-12)
    # a position-level policy: the stack's own position controller, called as a user's function
    from hoverlab.control import PositionController
    ctrl = PositionController(planar())
    state = {}

    def position_policy(t, x_hat, waypoint):
        if not state:
            ctrl.reset({"x": x_hat}, None)
            state["ok"] = True
        return ctrl.update(t, {"x_hat": x_hat, "waypoint": waypoint})["attitude_sp"]

    pos = flight_stack(planar(), waypoints=wp, policy=position_policy, policy_level="attitude")
    np.testing.assert_allclose(pos.run(np.zeros(6), 2.0)["x"][1], base, atol=1e-9)
    # motor-level policy: LQR straight to rotor thrusts
    model = planar()
    A, B = linearize(model)
    K = lqr(A, B, np.diag([10, 10, 1, 1, 1, 0.1]), np.diag([100.0, 100.0])).K
    x_eq, u_eq = model.equilibrium()
    motors = flight_stack(model, policy=lambda t, x, w: u_eq - (x - x_eq) @ K.T, policy_level="motors")
    x0 = np.array([0.2, 0.1, 0, 0, 0, 0])
    assert np.all(np.abs(motors.run(x0, 6.0)["x"][1][-1]) < 1e-2)


def test_policy_errors_name_the_problem():
    bad_shape = flight_stack(planar(), policy=lambda t, x, w: np.zeros(3), policy_level="attitude")
    with pytest.raises(HoverlabError, match=r"must return shape \(2,\)"):
        bad_shape.run(np.zeros(6), 0.1)
    nan = flight_stack(planar(), policy=lambda t, x, w: np.array([np.nan, 0.0]), policy_level="attitude")
    with pytest.raises(HoverlabError, match="non-finite"):
        nan.run(np.zeros(6), 0.1)
    with pytest.raises(HoverlabError, match="policy_level"):
        flight_stack(planar(), policy=lambda t, x, w: 0, policy_level="vision")
    with pytest.raises(HoverlabError, match="policy must be a function"):
        flight_stack(planar(), policy=3, policy_level="waypoint")


def test_batched_vehicles_each_with_their_own_mass():
    masses = np.array([0.027, 0.030, 0.033])
    batch_plant = PlanarQuadrotor(CF.replace(mass=masses))
    x0 = np.zeros((3, 6))
    wp = [(0.0, [0.3, 0.1])]
    batch = flight_stack(batch_plant, planar(), waypoints=wp).run(x0, 1.0)["x"][1]
    for i, m in enumerate(masses):
        single = flight_stack(planar(mass=m), planar(), waypoints=wp).run(np.zeros(6), 1.0)["x"][1]
        np.testing.assert_allclose(batch[:, i], single, rtol=1e-10, atol=1e-12)


def test_sensors_noise_bias_latency_and_bad_levels():
    model = planar()
    mocap = MotionCapture(model, rate_hz=100.0, noise_std=[0.01, 0.01, 0.0], bias=[0.0, 0.05, 0.0], latency=3)
    loop = flight_stack(model, sensors=[mocap])
    log = loop.run(np.zeros(6), 4.0, seed=7)
    t, z = log["pose_meas"]
    assert np.std(z[10:, 0]) == pytest.approx(0.01, rel=0.15)
    assert np.mean(z[10:, 1]) == pytest.approx(0.05, abs=3e-3)
    again = flight_stack(model, sensors=[MotionCapture(model, rate_hz=100.0, noise_std=[0.01, 0.01, 0.0],
                                                       bias=[0.0, 0.05, 0.0], latency=3)]).run(np.zeros(6), 4.0, seed=7)
    np.testing.assert_array_equal(again["pose_meas"][1], z)  # same seed, same noise
    with pytest.raises(HoverlabError, match="noise_std"):
        MotionCapture(model, noise_std=-0.1)
    with pytest.raises(HoverlabError, match="latency"):
        Gyro(model, latency=1.5)


def test_latency_delays_by_whole_samples():
    model = planar()
    x0 = np.zeros(6)
    x0[0] = 0.3
    log = flight_stack(model, sensors=[MotionCapture(model, rate_hz=100.0, latency=2)]).run(x0, 0.5)
    t, z = log["pose_meas"]
    ty, y = log.entry("x", "y")
    np.testing.assert_allclose(z[5:, 0], np.interp(t[3:-2], ty, y), atol=1e-12)


def test_kalman_filter_beats_the_raw_measurement():
    model = planar()
    noise = 0.01
    sensors = [MotionCapture(model, rate_hz=100.0, noise_std=[noise, noise, 0.02]),
               Gyro(model, rate_hz=500.0, noise_std=0.05)]
    for steady in (True, False):
        kf = KalmanFilter(model, rate_hz=500.0, pose_std=[noise, noise, 0.02], gyro_std=0.05, steady_state=steady,
                          process_std=[0.0, 0.0, 0.0, 0.05, 0.05, 0.5])
        log = flight_stack(model, sensors=sensors, estimator=kf, waypoints=[(0.0, [0.2, 0.0])]).run(
            np.zeros(6), 4.0, seed=3)
        t_hat, xh = log["x_hat"]
        tx, xs = log["x"]
        true_at = xs[np.searchsorted(tx, t_hat)]
        est_err = np.std((xh - true_at)[500:, 0])
        assert est_err < 0.6 * noise


def test_complementary_filter_rejects_gyro_bias_drift():
    model = planar()
    sensors = [MotionCapture(model, rate_hz=100.0, noise_std=[0.002, 0.002, 0.01]),
               Gyro(model, rate_hz=500.0, bias=0.05)]
    log = flight_stack(model, sensors=sensors, estimator=ComplementaryFilter(model, tau=0.2)).run(np.zeros(6), 6.0)
    _, x = log["x"]
    assert np.max(np.abs(x[-1000:, 2])) < 0.03  # pure gyro integration would drift 0.3 rad in 6 s


def test_gusts_and_impulse_are_seeded_and_recovered_from():
    model = planar()
    world = [Gusts(std=[0.01, 0.005], tau=0.3), Impulse(force=[0.2, 0.0], t0=1.0, duration=0.02)]
    a = flight_stack(model, disturbances=world).run(np.zeros(6), 5.0, seed=1)
    b = flight_stack(model, disturbances=world).run(np.zeros(6), 5.0, seed=1)
    np.testing.assert_array_equal(a["x"][1], b["x"][1])
    assert np.max(np.abs(a["x"][1][-500:, 0])) < 0.05
    with pytest.raises(HoverlabError, match="std"):
        Gusts(std=[-1.0, 0.0])


def test_motor_lag_slows_the_response():
    x0 = np.zeros(6)
    x0[0] = 0.3
    fast = flight_stack(planar()).run(x0, 3.0)
    lagged = flight_stack(planar(), motor_tau=0.03).run(x0, 3.0)
    _, u_fast = fast["u"]
    _, u_lag = lagged["u"]
    assert np.max(np.abs(np.diff(u_lag, axis=0))) < np.max(np.abs(np.diff(u_fast, axis=0)))
    assert abs(lagged["x"][1][-1, 0]) < 0.03


def test_lqr_hover_3d_in_the_stack():
    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    K = lqr(A, B, np.eye(12), np.eye(4) * 1e3).K
    x0, _ = quad.equilibrium()
    x0[0:3] = [0.2, -0.1, 0.1]
    log = flight_stack(quad, lqr_gain=K, waypoints=[(0.0, [0.0, 0.0, 0.0])]).run(x0, 8.0)
    assert np.all(np.abs(log["x"][1][-1, 0:3]) < 1e-2)


def test_divergence_reports_time_and_state():
    loop = flight_stack(planar(), policy=lambda t, x, w: np.array([0.3, 0.0]), policy_level="motors")
    with pytest.raises(DivergenceError) as info:
        loop.run(np.zeros(6), 60.0)
    assert 0 < info.value.t < 60 and info.value.x.shape == (6,)


def test_logs_export_and_plot(tmp_path):
    log = flight_stack(planar(), waypoints=[(0.0, [0.2, 0.1])]).run(np.zeros(6), 0.5)
    log.to_npz(tmp_path / "flight.npz")
    data = np.load(tmp_path / "flight.npz")
    np.testing.assert_array_equal(data["x/values"], log["x"][1])
    assert list(data["x/units"])[2] == "rad"
    files = log.to_csv(tmp_path / "csv")
    header = (tmp_path / "csv" / "u.csv").read_text().splitlines()[0]
    assert header == "t [s],F1 [N],F2 [N]" and len(files) >= 5
    plot_flight(log, tmp_path / "flight.png")
    assert (tmp_path / "flight.png").stat().st_size > 10_000


def test_crazyflie_export(tmp_path):
    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    K = lqr(A, B, np.eye(12), np.eye(4) * 1e5).K
    from hoverlab.crazyflie import cascade_gains

    header, js = export_lqr(tmp_path / "gains", quad, K, rate_hz=500.0, pid_gains=cascade_gains())
    doc = json.loads(js.read_text())
    assert doc["state_order"][6] == "rx" and doc["output_units"] == ["N", "N*m", "N*m", "N*m"]
    np.testing.assert_allclose(np.array(doc["K_wrench"]), quad.mixer_matrix @ K, atol=1e-9 * np.abs(K).max())
    text = header.read_text()
    assert "controlModeForceTorque" in text and "HOVERLAB_K[4][12]" in text and "#define HOVERLAB_RATE_HZ 500" in text
    assert "#define HOVERLAB_PID_POS_KP 10.25f" in text and doc["pid_gains"]["att_rate_hz"] == 500.0
    greedy = lqr(A, B, np.eye(12) * 100, np.eye(4)).K
    with pytest.raises(HoverlabError, match="refusing to export"):
        export_lqr(tmp_path / "bad", quad, greedy)
    export_lqr(tmp_path / "forced", quad, greedy, force=True)


def test_crazyflie_export_checks_the_sampled_loop(tmp_path):
    """A gain designed in continuous time that the firmware's held command destabilizes at 5 Hz is refused,
    and the JSON records the spectral radius of the loop sampled at the export rate."""
    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    K = lqr(A, B, np.eye(12), np.eye(4) * 1e5).K
    with pytest.raises(HoverlabError, match=r"sampled at 5 Hz .*dt=1/5"):
        export_lqr(tmp_path / "slow", quad, K, rate_hz=5.0)
    _, js = export_lqr(tmp_path / "forced", quad, K, rate_hz=5.0, force=True)
    assert json.loads(js.read_text())["sampled_loop"]["spectral_radius"] > 1
    K5 = lqr(A, B, np.eye(12), np.eye(4) * 1e5, dt=0.2).K  # the same weights, designed for the 5 Hz loop
    _, js = export_lqr(tmp_path / "designed", quad, K5, rate_hz=5.0)
    Ad, Bd = c2d(A, B, 0.2)
    radius = json.loads(js.read_text())["sampled_loop"]["spectral_radius"]
    assert radius == pytest.approx(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ K5))), rel=1e-12) and radius < 1


def test_export_default_region_is_the_cli_default():
    """One default region for export_lqr, `hoverlab export --x-max` and the reality-gap study."""
    from hoverlab.cli import build_parser
    from hoverlab.crazyflie import DEFAULT_X_MAX
    from hoverlab.studies._reality_gap import EXPORT_X_MAX

    args = build_parser().parse_args(["export"])
    assert tuple(float(v) for v in args.x_max.split(",")) == DEFAULT_X_MAX == tuple(EXPORT_X_MAX)


def test_cli_export_designs_for_the_loop_rate(tmp_path, capsys):
    """`hoverlab export --rate R` writes the sampled-data LQR for the period 1/R (after the motor fit)."""
    from hoverlab.cli import main
    from hoverlab.control import bryson, scale_input_weight

    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    _, u_eq = quad.equilibrium()
    x_max = np.array([0.3, 0.3, 0.3, 1, 1, 1, 0.3, 0.3, 0.5, 3, 3, 3])
    Q, R = bryson(x_max, np.minimum(quad.u_max - u_eq, u_eq - quad.u_min))
    for rate in (500.0, 100.0, 50.0):  # 50 Hz: SciPy's balanced DARE fails on the bisection's largest R
        assert main(["export", "--out", str(tmp_path / f"cf{rate:g}"), "--rate", f"{rate:g}", "--json"]) == 0
        doc = json.loads(capsys.readouterr().out)
        expected, rho, _ = scale_input_weight(A, B, Q, R, x_max, u_eq, quad.u_min, quad.u_max, dt=1 / rate)
        assert doc["dt_s"] == 1 / rate and doc["R_scale"] == pytest.approx(rho, rel=1e-12)
        np.testing.assert_allclose(doc["K"], expected.K, rtol=1e-10, atol=1e-14)
        eig = np.array(doc["sampled_loop_eigenvalues"]) @ [1, 1j]  # [re, im] pairs
        np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(expected.closed_loop_eigenvalues), atol=1e-12)
        assert expected.dt == 1 / rate and np.max(np.abs(eig)) < 1


def test_crazyflie_header_compiles(tmp_path):
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler on this machine")
    quad = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(quad, error_state=True)
    header, _ = export_lqr(tmp_path / "gains", quad, lqr(A, B, np.eye(12), np.eye(4) * 1e5).K)
    src = tmp_path / "use.c"
    src.write_text('#include "gains.h"\n'
                   'float out(const float e[12], int i) { float u = HOVERLAB_HOVER[i];\n'
                   '  for (int j = 0; j < HOVERLAB_STATE_DIM; j++) u -= HOVERLAB_K[i][j] * e[j];\n'
                   '  return u; }\n')
    subprocess.run([cc, "-std=c99", "-Wall", "-Werror", "-c", str(src), "-o", str(tmp_path / "use.o")],
                   check=True, cwd=tmp_path, capture_output=True)


def test_mismatched_batch_sizes_are_named():
    three = PlanarQuadrotor(CF.replace(mass=np.array([0.027, 0.03, 0.033])))
    with pytest.raises(HoverlabError, match="batch sizes do not match"):
        flight_stack(three, planar()).run(np.zeros((2, 6)), 0.1)
    wind = ConstantWind(force=np.zeros((2, 2)))
    with pytest.raises(HoverlabError, match="ConstantWind force has shape"):
        flight_stack(planar(), disturbances=[wind]).run(np.zeros((3, 6)), 0.1)
