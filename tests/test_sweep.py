"""Sweeps: spec validation, chunk seeding, determinism across executors, resume after interruption and
killed workers, the report, the CLI."""

import json
import os
import signal

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("pyarrow")  # in the test extra; the sweep's storage

from hoverlab import HoverlabError  # noqa: E402
from hoverlab.cli import main  # noqa: E402
from hoverlab.sweep import (Chunk, LocalExecutor, SweepResult, SweepSpec, compute_chunk, draw_scenarios,  # noqa: E402
                            expected_chunks, load_spec, run_sweep, spec_from_dict, summarize, write_report)

SHORT = {"episode_seconds": 0.5}  # 50 policy steps: the tests check bookkeeping, not flight


def small_spec(**kw):
    doc = dict(policy="pid", episodes=30, chunk_size=8, seed=7, env_kwargs=SHORT,
               scenarios={"mass": {"uniform": [0.8, 1.2]}, "wind_y": {"choice": [0.0, 0.02]}, "z0": 0.0, "vy0": 0.0,
                          "vz0": 0.0, "omega0": 0.0, "theta0": {"uniform": [-0.1, 0.1]}})
    doc.update(kw)
    return SweepSpec(**doc)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small sweep run in this process, chunk by chunk: what every other executor must reproduce."""
    spec = small_spec()
    result = run_sweep(spec, tmp_path_factory.mktemp("ref"), LocalExecutor(1), progress=False)
    return spec, result.table()


def assert_same_table(a, b):
    assert sorted(a) == sorted(b)
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), k


# -- specs ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("doc, field", [
    ({"episodes": 0}, "episodes"),
    ({"chunk_size": 2.5}, "chunk_size"),
    ({"epsiodes": 10}, "epsiodes"),
    ({"scenarios": {"mas": 1.0}}, "scenarios.mas"),
    ({"scenarios": {"mass": {"uniform": [1.2, 0.8]}}}, "scenarios.mass.uniform"),
    ({"scenarios": {"mass": {"uniform": [0.0, 1.2]}}}, "scenarios.mass"),
    ({"scenarios": {"mass": {"normal": [1.0, 0.1]}}}, "scenarios.mass"),  # can go negative
    ({"scenarios": {"wind_y": {"gauss": [0, 1]}}}, "scenarios.wind_y"),
    ({"scenarios": {"wind_y": {"uniform": [0, "x"]}}}, "scenarios.wind_y.uniform[1]"),
    ({"scenarios": {"wind_y": {"normal": [0, -1]}}}, "scenarios.wind_y.normal"),
    ({"scenarios": {"y0": {"choice": []}}}, "scenarios.y0.choice"),
    ({"policy": {"kind": "mcp"}}, "policy.kind"),
    ({"policy": {"kind": "lqr", "q": 3}}, "policy"),
    ({"policy": {"kind": "file"}}, "policy.path"),
    ({"policy": {"kind": "train", "algo": "ppo"}}, "policy.algo"),
    ({"grid": {"q_scale": []}}, "grid.q_scale"),
    ({"env": "hoverlab/QuadHover-v0"}, "env"),
    ({"env_kwargs": {"randomization": None}}, "env_kwargs.randomization"),
    ({"success_tolerance": -1}, "success_tolerance"),
    ({"policy": "pid", "env_kwargs": {"action_level": "attitude"}}, "baseline: LQR acts on rotor thrusts"),
])
def test_bad_specs_name_the_field(doc, field):
    with pytest.raises(HoverlabError, match=field.replace("[", r"\[").replace("]", r"\]")):
        spec_from_dict(doc)


def test_grid_parameters_are_checked_against_the_policy():
    with pytest.raises(HoverlabError, match="grid point lqr\\(q_scal=1\\)"):
        spec_from_dict({"policy": "lqr", "grid": {"q_scal": [1]}})


def test_spec_files_toml_json_yaml_agree(tmp_path):
    toml = tmp_path / "s.toml"
    toml.write_text('episodes = 64\nseed = 3\n[policy]\nkind = "lqr"\nq_scale = 2.0\n'
                    '[scenarios]\nmass = {uniform = [0.9, 1.1]}\nwind_z = -0.01\n[grid]\nr_scale = [1.0, 4.0]\n')
    spec = load_spec(toml)
    (tmp_path / "s.json").write_text(json.dumps(spec.as_doc()))
    import yaml

    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec.as_doc()))
    assert load_spec(tmp_path / "s.json").digest() == load_spec(tmp_path / "s.yaml").digest() == spec.digest()
    assert [v.params for v in spec.variants()] == [{"q_scale": 2.0, "r_scale": 1.0}, {"q_scale": 2.0, "r_scale": 4.0}]
    (tmp_path / "bad.toml").write_text("episodes = = 3\n")
    with pytest.raises(HoverlabError, match="bad.toml is not valid TOML"):
        load_spec(tmp_path / "bad.toml")
    with pytest.raises(HoverlabError, match="no sweep spec file"):
        load_spec(tmp_path / "missing.toml")


# -- chunks and seeds ---------------------------------------------------------------------------------

def test_chunk_scenarios_depend_on_seed_and_index_only():
    a, b = small_spec(episodes=100), small_spec(episodes=1000, grid={})
    sa, ea = draw_scenarios(a, 3)
    sb, eb = draw_scenarios(b, 3)
    assert ea == eb and all(np.array_equal(sa[k], sb[k]) for k in sa)
    s4, e4 = draw_scenarios(a, 4)
    assert e4 != ea and not np.array_equal(s4["mass"], sa["mass"])
    assert np.all((sa["mass"] >= 0.8) & (sa["mass"] <= 1.2)) and set(np.unique(sa["wind_y"])) <= {0.0, 0.02}
    assert np.all(sa["motor"] == 1.0) and np.all(np.abs(sa["theta0"]) <= 0.1) and np.all(np.abs(sa["y0"]) <= 0.25)
    assert len(draw_scenarios(a, a.n_chunks - 1)[0]["mass"]) == 100 - 8 * 12  # the last chunk is short
    assert expected_chunks(a) == {Chunk(v, c) for v in (0, 1) for c in range(13)}  # pid + the lqr baseline


def test_chunk_costs_match_the_single_env():
    """The batched chunk against an independent path: the single env (its scalar fast path) from the same
    start, nominal vehicle, LQR."""
    spec = SweepSpec(policy="lqr", episodes=3, chunk_size=3, scenarios={"y0": {"choice": [0.1, -0.2]},
                     "vz0": 0.3, "theta0": 0.05, "z0": 0.0, "vy0": 0.0, "omega0": 0.0}, env_kwargs=SHORT)
    table = compute_chunk(spec, spec.policy, Chunk(0, 0))
    import hoverlab.rl as rl

    env = gym.make("hoverlab/PlanarHover-v0", **SHORT)
    for i in range(3):
        x0 = np.array([table[k][i] for k in ("y0", "z0", "theta0", "vy0", "vz0", "omega0")])
        ev = rl.evaluate(env, rl.lqr_policy(env), initial_states=[x0])
        assert table["cost"][i] == pytest.approx(ev["mean_cost"], rel=1e-9)
        assert not table["crashed"][i] and table["steps"][i] == 50


def test_lqr_weights_scaled_together_leave_the_gain_unchanged():
    """K(cQ, cR) = K(Q, R): the weighted-LQR path gives the plain LQR's costs; Q alone changes them."""
    spec = SweepSpec(policy="lqr", episodes=6, chunk_size=6, env_kwargs=SHORT)
    plain = compute_chunk(spec, spec.policy, Chunk(0, 0))["cost"]
    from hoverlab.sweep import PolicySpec

    both = compute_chunk(spec, PolicySpec("lqr", {"q_scale": 3.0, "r_scale": 3.0}), Chunk(0, 0))["cost"]
    q_only = compute_chunk(spec, PolicySpec("lqr", {"q_scale": 30.0}), Chunk(0, 0))["cost"]
    np.testing.assert_allclose(both, plain, rtol=1e-8)
    assert np.max(np.abs(q_only / plain - 1)) > 0.01


