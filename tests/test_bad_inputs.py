"""The bad-input audit as tests: every entry feeds hoverlab something a new user might, and asserts the
error type AND that the message names the parameter (or CLI option) at fault.

``CASES`` are the library's boundaries, ``ENGINE_CASES`` the environments' and the flight loop's,
``RL_CASES`` the certificate's, ``CLI_CASES`` the command line's.
"""

from __future__ import annotations

import json
import pathlib
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from hoverlab import DivergenceError, HoverlabError
from hoverlab._validate import InputTypeError, ShapeError, WorkLimitError, as_matrix, as_vector, positive, scalar
from hoverlab.analysis import classify, controllability, jacobian, linearize, modes, observability, step_metrics
from hoverlab.analysis import step_response, trim, validity_map
from hoverlab.cli import main
from hoverlab.control import PID, OpenLoop, StateFeedback, bryson, lqr, quadratic_cost
from hoverlab.crazyflie import export_lqr
from hoverlab.models import (DoubleIntegrator, DoubleIntegratorParams, LinearModel, PendulumParams, PlanarQuadrotor,
                             PlanarQuadrotorParams, Quadrotor, QuadrotorParams, make_model)
from hoverlab.sensing import Accelerometer, ComplementaryFilter, Gyro, KalmanFilter, MotionCapture, PerfectEstimator
from hoverlab.sim import (StepStabilityWarning, check_step_stability, simulate, simulate_adaptive, simulate_linear,
                          time_grid)
from hoverlab.stack import flight_stack
from hoverlab.world import ConstantWind, Gusts, Impulse, SumOfDisturbances

PQ = PlanarQuadrotor()
DI = DoubleIntegrator()
QUAD = Quadrotor(QuadrotorParams.crazyflie())
A2 = np.array([[0.0, 1.0], [0.0, 0.0]])
B2 = np.array([[0.0], [1.0]])
LIN = LinearModel(A2, B2)
K2 = np.array([[1.0, 1.5]])
NAN, INF = float("nan"), float("inf")
BAD = ValueError  # every bad-input error is a ValueError (InputTypeError is a TypeError too)


def _traj():
    return simulate(DI, [1.0, 0.0], StateFeedback(K2), T=0.05, dt=0.01)


def C(id_, fn, needle, exc=BAD):
    return pytest.param(fn, exc, needle, id=id_)


# -- parameters of models (validated through hoverlab._validate.positive) ------------------------------------
_MODEL_PARAMS = [(PlanarQuadrotorParams, f) for f in ("mass", "inertia", "arm", "rotor_thrust_max")] + \
                [(QuadrotorParams, f) for f in ("mass", "arm", "rotor_thrust_max")] + \
                [(DoubleIntegratorParams, "mass"), (PendulumParams, "mass"), (PendulumParams, "length")]
_BAD_VALUES = [("string", "0.03", InputTypeError), ("nan", NAN, HoverlabError), ("negative", -1.0, HoverlabError),
               ("zero", 0.0, HoverlabError), ("none", None, InputTypeError), ("list_of_str", ["a"], InputTypeError)]
MODEL_CASES = [C(f"{cls.__name__}.{field}={tag}", (lambda cls=cls, field=field, v=v: cls(**{field: v})), field, exc)
               for cls, field in _MODEL_PARAMS for tag, v, exc in _BAD_VALUES]

