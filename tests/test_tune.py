"""The tuner's computations (no browser): closed forms, python-control, the nonlinear plant, and the page's
callbacks driven directly on a Bokeh document."""

import math
import sys

import numpy as np
import pytest

from hoverlab import HoverlabError
from hoverlab.analysis import linearize, step_response
from hoverlab.cli import main as cli
from hoverlab.control import bryson
from hoverlab.models import PlanarQuadrotor
from hoverlab.tune import TuneParams, closed_loop, evaluate, parse_value, root_locus, simulate_nonlinear


def pd_overshoot_pct(kp, kd):
    zeta = kd / (2 * math.sqrt(kp))
    return 100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))


@pytest.mark.parametrize("kp,kd", [(9.0, 1.5), (9.0, 3.0), (16.0, 2.0)])
def test_altitude_pd_overshoot_matches_closed_form(kp, kd):
    # altitude under the PID (ki = 0) is the course's PD on a double integrator: z'' = -kp z - kd vz
    res = evaluate(TuneParams(axis="z", kp=kp, kd=kd))
    assert res.metrics.overshoot == pytest.approx(pd_overshoot_pct(kp, kd), rel=1e-4)
    zeta_poles = sorted(np.linalg.eigvals(np.array([[0, 1], [-kp, -kd]])), key=lambda z: z.imag)
    for lam in zeta_poles:
        assert np.min(np.abs(res.loop.poles - lam)) < 1e-9