# -- executors, resume --------------------------------------------------------------------------------

def test_two_workers_give_the_same_results(reference, tmp_path):
    spec, ref = reference
    with LocalExecutor(2) as pool:
        result = run_sweep(spec, tmp_path, pool, progress=False)
    assert result.computed == len(expected_chunks(spec))
    assert_same_table(result.table(), ref)


def test_interrupted_sweep_resumes_only_the_missing_chunks(reference, tmp_path):
    spec, ref = reference
    calls = []

    def interrupted(spec, policy, chunk):
        if len(calls) == 5:
            raise KeyboardInterrupt
        calls.append(chunk)
        return compute_chunk(spec, policy, chunk)

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path, LocalExecutor(1), progress=False, chunk_fn=interrupted)
    from hoverlab.sweep import SweepStore

    store = SweepStore(tmp_path)
    assert store.done() == set(calls)
    (tmp_path / "chunks" / ".v000-c0000009.parquet.x.tmp").write_bytes(b"half a file")  # a crash mid-write
    resumed = []

    def counting(spec, policy, chunk):
        resumed.append(chunk)
        return compute_chunk(spec, policy, chunk)

    result = run_sweep(spec, tmp_path, LocalExecutor(1), progress=False, chunk_fn=counting)
    assert sorted(resumed, key=str) == sorted(expected_chunks(spec) - set(calls), key=str)
    assert store.done() == expected_chunks(spec) and not list((tmp_path / "chunks").glob(".*"))
    assert_same_table(result.table(), ref)
    assert run_sweep(spec, tmp_path, LocalExecutor(1), progress=False).computed == 0  # nothing left to do