CASES = MODEL_CASES + [
    # models
    C("make_model-unknown", lambda: make_model("hexacopter"), "model"),
    C("make_model-typo-hint", lambda: make_model("quadrotr"), "did you mean"),
    C("make_model-int", lambda: make_model(3), "model", InputTypeError),
    C("check_state-short", lambda: PQ.check_state([0, 0, 0]), "x0", ShapeError),
    C("check_state-string", lambda: PQ.check_state("000000"), "x0", InputTypeError),
    C("check_state-ragged", lambda: PQ.check_state([[0] * 6, [0] * 5]), "x0", ShapeError),
    C("check_state-empty", lambda: PQ.check_state([]), "x0", ShapeError),
    C("check_state-complex", lambda: PQ.check_state(np.zeros(6) + 1j), "x0", InputTypeError),
    C("check_state-bool", lambda: PQ.check_state([True] * 6), "x0", InputTypeError),
    C("check_input-nan", lambda: PQ.check_input([NAN, 0.1]), "u"),
    # simulate
    C("simulate-model-not-model", lambda: simulate("planar", np.zeros(6)), "model", InputTypeError),
    C("simulate-x0-nan", lambda: simulate(PQ, [NAN, 0, 0, 0, 0, 0]), "x0"),
    C("simulate-x0-inf", lambda: simulate(PQ, [INF, 0, 0, 0, 0, 0]), "x0"),
    C("simulate-x0-wrong-length", lambda: simulate(PQ, np.zeros(5)), "x0", ShapeError),
    C("simulate-x0-string", lambda: simulate(PQ, "zeros"), "x0", InputTypeError),
    C("simulate-dt-zero", lambda: simulate(PQ, np.zeros(6), dt=0.0), "dt"),
    C("simulate-dt-negative", lambda: simulate(PQ, np.zeros(6), dt=-1e-3), "dt"),
    C("simulate-dt-nan", lambda: simulate(PQ, np.zeros(6), dt=NAN), "dt"),
    C("simulate-dt-string", lambda: simulate(PQ, np.zeros(6), dt="0.001"), "dt", InputTypeError),
    C("simulate-T-zero", lambda: simulate(PQ, np.zeros(6), T=0.0), "T"),
    C("simulate-T-inf", lambda: simulate(PQ, np.zeros(6), T=INF), "T"),
    C("simulate-T-array", lambda: simulate(PQ, np.zeros(6), T=[1.0]), "T", ShapeError),
    C("simulate-T-huge", lambda: simulate(PQ, np.zeros(6), T=1e9), "T"),
    C("simulate-work-limit", lambda: simulate(PQ, np.zeros((1000, 6)), T=10.0, dt=1e-3, max_steps=10 ** 6), "max_steps"),
    C("simulate-method-unknown", lambda: simulate(PQ, np.zeros(6), method="leapfrog"), "method"),
    C("simulate-method-int", lambda: simulate(PQ, np.zeros(6), method=4), "method", InputTypeError),
    C("simulate-control_dt-not-multiple", lambda: simulate(PQ, np.zeros(6), dt=1e-3, control_dt=1.5e-3), "control_dt"),
    C("simulate-control_dt-zero", lambda: simulate(PQ, np.zeros(6), control_dt=0.0), "control_dt"),
    C("simulate-constant-u-wrong-length", lambda: simulate(PQ, np.zeros(6), [0.1, 0.1, 0.1]), "controller", ShapeError),
    C("simulate-constant-u-string", lambda: simulate(PQ, np.zeros(6), "hover"), "controller", InputTypeError),
    C("simulate-controller-wrong-shape", lambda: simulate(PQ, np.zeros(6), lambda t, x: np.zeros(3)), "controller",
      ShapeError),
    C("simulate-controller-nan", lambda: simulate(PQ, np.zeros(6), lambda t, x: np.full(2, NAN)), "controller",
      DivergenceError),
    C("simulate-controller-batch-mismatch",
      lambda: simulate(PQ, np.zeros((3, 6)), lambda t, x: np.zeros((2, 2)), check_stability=False), "controller",
      ShapeError),
    C("simulate-diverges", lambda: simulate(DI, [0.0, 0.0], lambda t, x: np.array([1e9]), T=1.0, dt=0.01),
      "diverged", DivergenceError),
    C("simulate-divergence_bound-negative", lambda: simulate(PQ, np.zeros(6), divergence_bound=-1), "divergence_bound"),
    C("simulate-f_ext-string", lambda: simulate(PQ, np.zeros(6), f_ext="wind"), "f_ext", InputTypeError),
    C("time_grid-dt-zero", lambda: time_grid(1.0, 0.0), "dt"),
    C("time_grid-T-string", lambda: time_grid("1", 0.1), "T", InputTypeError),
    # simulate_linear
    C("simulate_linear-K-nan", lambda: simulate_linear(LIN, [1.0, 0.0], [[NAN, 1.0]], 1.0, 0.01), "K"),
    C("simulate_linear-K-shape", lambda: simulate_linear(LIN, [1.0, 0.0], np.ones((2, 2)), 1.0, 0.01), "K", ShapeError),
    C("simulate_linear-K-string", lambda: simulate_linear(LIN, [1.0, 0.0], "lqr", 1.0, 0.01), "K", InputTypeError),
    C("simulate_linear-destabilizing", lambda: simulate_linear(LIN, [1.0, 0.0], [[-100.0, -20.0]], 10.0, 0.01),
      "diverged", DivergenceError),
    C("simulate_linear-nonlinear-model", lambda: simulate_linear(PQ, np.zeros(6), np.zeros((2, 6)), 1.0, 0.01), "model",
      InputTypeError),
    C("simulate_linear-dt-zero", lambda: simulate_linear(LIN, [1.0, 0.0], K2, 1.0, 0.0), "dt"),
    # simulate_adaptive
    C("simulate_adaptive-batch", lambda: simulate_adaptive(PQ, np.zeros((2, 6))), "x0", ShapeError),
    C("simulate_adaptive-method", lambda: simulate_adaptive(PQ, np.zeros(6), method="rk4"), "method"),
    C("simulate_adaptive-rtol", lambda: simulate_adaptive(PQ, np.zeros(6), rtol=0.0), "rtol"),
    C("simulate_adaptive-t_eval-decreasing", lambda: simulate_adaptive(PQ, np.zeros(6), T=1.0, t_eval=[0.5, 0.1]),
      "t_eval"),
    C("simulate_adaptive-t_eval-beyond-T", lambda: simulate_adaptive(PQ, np.zeros(6), T=1.0, t_eval=[0.0, 2.0]),
      "t_eval"),
    C("simulate_adaptive-diverges", lambda: simulate_adaptive(DI, [1.0, 0.0], lambda t, x: np.array([1e3 * x[0]]),
                                                              T=10.0), "diverged", DivergenceError),
    C("simulate_adaptive-work-limit", lambda: simulate_adaptive(DI, [1.0, 0.0], lambda t, x: -1e4 * x[:1] - 1e2 * x[1:],
                                                                T=10.0, max_nfev=200), "max_nfev", WorkLimitError),
    C("simulate_adaptive-max_nfev-float", lambda: simulate_adaptive(DI, [1.0, 0.0], max_nfev=1.5), "max_nfev"),
    C("simulate_adaptive-controller-shape", lambda: simulate_adaptive(DI, [1.0, 0.0], lambda t, x: np.zeros(3), T=0.1),
      "controller", ShapeError),
    # Trajectory
    C("Trajectory.state-unknown", lambda: _traj().state("pitch"), "state name"),
    C("Trajectory.state-int", lambda: _traj().state(0), "state name"),
    C("Trajectory.input-unknown", lambda: _traj().input("thrust"), "input name"),
    # check_step_stability
    C("check_step_stability-dt-zero", lambda: check_step_stability(-np.eye(2), 0.0, "euler"), "dt"),
    C("check_step_stability-not-square", lambda: check_step_stability(np.ones((2, 3)), 0.01), "A_closed", ShapeError),
    C("check_step_stability-nan", lambda: check_step_stability([[NAN]], 0.01), "A_closed"),
    C("check_step_stability-semi-no-mask", lambda: check_step_stability(-np.eye(2), 0.01, "semi_implicit"),
      "velocity_mask"),
    C("check_step_stability-mask-length", lambda: check_step_stability(-np.eye(2), 0.01, "euler", [True]),
      "velocity_mask", ShapeError),
    # LQR and friends
    C("lqr-Q-shape", lambda: lqr(A2, B2, np.eye(3), np.eye(1)), "Q must be 2x2", ShapeError),
    C("lqr-Q-vector", lambda: lqr(A2, B2, [1.0, 1.0], np.eye(1)), "np.diag", ShapeError),
    C("lqr-Q-nan", lambda: lqr(A2, B2, [[NAN, 0], [0, 1]], np.eye(1)), "Q"),
    C("lqr-Q-string", lambda: lqr(A2, B2, "eye", np.eye(1)), "Q", InputTypeError),
    C("lqr-Q-asymmetric", lambda: lqr(A2, B2, [[1.0, 1.0], [0.0, 1.0]], np.eye(1)), "Q must be symmetric"),
    C("lqr-Q-indefinite", lambda: lqr(A2, B2, np.diag([1.0, -1.0]), np.eye(1)), "Q must be positive semidefinite"),
    C("lqr-R-zero", lambda: lqr(A2, B2, np.eye(2), [[0.0]]), "R must be positive definite"),
    C("lqr-R-ragged", lambda: lqr(A2, B2, np.eye(2), [[1.0], [1.0, 2.0]]), "R", ShapeError),
    C("lqr-A-not-square", lambda: lqr(np.ones((2, 3)), B2, np.eye(2), np.eye(1)), "A must be square"),
    C("lqr-A-empty", lambda: lqr(np.zeros((0, 0)), B2, np.eye(2), np.eye(1)), "A", ShapeError),
    C("lqr-B-rows", lambda: lqr(A2, np.ones((3, 1)), np.eye(2), np.eye(1)), "B must have 2 rows"),
    C("lqr-B-inf", lambda: lqr(A2, [[0.0], [INF]], np.eye(2), np.eye(1)), "B"),
    C("lqr-unstabilizable", lambda: lqr(np.diag([1.0, -1.0]), B2, np.eye(2), np.eye(1)), "(A, B) is not stabilizable"),
    C("lqr-undetectable", lambda: lqr(A2, B2, np.diag([0.0, 0.0]), np.eye(1)), "Q does not weigh"),
    C("lqr-dt-zero", lambda: lqr(A2, B2, np.eye(2), np.eye(1), dt=0.0), "dt"),
    C("lqr-dt-string", lambda: lqr(A2, B2, np.eye(2), np.eye(1), dt="0.01"), "dt", InputTypeError),
    C("bryson-empty", lambda: bryson([], [1.0]), "x_max", ShapeError),
    C("bryson-negative", lambda: bryson([1.0, -1.0], [1.0]), "x_max"),
    C("bryson-all-inf", lambda: bryson([INF, INF], [1.0]), "x_max"),
    C("bryson-nan", lambda: bryson([NAN], [1.0]), "x_max"),
    C("bryson-u_max-inf", lambda: bryson([1.0], [INF]), "u_max"),
    C("bryson-u_max-string", lambda: bryson([1.0], "1"), "u_max", InputTypeError),
    C("bryson-matrix", lambda: bryson(np.eye(2), [1.0]), "x_max", ShapeError),
    C("LQRResult.cost_to_go-shape", lambda: lqr(A2, B2, np.eye(2), np.eye(1)).cost_to_go([1.0]), "x0", ShapeError),
    C("quadratic_cost-Q-shape", lambda: quadratic_cost(_traj(), np.eye(3), np.eye(1)), "Q", ShapeError),
    C("quadratic_cost-traj", lambda: quadratic_cost("traj", np.eye(2), np.eye(1)), "traj"),
    # PID, feedback
    C("PID-kp-nan", lambda: PID(NAN), "kp"),
    C("PID-kp-string", lambda: PID("1"), "kp", InputTypeError),
    C("PID-ki-inf", lambda: PID(1.0, ki=INF), "ki"),
    C("PID-dt-zero", lambda: PID(1.0, dt=0.0), "dt"),
    C("PID-limits-swapped", lambda: PID(1.0, u_min=1.0, u_max=-1.0), "u_min"),
    C("PID-limits-nan", lambda: PID(1.0, u_min=NAN), "u_min"),
    C("PID-gains-batch-mismatch", lambda: PID([1.0, 2.0], ki=[1.0, 2.0, 3.0]), "ki", ShapeError),
    C("PID-anti_windup", lambda: PID(1.0, anti_windup="magic"), "anti_windup"),
    C("PID-derivative_on", lambda: PID(1.0, derivative_on="erorr"), "derivative_on"),
    C("PID-derivative_tau-negative", lambda: PID(1.0, derivative_tau=-0.1), "derivative_tau"),
    C("PID-back_calculation_gain-negative", lambda: PID(1.0, back_calculation_gain=-1.0), "back_calculation_gain"),
    C("PID.update-nan-setpoint", lambda: PID(1.0).update(NAN, 0.0), "setpoint"),
    C("PID.update-string-measurement", lambda: PID(1.0).update(1.0, "0"), "measurement", InputTypeError),
    C("PID.update-batch-mismatch", lambda: PID([1.0, 1.0]).update(np.zeros(3), np.zeros(3)), "setpoint", ShapeError),
    C("StateFeedback-K-nan", lambda: StateFeedback([[NAN, 1.0]]), "K"),
    C("StateFeedback-K-1d", lambda: StateFeedback([1.0, 2.0]), "K", ShapeError),
    C("StateFeedback-x_ref-length", lambda: StateFeedback(K2, x_ref=[0.0]), "x_ref"),
    C("StateFeedback-u_ref-length", lambda: StateFeedback(K2, u_ref=[0.0, 0.0]), "u_ref"),
    C("StateFeedback-error-not-callable", lambda: StateFeedback(K2, error="quat"), "error", InputTypeError),
    C("OpenLoop-string", lambda: OpenLoop("hover"), "u", InputTypeError),
    C("OpenLoop-none", lambda: OpenLoop(None), "u"),
    # analysis
    C("linearize-not-model", lambda: linearize("pq"), "model", InputTypeError),
    C("linearize-x-length", lambda: linearize(PQ, np.zeros(5)), "x", ShapeError),
    C("linearize-u-nan", lambda: linearize(PQ, np.zeros(6), [NAN, 0.1]), "u"),
    C("linearize-error_state-planar", lambda: linearize(PQ, error_state=True), "error_state"),
    C("jacobian-not-callable", lambda: jacobian(3.0, np.zeros(2)), "fun", InputTypeError),
    C("jacobian-z-2d", lambda: jacobian(lambda z: z, np.zeros((2, 2))), "z"),
    C("trim-x-string", lambda: trim(PQ, "hover"), "x", InputTypeError),
    C("trim-infeasible", lambda: trim(PQ, [0, 0, 0.5, 0, 0, 0]), "equilibrium"),
    C("trim-tol-negative", lambda: trim(PQ, tol=-1.0), "tol"),
    C("classify-not-square", lambda: classify(np.ones((2, 3))), "A must be square", ShapeError),
    C("classify-nan", lambda: classify([[NAN]]), "A"),
    C("modes-string", lambda: modes("A"), "A", InputTypeError),
    C("controllability-B-rows", lambda: controllability(A2, np.ones((3, 1))), "B must have 2 rows", ShapeError),
    C("observability-C-cols", lambda: observability(A2, np.ones((1, 3))), "C must have 2 columns", ShapeError),
    C("step_metrics-short", lambda: step_metrics([0, 1], [0, 1]), "y", ShapeError),
    C("step_metrics-nan", lambda: step_metrics([0, 1, 2], [0, NAN, 1]), "y"),
    C("step_metrics-t-decreasing", lambda: step_metrics([0, 2, 1], [0, 1, 1]), "t"),
    C("step_metrics-band", lambda: step_metrics([0, 1, 2], [0, 1, 1], band=2.0), "band"),
    C("step_metrics-zero-step", lambda: step_metrics([0, 1, 2], [1, 1, 1]), "step size"),
    C("step_response-output_index", lambda: step_response(-np.eye(2), B2, output_index=5), "output_index"),
    C("step_response-input_index", lambda: step_response(-np.eye(2), B2, input_index=1), "input_index"),
    C("step_response-B-rows", lambda: step_response(-np.eye(2), np.ones((3, 1))), "B", ShapeError),
    C("step_response-T-negative", lambda: step_response(-np.eye(2), B2, T=-1.0), "T"),
    C("step_response-points", lambda: step_response(-np.eye(2), B2, points=2), "points"),
    C("validity_map-K-shape", lambda: validity_map(PQ, np.ones((2, 5)), [0.1], [0.0]), "controller_gain", ShapeError),
    C("validity_map-tilts-nan", lambda: validity_map(PQ, np.zeros((2, 6)), [NAN], [0.0]), "tilts"),
    C("validity_map-tilt_index", lambda: validity_map(PQ, np.zeros((2, 6)), [0.1], [0.0], tilt_index=9), "tilt_index"),
    # world
    C("ConstantWind-none", lambda: ConstantWind(), "force"),
    C("ConstantWind-nan", lambda: ConstantWind(force=[NAN, 0.0]), "force"),
    C("ConstantWind-string", lambda: ConstantWind(force="0.1,0"), "force", InputTypeError),
    C("ConstantWind-4d", lambda: ConstantWind(force=[0.0] * 4), "force"),
    C("ConstantWind-acceleration-no-mass", lambda: ConstantWind(acceleration=[1.0, 0.0]), "mass"),
    C("ConstantWind-mass-negative", lambda: ConstantWind(acceleration=[1.0, 0.0], mass=-1.0), "mass"),
    C("ConstantWind-rate-zero", lambda: ConstantWind(force=[0.0, 0.0], rate_hz=0.0), "rate_hz"),
    C("Gusts-std-negative", lambda: Gusts([-0.1, 0.1]), "std"),
    C("Gusts-tau-zero", lambda: Gusts([0.1, 0.1], tau=0.0), "tau"),
    C("Gusts-mean-length", lambda: Gusts([0.1, 0.1], mean=[0.0]), "mean", ShapeError),
    C("Impulse-t0-negative", lambda: Impulse([1.0, 0.0], t0=-1.0), "t0"),
    C("Impulse-duration-zero", lambda: Impulse([1.0, 0.0], t0=0.0, duration=0.0), "duration"),
    C("Impulse-force-empty", lambda: Impulse([], t0=0.0), "force", ShapeError),
    C("SumOfDisturbances-mixed-dims", lambda: SumOfDisturbances([ConstantWind(force=[0, 0]),
                                                                 ConstantWind(force=[0, 0, 0])]), "dimensions"),
    C("SumOfDisturbances-not-block", lambda: SumOfDisturbances(["wind"]), "disturbances"),
    # sensing
    C("MotionCapture-model", lambda: MotionCapture(DI), "model"),
    C("MotionCapture-noise-negative", lambda: MotionCapture(PQ, noise_std=-1.0), "noise_std"),
    C("MotionCapture-noise-length", lambda: MotionCapture(PQ, noise_std=[0.1, 0.1]), "noise_std"),
    C("MotionCapture-latency-float", lambda: MotionCapture(PQ, latency=1.5), "latency"),
    C("MotionCapture-latency-negative", lambda: MotionCapture(PQ, latency=-1), "latency"),
    C("MotionCapture-rate-zero", lambda: MotionCapture(PQ, rate_hz=0.0), "rate_hz"),
    C("MotionCapture-bias-nan", lambda: MotionCapture(PQ, bias=NAN), "bias"),
    C("Gyro-model", lambda: Gyro(DI), "model"),
    C("Gyro-noise-string", lambda: Gyro(PQ, noise_std="low"), "noise_std", InputTypeError),
    C("Accelerometer-model", lambda: Accelerometer(DI), "model"),
    C("KalmanFilter-model", lambda: KalmanFilter(DI), "model"),
    C("KalmanFilter-pose_std-zero", lambda: KalmanFilter(PQ, pose_std=0.0), "pose_std"),
    C("KalmanFilter-process_std-length", lambda: KalmanFilter(PQ, process_std=[1.0, 2.0]), "process_std"),
    C("KalmanFilter-rate-negative", lambda: KalmanFilter(PQ, rate_hz=-5.0), "rate_hz"),
    C("ComplementaryFilter-tau", lambda: ComplementaryFilter(PQ, tau=0.0), "tau"),
    C("ComplementaryFilter-model", lambda: ComplementaryFilter(DI), "model"),
    C("PerfectEstimator-rate", lambda: PerfectEstimator(PQ, rate_hz=NAN), "rate_hz"),
    # flight_stack
    C("flight_stack-plant", lambda: flight_stack(DI), "plant"),
    C("flight_stack-nominal-kind", lambda: flight_stack(PQ, QUAD), "nominal"),
    C("flight_stack-estimator-string", lambda: flight_stack(PQ, estimator="kalman"), "estimator"),
    C("flight_stack-sensors-string", lambda: flight_stack(PQ, sensors="gyro"), "sensors"),
    C("flight_stack-3d-wind-on-planar", lambda: flight_stack(PQ, disturbances=[ConstantWind(force=[0.1, 0, 0])]),
      "disturbances"),
    C("flight_stack-2d-wind-on-3d", lambda: flight_stack(QUAD, disturbances=[ConstantWind(force=[0.1, 0])]),
      "disturbances"),
    C("flight_stack-disturbance-not-block", lambda: flight_stack(PQ, disturbances=["wind"]), "disturbances"),
    C("flight_stack-rate-zero", lambda: flight_stack(PQ, rates={"attitude": 0}), "rates['attitude']"),
    C("flight_stack-rate-string", lambda: flight_stack(PQ, rates={"position": "100"}), "rates['position']",
      InputTypeError),
    C("flight_stack-rate-unknown", lambda: flight_stack(PQ, rates={"atitude": 500.0}), "rate names"),
    C("flight_stack-rates-list", lambda: flight_stack(PQ, rates=[500.0]), "rates"),
    C("flight_stack-waypoint-length", lambda: flight_stack(PQ, waypoints=[(0.0, [1.0])]), "waypoints[0] position"),
    C("flight_stack-waypoint-3d-on-planar", lambda: flight_stack(PQ, waypoints=[(0.0, [1.0, 0.5, 2.0])]),
      "waypoints[0] position"),
    C("flight_stack-waypoint-nan", lambda: flight_stack(PQ, waypoints=[(0.0, [NAN, 0.0])]), "waypoints[0] position"),
    C("flight_stack-waypoint-time-negative", lambda: flight_stack(PQ, waypoints=[(-1.0, [0.0, 0.0])]),
      "waypoints[0] time"),
    C("flight_stack-waypoint-not-pair", lambda: flight_stack(PQ, waypoints=[[0.0, 1.0, 2.0]]), "waypoints[0]"),
    C("flight_stack-waypoints-empty", lambda: flight_stack(PQ, waypoints=[]), "waypoints"),
    C("flight_stack-waypoints-decreasing", lambda: flight_stack(PQ, waypoints=[(1.0, [0, 0]), (0.5, [1, 1])]),
      "waypoints"),
    C("flight_stack-policy-not-callable", lambda: flight_stack(PQ, policy="ppo.zip"), "policy", InputTypeError),
    C("flight_stack-policy_level-unknown", lambda: flight_stack(PQ, policy=lambda t, x, w: w, policy_level="motor"),
      "policy_level"),
    C("flight_stack-lqr_gain-shape", lambda: flight_stack(PQ, lqr_gain=np.ones((2, 5))), "lqr_gain", ShapeError),
    C("flight_stack-motor_tau-negative", lambda: flight_stack(PQ, motor_tau=-0.01), "motor_tau"),
    C("flight_stack-max_tilt-zero", lambda: flight_stack(PQ, max_tilt=0.0), "max_tilt"),
    C("flight_stack-method", lambda: flight_stack(PQ, method="euler2"), "method"),
    # crazyflie export
    C("export_lqr-model", lambda: export_lqr("/nonexistent/x", PQ, np.zeros((4, 12))), "model"),
    C("export_lqr-K-shape", lambda: export_lqr("/nonexistent/x", QUAD, np.zeros((4, 13))), "K", ShapeError),
    C("export_lqr-K-nan", lambda: export_lqr("/nonexistent/x", QUAD, np.full((4, 12), NAN)), "K"),
    C("export_lqr-rate-nan", lambda: export_lqr("/nonexistent/x", QUAD, np.zeros((4, 12)), rate_hz=NAN), "rate_hz"),
    C("export_lqr-rate-zero", lambda: export_lqr("/nonexistent/x", QUAD, np.zeros((4, 12)), rate_hz=0), "rate_hz"),
    C("export_lqr-rate-not-divisor", lambda: export_lqr("/nonexistent/x", QUAD, np.zeros((4, 12)), rate_hz=300),
      "rate_hz"),
    C("export_lqr-x_max-length", lambda: export_lqr("/nonexistent/x", QUAD, np.zeros((4, 12)), x_max=[1.0]), "x_max",
      ShapeError),
    C("export_lqr-path", lambda: export_lqr(None, QUAD, np.zeros((4, 12))), "path_stem"),
    # the helpers themselves
    C("scalar-bool", lambda: scalar("dt", True), "dt", InputTypeError),
    C("positive-array-with-string", lambda: positive("mass", np.array(["1"])), "mass", InputTypeError),
    C("as_matrix-3d", lambda: as_matrix("Q", np.zeros((2, 2, 2))), "Q", ShapeError),
    C("as_vector-scalar", lambda: as_vector("x_max", 1.0, 3), "x_max", ShapeError),
]

