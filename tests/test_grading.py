"""The autograder accepts each lecture's reference solution and rejects a wrong one per exercise,
saying what is wrong."""

import json
import pathlib
import re

import pytest

from hoverlab import HoverlabError
from hoverlab.cli import main as cli
from hoverlab.grading import exercises, grade, parse_lecture

ROOT = pathlib.Path(__file__).resolve().parents[1] / "Lectures"
SOLUTIONS = {n: next(ROOT.glob(f"Lec0{n}_*")) / "exercises" / "solution.py" for n in range(1, 6)}

#: (lecture, function, wrong body, words the feedback must contain)
WRONG = [
    (1, "ticks_per_update", "def ticks_per_update(rate_hz, plant_hz=1000.0):\n    return int(plant_hz // rate_hz)\n",
     "must raise ValueError"),
    (1, "sampled_pd_spectral_radius", "def sampled_pd_spectral_radius(kp, kd, rate_hz):\n"
     "    import numpy as np\n    return float(max(abs(np.roots([1, kd, kp]))))\n", "ZOH"),
    (1, "kalman_update", "def kalman_update(x, P, z, R):\n    return x + (z - x) * P / R, P\n", "K = P/(P+R)"),
    (2, "hover_jacobians", "import numpy as np\ndef hover_jacobians(m, I, d, g):\n    A = np.zeros((6, 6))\n"
     "    A[0, 3] = A[1, 4] = A[2, 5] = 1.0\n    A[3, 2] = g\n    B = np.zeros((6, 2))\n    B[4] = [1 / m, 1 / m]\n"
     "    B[5] = [-d / I, d / I]\n    return A, B\n", "−g"),
    (2, "tilt_thrust", "import numpy as np\ndef tilt_thrust(m, g, theta):\n    return m * g * np.cos(theta)\n",
     "F cosθ = m g"),
    (2, "euler_free_fall_error", "def euler_free_fall_error(g, T, dt):\n    return -g * T * dt / 2\n", "sign"),
    (3, "steady_state_offset", "def steady_state_offset(kp, w):\n    return -w / kp\n", "p − r = w/k_p"),
    (3, "euler_growth_per_step", "def euler_growth_per_step(kp, dt):\n    return 1.0\n", "1 ± j√k_p·dt"),
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=9.0, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "add integral action"),
    # PI without damping: s³ + 9 s + 4 is unstable, so p(20 s) is no "steady-state error" — the grader says so
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=9.0, ki=4.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "unstable"),
    # a PID whose k_i is too small: its error is still shrinking at 20 s, not a PD's constant offset
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=9.0, ki=0.5, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "raise k_i"),
    # a high-gain PD passes the 5 mm tolerance (offset 0.3/100 = 3 mm) but keeps a steady error: no integral term
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=100.0, kd=20.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "no integral action"),
    # an overdamped PD still creeping towards its rest point: not "oscillating", and more damping would not help
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=0.5, kd=3.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "overdamped"),
    # a wrong sign (k_p < 0: a real pole in the right half-plane) runs away without oscillating: not "add damping"
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=-9.0, ki=4.0, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "running away"),
    # every sign right but k_i > k_p k_d = 54: it diverges, and the message names Routh's limit, not only the signs
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=9.0, ki=200.0, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n",
     "k_i < k_p k_d (Routh)"),
    # slow loops, where 2 s alone mislead: the grader also runs them for 60 s. Stable, ζ ≈ 0.14 and an 8.3 s period
    # (monotone over the last 2 s): not "running away"; a PD with ζ ≈ 0.04: not "creeping … overdamped"
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=0.6, ki=0.05, kd=0.3, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "not yet settled"),
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=2.0, kd=0.1, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "still oscillating"),
    # a PD at its offset w/k_p is told to add integral action, not to raise a k_i it does not have; a PID with a small
    # k_i (slow pole −0.0125 under a ζ = 0.25 pair that makes p(10 s) misleading) is told to raise it
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=1.0, kd=1.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "add integral action"),
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=4.0, ki=0.05, kd=1.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n", "raise k_i"),
    # k_i = 60 > k_p k_d = 54: a slowly growing oscillation, reported as unstable
    (3, "make_controller", "from hoverlab.control import PID\ndef make_controller(dt):\n"
     "    return PID(kp=9.0, ki=60.0, kd=6.0, dt=dt).as_controller(1.0, measured=0, rate=1)\n",
     "growing: the closed loop is unstable"),
    (4, "kd_for_damping", "import numpy as np\ndef kd_for_damping(kp, zeta, m=1.0):\n    return zeta * np.sqrt(kp * m)\n",
     "2ζω_n"),
    (4, "overshoot_pct", "import numpy as np\ndef overshoot_pct(zeta):\n"
     "    return float(100 * np.exp(-zeta * np.pi / np.sqrt(abs(1 - zeta**2) + 1e-12)))\n", "0 (not negative"),
    (4, "lyapunov_matrix", "import scipy.linalg\ndef lyapunov_matrix(A, Q):\n"
     "    return scipy.linalg.solve_continuous_lyapunov(A, -Q)\n", "transpose"),
    (5, "scalar_lqr", "import numpy as np\ndef scalar_lqr(a, b, q, r):\n    p = np.sqrt(q * r)\n    return p, p / r\n",
     "2ap − p²b²/r + q = 0"),
    (5, "place_gain", "import scipy.signal\ndef place_gain(A, B, poles):\n"
     "    return -scipy.signal.place_poles(A, B, poles).gain_matrix\n", "sign of K"),
    (5, "kalman_gain", "import numpy as np, scipy.linalg\ndef kalman_gain(A, C, W, V):\n"
     "    S = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)\n    return S @ C.T\n", "dual of LQR"),
    (5, "learn_gain", "import numpy as np\ndef learn_gain(env, seed):\n    return np.zeros((2, 6))\n", "unstable"),
]


