"""Loading a student's solution file and running the checks of one lecture."""

from __future__ import annotations

import importlib
import importlib.util
import pathlib
import re
import sys
import traceback
import uuid
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .._validate import HoverlabError


class Wrong(Exception):
    """Raised by a check: the message says what is wrong and, where it can, how to fix it."""


@dataclass(frozen=True)
class Exercise:
    lecture: int
    number: int
    function: str  #: the name the solution file must define
    title: str  #: one line, Vietnamese
    check: Callable  #: check(fn) -> str (what passed) or raises Wrong


@dataclass
class ExerciseResult:
    exercise: Exercise
    passed: bool
    message: str

    def as_dict(self):
        return {"exercise": f"{self.exercise.lecture}.{self.exercise.number}", "function": self.exercise.function,
                "title": self.exercise.title, "passed": self.passed, "message": self.message}


@dataclass
class GradeReport:
    lecture: int
    path: str
    results: list[ExerciseResult] = field(default_factory=list)

    @property
    def passed(self) -> int:
        return sum(r.passed for r in self.results)

    @property
    def all_passed(self) -> bool:
        return self.passed == len(self.results)

    def as_dict(self):
        return {"lecture": self.lecture, "path": self.path, "passed": self.passed, "total": len(self.results),
                "results": [r.as_dict() for r in self.results]}

    def text(self) -> str:
        lines = [f"Lecture {self.lecture} — {self.path}"]
        for r in self.results:
            mark = "✔" if r.passed else "✘"
            lines.append(f"  {mark} {r.exercise.lecture}.{r.exercise.number} {r.exercise.function}: {r.exercise.title}")
            lines.append(f"      {r.message}")
        lines.append(f"{self.passed}/{len(self.results)} exercises passed")
        return "\n".join(lines)


_MODULES = {1: "_lec01", 2: "_lec02", 3: "_lec03", 4: "_lec04", 5: "_lec05"}


def parse_lecture(value) -> int:
    """``2``, ``"2"``, ``"Lec02"``, ``"lec2"`` or ``"Lec02_Dynamics"`` -> 2."""
    m = re.fullmatch(r"(?i)(?:lec)?0*([1-5])(?:_\w*)?", str(value).strip())
    if not m:
        raise HoverlabError(f"lecture must be Lec01 … Lec05 (or 1 … 5), got {value!r}")
    return int(m.group(1))


def exercises(lecture) -> list[Exercise]:
    """The exercises of one lecture, in order."""
    n = parse_lecture(lecture)
    return importlib.import_module(f".{_MODULES[n]}", __package__).EXERCISES


def _load(path) -> object:
    path = pathlib.Path(path)
    if not path.is_file() or path.suffix != ".py":
        raise HoverlabError(f"solution must be an existing .py file, got {str(path)!r}")
    name = f"hoverlab_solution_{uuid.uuid4().hex}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except Exception as exc:  # the student's file itself fails: say where
        tb = traceback.extract_tb(exc.__traceback__)[-1]
        raise HoverlabError(f"solution {str(path)!r} fails to import: {type(exc).__name__}: {exc} "
                            f"(line {tb.lineno})") from exc
    finally:
        sys.modules.pop(name, None)
    return module


def grade(lecture, path) -> GradeReport:
    """Check every exercise of ``lecture`` against the solution file at ``path``."""
    n = parse_lecture(lecture)
    module = _load(path)
    report = GradeReport(n, str(path))
    for ex in exercises(n):
        fn = getattr(module, ex.function, None)
        if not callable(fn):
            report.results.append(ExerciseResult(ex, False, f"define a function `{ex.function}` (see the exercise text)"))
            continue
        try:
            with np.errstate(divide="raise", invalid="raise", over="raise", under="ignore"):
                report.results.append(ExerciseResult(ex, True, ex.check(fn)))
        except Wrong as exc:
            report.results.append(ExerciseResult(ex, False, str(exc)))
        except Exception as exc:  # noqa: BLE001 - a crash in the student's code is feedback, not a grader bug
            report.results.append(ExerciseResult(ex, False, f"`{ex.function}` raised {type(exc).__name__}: {exc}"))
    return report


def close(name: str, got, expected, rtol=1e-6, atol=1e-9, hint: str = ""):
    """Raise :class:`Wrong` unless ``got`` matches ``expected`` (arrays compared entry by entry)."""
    try:
        g = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        raise Wrong(f"{name}: expected a number/array, got {got!r}") from None
    e = np.asarray(expected, dtype=float)
    if g.shape != e.shape:
        raise Wrong(f"{name}: expected shape {e.shape}, got {g.shape}")
    if not np.allclose(g, e, rtol=rtol, atol=atol):
        raise Wrong(f"{name}: expected {_show(e)}, got {_show(g)}" + (f" — {hint}" if hint else ""))


def _show(a: np.ndarray) -> str:
    """A number as a student writes it (``1``, not NumPy's ``1.``); arrays to 6 significant digits."""
    if a.ndim == 0:
        return f"{float(a):.6g}"
    text = np.array2string(a, separator=", ", formatter={"float_kind": lambda v: f"{v:.6g}"})
    return " ".join(text.split())  # one line, so the message reads as one sentence