# CLI: (argv, the option that must be named, text the message must contain)
CLI_CASES = [
    (["lqr", "--Q", "1,2", "--R", "1"], "--Q", "--Q needs 6"),
    (["lqr", "--Q", "1,x,1,1,1,1", "--R", "1"], "--Q", "not a number"),
    (["lqr", "--Q", "[[1,0],[0,1]]", "--R", "1"], "--Q", "6x6"),
    (["lqr", "--Q", "nan", "--R", "1"], "--Q", "finite"),
    (["lqr", "--Q", "1", "--R", "-1"], "--R", "positive definite"),
    (["lqr", "--Q", "1", "--R", "1", "--dt", "0"], "--dt", "--dt"),
    (["lqr", "--Q", "1", "--R", "1", "--dt", "nan"], "--dt", "--dt"),
    (["lqr", "--x-max", "1,2"], "--x-max", "6 comma-separated"),
    (["lqr", "--x-max", "1,1,1,1,1,-1"], "--x-max", "> 0"),
    (["lqr"], "--x-max", "needs --x-max"),
    (["lqr", "--model", "foo"], "--model", "unknown model"),
    (["lqr", "--model", "quadrotr", "--x-max", "1"], "--model", "did you mean"),
    (["lqr", "--preset", "heavy", "--x-max", "1"], "--preset", "preset"),
    (["lqr", "--inputs", "torques"], "--inputs", "--inputs"),
    (["lqr", "--model", "double_integrator", "--x-max", "1,1"], "--R", "finite actuator limits"),
    (["analyze", "--model", "planar_quadrotor"], "--controller", "pd needs"),
    (["analyze", "--kp", "1e308"], "--kp", "--kp"),
    (["analyze", "--kp", "nan"], "--kp", "--kp"),
    (["analyze", "--kd", "abc"], "--kd", "--kd"),
    (["analyze", "--output", "7"], "--output", "--output"),
    (["analyze", "--output", "-1"], "--output", "--output"),
    (["analyze", "--controller", "lqr", "--Q", "1,2,3"], "--Q", "--Q needs 2"),
    (["analyze", "--controller", "mpc"], "--controller", "--controller"),
    (["fly", "--to", "1"], "--to", "2 comma-separated"),
    (["fly", "--to", "1,0.5,2"], "--to", "got 3"),
    (["fly", "--to", "a,b"], "--to", "not a number"),
    (["fly", "--to", "nan,1"], "--to", "finite"),
    (["fly", "--model", "quadrotor", "--to", "1,2"], "--to", "3 comma-separated"),
    (["fly", "--wind", "0.1,0,0"], "--wind", "--wind"),
    (["fly", "--T", "1e9"], "--T", "--T"),
    (["fly", "--T", "0"], "--T", "--T"),
    (["fly", "--attitude-rate", "0"], "--attitude-rate", "--attitude-rate"),
    (["fly", "--attitude-rate", "300"], "--attitude-rate", "divide"),
    (["fly", "--tolerance", "-1"], "--tolerance", "--tolerance"),
    (["fly", "--model", "pendulum"], "--model", "--model"),
    (["export", "--rate", "nan"], "--rate", "--rate"),
    (["export", "--rate", "0"], "--rate", "--rate"),
    (["export", "--rate", "300"], "--rate", "1000 Hz"),
    (["export", "--x-max", "1,2"], "--x-max", "12 comma-separated"),
    (["export", "--Q", "1,2"], "--Q", "--Q needs 12"),
    (["lecture", "7"], "number", "invalid choice"),
    (["frobnicate"], None, "invalid choice"),
]