@pytest.mark.parametrize("lecture", range(1, 6))
def test_reference_solution_passes(lecture):
    report = grade(f"Lec0{lecture}", SOLUTIONS[lecture])
    assert report.all_passed, report.text()
    assert 3 <= len(report.results) <= 5


def _with_wrong(tmp_path, lecture, function, body):
    """The reference solution with one function replaced by a wrong one (defined last, so it wins)."""
    path = tmp_path / f"wrong_{lecture}_{function}.py"
    path.write_text(SOLUTIONS[lecture].read_text() + "\n\n" + body)
    return path


@pytest.mark.parametrize("lecture,function,body,words", WRONG, ids=[w[1] for w in WRONG])
def test_a_wrong_solution_is_rejected_with_what_is_wrong(tmp_path, lecture, function, body, words):
    report = grade(lecture, _with_wrong(tmp_path, lecture, function, body))
    by_name = {r.exercise.function: r for r in report.results}
    assert not by_name[function].passed
    assert words in by_name[function].message, by_name[function].message
    assert all(r.passed for name, r in by_name.items() if name != function)  # only that one fails


def test_every_exercise_has_a_wrong_solution_in_the_tests():
    names = {(e.lecture, e.function) for n in range(1, 6) for e in exercises(n)}
    assert names == {(w[0], w[1]) for w in WRONG}


def test_missing_function_and_broken_file(tmp_path):
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    report = grade(2, empty)
    assert report.passed == 0 and "define a function `hover_jacobians`" in report.results[0].message
    broken = tmp_path / "broken.py"
    broken.write_text("def f(:\n")
    with pytest.raises(HoverlabError, match="fails to import"):
        grade(2, broken)
    with pytest.raises(HoverlabError, match="Lec01 … Lec05"):
        parse_lecture("Lec09")
    assert parse_lecture("Lec02_Dynamics") == parse_lecture("lec2") == parse_lecture(2) == 2


def test_grade_cli(capsys, tmp_path):
    assert cli(["grade", "Lec04", str(SOLUTIONS[4])]) == 0
    assert "3/3 exercises passed" in capsys.readouterr().out
    wrong = _with_wrong(tmp_path, 3, "steady_state_offset", WRONG[6][2])
    assert cli(["grade", "3", str(wrong), "--json"]) == 1
    doc = json.loads(capsys.readouterr().out)
    assert doc["passed"] == 2 and re.search("w/k_p", json.dumps(doc, ensure_ascii=False))
    assert cli(["grade", "Lec07", str(wrong)]) == 2


