"""Helpers shared by the CLI's subcommands: parsing matrices, building the plant, JSON output."""

from __future__ import annotations

import json

import numpy as np

from .._validate import HoverlabError
from ..analysis import linearize
from ..models import PlanarQuadrotor, Quadrotor, make_model


def parse_weights(text: str, n: int, name: str) -> np.ndarray:
    """``"1,2,3"`` -> diag(1, 2, 3); a single number -> that number times the identity; ``"[[..],[..]]"``
    (JSON) -> a full matrix."""
    text = text.strip()
    try:
        if text.startswith("[["):
            return np.array(json.loads(text), float)
        values = [float(v) for v in text.replace(" ", "").split(",") if v]
    except (ValueError, json.JSONDecodeError):
        raise HoverlabError(f"--{name} must be comma-separated numbers (a diagonal) or a JSON matrix, got {text!r}")
    if len(values) == 1:
        values = values * n
    if len(values) != n:
        raise HoverlabError(f"--{name} needs {n} diagonal entries, got {len(values)}")
    return np.diag(values)


def plant(args):
    """Model, operating point and linearization for ``--model``/``--preset``/``--inputs``."""
    model = make_model(args.model, **({"preset": args.preset} if args.preset else {}))
    x_eq, u_eq = model.equilibrium()
    A, B = linearize(model, x_eq, u_eq, error_state=isinstance(model, Quadrotor))
    names = list(model.error_state.names if isinstance(model, Quadrotor) else model.state.names)
    inputs = list(model.input.names)
    u_lo, u_hi = model.u_min - u_eq, model.u_max - u_eq
    if getattr(args, "inputs", "rotors") == "wrench":
        if not isinstance(model, PlanarQuadrotor):
            raise HoverlabError("--inputs wrench is for planar_quadrotor (inputs [dF, M])")
        mix = np.linalg.inv(model.mixer_matrix)
        B = B @ mix  # rotor thrusts = mix @ [F, M]
        inputs = ["dF", "M"]
        u_lo, u_hi = model.wrench_limits()
    return model, A, B, names, inputs, u_lo, u_hi


from .._json import dump_json as dump_json, to_jsonable as to_jsonable  # noqa: E402


def add_plant_args(p, default_model: str) -> None:
    """``--model``, ``--preset``, ``--inputs`` and ``--json``, shared by the commands that build a plant."""
    p.add_argument("--model", default=default_model,
                   help="double_integrator, pendulum, planar_quadrotor or quadrotor (default %(default)s)")
    p.add_argument("--preset", default=None, help="parameter preset: crazyflie or seed (quadrotors)")
    p.add_argument("--inputs", default="rotors", choices=["rotors", "wrench"],
                   help="planar quadrotor input coordinates: rotor thrusts [F1, F2] or [dF, M]")
    p.add_argument("--json", action="store_true", help="print one JSON document")
