"""Running a sweep: plan the chunks, skip those on disk, run the rest on an executor, write each as it
arrives."""

from __future__ import annotations

import io
import pathlib
import sys
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._validate import HoverlabError
from ._evaluate import Chunk, compute_chunk
from ._executors import LocalExecutor
from ._spec import PolicySpec, SweepSpec, load_spec, spec_from_dict
from ._store import SweepStore, _atomic_write


def plan_policies(spec: SweepSpec) -> tuple[list[PolicySpec], int | None]:
    """The policies a sweep evaluates, in variant order: the grid's variants, then the baseline unless it
    is one of them; and the baseline's variant number (None without a baseline)."""
    policies = spec.variants()
    if spec.baseline is None:
        return policies, None
    docs = [p.as_doc() for p in policies]
    if spec.baseline.as_doc() in docs:
        return policies, docs.index(spec.baseline.as_doc())
    return policies + [spec.baseline], len(policies)


def expected_chunks(spec: SweepSpec) -> set[Chunk]:
    """Every chunk of the sweep: (variant, scenario block) pairs."""
    n_policies = len(plan_policies(spec)[0])
    return {Chunk(v, c) for c in range(spec.n_chunks) for v in range(n_policies)}


def train_policy(params: dict) -> dict:
    """Train one grid point of kind ``"train"`` (what ``hoverlab train`` does); returns the linear policy's
    arrays."""
    from ..rl import ARSConfig, train_ars
    from ..rl._train import LSPIConfig, train_lspi

    algo = params.get("algo", "lspi")
    seed = int(params.get("seed", 0))
    it = params.get("iterations")
    if algo == "lspi":
        result = train_lspi(config=LSPIConfig(iterations=it or 12, seed=seed, target=None), progress=False)
    else:
        result = train_ars(config=ARSConfig(iterations=it or 300, seed=seed, target=None), progress=False)
    return {"W": result.policy.W, "b": result.policy.b}


def _save_npz(path: pathlib.Path, arrays: dict) -> None:
    def write(tmp):
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        pathlib.Path(tmp).write_bytes(buf.getvalue())

    _atomic_write(path, write)


@dataclass
class SweepResult:
    """A finished (or partly finished) sweep on disk; :meth:`table` reads it, :mod:`._report` sums it up."""

    root: pathlib.Path
    spec: SweepSpec
    policies: list[PolicySpec]
    baseline: int | None
    computed: int = 0  #: chunks computed by this run (the others were on disk)

    def table(self) -> dict[str, np.ndarray]:
        return SweepStore(self.root).read()

    @classmethod
    def load(cls, root) -> "SweepResult":
        store = SweepStore(root)
        spec = spec_from_dict(store.manifest()["spec"])
        policies, baseline = plan_policies(spec)
        return cls(pathlib.Path(root), spec, policies, baseline)


def _as_spec(spec) -> SweepSpec:
    if isinstance(spec, SweepSpec):
        return spec
    if isinstance(spec, dict):
        return spec_from_dict(spec)
    if isinstance(spec, (str, pathlib.Path)):
        return load_spec(spec)
    raise HoverlabError(f"spec must be a SweepSpec, a dict or a spec file path, got {type(spec).__name__}")


def run_sweep(spec, out, executor=None, *, overwrite: bool = False, progress: bool = True,
              chunk_fn: Callable = compute_chunk) -> SweepResult:
    """Evaluate ``spec`` (a :class:`SweepSpec`, a dict or a spec file) into the folder ``out``.

    Chunks already in ``out`` (from an interrupted run of the same spec) are kept and only the missing
    ones run. ``executor``: :class:`LocalExecutor` (default, all cores) or :class:`RayExecutor`.
    ``chunk_fn(spec, policy, chunk) -> table`` computes one chunk (:func:`compute_chunk`; a wrapper may
    add logging or fault injection). Ctrl-C stops after writing what has finished.
    """
    spec = _as_spec(spec)
    if executor is None:
        with LocalExecutor() as executor:
            return run_sweep(spec, out, executor, overwrite=overwrite, progress=progress, chunk_fn=chunk_fn)
    store = SweepStore(out)
    policies, baseline = plan_policies(spec)
    store.open(spec, [p.as_doc() for p in policies], overwrite=overwrite)

    # grid points to train: once each, on the executor, kept as .npz beside the chunks
    trained = {}
    for v, p in enumerate(policies):
        if p.kind == "train":
            path = store.root / "policies" / f"v{v:03d}.npz"
            policies[v] = PolicySpec("train", {**p.params, "path": str(path)})
            if not path.exists():
                trained[v] = p.params
    if trained:
        (store.root / "policies").mkdir(exist_ok=True)
        for v, arrays in _run_training(executor, trained):
            _save_npz(pathlib.Path(policies[v].params["path"]), arrays)

    todo = sorted(expected_chunks(spec) - store.done(), key=lambda c: (c.index, c.variant))
    total = len(policies) * spec.episodes
    left = sum(spec.chunk_episodes(c.index) for c in todo)
    bar = _progress(progress, total, total - left, executor)
    computed = 0
    try:
        for chunk, table in _run_chunks(executor, chunk_fn, spec, policies, todo):
            store.write(chunk, table)
            computed += 1
            if bar is not None:
                bar.update(len(table["episode"]))
    finally:
        if bar is not None:
            bar.close()
    missing = expected_chunks(spec) - store.done()
    if missing:
        raise HoverlabError(f"{len(missing)} chunk(s) did not finish (first {sorted(missing, key=str)[0].name}); "
                            f"rerun to complete them")
    return SweepResult(store.root, spec, policies, baseline, computed)


def _run_training(executor, trained: dict):
    for (v, _), arrays in executor.run(_train_item, (), list(trained.items())):
        yield v, arrays


def _train_item(item):
    return train_policy(item[1])


def _chunk_item(spec, chunk_fn, item):
    policy, chunk = item
    return chunk_fn(spec, policy, chunk)


def _run_chunks(executor, chunk_fn, spec, policies, todo):
    for (_, chunk), table in executor.run(_chunk_item, (spec, chunk_fn), [(policies[c.variant], c) for c in todo]):
        yield chunk, table


def _progress(enabled: bool, total: int, initial: int, executor):
    if not enabled:
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:  # the progress bar is a convenience: without tqdm the sweep runs silently
        return None

    return tqdm(total=total, initial=initial, unit="ep", unit_scale=True, desc=f"sweep [{executor.describe()}]",
                file=sys.stderr, smoothing=0.1)