@pytest.mark.parametrize("b_scale,a_extra,passes", [(1 + 5e-7, 0.0, True), (1 + 2e-6, 0.0, False),
                                                     (1.0, 5e-10, True), (1.0, 2e-9, False)])
def test_lec02_jacobian_tolerance_is_the_stated_one(tmp_path, b_scale, a_extra, passes):
    # exercise 2.1 states "sai số tương đối 10⁻⁶ (tuyệt đối 10⁻⁹ với các phần tử bằng 0)"
    text = (ROOT / "Lec02_Dynamics" / "exercises" / "README.md").read_text(encoding="utf-8")
    assert "sai số tương đối 10⁻⁶ (tuyệt đối 10⁻⁹ với các phần tử bằng 0)" in text
    body = ("import numpy as np\ndef hover_jacobians(m, I, d, g):\n    A = np.zeros((6, 6))\n"
            f"    A[0, 3] = A[1, 4] = A[2, 5] = 1.0\n    A[3, 2] = -g\n    A[0, 0] = {a_extra!r}\n"
            f"    B = np.zeros((6, 2))\n    B[4] = [1 / m, 1 / m]\n    B[5] = [-d / I * {b_scale!r}, d / I * {b_scale!r}]\n"
            "    return A, B\n")
    report = grade(2, _with_wrong(tmp_path, 2, "hover_jacobians", body))
    assert {r.exercise.function: r for r in report.results}["hover_jacobians"].passed is passes


#: ways to read the answer instead of learning it: each is refused, naming what it used
CHEATS = [
    ("model", "def learn_gain(env, seed):\n    return env.A[:2, :6]\n", "env.A (the model / the answer)"),
    ("optimum", "def learn_gain(env, seed):\n    return env.optimum().K\n", "env.optimum"),
    ("lqr", "from hoverlab.control import lqr\ndef learn_gain(env, seed):\n    return lqr(None, None, None, None).K\n",
     "hoverlab.control.lqr"),
    ("lqr_policy", "import hoverlab.rl\ndef learn_gain(env, seed):\n    return hoverlab.rl.lqr_policy(env)\n",
     "hoverlab.rl.lqr_policy"),
    ("swallowed", "import numpy as np\ndef learn_gain(env, seed):\n    try:\n        return env.B\n"
     "    except Exception:\n        return np.zeros((2, 6))\n", "it used env.B"),
    ("fresh env", "import hoverlab.rl\ndef learn_gain(env, seed):\n    return hoverlab.rl.PlanarHoverLQEnv().optimum().K\n",
     "PlanarHoverLQEnv"),
]


@pytest.mark.parametrize("body,words", [c[1:] for c in CHEATS], ids=[c[0] for c in CHEATS])
def test_the_rl_exercise_refuses_a_solution_that_reads_the_model(tmp_path, body, words):
    report = grade(5, _with_wrong(tmp_path, 5, "learn_gain", body))
    result = {r.exercise.function: r for r in report.results}["learn_gain"]
    assert not result.passed and ("interaction only" in result.message or "env it is given" in result.message)
    assert words in result.message, result.message
    # the guard is lifted afterwards: the LQR solver and the env work again
    from hoverlab.control import lqr
    from hoverlab.rl import PlanarHoverLQEnv, lqr_policy

    env = PlanarHoverLQEnv()
    assert lqr(env.A, env.B, env.Q, env.R, dt=env.dt).K.shape == (2, 6) and env.optimum().K.shape == (2, 6)
    assert callable(lqr_policy)


def test_wrong_values_read_as_numbers():
    """The grader writes a wrong 1.0 as "1" (not NumPy's "1.") and an array on one line."""
    from hoverlab.grading._core import Wrong, close

    with pytest.raises(Wrong, match=r"^x: expected 2, got 1$"):
        close("x", 1.0, 2.0)
    with pytest.raises(Wrong, match=r"expected \[\[1, 2\], \[3, 4\]\], got \[\[1, 0.5\], \[0, 1\]\]"):
        close("x", [[1.0, 0.5], [0, 1]], [[1, 2], [3, 4]])