def test_a_different_spec_in_the_same_folder_is_refused(reference, tmp_path):
    spec, _ = reference
    run_sweep(small_spec(episodes=8), tmp_path, LocalExecutor(1), progress=False)
    with pytest.raises(HoverlabError, match="holds another sweep"):
        run_sweep(spec, tmp_path, LocalExecutor(1), progress=False)


# -- Ray ----------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ray_local():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="error", log_to_driver=False)
    yield ray
    ray.shutdown()


def test_ray_local_gives_the_same_results(reference, ray_local, tmp_path):
    from hoverlab.sweep import RayExecutor

    spec, ref = reference
    result = run_sweep(spec, tmp_path, RayExecutor(), progress=False)
    assert_same_table(result.table(), ref)


def test_ray_worker_killed_mid_sweep(reference, ray_local, tmp_path):
    """A worker dies (SIGKILL) in the middle of a chunk; Ray retries the task and the sweep ends with
    exactly the expected chunks and the reference results."""
    from hoverlab.sweep import RayExecutor, SweepStore

    spec, ref = reference
    marker = tmp_path / "killed-once"

    def dies_once(spec, policy, chunk):
        if chunk == Chunk(0, 2) and not marker.exists():
            marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)
        return compute_chunk(spec, policy, chunk)

    result = run_sweep(spec, tmp_path / "out", RayExecutor(max_retries=2), progress=False, chunk_fn=dies_once)
    assert marker.exists()
    assert SweepStore(tmp_path / "out").done() == expected_chunks(spec)
    assert_same_table(result.table(), ref)


# -- grids, report, CLI -----------------------------------------------------------------------------------

def test_training_grid_trains_each_seed_once(tmp_path):
    spec = SweepSpec(policy={"kind": "train", "algo": "lspi", "iterations": 1}, grid={"seed": [0, 1]},
                     episodes=4, chunk_size=4, env_kwargs=SHORT)
    result = run_sweep(spec, tmp_path, LocalExecutor(1), progress=False)
    files = sorted((tmp_path / "policies").glob("*.npz"))
    assert [f.name for f in files] == ["v000.npz", "v001.npz"]
    assert not np.array_equal(np.load(files[0])["W"], np.load(files[1])["W"])
    stamp = [f.stat().st_mtime_ns for f in files]
    run_sweep(spec, tmp_path, LocalExecutor(1), progress=False)
    assert [f.stat().st_mtime_ns for f in files] == stamp  # not retrained on resume
    assert len(result.table()["episode"]) == 3 * 4


def test_summary_and_report(reference, tmp_path):
    spec, ref = reference
    result = run_sweep(spec, tmp_path, LocalExecutor(1), progress=False)
    s = summarize(result)
    pid, lqr = s["policies"]
    assert pid["policy"] == "pid" and lqr["baseline"] and s["baseline"] == "lqr"
    a, b = ref["variant"] == 0, ref["variant"] == 1
    assert pid["success_rate"] == ref["success"][a].mean() and pid["episodes"] == 30
    ratio = ref["cost"][a] / ref["cost"][b]  # both sorted by episode
    assert pid["ratio_to_baseline"]["p50"] == pytest.approx(np.median(ratio))
    assert pid["worst"][0]["ratio"] == pytest.approx(ratio.max())
    lo, hi = pid["success_ci95"]
    assert lo <= pid["success_rate"] <= hi
    page = write_report(SweepResult.load(tmp_path)).read_text()
    assert page.count("data:image/png;base64,") == 2 and "Worst scenarios" in page


def test_cli_sweep(tmp_path, capsys):
    spec = tmp_path / "s.json"
    spec.write_text(json.dumps({"policy": "lqr", "baseline": "none", "episodes": 6, "chunk_size": 3,
                                "env_kwargs": SHORT, "scenarios": {"motor": {"uniform": [0.9, 1.1]}}}))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["computed_chunks"] == 2 and doc["policies"][0]["episodes"] == 6
    assert (tmp_path / "o" / "report.html").exists()
    spec.write_text(json.dumps({"scenarios": {"wind": 0.1}}))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "p")])
    assert code == 2 and "scenarios.wind: unknown scenario parameter" in capsys.readouterr().err
