"""One way to run the independent jobs of every sweep -- the multi-start
search's local solves, the rows of a placement map, the points of the
energy-time curve, Monte Carlo samples -- behind ``concurrent.futures``.

Three backends, one :class:`Sweeper`:

* ``jobs`` 1 and no scheduler: in this process, one job after another;
* a local pool of ``jobs`` forked processes (``ProcessPoolExecutor``);
* a Dask distributed cluster (``scheduler`` tcp://HOST:PORT), through the
  client's ``concurrent.futures`` executor; dask is imported only then
  (the optional ``cluster`` extra).

A job is a module-level function and picklable arguments; its result must
not depend on the process that ran it, so a sweep gives the same results,
job by job, on every backend. A worker process that dies (killed, out of
memory) costs only the jobs it had not finished: they are run again, up to
:data:`RETRIES` times each -- on a fresh pool for the local backend (one
dead worker breaks a ``ProcessPoolExecutor``), by resubmission for Dask
(whose scheduler also reschedules a lost worker's tasks by itself).

Workers keep what is costly to build and the same for many jobs (a task's
plants) in robot/cache.py's ``cached``, per process and thread; a forked worker inherits
what the parent cached before the pool started.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import multiprocessing
import signal
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Sequence

RETRIES = 3          # runs of a job after the first, when its worker died
CONNECT_TIMEOUT_S = 10.0


class SweepError(RuntimeError):
    """A job's workers kept dying."""


class BackendError(SweepError):
    """The backend asked for cannot be used: dask missing, or no scheduler answers."""


@dataclasses.dataclass(frozen=True)
class Backend:
    """Where a sweep runs: ``jobs`` local processes, or the Dask cluster
    whose scheduler is at ``scheduler`` (tcp://HOST:PORT; ``jobs`` unused)."""
    jobs: int = 1
    scheduler: str | None = None

    def describe(self) -> str:
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        return "this process" if self.jobs <= 1 else f"{self.jobs} local processes"


#: (jobs done, jobs in all, the result of the job just done)
ProgressCallback = Callable[[int, int, Any], None]


def _ignore_interrupt() -> None:
    """Local workers leave Ctrl-C to the parent, which stops them all."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Sweeper:
    """Runs lists of jobs on a :class:`Backend`; a context manager (the pool
    or the cluster connection is closed on exit)."""

    def __init__(self, backend: Backend = Backend()):
        self.backend = backend
        self._executor: concurrent.futures.Executor | None = None
        self._workers = 0   # the local pool's processes
        self._client = None
        if backend.scheduler is not None:
            if "://" not in backend.scheduler:
                raise BackendError(f"--scheduler {backend.scheduler!r}: not a scheduler's "
                                   f"address (tcp://HOST:PORT)")
            self._client = _connect(backend.scheduler)

    def __enter__(self) -> "Sweeper":
        return self

    def __exit__(self, *exc) -> None:
        self.close(interrupted=exc[0] is not None)

    @property
    def parallel(self) -> bool:
        return self._client is not None or self.backend.jobs > 1

    def _pool(self, jobs: int) -> concurrent.futures.Executor:
        """The executor for a sweep of ``jobs`` jobs: never more local
        processes than jobs (a pool too small for a later, larger sweep is
        replaced)."""
        if self._client is None and self._executor is not None and \
                self._workers < min(self.backend.jobs, jobs):
            self._discard_pool()
        if self._executor is None:
            if self._client is not None:
                # pure=False: a job submitted again is run again, not looked up.
                self._executor = self._client.get_executor(pure=False)
            else:
                self._workers = min(self.backend.jobs, jobs)
                self._executor = concurrent.futures.ProcessPoolExecutor(
                    max_workers=self._workers,
                    mp_context=multiprocessing.get_context("fork"),
                    initializer=_ignore_interrupt)
        return self._executor

    def _discard_pool(self, interrupted: bool = False) -> None:
        executor, self._executor = self._executor, None
        if executor is None:
            return
        if isinstance(executor, concurrent.futures.ProcessPoolExecutor):
            # ProcessPoolExecutor (Python 3.11) cannot stop a running job:
            # on an interrupt its processes are terminated directly.
            processes = list((getattr(executor, "_processes", None) or {}).values())
            executor.shutdown(wait=not interrupted, cancel_futures=True)
            for process in processes if interrupted else ():
                process.terminate()
        else:
            executor.shutdown(wait=not interrupted)

    def close(self, interrupted: bool = False) -> None:
        self._discard_pool(interrupted)
        if self._client is not None:
            self._client.close()
            self._client = None

    def map(self, function: Callable, items: Sequence[tuple],
            progress: ProgressCallback | None = None) -> list:
        """``[function(*item) for item in items]``, in item order, run on
        the backend; ``progress(done, total, result)`` after each job.

        Raises:
            SweepError: a job's worker died more than RETRIES times.
            KeyboardInterrupt: the workers are stopped, nothing returned.
        """
        total = len(items)
        results: list[Any] = [None] * total
        if not self.parallel or total == 0:
            for k, item in enumerate(items):
                results[k] = function(*item)
                if progress:
                    progress(k + 1, total, results[k])
            return results
        attempts = [0] * total
        pending = list(range(total))
        done = 0
        try:
            while pending:
                futures = {self._pool(total).submit(function, *items[k]): k for k in pending}
                pending = []
                for future in concurrent.futures.as_completed(futures):
                    k = futures[future]
                    try:
                        results[k] = future.result()
                    except Exception as e:
                        if not _worker_died(e):
                            raise
                        attempts[k] += 1
                        if attempts[k] > RETRIES:
                            raise SweepError(
                                f"job {k + 1} of {total}: its worker died {attempts[k]} "
                                f"times ({type(e).__name__}: {e})") from None
                        pending.append(k)
                        continue
                    done += 1
                    if progress:
                        progress(done, total, results[k])
                if pending and self._client is None:
                    self._discard_pool()   # a broken pool takes no more jobs
        except BaseException:
            self._discard_pool(interrupted=True)
            raise
        return results


def _worker_died(error: Exception) -> bool:
    """Whether a job failed because its process died, not by its own error."""
    if isinstance(error, BrokenProcessPool):
        return True
    return type(error).__name__ == "KilledWorker"    # distributed.scheduler.KilledWorker


def _connect(address: str):
    """A Dask client of the scheduler at ``address``.

    Raises:
        BackendError: dask[distributed] is not installed, or no scheduler answers.
    """
    try:
        import distributed
    except ImportError:
        raise BackendError("--scheduler needs Dask: pip install 'irb_drake[cluster]'") from None
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, ValueError, TypeError) as e:
        raise BackendError(f"--scheduler {address}: no Dask scheduler answers there "
                         f"({type(e).__name__}: {e})") from None