@pytest.mark.parametrize("fn,exc,needle", CASES)
def test_bad_input_is_refused_and_named(fn, exc, needle):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StepStabilityWarning)
        with pytest.raises(exc) as info:
            fn()
    err = info.value
    if not isinstance(err, DivergenceError):
        assert isinstance(err, (ValueError, TypeError))
    assert needle in str(err), f"message does not name {needle!r}: {err}"


@pytest.mark.parametrize("argv,option,needle", CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_cli_bad_input_exits_2_with_a_named_option(capsys, tmp_path, monkeypatch, argv, option, needle):
    monkeypatch.chdir(tmp_path)
    code = main(argv + ["--json"])
    out = capsys.readouterr()
    assert code == 2, out.err
    assert "Traceback" not in out.err + out.out
    assert needle in out.err, out.err
    doc = json.loads(out.out)
    assert doc["exit_code"] == 2 and needle in doc["error"]
    if option is not None:
        assert doc["option"] == option, doc
    assert not any(tmp_path.rglob("*")), "a failed command left a file behind"


def test_export_failure_keeps_the_existing_pair(capsys, tmp_path):
    stem = tmp_path / "cf"
    assert main(["export", "--out", str(stem)]) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert set(before) == {"cf.h", "cf.json"}
    for rate in ("nan", "0", "300"):
        assert main(["export", "--out", str(stem), "--rate", rate]) == 2
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert main(["export", "--out", str(stem), "--rate", "250"]) == 0
    doc = json.loads((tmp_path / "cf.json").read_text())
    assert doc["loop_rate_hz"] == 250 and "HOVERLAB_RATE_HZ 250" in (tmp_path / "cf.h").read_text()
    capsys.readouterr()


def test_write_atomically_rolls_back_the_pair(tmp_path, monkeypatch):
    import os

    from hoverlab import _io

    a, b = tmp_path / "x.h", tmp_path / "x.json"
    _io.write_atomically({a: "old h", b: "old json"})
    real = os.replace
    calls = []

    def flaky(src, dst):
        calls.append(dst)
        if pathlib.Path(dst) == b and str(src).endswith(".tmp"):
            raise OSError("disk full")
        return real(src, dst)

    monkeypatch.setattr(_io.os, "replace", flaky)
    with pytest.raises(OSError):
        _io.write_atomically({a: "new h", b: "new json"})
    monkeypatch.setattr(_io.os, "replace", real)
    assert a.read_text() == "old h" and b.read_text() == "old json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.h", "x.json"]


