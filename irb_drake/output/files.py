"""Writing results without destroying anything: result folders, atomic
files, CSV tables.

Rules (every script follows them through :class:`ResultFolder`):

* A run writes into a folder it may own: one it creates, one that is empty,
  or one that holds the marker file an earlier irb_drake run left there. A
  folder with other content is refused (:class:`OutputError`, exit 2).
* A run replaces only the files it writes, each one atomically: it is
  written to a hidden temporary file beside its target and renamed over it.
  Nothing else in the folder is touched; a run that fails or is killed
  before the rename leaves the earlier file byte for byte.
* Files and folders get the mode the umask gives (not mkstemp's 0600).
* A run killed mid-write can leave a hidden temporary *file* (never a
  folder); the next run into the same folder removes such leftovers, and
  only those (they carry this module's prefix).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

import numpy as np

MARKER = ".irb_drake"            # in every folder irb_drake writes
_TEMPORARY = ".irb_drake-partial-"


class OutputError(ValueError):
    """A result folder that may not be written (one line: which and why)."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class ResultFolder:
    """A folder irb_drake may write its files into (module docstring)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def check(self) -> "ResultFolder":
        """Raises if the folder may not be written; creates nothing (a run
        checks before it computes, and claims when it writes).

        Raises:
            OutputError: the path is a file, or lies under one; it or the
                nearest folder it would be made in may not be written; or it
                is a folder that is not empty and holds no marker.
        """
        p = self.path
        if p.exists() and not p.is_dir():
            raise OutputError(f"{p}: exists and is not a folder")
        ancestor = p
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise OutputError(f"{p}: {ancestor} is a file, not a folder")
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise OutputError(f"{p}: {ancestor} may not be written (permissions)")
        if p.is_dir() and not (p / MARKER).is_file() and any(p.iterdir()):
            raise OutputError(f"{p}: a folder irb_drake did not make, and not empty; "
                              f"refusing to write into it (choose an empty or new folder)")
        return self

    def claim(self) -> "ResultFolder":
        """Creates or adopts the folder (see :meth:`check`) and marks it."""
        p = self.check().path
        p.mkdir(parents=True, exist_ok=True)   # mode 0777 less the umask
        if not (p / MARKER).is_file():
            self.write_bytes(MARKER, b"irb_drake writes its results here\n")
        for leftover in p.glob(_TEMPORARY + "*"):
            with contextlib.suppress(OSError):
                leftover.unlink()
        return self

    def sub(self, name: str) -> "ResultFolder":
        """A claimed subfolder (e.g. execution/)."""
        return ResultFolder(self.path / name).claim()

    def write_bytes(self, name: str, data: bytes) -> Path:
        return self.write_with(name, lambda path: _write_synced(path, data))

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode())

    def write_with(self, name: str, writer) -> Path:
        """``writer(path)`` writes the file's content to ``path`` (a plot, a table);
        the file then replaces ``name`` in one rename, with the umask's mode."""
        suffix = Path(name).suffix   # matplotlib picks the format from it
        fd, tmp = tempfile.mkstemp(prefix=_TEMPORARY, suffix=suffix, dir=self.path)
        os.close(fd)
        try:
            writer(Path(tmp))
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, self.path / name)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        return self.path / name


def _write_synced(path: Path, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def table_text(header: list[str], rows: np.ndarray) -> str:
    """A CSV table: one header line of column names, then the rows."""
    lines = [",".join(header)]
    lines += [",".join(f"{x:.9g}" for x in row) for row in np.atleast_2d(rows)]
    return "\n".join(lines) + "\n"
