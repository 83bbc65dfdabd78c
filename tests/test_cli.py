import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from hoverlab.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_lqr_json(capsys):
    code, out, _ = run(capsys, "lqr", "--model", "planar_quadrotor", "--Q", "10,10,1,1,1,0.1", "--R", "1,1",
                       "--x-max", "1,1,0.5,1,1,5", "--json")
    doc = json.loads(out)
    assert code == 0 and np.array(doc["K"]).shape == (2, 6)
    assert doc["actuator_demand"]["feasible"] is False and doc["warnings"]


def test_lqr_bryson_discrete(capsys):
    code, out, _ = run(capsys, "lqr", "--x-max", "0.5,0.5,0.3,1,1,3", "--dt", "0.01", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["dt"] == 0.01
    assert all(np.hypot(*z) < 1 for z in doc["closed_loop_eigenvalues"])


def test_quadrotor_lqr(capsys):
    code, out, _ = run(capsys, "lqr", "--model", "quadrotor", "--Q", "1", "--R", "100", "--json")
    assert code == 0 and np.array(json.loads(out)["K"]).shape == (4, 12)


def test_analyze_json(capsys):
    code, out, _ = run(capsys, "analyze", "--kp", "9", "--kd", "1.5", "--json")
    doc = json.loads(out)
    assert doc["stability"] == "asymptotically stable"
    zeta = 1.5 / (2 * 3)
    assert doc["step_metrics"]["overshoot"] == pytest.approx(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)),
                                                             rel=1e-3)


def test_analyze_text(capsys):
    code, out, _ = run(capsys, "analyze", "--kd", "0")
    assert code == 0 and "marginally stable" in out


@pytest.mark.parametrize("argv,needle", [
    (["lqr", "--Q", "1,2", "--R", "1"], "--Q needs 6"),
    (["lqr", "--model", "hexacopter", "--Q", "1", "--R", "1"], "unknown model"),
    (["lqr", "--Q", "1", "--R", "-1"], "positive definite"),
    (["lqr", "--Q", "1", "--R", "1", "--dt", "0"], "dt"),
    (["analyze", "--model", "planar_quadrotor"], "pd needs"),
])
def test_errors_are_messages_not_tracebacks(capsys, argv, needle):
    code, _, err = run(capsys, *argv)
    assert code == 2 and needle in err and "Traceback" not in err


def test_a_reader_that_closes_early_gets_no_traceback():
    # `hoverlab grade ... | head -1`: the pipe closes while the grader still prints
    root = pathlib.Path(__file__).resolve().parents[1]
    solution = root / "Lectures/Lec01_Robotics/exercises/solution.py"
    proc = subprocess.Popen([sys.executable, "-m", "hoverlab", "grade", "Lec01", str(solution)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert first.startswith(b"Lecture 1")
    assert "Traceback" not in err and "Broken pipe" not in err and "BrokenPipeError" not in err