def test_failing_lecture_leaves_no_partial_output(capsys, tmp_path, monkeypatch):
    from hoverlab import lectures

    def boom(number, out):
        pathlib.Path(out, "lec01").mkdir(parents=True)
        pathlib.Path(out, "lec01", "half.png").write_bytes(b"partial")
        raise RuntimeError("demo crashed")

    monkeypatch.setattr(lectures, "run_lecture", boom)
    monkeypatch.setenv("HOVERLAB_DEBUG", "")
    assert main(["tour", "--workers", "1", "--out", str(tmp_path / "out")]) == 3  # in-process: the patch applies
    assert main(["lecture", "1", "--out", str(tmp_path / "out")]) == 3
    assert list((tmp_path / "out").rglob("*")) == []
    assert "Traceback" not in capsys.readouterr().err


def test_fly_exit_codes(capsys):
    assert main(["fly"]) == 0
    capsys.readouterr()
    assert main(["fly", "--T", "3", "--wind", "0.5,0", "--json"]) == 1  # blown far off: completed, missed
    doc = json.loads(capsys.readouterr().out)
    assert doc["reached"] is False and doc["final_distance_m"] > 1.0


def test_claims_table_fits_80_columns():
    from types import SimpleNamespace

    from hoverlab.cli._table import _cells, claims_table

    long = "Một tuyên bố rất dài của bài giảng " * 6
    claims = [SimpleNamespace(lecture=i, seed_says=long, measured="đo được " * 20, verdict=v)
              for i, v in zip(range(1, 4), ("holds", "partly", "fails"))]
    table = claims_table([SimpleNamespace(claims=claims)])
    assert all(_cells(line) <= 80 for line in table.splitlines())
    assert table.count("…") == 6 and "◐ partly" in table


