"""A sweep's folder: ``manifest.json`` (the spec, its digest and the plan) and one Parquet file per
finished chunk under ``chunks/``.

A chunk's file is written to a temporary name and renamed into place (atomic on POSIX and Windows), so a
file under its final name is always complete: the set of finished chunks is the set of files, and after
Ctrl-C, a crash or a killed worker a rerun computes exactly the missing ones. Writing a chunk twice (a
retried task) replaces it with identical content, never a duplicate.
"""

from __future__ import annotations

import json
import os
import pathlib
import tempfile

import numpy as np

from .._validate import HoverlabError
from ._evaluate import Chunk
from ._spec import SweepSpec

MANIFEST = "manifest.json"
FORMAT_VERSION = 1


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise HoverlabError("sweeps store their results as Parquet and need pyarrow: pip install "
                            "'hoverlab[sweep]'") from None
    return pa, pq


def _atomic_write(path: pathlib.Path, write) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results are meant to be shared
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


class SweepStore:
    """The folder ``root`` of one sweep (created on :meth:`open`)."""

    def __init__(self, root):
        self.root = pathlib.Path(root)
        self.chunks = self.root / "chunks"

    def open(self, spec: SweepSpec, policies: list[dict], overwrite: bool = False) -> None:
        """Start a sweep here, or check that the sweep already here is this one (same spec digest)."""
        path = self.root / MANIFEST
        doc = {"format": FORMAT_VERSION, "digest": spec.digest(), "spec": spec.as_doc(), "policies": policies,
               "n_chunks": spec.n_chunks}
        if path.exists() and not overwrite:
            old = self.manifest()
            if old.get("digest") != doc["digest"]:
                raise HoverlabError(f"{self.root} holds another sweep (spec digest {old.get('digest')}, this one "
                                    f"{doc['digest']}); choose another --out, or --overwrite to start afresh")
            self._clean()
            return
        if overwrite and self.chunks.exists():
            for f in self.chunks.glob("*.parquet"):
                f.unlink()
        self.chunks.mkdir(parents=True, exist_ok=True)
        _atomic_write(path, lambda tmp: pathlib.Path(tmp).write_text(json.dumps(doc, indent=2), encoding="utf-8"))
        self._clean()

    def _clean(self) -> None:
        for stale in self.chunks.glob(".*.tmp"):  # half-written chunks of an earlier, interrupted run
            stale.unlink(missing_ok=True)

    def manifest(self) -> dict:
        path = self.root / MANIFEST
        if not path.exists():
            raise HoverlabError(f"no sweep at {self.root} (no {MANIFEST})")
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise HoverlabError(f"{path} is damaged ({exc}); rerun with --overwrite") from None

    def path(self, chunk: Chunk) -> pathlib.Path:
        return self.chunks / f"{chunk.name}.parquet"

    def done(self) -> set[Chunk]:
        """The chunks whose results are on disk."""
        out = set()
        for f in self.chunks.glob("v*-c*.parquet"):
            v, c = f.stem.split("-")
            out.add(Chunk(int(v[1:]), int(c[1:])))
        return out

    def write(self, chunk: Chunk, table: dict[str, np.ndarray]) -> None:
        pa, pq = _pyarrow()
        cols = {"variant": np.full(len(table["episode"]), chunk.variant, np.int32), **table}
        t = pa.table({k: pa.array(np.asarray(v)) for k, v in cols.items()})
        _atomic_write(self.path(chunk), lambda tmp: pq.write_table(t, tmp))

    def read(self) -> dict[str, np.ndarray]:
        """All finished chunks as one table (name -> column), sorted by variant and episode."""
        pa, pq = _pyarrow()
        files = sorted(self.chunks.glob("v*-c*.parquet"))
        if not files:
            raise HoverlabError(f"no finished chunks under {self.chunks}")
        table = pa.concat_tables([pq.read_table(f) for f in files])
        return {name: table.column(name).to_numpy() for name in table.column_names}