def test_lqr_gain_matches_python_control():
    control = pytest.importorskip("control")
    p = TuneParams(controller="lqr", pos_max=0.4, theta_max=0.2, vel_max=0.8, omega_max=4.0, u_scale=0.5)
    model = PlanarQuadrotor()
    A, B = linearize(model)
    B = B @ np.linalg.inv(model.mixer_matrix)
    lo, hi = model.wrench_limits()
    Q, R = bryson([0.4, 0.4, 0.2, 0.8, 0.8, 4.0], 0.5 * np.minimum(-lo, hi))
    K_ref, _, _ = control.lqr(A, B, Q, R)
    np.testing.assert_allclose(closed_loop(p).K, K_ref, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("params", [TuneParams(), TuneParams(ki=1.0), TuneParams(controller="lqr", u_scale=0.3)])
def test_linear_step_matches_the_nonlinear_plant_for_a_small_step(params):
    # a 1 cm step barely leaves hover: the nonlinear run must follow the exact linear response
    p = params.replace(step=0.01, dt=0.002)
    res = simulate_nonlinear(evaluate(p))
    assert res.error is None and res.sim is not None
    t, y = res.sim.t, res.sim.x[:, 0]
    y_lin = p.step * np.interp(t, res.linear.t, res.linear.y)
    assert np.max(np.abs(y - y_lin)) < 2e-3 * p.step


def test_step_response_is_the_librarys():
    p = TuneParams(kp=12.0, kd=2.5)
    loop = closed_loop(p)
    ref = step_response(loop.A, loop.Br, input_index=0, output_index=0).metrics
    assert evaluate(p).metrics == ref


def test_actuator_demand_and_warnings():
    p = TuneParams(controller="lqr", step=1.0, tilt=0.2)
    res = evaluate(p)
    lo, hi = PlanarQuadrotor().wrench_limits()
    box = np.array([1.0, 0, 0.2, 0, 0, 0])
    np.testing.assert_allclose(res.demand.demand, np.abs(res.loop.K) @ box)
    np.testing.assert_allclose(res.demand.ratio, res.demand.demand / np.minimum(-lo, hi))
    assert not res.demand.feasible and any(w.startswith("actuator limit") for w in res.warnings)
    gentle = evaluate(TuneParams(kp=1.0, kd=1.5, step=0.1))
    assert gentle.demand.feasible and not gentle.warnings


def test_unstable_integrator_step_is_reported_with_the_librarys_message():
    res = evaluate(TuneParams(controller="lqr", integrator="euler", dt=0.02))  # attitude mode near -320 1/s
    msg = [w for w in res.warnings if "largest stable dt" in w]
    assert msg and "euler with dt = 0.02 s is unstable" in msg[0]


def test_unstable_gain_is_flagged_and_the_simulation_reports_divergence():
    res = simulate_nonlinear(evaluate(TuneParams(kp=9.0, kd=0.0, ki=30.0)))
    assert any("unstable" in w for w in res.warnings)
    assert math.isnan(res.metrics.overshoot)


def test_root_locus_passes_through_the_current_poles():
    for p in (TuneParams(ki=2.0), TuneParams(controller="lqr")):
        loc = root_locus(p)
        k = int(np.argmin(np.abs(np.log(loc.factors))))
        assert loc.factors[k] == pytest.approx(1.0)
        poles = np.sort_complex(evaluate(p).loop.poles)
        np.testing.assert_allclose(loc.eigenvalues[k], poles, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("text,message", [
    ("__import__('os').system('echo hi')", "kd must be a number in 1/s, got \"__import__('os').system('echo hi')\""),
    ("nan", "kd must be a finite number"),
    ("1+1", "kd must be a number in 1/s, got '1+1'"),
])
def test_typed_text_is_parsed_never_evaluated(text, message):
    with pytest.raises(HoverlabError) as err:
        parse_value("kd", text)
    assert message in str(err.value)


def test_parse_value_accepts_numbers():
    assert parse_value("dt", " 2.5e-3 ") == 0.0025
    with pytest.raises(HoverlabError, match="unknown knob 'gain'"):
        parse_value("gain", "1")


@pytest.mark.parametrize("changes,message", [
    ({"kd": -1.0}, "kd must be finite and >= 0 1/s, got -1.0"),
    ({"dt": 0.5}, "dt must be in [0.0001, 0.05] s, got 0.5"),
    ({"integrator": "leapfrog"}, "unknown integrator 'leapfrog'"),
    ({"controller": "mpc"}, "unknown controller 'mpc'"),
    ({"step": 0.0}, "step must be a non-zero distance"),
    ({"tilt": 2.0}, "tilt must be in [-1.5, 1.5] rad"),
    ({"kp": "9"}, "kp must be a number"),
])
def test_out_of_range_values_get_clear_errors(changes, message):
    with pytest.raises(HoverlabError) as err:
        TuneParams(**changes)
    assert message in str(err.value)


def test_page_callbacks_without_a_browser():
    pytest.importorskip("bokeh")
    from bokeh.document import Document

    from hoverlab.tune._app import TunerPage

    page = TunerPage(Document())
    page._slow(page.generation)
    assert page.frames is not None and len(page.src_sim.data["t"]) > 10
    page.sliders["kd"].value = 2.0  # what a slider move does on the server
    expected = evaluate(TuneParams(kd=2.0)).metrics.overshoot
    assert f"data-value='{expected!r}'" in page.metrics.text
    page.texts["kp"].value = "abc"  # typed garbage: the API's message, state kept
    assert "kp must be a number in 1/s^2, got &#x27;abc&#x27;" in page.error.text
    assert page.params.kp == 9.0 and page.params.kd == 2.0
    page.texts["kp"].value = "100"  # valid beyond the slider's range: accepted, slider extended
    assert page.params.kp == 100.0 and page.sliders["kp"].end >= 100.0 and page.error.text == ""
    page.texts["dt"].value = "-1"
    assert "dt must be finite and &gt; 0 s, got -1.0" in page.error.text
    page._toggle_play()
    before = dict(page.src_body.data)
    page._tick()
    assert not np.array_equal(before["y"], page.src_body.data["y"]) or page.frame == 1


def test_cli_says_what_to_install_without_bokeh(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "bokeh", None)
    assert cli(["tune", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert 'pip install "hoverlab[tune]"' in err


def test_cli_rejects_a_bad_port(capsys):
    assert cli(["tune", "--no-browser", "--port", "70000"]) == 2
    assert "--port must be an integer in 1..65535, got 70000" in capsys.readouterr().err