def test_step_stability_fixes_are_computed():
    # the example: a -71 429 1/s pole at dt = 2 ms; RK4 is unstable too, so it must not be suggested
    res = check_step_stability([[-71429.0]], 2e-3, "euler", warn=False)
    assert res.max_stable_dt_by_method["euler"] == pytest.approx(2 / 71429)
    assert res.max_stable_dt_by_method["rk4"] == pytest.approx(2.7853 / 71429, rel=1e-3)
    assert "No fixed-step method here is stable" in res.message() and "RK4 instead" not in res.message()
    res = check_step_stability([[-500.0]], 5e-3, "euler", warn=False)  # z = -2.5: RK4 (limit -2.785) is stable
    assert not res.stable and "rk4 is stable" in res.message()


def test_step_stability_covers_plain_callables_and_semi_implicit():
    m = PlanarQuadrotor()
    A, B = linearize(m)
    K = lqr(A, B, np.eye(6), 100 * np.eye(2)).K
    x_eq, u_eq = m.equilibrium()
    law = lambda t, x: u_eq - (x - x_eq) @ K.T  # noqa: E731  (a plain function: no .K to read)
    fast = np.max(np.abs(np.linalg.eigvals(A - B @ K)))
    for method in ("euler", "semi_implicit", "rk4"):
        with pytest.warns(StepStabilityWarning, match="largest stable dt"):
            simulate(m, x_eq, law, T=0.1, dt=0.05, method=method)
    with warnings.catch_warnings():
        warnings.simplefilter("error", StepStabilityWarning)
        simulate(m, x_eq, law, T=0.05, dt=0.5 / fast, method="euler")


