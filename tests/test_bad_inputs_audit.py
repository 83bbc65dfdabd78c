"""Bad inputs from the second audit: each case asserts the error type and that the message names the parameter."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hoverlab import HoverlabError
from hoverlab._validate import InputTypeError, ShapeError
from hoverlab.analysis import linearize, step_metrics
from hoverlab.cli import main
from hoverlab.control import StateFeedback, actuator_demand, lqr
from hoverlab.control._mpc import MPC
from hoverlab.control._schedule import GainScheduled
from hoverlab.models import (DoubleIntegrator, LinearModel, Pendulum, PlanarQuadrotor, Quadrotor, QuadrotorParams)
from hoverlab.sim import check_step_stability, simulate
from hoverlab.sim._integrators import c2d
from hoverlab.stack import flight_stack
from hoverlab.stack._loop import FlightLoop

PQ = PlanarQuadrotor()
X_EQ, U_EQ = PQ.equilibrium()
K = lqr(*linearize(PQ), np.eye(6), np.eye(2)).K
XM = [0.5] * 6

CASES = [
    ("params-int", lambda: PlanarQuadrotor(params=5), InputTypeError, "params"),
    ("params-3d-in-planar", lambda: PlanarQuadrotor(QuadrotorParams()), InputTypeError, "params"),
    ("params-quad", lambda: Quadrotor(params=5), InputTypeError, "params"),
    ("params-di", lambda: DoubleIntegrator(params=5), InputTypeError, "params"),
    ("params-pend", lambda: Pendulum(params="a"), InputTypeError, "params"),
    ("hover-planar", lambda: PlanarQuadrotor(rotor_thrust_max=0.1).equilibrium(), HoverlabError, "rotor_thrust_max"),
    ("hover-3d", lambda: Quadrotor(rotor_thrust_max=0.01).equilibrium(), HoverlabError, "rotor_thrust_max"),
    ("f-short-x", lambda: PQ.f(np.zeros(5), np.zeros(2)), ShapeError, "x must have 6"),
    ("f-3d-short-x", lambda: Quadrotor().f(np.zeros(12), np.zeros(4)), ShapeError, "x must have 13"),
    ("f-long-u", lambda: PQ.f(np.zeros(6), np.zeros(3)), ShapeError, "u must have 2"),
    ("f-batch", lambda: PQ.f(np.zeros((3, 6)), np.zeros((4, 2))), ShapeError, "x and u"),
    ("f-string", lambda: PQ.f("abc", np.zeros(2)), InputTypeError, "x must"),
    ("dt-gt-T", lambda: simulate(PQ, X_EQ, U_EQ, T=0.1, dt=1.0), HoverlabError, "dt"),
    ("f_ext-shape", lambda: simulate(PQ, X_EQ, U_EQ, T=0.01, f_ext=np.zeros(5)), ShapeError, "f_ext"),
    ("f_ext-callable", lambda: simulate(PQ, X_EQ, U_EQ, T=0.01, f_ext=lambda t, x: np.zeros(5)), ShapeError, "f_ext"),
    ("tol", lambda: check_step_stability(-np.eye(2), 0.01, tol=-1), HoverlabError, "tol"),
    ("feedback-x", lambda: StateFeedback(K, X_EQ, U_EQ)(0.0, np.zeros(5)), ShapeError, "x must have 6"),
    ("mpc-horizon", lambda: MPC(PQ, np.eye(6), np.eye(2), horizon=10**7), HoverlabError, "horizon"),
    ("mpc-option", lambda: MPC(PQ, np.eye(6), np.eye(2), foo_bar=3), HoverlabError, "foo_bar"),
    ("demand-names", lambda: actuator_demand(K, XM, U_EQ, 0, 0.294, input_names=["a"]), ShapeError, "input_names"),
    ("demand-nan", lambda: actuator_demand(K, XM, [np.nan, 0.1], 0, 0.294), HoverlabError, "u_ref"),
    ("demand-KT", lambda: actuator_demand(np.zeros((6, 2)), XM, U_EQ, 0, 0.294), ShapeError, "K must"),
    ("demand-limits", lambda: actuator_demand(K, XM, U_EQ, 1, 0), HoverlabError, "u_min must be below u_max"),
    ("run-T", lambda: flight_stack(PQ).run(X_EQ, T=1e9), HoverlabError, "T = "),
    ("run-seed", lambda: flight_stack(PQ).run(X_EQ, T=0.01, seed="a"), InputTypeError, "seed"),
    ("pos-gain-value", lambda: flight_stack(PQ, position_gains={"kp": "a"}), InputTypeError, "position_gains"),
    ("pos-gain-key", lambda: flight_stack(PQ, position_gains={"zz": 1}), HoverlabError, "position_gains"),
    ("att-gain-key", lambda: flight_stack(PQ, attitude_gains={"zz": 1}), HoverlabError, "attitude_gains"),
    ("loop-blocks", lambda: FlightLoop(PQ, 5), InputTypeError, "blocks"),
    ("tilts-empty", lambda: GainScheduled.tilt(PQ, np.eye(6), np.eye(2), []), ShapeError, "tilts"),
    ("tilts-order", lambda: GainScheduled.tilt(PQ, np.eye(6), np.eye(2), [0.3, 0.0, 0.1]), HoverlabError, "tilts"),
    ("tilts-nan", lambda: GainScheduled.tilt(PQ, np.eye(6), np.eye(2), [0.0, np.nan]), HoverlabError, "tilts"),
    ("step-y", lambda: step_metrics(np.linspace(0, 1, 10), np.zeros(10)), HoverlabError, "y "),
    ("c2d", lambda: c2d(np.zeros((2, 3)), np.zeros((2, 1)), 0.1), ShapeError, "A must"),
    ("linear-A", lambda: LinearModel(np.zeros((2, 3)), np.zeros((2, 1))), ShapeError, "A must"),
]


@pytest.mark.parametrize("call, error, name", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input(call, error, name):
    with pytest.raises(error) as info:
        call()
    assert name in str(info.value)


def test_complex_step_still_works():
    d = PQ.f(X_EQ + 0j, U_EQ + 1e-20j)
    assert d.dtype.kind == "c" and abs(d[4].imag) > 0


@pytest.mark.parametrize("argv, command, option", [
    (["lqr", "--dt", "-1"], "lqr", "--dt"),
    (["analyze", "--kp", "abc"], "analyze", "--kp"),
    (["lecture", "abc"], "lecture", "number"),
    (["realitygap", "--T", "-1"], "realitygap", "--T"),
])
def test_cli_errors(argv, command, option, capsys):
    assert main(argv + ["--json"]) == 2
    out, err = capsys.readouterr()
    doc = json.loads(out)
    assert doc["option"] == option and "\n" not in doc["error"]
    assert err.startswith(f"hoverlab {command}: error:") and err.count("\n") == 1
