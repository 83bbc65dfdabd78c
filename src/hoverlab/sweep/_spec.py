"""What a sweep evaluates: the policy (or a grid of policies) and the scenario space, declared in Python or
in a TOML / JSON / YAML file. Every bad field raises :class:`~hoverlab.HoverlabError` naming the field.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import pathlib
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .._validate import HoverlabError

#: scenario parameters of the planar tasks, in draw order, with their unit and default (what the env does
#: when the sweep does not vary it). Factors scale the nominal vehicle; winds are constant forces; the
#: initial state is the error from the hover point.
SCENARIO_PARAMS: dict[str, tuple[str, object]] = {
    "mass": ("scale factor", 1.0),
    "inertia": ("scale factor", 1.0),
    "arm": ("scale factor", 1.0),
    "motor": ("scale factor (thrust per command)", 1.0),
    "wind_y": ("N", 0.0),
    "wind_z": ("N", 0.0),
    "y0": ("m", ("uniform", (-0.25, 0.25))),
    "z0": ("m", ("uniform", (-0.25, 0.25))),
    "theta0": ("rad", ("uniform", (-0.15, 0.15))),
    "vy0": ("m/s", ("uniform", (-0.5, 0.5))),
    "vz0": ("m/s", ("uniform", (-0.5, 0.5))),
    "omega0": ("rad/s", ("uniform", (-1.5, 1.5))),
}
#: parameters that scale the vehicle and must stay > 0
FACTORS = ("mass", "inertia", "arm", "motor")
INITIAL_STATE = ("y0", "z0", "theta0", "vy0", "vz0", "omega0")
#: environments a sweep can run (planar: the scenario parameters above are the planar vehicle's)
ENVS = ("hoverlab/PlanarHover-v0", "hoverlab/PlanarTrack-v0")


class Law(str, Enum):
    """How a scenario parameter is drawn per episode."""

    CONSTANT = "constant"
    UNIFORM = "uniform"  #: [low, high]
    LOGUNIFORM = "loguniform"  #: [low, high], both > 0
    NORMAL = "normal"  #: [mean, std]
    CHOICE = "choice"  #: [v1, v2, ...], equally likely


def _number(where: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
        raise HoverlabError(f"{where} must be a finite number, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Dist:
    """A per-episode distribution of one scenario parameter (``Dist.parse`` reads the file forms:
    ``1.1``, ``{uniform = [0.8, 1.2]}``, ``{normal = [0, 0.05]}``, ``{choice = [0, 0.1]}``)."""

    law: Law
    args: tuple[float, ...]

    @classmethod
    def parse(cls, where: str, value) -> "Dist":
        if isinstance(value, Dist):
            return value
        if not isinstance(value, dict):
            return cls(Law.CONSTANT, (_number(where, value),))
        if len(value) != 1:
            raise HoverlabError(f"{where} must have exactly one law (one of {', '.join(m.value for m in Law)}), "
                                f"got {sorted(value)}")
        (name, args), = value.items()
        try:
            law = Law(name)
        except ValueError:
            raise HoverlabError(f"{where}: unknown law {name!r}; expected one of "
                                f"{', '.join(m.value for m in Law)}") from None
        where = f"{where}.{name}"
        if law is Law.CONSTANT:
            return cls(law, (_number(where, args),))
        if not isinstance(args, (list, tuple)):
            raise HoverlabError(f"{where} must be a list, got {args!r}")
        nums = tuple(_number(f"{where}[{i}]", a) for i, a in enumerate(args))
        if law is Law.CHOICE:
            if not nums:
                raise HoverlabError(f"{where} must list at least one value, got []")
            return cls(law, nums)
        if len(nums) != 2:
            raise HoverlabError(f"{where} needs two numbers ({'mean, std' if law is Law.NORMAL else 'low, high'}), "
                                f"got {len(nums)}")
        a, b = nums
        if law is Law.NORMAL and b < 0:
            raise HoverlabError(f"{where}: the std must be >= 0, got {b}")
        if law in (Law.UNIFORM, Law.LOGUNIFORM) and a > b:
            raise HoverlabError(f"{where} needs low <= high, got [{a}, {b}]")
        if law is Law.LOGUNIFORM and a <= 0:
            raise HoverlabError(f"{where} needs low > 0 (a log-uniform range), got {a}")
        return cls(law, nums)

    def support(self) -> tuple[float, float]:
        """Smallest and largest value the law can give (normal: +-inf unless its std is 0)."""
        if self.law is Law.CONSTANT:
            return self.args[0], self.args[0]
        if self.law is Law.NORMAL:
            return (self.args[0], self.args[0]) if self.args[1] == 0 else (-math.inf, math.inf)
        return min(self.args), max(self.args)

    @property
    def varies(self) -> bool:
        lo, hi = self.support()
        return lo != hi

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        a = self.args
        if self.law is Law.CONSTANT:
            return np.full(n, a[0])
        if self.law is Law.UNIFORM:
            return rng.uniform(a[0], a[1], n)
        if self.law is Law.LOGUNIFORM:
            return np.exp(rng.uniform(math.log(a[0]), math.log(a[1]), n))
        if self.law is Law.NORMAL:
            return a[0] + a[1] * rng.standard_normal(n)
        return np.asarray(a)[rng.integers(0, len(a), n)]

    def as_doc(self):
        return self.args[0] if self.law is Law.CONSTANT else {self.law.value: list(self.args)}


@dataclass(frozen=True)
class PolicySpec:
    """A controller or policy by registry name (``hoverlab.sweep.POLICIES``) and its keyword parameters."""

    kind: str = "lqr"
    params: dict = field(default_factory=dict)

    def label(self) -> str:
        inner = ", ".join(f"{k}={v}" for k, v in sorted(self.params.items()))
        return f"{self.kind}({inner})" if inner else self.kind

    def as_doc(self) -> dict:
        return {"kind": self.kind, **self.params}


def _policy(where: str, value) -> PolicySpec:
    from ._policies import POLICIES, check_params

    if isinstance(value, PolicySpec):
        spec = value
    elif isinstance(value, str):
        spec = PolicySpec(value)
    elif isinstance(value, dict):
        params = dict(value)
        kind = params.pop("kind", None)
        if not isinstance(kind, str):
            raise HoverlabError(f"{where}.kind must name a policy (one of {', '.join(POLICIES)}), got {kind!r}")
        spec = PolicySpec(kind, params)
    else:
        raise HoverlabError(f"{where} must be a policy name or a table with 'kind', got {value!r}")
    if spec.kind not in POLICIES:
        raise HoverlabError(f"{where}.kind: unknown policy {spec.kind!r}; expected one of {', '.join(POLICIES)}")
    check_params(where, spec)
    return spec


_TOP = ("env", "env_kwargs", "policy", "baseline", "grid", "scenarios", "episodes", "chunk_size", "seed",
        "success_tolerance")


@dataclass(frozen=True)
class SweepSpec:
    """One sweep: ``policy`` (or each point of ``grid`` applied to it) over ``episodes`` scenarios drawn
    from ``scenarios``, in chunks of ``chunk_size`` episodes run as one batch.

    ``grid`` maps policy parameters to lists of values (their Cartesian product gives the variants, e.g.
    ``{"q_scale": [0.1, 1, 10]}`` for LQR weights or ``{"seed": [0, 1, 2]}`` for training seeds); every
    variant sees the same scenarios (chunk ``c``'s draws depend only on ``seed`` and ``c``). ``baseline``
    (``"lqr"`` by default, ``None`` for none) is evaluated on those scenarios too and the report compares
    costs against it. ``success_tolerance`` (m): an episode succeeds if it does not crash and ends within
    this distance of the target. ``env_kwargs`` go to ``gymnasium.make_vec`` (``action_level``,
    ``obs_noise_std``, ``episode_seconds``...).
    """

    policy: PolicySpec = field(default_factory=PolicySpec)
    scenarios: dict = field(default_factory=dict)
    episodes: int = 1000
    chunk_size: int = 500
    seed: int = 0
    grid: dict = field(default_factory=dict)
    baseline: PolicySpec | None = field(default_factory=PolicySpec)
    env: str = "hoverlab/PlanarHover-v0"
    env_kwargs: dict = field(default_factory=dict)
    success_tolerance: float = 0.1

    def __post_init__(self):
        if self.env not in ENVS:
            raise HoverlabError(f"env must be one of {', '.join(ENVS)} (the scenario parameters are the planar "
                                f"vehicle's), got {self.env!r}")
        if not isinstance(self.env_kwargs, dict):
            raise HoverlabError(f"env_kwargs must be a table of keyword arguments, got {self.env_kwargs!r}")
        for key in ("randomization", "num_envs", "wind", "mismatch"):
            if key in self.env_kwargs:
                raise HoverlabError(f"env_kwargs.{key}: the sweep sets vehicles, winds and batch sizes itself; "
                                    f"declare them under scenarios")
        for name in ("episodes", "chunk_size", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < (0 if name == "seed" else 1):
                raise HoverlabError(f"{name} must be a{' non-negative' if name == 'seed' else ' positive'} integer, "
                                    f"got {v!r}")
        tol = _number("success_tolerance", self.success_tolerance)
        if tol <= 0:
            raise HoverlabError(f"success_tolerance must be > 0 m, got {tol}")
        object.__setattr__(self, "policy", _policy("policy", self.policy))
        if self.baseline is not None:
            object.__setattr__(self, "baseline", _policy("baseline", self.baseline))
        level = str(self.env_kwargs.get("action_level", "motors"))
        for name in ("policy", "baseline"):
            p = getattr(self, name)
            if p is not None and p.kind == "lqr" and level != "motors":
                raise HoverlabError(f"{name}: LQR acts on rotor thrusts; at action_level {level!r} use 'pid' "
                                    f"(the cascade is the baseline there), or baseline = 'none'")
        if not isinstance(self.scenarios, dict):
            raise HoverlabError(f"scenarios must be a table of parameter -> value or law, got {self.scenarios!r}")
        scen = {}
        for name, value in self.scenarios.items():
            if name not in SCENARIO_PARAMS:
                raise HoverlabError(f"scenarios.{name}: unknown scenario parameter; expected some of "
                                    f"{', '.join(SCENARIO_PARAMS)}")
            d = Dist.parse(f"scenarios.{name}", value)
            if name in FACTORS:
                lo, _ = d.support()
                if not lo > 0:
                    raise HoverlabError(f"scenarios.{name} scales the vehicle and must stay > 0; {d.as_doc()} can "
                                        f"give {lo}")
            scen[name] = d
        for name, (_, default) in SCENARIO_PARAMS.items():
            if name not in scen:
                scen[name] = Dist(Law.CONSTANT, (default,)) if not isinstance(default, tuple) else \
                    Dist(Law(default[0]), tuple(default[1]))
        object.__setattr__(self, "scenarios", {k: scen[k] for k in SCENARIO_PARAMS})
        if not isinstance(self.grid, dict):
            raise HoverlabError(f"grid must be a table of policy parameter -> list of values, got {self.grid!r}")
        for name, values in self.grid.items():
            if not isinstance(values, (list, tuple)) or not values:
                raise HoverlabError(f"grid.{name} must be a non-empty list of values, got {values!r}")
            if name == "kind":
                raise HoverlabError("grid.kind: sweep one policy kind at a time (run a sweep per kind)")
        for v in self.variants():
            _policy(f"grid point {v.label()}", v)

    # -- derived ---------------------------------------------------------------------------------
    def variants(self) -> list[PolicySpec]:
        """The policies evaluated: the grid's Cartesian product applied to ``policy`` (just ``policy``
        without a grid)."""
        if not self.grid:
            return [self.policy]
        names = list(self.grid)
        return [PolicySpec(self.policy.kind, {**self.policy.params, **dict(zip(names, combo))})
                for combo in itertools.product(*(self.grid[n] for n in names))]

    @property
    def n_chunks(self) -> int:
        return -(-self.episodes // self.chunk_size)

    def chunk_episodes(self, chunk: int) -> int:
        return min(self.chunk_size, self.episodes - chunk * self.chunk_size)

    @property
    def swept(self) -> list[str]:
        """Scenario parameters that vary."""
        return [k for k, d in self.scenarios.items() if d.varies]

    def as_doc(self) -> dict:
        """A JSON-able document that :func:`spec_from_dict` reads back to an equal spec."""
        return {"env": self.env, "env_kwargs": dict(self.env_kwargs), "policy": self.policy.as_doc(),
                "baseline": self.baseline.as_doc() if self.baseline else None,
                "grid": {k: list(v) for k, v in self.grid.items()},
                "scenarios": {k: d.as_doc() for k, d in self.scenarios.items()},
                "episodes": int(self.episodes), "chunk_size": int(self.chunk_size), "seed": int(self.seed),
                "success_tolerance": float(self.success_tolerance)}

    def digest(self) -> str:
        """A hash of everything that determines the results (the manifest's identity check)."""
        return hashlib.sha256(json.dumps(self.as_doc(), sort_keys=True).encode()).hexdigest()[:16]


def spec_from_dict(doc: dict) -> SweepSpec:
    """A :class:`SweepSpec` from a parsed TOML/JSON/YAML document, naming any unknown or bad field."""
    if not isinstance(doc, dict):
        raise HoverlabError(f"a sweep spec must be a table of fields, got {type(doc).__name__}")
    unknown = sorted(set(doc) - set(_TOP))
    if unknown:
        raise HoverlabError(f"unknown spec field(s) {', '.join(unknown)}; expected some of {', '.join(_TOP)}")
    kw = dict(doc)
    if "baseline" in kw and kw["baseline"] in ("none", "", False):
        kw["baseline"] = None
    return SweepSpec(**kw)


def load_spec(path) -> SweepSpec:
    """Read a spec from ``.toml`` (stdlib ``tomllib``), ``.json`` or ``.yaml``/``.yml`` (PyYAML)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise HoverlabError(f"no sweep spec file at {path}")
    text = path.read_text(encoding="utf-8")
    suffix = path.suffix.lower()
    try:
        if suffix == ".toml":
            import tomllib

            doc = tomllib.loads(text)
        elif suffix == ".json":
            doc = json.loads(text)
        elif suffix in (".yaml", ".yml"):
            try:
                import yaml
            except ImportError:
                raise HoverlabError(f"reading {path.name} needs PyYAML (pip install pyyaml), or write the spec as "
                                    ".toml or .json") from None
            doc = yaml.safe_load(text)
        else:
            raise HoverlabError(f"unknown spec file type {path.suffix!r}; expected .toml, .json, .yaml or .yml")
    except HoverlabError:
        raise
    except Exception as exc:  # each parser has its own error class; all mean the same to the user
        raise HoverlabError(f"{path.name} is not valid {suffix[1:].upper()}: {exc}") from None
    return spec_from_dict(doc)