def test_probing_a_controller_keeps_runs_bitwise_deterministic():
    def run(check):
        pid = PID(4.0, 1.0, 2.0, dt=0.01)
        return simulate(DI, [0.0, 0.0], pid.as_controller(1.0, 0), T=1.0, dt=0.01, check_stability=check).x

    assert np.array_equal(run(True), run(False))
    a = simulate(PQ, PQ.equilibrium()[0] + 0.01, None, T=0.2, dt=1e-3)
    b = simulate(PQ, PQ.equilibrium()[0] + 0.01, None, T=0.2, dt=1e-3)
    assert np.array_equal(a.x, b.x)


# -- property-based: shapes, dtypes, non-finite values --------------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=3, max_side=7)))
def test_state_of_any_shape_is_accepted_or_refused_by_name(x):
    ok_shape = x.shape[-1] == 6
    finite = bool(np.all(np.isfinite(x)))
    if ok_shape and finite:
        assert PQ.check_state(x).shape == x.shape
    else:
        with pytest.raises(HoverlabError, match="x0"):
            PQ.check_state(x)


@settings(max_examples=40, deadline=None)
@given(st.one_of(st.text(max_size=5), st.none(), st.booleans(), st.complex_numbers(allow_nan=False).filter(
    lambda z: z.imag != 0), st.lists(st.text(max_size=2), min_size=1, max_size=3)))
