"""Writing results: the atomic directory, CSV tables, the versions stamp."""

from __future__ import annotations

import contextlib
import importlib.metadata
import platform
import shutil
import tempfile
from pathlib import Path

import numpy as np


def versions() -> dict:
    def version(package):
        try:
            return importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"
    return {"irb_drake": version("irb_drake"), "drake": version("drake"),
            "numpy": version("numpy"), "python": platform.python_version()}


def write_table(filename: Path, header: list[str], rows: np.ndarray) -> None:
    """A CSV table: one header line of column names, then the rows."""
    np.savetxt(filename, rows, delimiter=",", header=",".join(header), comments="",
               fmt="%.9g")


@contextlib.contextmanager
def atomic_directory(target: Path):
    """Yields a temporary sibling of ``target`` to write into; on success it
    replaces ``target``, on failure it is removed and ``target`` stays as it was."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        yield tmp
        replace_directory(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def replace_directory(new: Path, target: Path) -> None:
    """Moves ``new`` to ``target``, replacing what was there."""
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old.", dir=target.parent))
        old.rmdir()
        target.rename(old)
    new.rename(target)
    if old is not None:
        with contextlib.suppress(OSError):
            shutil.rmtree(old)
