"""Writing results without destroying anything: result folders, whole
result sets, atomic files, CSV tables.

Rules (every script follows them through :class:`ResultFolder`):

* A run writes into a folder it may own: one it creates, one that is empty,
  or one that holds the marker file an earlier irb_drake run left there. A
  folder with other content is refused (:class:`OutputError`, exit 2), and
  so is one under a file or in a folder that may not be written -- checked
  before any work (:meth:`ResultFolder.check`).
* A run's files are one set, replaced whole or not at all
  (:meth:`ResultFolder.replacing`): they are written into a staging copy of
  the folder beside it -- the folder's other files hard-linked into it, so
  nothing else is changed -- which is then swapped in by one atomic rename
  (Linux's renameat2 RENAME_EXCHANGE). Ctrl-C or a kill at any instant
  leaves the earlier set or the new one, complete.
* A run claims the folder it writes before any work (:meth:`ResultFolder.claim`:
  a lock file beside the folder, holding its pid, kept until the run ends),
  so a second run into it is refused at once, naming the first one's
  process; a run that was killed leaves a stale lock (a dead process's, or
  one left empty) and staging copy, which the next run takes over.
* Files and folders get the mode the umask gives (not mkstemp's 0600).
* A single file outside a result set (identify_friction's robot file) is
  written to a hidden temporary file beside its target and renamed over it.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import errno
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

MARKER = ".irb_drake"            # in every folder irb_drake writes
_MARKER_TEXT = b"irb_drake writes its results here\n"
_TEMPORARY = ".irb_drake-partial-"
_STAGING = ".irb_drake-staging-"   # + folder name + "-" + pid, beside the folder
_LOCK = ".irb_drake-lock-"         # + folder name, beside the folder
_RENAME_EXCHANGE = 2               # linux/fs.h
_AT_FDCWD = -100
# What this process has put in place, in order: result sets swapped in and
# single files renamed in outside a set (what an interrupted run reports).
_PUT_IN_PLACE: list[Path] = []
# The locks this process claimed (ResultFolder.claim), released when it ends,
# and the folders a claim made to hold its lock (removed then where still empty).
_CLAIMED: set[Path] = set()
_MADE_FOR_CLAIMS: list[Path] = []


class OutputError(ValueError):
    """A result folder that may not be written (one line: which and why)."""


def interrupted_line() -> str:
    """What an interrupted run says: what it had put in place, if anything
    (a result set is only ever replaced whole)."""
    if not _PUT_IN_PLACE:
        return "interrupted: nothing written"
    return f"interrupted: wrote {', '.join(map(str, _PUT_IN_PLACE))}, nothing else"


def release_claims() -> None:
    """Removes the locks this process claimed (at its exit; a test between
    the runs of commands it makes in its own process)."""
    for lock in list(_CLAIMED):
        with contextlib.suppress(OSError, ValueError):
            if int(lock.read_text().strip()) == os.getpid():
                lock.unlink()
    _CLAIMED.clear()
    for folder in reversed(_MADE_FOR_CLAIMS):   # the deepest first
        with contextlib.suppress(OSError):
            folder.rmdir()                       # only where nothing was written
    _MADE_FOR_CLAIMS.clear()


atexit.register(release_claims)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a lock's owner)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's process
        return True
    return True


def _exchange(a: Path, b: Path) -> None:
    """Swaps the folders a and b in one atomic rename (renameat2
    RENAME_EXCHANGE); where the system has none, two renames."""
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None and renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD,
                                           os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return
    code = ctypes.get_errno() if renameat2 is not None else errno.ENOSYS
    if code not in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        raise OSError(code, os.strerror(code), str(a))
    # Not atomic: a kill between the two renames leaves b under a's staging name.
    aside = a.with_name(a.name + "-aside")
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)


def _link_tree(source: Path, target: Path) -> None:
    """``target`` made a copy of folder ``source`` whose files are hard links
    to source's (a copy where a link cannot be made); leftovers skipped."""
    for folder, subfolders, files in os.walk(source):
        here = target / Path(folder).relative_to(source)
        here.mkdir(exist_ok=True)
        subfolders[:] = [d for d in subfolders if not d.startswith(_STAGING)]
        for name in files:
            if name.startswith(_TEMPORARY):
                continue
            try:
                os.link(Path(folder) / name, here / name)
            except OSError:
                shutil.copy2(Path(folder) / name, here / name)