def test_non_numbers_are_never_coerced(value):
    with pytest.raises(InputTypeError, match="mass"):
        PlanarQuadrotorParams(mass=value)


@settings(max_examples=30, deadline=None)
@given(st.sampled_from([NAN, INF, -INF]), st.integers(0, 3), st.integers(0, 3))
def test_non_finite_weights_are_named(bad, i, j):
    Q = np.eye(4)
    Q[i, j] = bad
    with pytest.raises(HoverlabError, match=r"Q must contain only finite numbers .*index \(%d, %d\)" % (i, j)):
        lqr(np.zeros((4, 4)), np.eye(4), Q, np.eye(4))


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 5), st.integers(1, 5))
def test_batch_size_mismatch_between_gains_is_named(n, m):
    if n == m or 1 in (n, m):
        PID(np.ones(n), ki=np.ones(m))
    else:
        with pytest.raises(ShapeError, match="ki has batch shape"):
            PID(np.ones(n), ki=np.ones(m))


# -- pending: the fix lies in files of the engine rewrite (issue 8) -------------------------------------------
def _env(**kwargs):
    import gymnasium as gym

    import hoverlab.rl  # noqa: F401  (registers the ids)

    return gym.make("hoverlab/PlanarHover-v0", **kwargs)


def _step_after_end():
    import gymnasium as gym

    env = _env()
    env.reset(seed=0)
    for _ in range(10_000):
        _, _, terminated, truncated, _ = env.step(np.ones(env.action_space.shape))
        if terminated or truncated:
            break
    try:
        env.step(np.zeros(env.action_space.shape))
    except gym.error.ResetNeeded as exc:  # the rule: gymnasium.error.ResetNeeded, which is not a ValueError
        raise HoverlabError(f"step: {exc}") from exc


def _certify(**kwargs):
    from hoverlab.rl import PlanarHoverLQEnv, certify, lqr_policy

    return certify(lqr_policy(PlanarHoverLQEnv()), **kwargs)


def _certify_huge():
    from hoverlab.rl import certify

    return certify(lambda obs: np.full(2, 1e200))


# (call, expected error type, text the message must contain): the message the lead's fix should give is in
# the comment of each entry
ENGINE_CASES = [
    # "control_hz must be > 0 Hz, got 0" (today: 0 silently becomes the default)
    C("env-control_hz-zero", lambda: _env(control_hz=0), "control_hz"),
    # "physics_hz must be > 0 Hz, got 0"
    C("env-physics_hz-zero", lambda: _env(physics_hz=0), "physics_hz"),
    # "randomization must be a DomainRandomization or None, got the string 'heavy'" (today: AttributeError)
    C("env-randomization-string", lambda: _env(randomization="heavy").reset(seed=0), "randomization"),
    # "step: the episode ended (terminated); call reset() before step() again" (rl/_guards.py EpisodeGuard)
    C("env-step-after-termination", _step_after_end, "reset()"),
    # "FlightLoop: plant_rate_hz must be > 0 Hz, got the string '1000'" (today: accepted by np.asarray)
    C("FlightLoop-rate-string", lambda: __import__("hoverlab.stack", fromlist=["FlightLoop"]).FlightLoop(
        PQ, [], plant_rate_hz="1000"), "plant_rate_hz", InputTypeError),
]

RL_CASES = [
    # "cost_tol must be a finite number >= 0, got nan" (today: the verdict changes)
    C("certify-cost_tol-nan", lambda: _certify(cost_tol=NAN), "cost_tol"),
    # "gain_tol must be >= 0, got -1"
    C("certify-gain_tol-negative", lambda: _certify(gain_tol=-1.0), "gain_tol"),
    # "policy returned a non-finite or huge action ... (cost ratio undefined)" (today: cost ratio NaN)
    C("certify-policy-1e200", _certify_huge, "policy", (HoverlabError, DivergenceError)),
]

RL_CLI_CASES = [
    # cli/train.py: "argument --iterations: must be a whole number >= 1, got '-5'" (today: exit 0)
    (["train", "--iterations", "-5"], "--iterations", "--iterations"),
    # cli/rl.py: "--env must be one of hoverlab/PlanarHover-v0, ... got 'typo'" (today: internal error, exit 3)
    (["rl", "evaluate", "--env", "typo"], "--env", "--env"),
    # cli/rl.py: "argument --cost-tol: must be a finite number >= 0, got 'nan'" (today: exit 0)
    (["rl", "certify", "--cost-tol", "nan"], "--cost-tol", "--cost-tol"),
    # cli/rl.py: "argument --gain-tol: must be >= 0, got '-1'"
    (["rl", "certify", "--gain-tol", "-1"], "--gain-tol", "--gain-tol"),
]



@pytest.mark.parametrize("fn,exc,needle", RL_CASES)
def test_rl_bad_input(fn, exc, needle):
    test_bad_input_is_refused_and_named(fn, exc, needle)


@pytest.mark.parametrize("fn,exc,needle", ENGINE_CASES)
def test_engine_bad_input(fn, exc, needle):
    test_bad_input_is_refused_and_named(fn, exc, needle)


@pytest.mark.parametrize("argv,option,needle", RL_CLI_CASES, ids=[" ".join(c[0]) for c in RL_CLI_CASES])
def test_rl_cli_bad_input(capsys, tmp_path, monkeypatch, argv, option, needle):
    test_cli_bad_input_exits_2_with_a_named_option(capsys, tmp_path, monkeypatch, argv, option, needle)


def test_catalog_size():
    assert len(CASES) + len(CLI_CASES) >= 150
