"""Helpers shared by the CLI's subcommands: parsing matrices, building the plant, JSON output."""

from __future__ import annotations

import argparse
import json

import numpy as np

from .._validate import HoverlabError
from ..analysis import linearize
from ..models import PlanarQuadrotor, Quadrotor, make_model


class CLIError(HoverlabError):
    """Bad command-line input: ``option`` names the option (``--to``) for the ``--json`` error document."""


def _numbers(text, option: str, what: str) -> list[float]:
    if not isinstance(text, str):
        raise CLIError(f"{option} must be {what}, got {text!r}", option)
    parts = [p.strip() for p in text.strip().strip("[]()").replace(";", ",").split(",")]
    if parts == [""]:
        raise CLIError(f"{option} must be {what}, got an empty value", option)
    values = []
    for p in parts:
        try:
            values.append(float(p))
        except ValueError:
            raise CLIError(f"{option} must be {what}, got {text!r} ({p!r} is not a number)", option) from None
    return values


def parse_vector(text, option: str, n: int | None = None, *, names=None, unit: str = "", finite: bool = True,
                 positive: bool = False, allow_inf: bool = False, broadcast: bool = False) -> np.ndarray:
    """``"1,0.5"`` -> array([1.0, 0.5]), checking the count (``n``), finiteness and sign, with messages that
    name the option, the expected length and entry names: ``--to must be 2 numbers 'y,z' (m), got 1: '1'``.

    ``broadcast``: a single number stands for all ``n`` entries.
    """
    form = f"{n} comma-separated numbers" if n else "comma-separated numbers"
    if names:
        form += f" '{','.join(names)}'"
    form += f" ({unit})" if unit else ""
    values = _numbers(text, option, form)
    if broadcast and n and len(values) == 1:
        values = values * n
    if n is not None and len(values) != n:
        raise CLIError(f"{option} must be {form}, got {len(values)}: {text!r}", option)
    arr = np.array(values, float)
    if np.any(np.isnan(arr)) or (finite and not allow_inf and not np.all(np.isfinite(arr))):
        raise CLIError(f"{option} must be finite numbers, got {text!r}", option)
    if positive and np.any(arr <= 0):
        raise CLIError(f"{option} must be numbers > 0{' (inf: no limit)' if allow_inf else ''}, got {text!r}", option)
    return arr


def parse_matrix(text, option: str, shape: tuple[int, int], what: str = "") -> np.ndarray:
    """A JSON matrix ``"[[1,0],[0,2]]"`` of ``shape``, finite."""
    try:
        M = np.array(json.loads(text), float)
    except (ValueError, TypeError, json.JSONDecodeError):
        raise CLIError(f"{option} must be a JSON matrix like [[1,0],[0,1]] of shape {shape[0]}x{shape[1]}{what}, got "
                       f"{text!r}", option) from None
    if M.shape != shape:
        raise CLIError(f"{option} must be {shape[0]}x{shape[1]}{what}, got shape {M.shape}", option)
    if not np.all(np.isfinite(M)):
        raise CLIError(f"{option} must contain only finite numbers, got {text!r}", option)
    return M


def parse_weights(text: str, n: int, name: str, what: str = "") -> np.ndarray:
    """``"1,2,3"`` -> diag(1, 2, 3); a single number -> that number times the identity; ``"[[..],[..]]"``
    (JSON) -> a full matrix. ``name`` is the option without dashes (``Q``)."""
    option = f"--{name}"
    if isinstance(text, str) and text.strip().startswith("[["):
        return parse_matrix(text.strip(), option, (n, n), what)
    values = _numbers(text, option, f"{n} comma-separated diagonal entries{what}, one number, or a JSON matrix")
    if len(values) == 1:
        values = values * n
    if len(values) != n:
        raise CLIError(f"{option} needs {n} diagonal entries{what}, got {len(values)}: {text!r}", option)
    if not np.all(np.isfinite(values)):
        raise CLIError(f"{option} must contain only finite numbers, got {text!r}", option)
    return np.diag(values)


def finite_float(option_kind: str = "number", low: float | None = None, high: float | None = None,
                 low_open: bool = False, unit: str = ""):
    """An argparse ``type`` for a finite float within ``[low, high]`` (``low_open``: ``> low``)."""

    def convert(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a {option_kind}{' in ' + unit if unit else ''}, got "
                                             f"{text!r}") from None
        if not np.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be a finite {option_kind}, got {text!r}")
        if low is not None and (v <= low if low_open else v < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if low_open else '>='} {low:g}{' ' + unit if unit else ''}, "
                                             f"got {text!r}")
        if high is not None and v > high:
            raise argparse.ArgumentTypeError(f"must be <= {high:g}{' ' + unit if unit else ''}, got {text!r}")
        return v

    convert.__name__ = option_kind
    return convert


def bounded_int(low: int | None = None, high: int | None = None):
    """An argparse ``type`` for a whole number within ``[low, high]``."""

    def convert(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if (low is not None and v < low) or (high is not None and v > high):
            rng = f">= {low}" if high is None else f"in {low}..{high}"
            raise argparse.ArgumentTypeError(f"must be a whole number {rng}, got {text!r}")
        return v

    convert.__name__ = "integer"
    return convert


def plant(args):
    """Model, operating point and linearization for ``--model``/``--preset``/``--inputs``."""
    try:
        model = make_model(args.model, **({"preset": args.preset} if args.preset else {}))
    except HoverlabError as exc:
        option = "--preset" if "preset" in str(exc) else "--model"
        raise CLIError(str(exc), option) from None
    except ValueError as exc:
        raise CLIError(str(exc), "--preset") from None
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
