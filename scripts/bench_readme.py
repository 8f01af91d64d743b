"""Measures the README's quick-start figures: the wall time of
``python scripts/optimize.py`` (planning circle_r15 into a scratch folder) and
of the test suite (``python -m pytest``), with the machine they ran on.

    python scripts/bench_readme.py [--runs N] [--suite-runs M] [--fast-suite]

Prints each run's time and the median, the cores and the load average
before and after (a loaded machine runs slower: the README says which it
measured). ``--suite-runs 0`` leaves the suite out; ``--fast-suite`` times
``pytest -m "not slow"`` (the tests a developer runs locally) instead of the
whole suite CI runs.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _timed(command: list[str], cwd: Path) -> float:
    """The wall time [s] of ``command``; exits if it fails."""
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        last = (done.stdout.strip() or done.stderr.strip()).splitlines()[-1:]
        sys.exit(f"error: {' '.join(command)} failed ({done.returncode}) after {wall:.1f} s: "
                 f"{' '.join(last)}")
    return wall


def _report(label: str, times: list[float]) -> None:
    runs = ", ".join(f"{t:.1f}" for t in times)
    print(f"{label}: median {statistics.median(times):.1f} s over {len(times)} run(s) ({runs})")


def main() -> int:
    parser = argparse.ArgumentParser(description="Times the README's quick-start commands.")
    parser.add_argument("--runs", type=int, default=3, help="optimize.py runs (default 3)")
    parser.add_argument("--suite-runs", type=int, default=1,
                        help="test-suite runs (default 1; 0: none)")
    parser.add_argument("--fast-suite", action="store_true",
                        help='time pytest -m "not slow" instead of the whole suite')
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} "
          f"(1 min) before")
    with tempfile.TemporaryDirectory() as scratch:
        times = [_timed([sys.executable, "scripts/optimize.py", "--out",
                         str(Path(scratch) / f"plan{k}")], ROOT) for k in range(args.runs)]
    _report("python scripts/optimize.py", times)
    if args.suite_runs > 0:
        command = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"]
        if args.fast_suite:
            command += ["-m", "not slow"]
        suite = [_timed(command, ROOT) for _ in range(args.suite_runs)]
        _report(" ".join(["python -m pytest"] + command[6:]), suite)
    print(f"load average {os.getloadavg()[0]:.2f} (1 min) after")
    return 0


if __name__ == "__main__":
    sys.exit(main())
