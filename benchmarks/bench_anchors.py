"""Anchors side by side: hoverlab against crazyflow (JAX) at N = 4096, and single envs against CartPole-v1.

Part 1 installs crazyflow (PyPI, JAX CPU) into its own virtual environment, ``benchmarks/.anchors-venv/``
(git-ignored, reused when present), runs it in a subprocess with that venv's Python (``_anchors_crazyflow.py``)
and then hoverlab's vector envs in this process, one after the other on the same machine, with the threads
each gets by default (XLA: all cores; Numba's parallel loop: ``numba.get_num_threads()``) and again on one
thread each. Rates are env steps per wall second and simulated seconds per wall second
(``N * steps_per_s / control_hz``); the first call of each (JIT compilation) is timed apart and excluded.
When crazyflow cannot be installed (no registry, a failed install, an unsupported Python) its part is skipped
with the reason printed, and hoverlab's numbers are still measured.

Part 2 (no venv): microseconds per step of single envs through ``gym.make``: CartPole-v1 against
``hoverlab/PlanarHover-v0``, ``hoverlab/PlanarHoverAttitude-v0`` and ``hoverlab/QuadHover-v0``.

Medians of repeats, random actions from a seeded pool drawn before timing, episode ends handled by autoreset
(vector envs) or ``reset()`` (single envs). Writes ``benchmarks/results/anchors.json``. Run with
``OPENBLAS_NUM_THREADS=1`` (``make bench-anchors`` sets it).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
VENV = pathlib.Path(os.environ.get("HOVERLAB_ANCHORS_VENV", HERE / ".anchors-venv"))  # the override: tests, CI
SIDE_SCRIPT = HERE / "_anchors_crazyflow.py"
RESULTS = HERE / "results" / "anchors.json"
XLA_ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
INSTALL_TIMEOUT_S = 1800

sys.path.insert(0, str(HERE))  # _anchors_timing, shared with the crazyflow side

#: (row, crazyflow case, hoverlab id, hoverlab make_vec kwargs, counts for the goal)
PAIRS = [
    ("3D attitude vs crazyflow env defaults (so_rpy, 500 Hz)", "env_attitude_so_rpy_500",
     "hoverlab/QuadHoverAttitude-v0", {}, True),
    ("3D attitude, policy 50 Hz both (crazyflow so_rpy)", "env_attitude_so_rpy_50",
     "hoverlab/QuadHoverAttitude-v0", {}, True),
    ("3D attitude, policy 50 Hz both (crazyflow first_principles)", "env_attitude_fp_50",
     "hoverlab/QuadHoverAttitude-v0", {}, True),
    ("3D attitude, 50 Hz, hoverlab on Euler like crazyflow", "env_attitude_fp_50",
     "hoverlab/QuadHoverAttitude-v0", {"method": "euler"}, False),
    ("3D lowest level: crazyflow Sim rotor_vel vs QuadHover-v0 motors, 100 Hz", "sim_rotor_vel_fp_100",
     "hoverlab/QuadHover-v0", {}, False),
]


def _pip_tail(proc: subprocess.CompletedProcess, lines: int = 6) -> str:
    text = [ln for ln in (proc.stdout + proc.stderr).splitlines()
            if ln.strip() and "is ignored: it is neither a file nor a directory" not in ln]
    return "\n    ".join(text[-lines:]) or "(no output)"


def anchors_python() -> tuple[pathlib.Path | None, str]:
    """The anchors venv's Python with crazyflow importable, installing it if needed; ``(None, why)`` if not."""
    py = VENV / "bin" / "python"
    check = [str(py), "-c", "import crazyflow, jax"]
    if py.exists() and subprocess.run(check, capture_output=True, text=True).returncode == 0:
        return py, f"reused {VENV}"
    if not (3, 11) <= sys.version_info[:2] < (3, 14):
        return None, f"crazyflow needs Python 3.11-3.13 (MuJoCo wheels), this is {platform.python_version()}"
    print(f"installing crazyflow into {VENV} (once; about 1.3 GB with JAX and MuJoCo) ...", flush=True)
    env = dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_NO_INPUT="1")
    try:
        if not py.exists():
            proc = subprocess.run([sys.executable, "-m", "venv", str(VENV)], capture_output=True, text=True)
            if proc.returncode != 0:
                return None, f"python -m venv failed (exit {proc.returncode}):\n    {_pip_tail(proc)}"
        proc = subprocess.run([str(py), "-m", "pip", "install", "-q", "crazyflow"], capture_output=True, text=True,
                              env=env, timeout=INSTALL_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return None, f"pip install crazyflow did not finish in {INSTALL_TIMEOUT_S} s (registry unreachable?)"
    if proc.returncode != 0:
        return None, f"pip install crazyflow failed (exit {proc.returncode}; no registry?):\n    {_pip_tail(proc)}"
    proc = subprocess.run(check, capture_output=True, text=True)
    if proc.returncode != 0:
        return None, f"crazyflow installed but does not import:\n    {_pip_tail(proc)}"
    return py, f"installed crazyflow into {VENV}"


class CrazyflowWorker:
    """The crazyflow side (``_anchors_crazyflow.py``) in a subprocess of the anchors venv's Python: it builds and
    compiles its cases once, then times one block of each on request, so its blocks interleave with hoverlab's."""

    def __init__(self, py, cases, num_envs, seconds, one_thread: bool):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", JAX_PLATFORMS="cpu")
        env.pop("PYTHONPATH", None)  # keep hoverlab's tree out of the anchors venv
        if one_thread:
            env["XLA_FLAGS"] = (env.get("XLA_FLAGS", "") + " " + XLA_ONE_THREAD).strip()
        cmd = [str(py), str(SIDE_SCRIPT), "--num-envs", str(num_envs), "--seconds", str(seconds),
               "--cases", ",".join(cases)]
        self._err = tempfile.TemporaryFile(mode="w+")
        self._cwd = tempfile.TemporaryDirectory(prefix="anchors-")  # MuJoCo drops a MUJOCO_LOG.TXT in the cwd
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._err, text=True,
                                     env=env, cwd=self._cwd.name)
        self.meta = self._read("ready")

    def _read(self, key):
        for line in self.proc.stdout:
            if not line.startswith("{"):
                continue  # MuJoCo's warnings
            try:
                obj = json.loads(line)
            except json.JSONDecodeError:
                continue
            if key in obj:
                return obj[key]
            if "error" in obj:
                raise RuntimeError(obj["error"])
        self._err.seek(0)
        tail = "\n    ".join(self._err.read().splitlines()[-8:])
        raise RuntimeError(f"crazyflow worker ended (exit {self.proc.wait()}):\n    {tail}")

    def _ask(self, cmd, key):
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()
        return self._read(key)

    def block(self) -> dict:
        return self._ask("block", "block")

    def summary(self) -> dict:
        return self._ask("summary", "summary")

    def close(self):
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write("quit\n")
                self.proc.stdin.close()
                self.proc.wait(timeout=60)
            except (OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        self._err.close()
        self._cwd.cleanup()


def hoverlab_vector_env(env_id, num_envs, kwargs, seed=0):
    """hoverlab's native vector env through ``gym.make_vec`` and a step on a seeded pool of random actions."""
    import gymnasium as gym
    import numpy as np

    import hoverlab.rl  # noqa: F401  (registers the ids)

    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    pool = [rng.uniform(-1.0, 1.0, env.action_space.shape) for _ in range(8)]
    i = [0]

    def step():
        env.step(pool[i[0] % len(pool)])
        i[0] += 1

    task = env.unwrapped.task
    setup = dict(control_hz=float(task.control_hz), physics_hz=float(task.physics_hz), substeps=int(task.substeps),
                 level=task.level.value, method=kwargs.get("method", "rk4"))
    return env, step, setup


def single_env(env_id, seed=0):
    """One env through ``gym.make`` (wrappers included) and a step on a seeded pool of random actions."""
    import gymnasium as gym

    import hoverlab.rl  # noqa: F401

    env = gym.make(env_id)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    pool = [env.action_space.sample() for _ in range(64)]
    i = [0]

    def step():
        _, _, term, trunc, _ = env.step(pool[i[0] % len(pool)])
        if term or trunc:
            env.reset()
        i[0] += 1

    return env, step


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "load average %.2f, %.2f, %.2f" % os.getloadavg()


def _ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def _fmt(x, spec=",.0f"):
    return "n/a" if x is None else format(x, spec)


def _key(hid, kw):
    return hid + ("" if not kw else " " + json.dumps(kw, sort_keys=True))


def _print_anchor_table(label, num_envs, cf_meta, threads, jit, rows, cf, hl):
    print(f"\n-- N = {num_envs}, {label}: crazyflow XLA_FLAGS={(cf_meta or {}).get('xla_flags', '')!r}, "
          f"hoverlab Numba threads = {threads} (JIT {'on' if jit else 'OFF: NumPy fallback'}) --")
    print(f"{'work':66s} {'cf Hz':>5s} {'cf steps/s':>11s} {'cf sim-s/s':>10s} {'cpu':>4s} "
          f"{'hl Hz':>5s} {'hl steps/s':>11s} {'hl sim-s/s':>10s} {'cpu':>4s} {'hl/cf':>6s}")
    for r in rows:
        c, h = r["crazyflow"] or {}, r["hoverlab"]
        print(f"{r['row']:66s} {_fmt(c.get('control_hz'), '.0f'):>5s} {_fmt(c.get('env_steps_per_s')):>11s} "
              f"{_fmt(c.get('sim_s_per_s')):>10s} {_fmt(c.get('cpu_per_wall_median'), '.1f'):>4s} "
              f"{h['control_hz']:5.0f} {h['env_steps_per_s']:11,.0f} {h['sim_s_per_s']:10,.0f} "
              f"{h['cpu_per_wall_median']:4.1f} {_fmt(r['ratio_sim_s'], '.2f'):>6s}")
    if cf:
        print("crazyflow first call (JIT compile, excluded), s: "
              + ", ".join(f"{k} {v['first_call_s']:.1f}" for k, v in cf.items()))
    print("hoverlab first call (Numba; cached on disk after the first run), s: "
          + ", ".join(f"{k} {v['first_call_s']:.2f}" for k, v in hl.items()))


def part_anchors(args) -> dict:
    """Part 1: crazyflow vs hoverlab at N = num_envs, default threads then one thread each, blocks interleaved."""
    from hoverlab.engine import JIT_ENABLED, set_num_threads

    from _anchors_timing import Timer

    try:
        import numba
        default_threads = numba.config.NUMBA_NUM_THREADS  # NUMBA_NUM_THREADS or all cores
    except ImportError:  # hoverlab's NumPy fallback: one thread
        default_threads = 1
    py, why = anchors_python()
    print(f"crazyflow: {why}" if py else f"crazyflow part SKIPPED: {why}", flush=True)
    cases = list(dict.fromkeys(p[1] for p in PAIRS))
    hl_envs = {}
    for _, _, hid, kw, _ in PAIRS:
        if _key(hid, kw) not in hl_envs:
            hl_envs[_key(hid, kw)] = hoverlab_vector_env(hid, args.num_envs, kw)
    passes = [("default threads", False, default_threads)] + ([("1 thread each", True, 1)] if args.one_thread else [])
    out = {"crazyflow_status": why, "crazyflow_available": py is not None, "runs": []}
    for label, one, threads in passes:
        worker, cf_error = None, None
        if py:
            try:
                worker = CrazyflowWorker(py, cases, args.num_envs, args.seconds, one)
            except RuntimeError as e:
                cf_error = str(e)
                print(f"crazyflow worker ({label}) failed: {e}", flush=True)
        set_num_threads(threads)
        timers = {k: Timer(step, seconds=args.seconds) for k, (_, step, _) in hl_envs.items()}
        for t in timers.values():
            t.warm_up()
        try:
            for r in range(args.repeats):  # alternate who goes first, so a drift in load hits both sides alike
                if worker and r % 2 == 0:
                    worker.block()
                for t in timers.values():
                    t.block()
                if worker and r % 2 == 1:
                    worker.block()
            summary = worker.summary() if worker else {}
        except RuntimeError as e:
            cf_error, summary = str(e), {}
            print(f"crazyflow worker ({label}) failed: {e}", flush=True)
        finally:
            if worker:
                worker.close()
        cf = summary.get("cases", {})
        hl = {}
        for k, t in timers.items():
            h = dict(hl_envs[k][2], **t.summary(), threads=threads, jit=bool(JIT_ENABLED))
            h["env_steps_per_s"] = args.num_envs * h["calls_per_s_median"]
            h["sim_s_per_s"] = h["env_steps_per_s"] / h["control_hz"]
            hl[k] = h
        rows = []
        for name, case, hid, kw, goal in PAIRS:
            c, h = cf.get(case), hl[_key(hid, kw)]
            rows.append({"row": name, "crazyflow_case": case, "hoverlab_id": hid, "hoverlab_kwargs": kw,
                         "counts_for_goal": goal, "crazyflow": c, "hoverlab": h,
                         "ratio_steps": _ratio(h["env_steps_per_s"], c and c["env_steps_per_s"]),
                         "ratio_sim_s": _ratio(h["sim_s_per_s"], c and c["sim_s_per_s"])})
        out["runs"].append({"label": label, "one_thread": one, "numba_threads": threads, "hoverlab_jit": bool(JIT_ENABLED),
                            "crazyflow_meta": summary.get("meta"), "crazyflow_error": cf_error, "rows": rows})
        _print_anchor_table(label, args.num_envs, summary.get("meta"), threads, JIT_ENABLED, rows, cf, hl)
    set_num_threads(default_threads)
    for env, _, _ in hl_envs.values():
        env.close()
    return out


def part_single(args) -> dict:
    """Part 2: us per step of single envs via gym.make; hoverlab with default threads and with one."""
    from hoverlab.engine import set_num_threads

    from _anchors_timing import Timer

    try:
        import numba
        default_threads = numba.config.NUMBA_NUM_THREADS
    except ImportError:
        default_threads = 1
    ids = {"cartpole": "CartPole-v1", "planar_motors": "hoverlab/PlanarHover-v0",
           "planar_attitude": "hoverlab/PlanarHoverAttitude-v0", "quad_motors": "hoverlab/QuadHover-v0"}
    seconds, repeats = min(args.seconds, 1.0), max(args.repeats, 5)
    envs = {k: single_env(v) for k, v in ids.items()}
    thread_sets = [default_threads] + ([1] if args.one_thread and default_threads != 1 else [])
    timers = {}
    for th in thread_sets:
        set_num_threads(th)
        for k, (_, step) in envs.items():
            if k != "cartpole" or th == thread_sets[0]:  # CartPole runs no Numba
                timers[(k, th)] = Timer(step, seconds=seconds)
                timers[(k, th)].warm_up()
    for _ in range(repeats):
        for (k, th), t in timers.items():
            set_num_threads(th)
            t.block()
    set_num_threads(default_threads)
    for env, _ in envs.values():
        env.close()
    res = {}
    for (k, th), t in timers.items():
        s = t.summary()
        s["us_per_step"] = 1e6 / s["calls_per_s_median"]
        res.setdefault(str(th) if k != "cartpole" else "any", {})[k] = s
    cart = res["any"]["cartpole"]["us_per_step"]
    print(f"\n-- single envs via gym.make, us per step (median of {repeats} blocks of ~{seconds:g} s) --")
    print(f"{'environment':36s} {'threads':>7s} {'us/step':>10s} {'cpu':>4s}")
    print(f"{'CartPole-v1 (baseline)':36s} {'-':>7s} {cart:10.2f} {res['any']['cartpole']['cpu_per_wall_median']:4.1f}")
    ratios = []
    for th in thread_sets:
        r = res[str(th)]
        for k in ("planar_motors", "planar_attitude", "quad_motors"):
            print(f"{ids[k]:36s} {th:7d} {r[k]['us_per_step']:10.2f} {r[k]['cpu_per_wall_median']:4.1f}")
        us = {k: v["us_per_step"] for k, v in r.items()}
        for name, val, goal in (("planar motors / CartPole", us["planar_motors"] / cart, 0.5),
                                ("planar attitude / planar motors", us["planar_attitude"] / us["planar_motors"], 2.0),
                                ("3D motors / CartPole", us["quad_motors"] / cart, 1.0)):
            ratios.append({"ratio": name, "numba_threads": th, "value": val, "goal": f"<= {goal:g}", "met": val <= goal})
    for r in ratios:
        print(f"{r['ratio']:36s} {r['numba_threads']:7d} {r['value']:10.3f}   goal {r['goal']}: "
              f"{'met' if r['met'] else 'NOT met'}")
    return {"ids": ids, "measurements": res, "ratios": ratios}


def main(quick: bool = False, argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=4096)
    p.add_argument("--repeats", type=int, default=3, help="timed blocks per measurement (median quoted; >= 3)")
    p.add_argument("--seconds", type=float, default=2.0, help="wall seconds per timed block")
    p.add_argument("--no-one-thread", dest="one_thread", action="store_false",
                   help="skip the second pass with one thread on each side")
    p.add_argument("--quick", action="store_true", help="short blocks (0.5 s), default threads only")
    args = p.parse_args(argv)
    if quick or args.quick:
        args.seconds, args.one_thread = 0.5, False
    args.repeats = max(3, args.repeats)
    if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
        print("note: OPENBLAS_NUM_THREADS is not 1 (make bench-anchors sets it)")
    meta = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "host_cpus": os.cpu_count(),
            "python": platform.python_version(), "command": " ".join([sys.executable] + sys.argv),
            "uptime_before": _uptime(), "openblas_num_threads": os.environ.get("OPENBLAS_NUM_THREADS")}
    print(f"uptime before: {meta['uptime_before']}", flush=True)
    t0 = time.perf_counter()
    anchors = part_anchors(args)
    single = part_single(args)
    meta["uptime_after"], meta["wall_s"] = _uptime(), round(time.perf_counter() - t0, 1)
    print(f"\nuptime after: {meta['uptime_after']}  ({meta['wall_s']} s)")
    verdicts = []
    for run in anchors["runs"]:  # the goal, judged against the fastest of crazyflow's attitude-level variants
        judged = [r for r in run["rows"] if r["counts_for_goal"] and r["ratio_sim_s"] is not None]
        if judged:
            worst = min(judged, key=lambda r: r["ratio_sim_s"])
            verdicts.append({"run": run["label"], "goal": "hoverlab 3D attitude sim-s/s >= 2x crazyflow's attitude level",
                             "against": worst["crazyflow_case"], "ratio": worst["ratio_sim_s"],
                             "met": worst["ratio_sim_s"] >= 2.0,
                             "ratios_by_case": {r["crazyflow_case"]: r["ratio_sim_s"] for r in judged}})
            met = "met" if verdicts[-1]["met"] else "NOT met"
            print(f"goal, {run['label']}: 3D attitude >= 2x crazyflow's attitude level (its fastest variant here, "
                  f"{worst['crazyflow_case']}): {worst['ratio_sim_s']:.2f}x -> {met}")
    result = {"meta": meta, "anchors": anchors, "single": single, "goal_anchor": verdicts,
              "medians_of": args.repeats, "seconds_per_block": args.seconds, "num_envs": args.num_envs}
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {RESULTS.relative_to(HERE.parent)}")
    return result


if __name__ == "__main__":
    main()
    sys.exit(0)
