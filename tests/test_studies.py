"""The studies: small grids that still show each effect, the realistic vehicle's pieces, and the lectures'
numbers against the studies' own results."""

import json
import pathlib
import re

import numpy as np
import pytest

from hoverlab import HoverlabError
from hoverlab.studies import (PluginConfig, RealisticVehicle, RealityGapConfig, ROAConfig, plugin_levels,
                              pwm_to_thrust, reality_gap, region_of_attraction, thrust_to_pwm)

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLAIM_KEYS = {"lecture", "seed_says", "measured", "verdict", "why"}


def test_roa_small_grid(tmp_path):
    res = region_of_attraction("planar", seed=0, config=ROAConfig(tilts=(0.0,), offsets=(0.0, 6.0), T=3.0))
    assert res.recovered["lqr"].tolist() == [[True, False]]
    assert res.recovered["mpc"].tolist() == [[True, True]]
    assert np.max(res.peak["mpc"]) <= 1 + 1e-6 < np.max(res.peak["lqr"])
    assert res.aggressive["offset_m"] == 6.0 and res.aggressive["recovered"]["mpc"]
    rows = res.claims()
    assert rows and all(set(r) == CLAIM_KEYS for r in rows) and rows[0]["verdict"] == "holds"
    assert res.figure(tmp_path / "roa.png").stat().st_size > 1000
    json.dumps(res.as_dict())
    with pytest.raises(HoverlabError, match="vehicle"):
        region_of_attraction("boat")


def test_pwm_curve_roundtrip_and_quantization():
    f = np.linspace(0.001, 0.15, 50)
    np.testing.assert_allclose(pwm_to_thrust(thrust_to_pwm(f)), f, rtol=1e-12)
    assert thrust_to_pwm(10.0) == 65535 and thrust_to_pwm(0.0) == 0
    np.testing.assert_allclose(pwm_to_thrust(65535), 0.1600, atol=5e-4)  # Förster's full-PWM thrust
    with pytest.raises(HoverlabError, match="pwm_bits"):
        RealisticVehicle(pwm_bits=0)
    with pytest.raises(HoverlabError, match="mass_spread"):
        RealisticVehicle(mass_spread=1.5)


def test_reality_gap_small():
    cfg = RealityGapConfig(vehicles=2, T=1.5, R_scales=(1.0, 0.1), position_scales=(1.0,))
    res = reality_gap(seed=3, config=cfg)
    assert res.degradation > 1.05
    assert res.retuned_cost < res.realistic_cost
    assert res.retune["R_scale"] == 0.1
    assert set(res.claims()[0]) == CLAIM_KEYS


def test_plugin_levels_small():
    res = plugin_levels(seed=0, config=PluginConfig(vehicles=1, T=1.5, settle=0.5, tasks=("hover",)))
    for lv in ("waypoint", "attitude", "motors"):
        nom, real = res.rms["hover"][lv]
        assert np.isfinite(nom) and np.isfinite(real) and nom > 0
    assert "| hover | motors |" in res.table()
    assert set(res.claims()[0]) == CLAIM_KEYS
    with pytest.raises(HoverlabError, match="tasks"):
        PluginConfig(tasks=("fly",))


def _numbers(text):
    return [float(v) for v in re.findall(r"(?<![\w.])-?\d+(?:\.\d+)?", text)]


@pytest.mark.parametrize("readme, section, stored", [
    ("Lectures/Lec05_LQR/README.md", "## Vá giới hạn của LQR",
     ["lec05_roa_planar.json", "lec05_roa_3d.json", "lec05_reality_gap.json"]),
    ("Lectures/Lec01_Robotics/README.md", "## Đo: mức cắm policy và khoảng cách thực tế (sim-to-real)",
     ["lec01_plugin_levels.json"]),
])
def test_lecture_text_quotes_the_studies(readme, section, stored):
    """Every number the appended section quotes is the rendering of the stored study results, and those
    results are what the study functions return (rendered again here from the same JSON)."""
    from hoverlab.studies._lecture_text import render

    text = (ROOT / readme).read_text(encoding="utf-8")
    assert section in text
    body = text.split(section, 1)[1]
    folder = ROOT / pathlib.Path(readme).parent / "figures"
    docs = {name: json.loads((folder / name).read_text(encoding="utf-8")) for name in stored}
    assert render(section, docs).strip() == (section + body).strip()


def test_stored_roa_matches_the_study_at_its_aggressive_start():
    doc = json.loads((ROOT / "Lectures/Lec05_LQR/figures/lec05_roa_planar.json").read_text(encoding="utf-8"))
    a = doc["aggressive"]
    res = region_of_attraction("planar", seed=doc["seed"],
                               config=ROAConfig(tilts=(a["tilt_rad"],), offsets=(a["offset_m"],), T=4.0))
    assert {c: bool(res.recovered[c][0, 0]) for c in ("lqr", "scheduled", "mpc")} == a["recovered"]


def test_lec05_section_describes_the_retune_and_the_baselines():
    """The retune's motor fit keeps the export's unscaled x_max box (only Q's position maxima shrink), which
    is not what `hoverlab export --x-max` with shrunk maxima does; mpc_policy has no tilt bound unless asked,
    and both baselines refuse the linear-quadratic envs — as the generated Lec05 section says."""
    import inspect

    import gymnasium as gym

    from hoverlab.analysis import linearize
    from hoverlab.control import bryson, scale_input_weight
    from hoverlab.models import Quadrotor, QuadrotorParams
    from hoverlab.rl import mpc_policy, scheduled_policy
    from hoverlab.studies import export_gain
    from hoverlab.studies._reality_gap import EXPORT_X_MAX

    text = (ROOT / "Lectures/Lec05_LQR/README.md").read_text(encoding="utf-8")
    assert "trên cùng hộp\n`x_max` (chưa nhân) của export" in text
    model = Quadrotor(QuadrotorParams.crazyflie())
    A, B = linearize(model, error_state=True)
    _, u_eq = model.equilibrium()
    x_max = EXPORT_X_MAX.copy()
    x_max[0:3] *= 0.5
    Q, R = bryson(x_max, np.minimum(model.u_max - u_eq, u_eq - model.u_min))
    fit = {name: scale_input_weight(A, B, Q, R, box, u_eq, model.u_min, model.u_max, dt=1 / 500)[1]
           for name, box in (("export box", EXPORT_X_MAX), ("shrunk box", x_max))}
    assert export_gain(model, 1.0, 0.5)[1] == pytest.approx(fit["export box"])
    assert fit["shrunk box"] < 0.9 * fit["export box"]
    assert inspect.signature(mpc_policy).parameters["tilt_max"].default is None
    assert "`hoverlab.rl.mpc_policy(env)` (mặc định chỉ có ràng buộc lực rotor" in text
    for policy in (mpc_policy, scheduled_policy):
        with pytest.raises(HoverlabError, match="linear-quadratic"):
            policy(gym.make("hoverlab/PlanarHoverLQ-v0"))
