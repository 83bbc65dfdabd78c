"""Run a command's writes in a staging folder and move the results into place only when it succeeds."""

from __future__ import annotations

import contextlib
import os
import pathlib
import shutil
import tempfile


@contextlib.contextmanager
def staged_folder(out: pathlib.Path):
    """Yield a fresh folder inside ``out``; on success move its entries into ``out`` (replacing entries of the
    same name), on any failure delete it, so ``out`` holds either the whole new output or the old one."""
    out.mkdir(parents=True, exist_ok=True)
    stage = pathlib.Path(tempfile.mkdtemp(prefix=".staging-", dir=out))
    try:
        yield stage
        for entry in sorted(stage.iterdir()):
            target = out / entry.name
            backup = None
            if target.exists():
                backup = out / f".old-{entry.name}-{os.getpid()}"
                os.replace(target, backup)
            os.replace(entry, target)
            if backup is not None:
                shutil.rmtree(backup) if backup.is_dir() else backup.unlink()
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def relocate(obj, stage: pathlib.Path, out: pathlib.Path):
    """Replace the staging prefix by ``out`` in every string of a JSON-like document."""
    if isinstance(obj, dict):
        return {k: relocate(v, stage, out) for k, v in obj.items()}
    if isinstance(obj, list):
        return [relocate(v, stage, out) for v in obj]
    if isinstance(obj, (str, pathlib.Path)):
        return str(obj).replace(str(stage), str(out))
    return obj
