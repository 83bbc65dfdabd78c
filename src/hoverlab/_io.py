"""Atomic file output: a command either leaves every file it meant to write, or none of them.

Each file is written to a temporary file in its own folder (same file system), flushed, then moved into
place with ``os.replace``, which is atomic on POSIX and Windows. A group of files that belong together
(a C header and its JSON) is committed as a pair: all temporaries are written first, and if moving any
of them into place fails, the files already moved are put back as they were.
"""

from __future__ import annotations

import os
import pathlib
import tempfile


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_atomically(files: dict) -> list[pathlib.Path]:
    """Write ``{path: text or bytes}`` so that either all files get their new content or none changes."""
    staged = []
    try:
        for path, content in files.items():
            path = pathlib.Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
            os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else 0o666 & ~_umask())
            with os.fdopen(fd, "wb") as fh:
                fh.write(content.encode("utf-8") if isinstance(content, str) else content)
                fh.flush()
                os.fsync(fh.fileno())
            staged.append((path, pathlib.Path(tmp)))
    except BaseException:
        for _, tmp in staged:
            tmp.unlink(missing_ok=True)
        raise
    done = []  # (path, backup or None)
    try:
        for path, tmp in staged:
            backup = None
            if path.exists():
                fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".bak", dir=path.parent)
                os.close(fd)
                backup = pathlib.Path(name)
                os.replace(path, backup)
            try:
                os.replace(tmp, path)
            except BaseException:
                if backup is not None:
                    os.replace(backup, path)
                raise
            done.append((path, backup))
    except BaseException:
        for path, backup in reversed(done):
            if backup is not None:
                os.replace(backup, path)
            else:
                path.unlink(missing_ok=True)
        for _, tmp in staged:
            tmp.unlink(missing_ok=True)
        raise
    for _, backup in done:
        if backup is not None:
            backup.unlink(missing_ok=True)
    return [p for p, _ in staged]
