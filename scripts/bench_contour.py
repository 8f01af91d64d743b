"""Times a dense measured contour, as a laser scan of an edge gives it: a CSV
of N points (default 100 000) around a 600 x 400 mm rounded loop with 0.02 mm
of noise, read and fitted within 0.2 mm, then planned with the shipped
contour task's settings.

    python scripts/bench_contour.py [--points N] [--no-plan]

Prints the fit's time, its largest deviation from every point, the
process's peak memory, and the plan's time and result.
"""

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from irb_drake.formats.task_file import TASKS_DIR, load_task
from irb_drake.planning.optimiser.search import plan


def _loop(count: int, seed: int = 0) -> np.ndarray:
    """A rounded-rectangle-like loop (a superellipse, 600 x 400 mm) [mm], noisy."""
    theta = np.linspace(0.0, 2 * np.pi, count, endpoint=False)
    c, s = np.cos(theta), np.sin(theta)
    x = 300.0 * np.sign(c) * np.abs(c) ** 0.5
    y = 200.0 * np.sign(s) * np.abs(s) ** 0.5
    rng = np.random.default_rng(seed)
    return np.column_stack([x, y, np.zeros(count)]) + rng.normal(0.0, 0.02, (count, 3)) * [1, 1, 0]


def main() -> int:
    parser = argparse.ArgumentParser(description="Times a dense contour's fit and plan.")
    parser.add_argument("--points", type=int, default=100_000,
                        help="points of the scan (default 100 000)")
    parser.add_argument("--no-plan", action="store_true", help="only read and fit")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        points = _loop(args.points)
        rows = "\n".join(f"{x:.4f},{y:.4f},{z:.4f}" for x, y, z in points)
        first = ",".join(f"{v:.4f}" for v in points[0])
        (folder / "scan.csv").write_text("x,y,z\n" + rows + "\n" + first + "\n")
        raw = yaml.safe_load((TASKS_DIR / "contour_measured.yaml").read_text())
        raw["name"] = "dense_scan"
        raw["path"] = {"kind": "contour_csv", "file": "scan.csv", "tolerance_mm": 0.2}
        (folder / "task.yaml").write_text(yaml.safe_dump(raw))
        start = time.perf_counter()
        task = load_task(str(folder / "task.yaml"))
        read = time.perf_counter() - start
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        record = task.path_record
        print(f"{args.points} points: read and fitted in {read:.2f} s, largest deviation "
              f"{record['fit_deviation_mm']:.4f} mm (tolerance 0.2 mm), loop "
              f"{task.path.length() * 1e3:.1f} mm; peak memory {peak:.0f} MiB")
        if not args.no_plan:
            start = time.perf_counter()
            result = plan(task)
            print(f"planned in {time.perf_counter() - start:.1f} s: "
                  f"{'feasible' if result.feasible else 'NOT feasible'}, "
                  f"{result.energy:.3f} J at {result.lap_time:.3f} s a lap")
    return 0


if __name__ == "__main__":
    sys.exit(main())
