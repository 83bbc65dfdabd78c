"""Every lecture demo runs headless and its claims are checked against the numbers the seed prints."""

import json
import re

import numpy as np
import pytest

from hoverlab.cli import main as cli
from hoverlab.lectures import Verdict, run_lecture
from hoverlab.lectures import _seed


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
        assert (tour_dir / f.split(str(tour_dir) + "/")[-1]).exists() or __import__("pathlib").Path(f).exists()
    assert html.count("data:image/png;base64,") == len(figures)


def test_lec2_numbers_match_the_seed_print(claims):
    n = claims[2]["numbers"]
    seed = _seed.lec2_rollouts()
    assert n["matches_seed_code"] == 0.0
    assert n["free_fall_z_euler_m"] == pytest.approx(seed["off"][1]) and abs(n["free_fall_z_euler_m"] + 19.6) < 0.05
    assert n["hover_max_abs_state"] < 1e-12
    assert n["imbalance_turns"] > 2.5


def test_lec3_claims(claims):
    n = claims[3]["numbers"]
    assert n["matches_seed_code"] == 0.0
    assert n["p_center_m"] == pytest.approx(1.075, abs=1e-3)
    assert abs(n["p_final_m"] - 1.075) > 0.5  # the printed final value is not the centre
    verdicts = {c["seed_says"][:20]: c["verdict"] for c in claims[3]["claims"]}
    assert "partly" in verdicts.values()


def test_lec4_claims(claims):
    n = claims[4]["numbers"]
    assert n["matches_seed_code"] == 0.0
    assert n["under"]["seed_print_overshoot"] == pytest.approx(0.443, abs=1e-3)
    assert n["under"]["overshoot_exact_pct"] == pytest.approx(n["under"]["formula_overshoot_pct"], rel=1e-3)
    assert n["critical"]["overshoot_exact_pct"] == 0.0
    assert n["over"]["seed_print_overshoot"] < 0 and n["over"]["overshoot_pct"] == 0.0
    assert 0.6 < n["fastest_settling_zeta"] < 0.9
    w = n["windup_overshoot_pct"]
    assert w["none"] > w["clamp"] and w["none"] > w["back_calculation"]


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
    assert all(v["final_error_m"] < 0.02 for v in n["plug_in_points"].values())


def test_tour_table_prints_every_claim(capsys, tmp_path):
    assert cli(["lecture", "3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "1.075" in out and re.search(r"partly", out)


def test_lecture_json(capsys, tmp_path):
    assert cli(["lecture", "4", "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["lecture"] == 4 and all(c["verdict"] in {v.value for v in Verdict} for c in doc["claims"])


def test_lecture_demo_scripts_run(tmp_path, monkeypatch):
    import importlib.util
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
    scripts = sorted(root.glob("Lec0*/demo.py"))
    assert len(scripts) == 5
    for script in scripts:
        spec = importlib.util.spec_from_file_location("demo", script)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        result = module.main(out_dir=tmp_path / script.parent.name)
        assert result.figures
    for script in scripts:
        text = script.read_text()
        assert "from hoverlab.lectures" in text and "def main" in text
    with pytest.raises(ValueError):
        run_lecture(6, tmp_path)
