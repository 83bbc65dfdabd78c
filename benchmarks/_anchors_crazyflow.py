"""The crazyflow side of ``bench_anchors.py``: a worker run by the anchors venv's Python (never imports hoverlab).

It builds every case, warms each up (the first call, JIT compilation, timed apart), prints one JSON line
``{"ready": ...}`` and then answers commands on stdin, one JSON line each on stdout (MuJoCo writes warnings to
stdout too; the caller reads the lines that start with ``{``):

* ``block``: one timed block of every case -> ``{"block": {case: calls_per_s, ...}}``;
* ``summary``: every case's blocks so far and its setup -> ``{"summary": {...}}``;
* ``quit``.

So the caller can interleave crazyflow's blocks with hoverlab's (one after the other, never concurrently) and
both sides see the same load. ``python _anchors_crazyflow.py --num-envs 4096 --seconds 2 --cases a,b``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from importlib.metadata import version

import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np

import crazyflow  # noqa: F401  (registers the Drone* ids)
from crazyflow.control import Control
from crazyflow.drones import Drone
from crazyflow.dynamics import Dynamics
from crazyflow.sim import Sim
from crazyflow.sim.sim import rotor_vel_limits

from _anchors_timing import Timer  # this script's folder is on sys.path when it runs

DRONE = Drone.cf2x_L250  # the drone crazyflow's Gymnasium envs fly

#: case -> description. Every case runs crazyflow's physics at Sim's default 500 Hz (explicit Euler, float32);
#: an env's ``freq`` is the rate of env.step, i.e. of the policy.
CASES = {
    "env_attitude_so_rpy_500": "DroneReachPos-v0, attitude, so_rpy (its env defaults: policy 500 Hz = physics)",
    "env_attitude_so_rpy_50": "DroneReachPos-v0, attitude, so_rpy, freq=50 (policy 50 Hz, 10 physics substeps)",
    "env_attitude_fp_50": "DroneReachPos-v0, attitude, first_principles, freq=50 (Mellinger attitude loop + "
                          "mixer + rigid body at 500 Hz)",
    "sim_rotor_vel_fp_100": "Sim, rotor_vel (RPM) control, first_principles, 100 Hz commands, 5 substeps at 500 Hz "
                            "(no env: crazyflow has no rotor-level Gymnasium env)",
}


def _env_case(n, freq, dynamics, seconds, seed=0):
    env = gym.make_vec("DroneReachPos-v0", num_envs=n, freq=freq, dynamics=dynamics)
    env.reset(seed=seed)
    space = env.unwrapped.single_action_space
    rng = np.random.default_rng(seed)
    # a pool of random actions on the device, drawn before timing (drawing is not the simulator's work)
    pool = [jax.device_put(jnp.asarray(rng.uniform(space.low, space.high, (n, space.shape[0])).astype(np.float32)))
            for _ in range(8)]
    last, i = {}, [0]

    def step():
        last["out"] = env.step(pool[i[0] % len(pool)])
        i[0] += 1

    u = env.unwrapped
    setup = dict(control_hz=float(u.freq), physics_hz=float(u.sim.freq), substeps=int(u.n_substeps),
                 control=str(u.sim.control), dynamics=str(u.sim.dynamics), integrator=str(u.sim.integrator))
    return Timer(step, lambda: jax.block_until_ready(last["out"]), seconds), setup


def _sim_rotor_case(n, control_hz, seconds, seed=0):
    sim = Sim(n_worlds=n, n_drones=1, drone=DRONE, dynamics=Dynamics.first_principles, control=Control.rotor_vel)
    sim.reset()
    lo, hi = rotor_vel_limits(Dynamics.first_principles, DRONE)
    substeps = sim.freq // control_hz
    rng = np.random.default_rng(seed)
    pool = [jax.device_put(jnp.asarray(rng.uniform(lo, hi, (n, 1, 4)).astype(np.float32))) for _ in range(8)]
    i = [0]

    def step():
        sim.rotor_vel_control(pool[i[0] % len(pool)])
        sim.step(substeps)
        # episodes end as in its envs (crashed into the floor): reset those worlds, masked and jitted
        sim.reset(mask=sim.data.states.pos[:, 0, 2] < 0.0)
        i[0] += 1

    setup = dict(control_hz=float(control_hz), physics_hz=float(sim.freq), substeps=int(substeps),
                 control=str(sim.control), dynamics=str(sim.dynamics), integrator=str(sim.integrator))
    return Timer(step, lambda: jax.block_until_ready(sim.data.states.pos), seconds), setup


def _emit(obj):
    print(json.dumps(obj), flush=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=int, default=4096)
    p.add_argument("--seconds", type=float, default=2.0, help="wall seconds per timed block")
    p.add_argument("--cases", default=",".join(CASES))
    args = p.parse_args(argv)
    warnings.filterwarnings("ignore")
    n = args.num_envs
    cases = {}
    for case in args.cases.split(","):
        if case not in CASES:
            raise SystemExit(f"unknown case {case!r}; expected some of {', '.join(CASES)}")
        if case == "sim_rotor_vel_fp_100":
            timer, setup = _sim_rotor_case(n, 100, args.seconds)
        else:
            dyn = Dynamics.so_rpy if "so_rpy" in case else Dynamics.first_principles
            timer, setup = _env_case(n, int(case.rsplit("_", 1)[1]), dyn, args.seconds)
        timer.warm_up()
        cases[case] = (timer, dict(setup, what=CASES[case]))
    meta = {"crazyflow": version("crazyflow"), "jax": version("jax"), "jaxlib": version("jaxlib"),
            "devices": [str(d) for d in jax.devices()], "num_envs": n, "xla_flags": os.environ.get("XLA_FLAGS", ""),
            "cpu_count": os.cpu_count()}
    _emit({"ready": meta})
    for line in sys.stdin:
        cmd = line.strip()
        if cmd == "block":
            _emit({"block": {case: timer.block() for case, (timer, _) in cases.items()}})
        elif cmd == "summary":
            out = {}
            for case, (timer, setup) in cases.items():
                s = dict(setup, **timer.summary())
                s["env_steps_per_s"] = n * s["calls_per_s_median"]  # one call steps all n worlds
                s["sim_s_per_s"] = s["env_steps_per_s"] / s["control_hz"]
                out[case] = s
            _emit({"summary": {"meta": meta, "cases": out}})
        elif cmd == "quit":
            break
        elif cmd:
            _emit({"error": f"unknown command {cmd!r}; expected block, summary or quit"})
    return 0


if __name__ == "__main__":
    sys.exit(main())