class ResultFolder:
    """A folder irb_drake may write its files into (module docstring)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._staging: Path | None = None   # where files go during replacing()

    @property
    def _lock(self) -> Path:
        return self.path.parent / f"{_LOCK}{self.path.name}"

    def _lock_owner(self) -> int | None:
        """The pid of another live run that holds this folder, or None."""
        try:
            pid = int(self._lock.read_text().strip() or 0)
        except (OSError, ValueError):
            return None
        # 0 or less: no process's (os.kill(0, 0) would signal this one's group).
        return pid if 0 < pid != os.getpid() and _alive(pid) else None

    def check(self) -> "ResultFolder":
        """Raises if the folder may not be written; creates nothing (a run
        checks before it computes, and writes its set at the end).

        Raises:
            OutputError: the path is a file, or lies under one; it or the
                nearest folder it would be made in may not be written; it is
                a folder that is not empty and holds no marker; or another
                run is writing it.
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
        owner = self._lock_owner()
        if owner is not None:
            raise OutputError(f"{p}: another irb_drake run (pid {owner}) is writing it; "
                              f"wait for it or choose another folder")
        return self

    def claim(self) -> "ResultFolder":
        """:meth:`check`, then the folder's lock taken for the rest of this
        run (released when the process ends, :func:`release_claims`): a
        second run into the folder is refused before either computes.

        Raises:
            OutputError: as :meth:`check`.
        """
        self.check()
        if self._lock not in _CLAIMED:
            missing = [p for p in [self.path.parent, *self.path.parent.parents] if not p.exists()]
            self._take_lock()
            _MADE_FOR_CLAIMS.extend(reversed(missing))
            _CLAIMED.add(self._lock)
        return self

    def _take_lock(self) -> None:
        """The lock file beside the folder, holding this process's pid
        (written whole before it appears: a link of a file that holds it,
        so no run ever reads it empty); a dead run's lock, or an empty one,
        and its staging copies are removed."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        mine = self._lock.with_name(f"{self._lock.name}.{os.getpid()}")
        mine.write_text(f"{os.getpid()}\n")
        try:
            for _ in range(2):
                try:
                    os.link(mine, self._lock)
                except FileExistsError:
                    if self._lock_owner() is not None:
                        self.check()          # raises, naming the owner
                    with contextlib.suppress(OSError):
                        self._lock.unlink()   # a dead run's, or this process's own
                    continue
                break
            else:
                raise OutputError(f"{self.path}: could not take its lock {self._lock}")
        finally:
            with contextlib.suppress(OSError):
                mine.unlink()
        for stale in self.path.parent.glob(f"{_STAGING}{self.path.name}-*"):
            pid = stale.name.rsplit("-", 1)[-1]
            if pid.isdigit() and not _alive(int(pid)):
                shutil.rmtree(stale, ignore_errors=True)

    @contextlib.contextmanager
    def replacing(self):
        """The folder's new set of files: everything written to this folder
        (and its :meth:`sub` folders) inside the ``with`` goes into a staging
        copy, swapped in whole when the block ends; an exception or Ctrl-C
        in the block leaves the folder as it was.

        Raises:
            OutputError: as :meth:`check`.
        """
        self.check()
        claimed = self._lock in _CLAIMED   # then kept to the run's end
        if not claimed:
            self._take_lock()
        staging = self.path.parent / f"{_STAGING}{self.path.name}-{os.getpid()}"
        shutil.rmtree(staging, ignore_errors=True)
        try:
            if self.path.is_dir():
                _link_tree(self.path, staging)
            else:
                staging.mkdir()
            if not (staging / MARKER).is_file():
                _write_synced(staging / MARKER, _MARKER_TEXT)
            self._staging = staging
            yield self
            if self.path.is_dir():
                _exchange(staging, self.path)
            else:
                os.rename(staging, self.path)
            _PUT_IN_PLACE.append(self.path)
        finally:
            self._staging = None
            shutil.rmtree(staging, ignore_errors=True)   # the earlier set, or the unfinished one
            if not claimed:
                with contextlib.suppress(OSError):
                    self._lock.unlink()

    def sub(self, name: str) -> "ResultFolder":
        """A subfolder (e.g. execution/), part of this folder's set."""
        if self._staging is None:
            raise RuntimeError("ResultFolder.sub: only inside replacing()")
        child = ResultFolder(self.path / name)
        child._staging = self._staging / name
        child._staging.mkdir(exist_ok=True)
        if not (child._staging / MARKER).is_file():
            _write_synced(child._staging / MARKER, _MARKER_TEXT)
        return child

    def write_bytes(self, name: str, data: bytes) -> Path:
        return self.write_with(name, lambda path: _write_synced(path, data))

    def write_text(self, name: str, text: str) -> Path:
        return self.write_bytes(name, text.encode())

    def write_with(self, name: str, writer) -> Path:
        """``writer(path)`` writes the file's content to ``path`` (a plot, a table);
        the file then replaces ``name`` in one rename, with the umask's mode
        -- in the staging copy inside :meth:`replacing`, else in the folder
        itself (a single file). Returns where the file ends up."""
        folder = self._staging or self.path
        suffix = Path(name).suffix   # matplotlib picks the format from it
        fd, tmp = tempfile.mkstemp(prefix=_TEMPORARY, suffix=suffix, dir=folder)
        os.close(fd)
        try:
            writer(Path(tmp))
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, folder / name)
            if self._staging is None:
                _PUT_IN_PLACE.append(self.path / name)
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
