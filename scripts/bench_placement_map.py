"""Benchmarks placement maps of a task, and prints the figures.

    python scripts/bench_placement_map.py [--task NAME|FILE] [--points N] [--jobs J]
                                          [--x-c A:B:N] [--z-c A:B:N] [--dask]

Plans the task's free optimum, then at its alpha an N x N map (default 41)
over the task's start box of x_c and z_c (or the ranges given): with
constant speed at the optimum's lap time, and with the profile optimised
per cell, on J local processes (default all cores). Prints each map's wall
time, its rate, and the best cell against the free optimum; the region
within 2 % of it. With --dask, the optimised map again on an in-process
Dask LocalCluster of J workers, and whether it equals the local one cell by
cell.
"""

import argparse
import os

import numpy as np

from irb_drake.commands.arguments import (
    add_task_argument,
)
from irb_drake.formats.task_file import load_task
from irb_drake.output.map_report import NEAR_OPTIMUM, near_region
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.optimiser.sweep import Backend, Sweeper
from irb_drake.planning.studies.placement_map import MapProfile, PlacementMap, placement_map


def _range(text: str) -> np.ndarray:
    a, b, n = text.split(":")
    return np.linspace(float(a), float(b), int(n))


def _report(name: str, m: PlacementMap, free_energy: float) -> None:
    cells = len(m.flat())
    best = m.best()
    print(f"{name}: {cells} cells in {m.wall_time:.1f} s ({cells / m.wall_time:.1f} cells/s), "
          f"{sum(c.feasible for c in m.flat())} feasible")
    if best is not None:
        print(f"  best cell x_c {best.x_c:.4f} m, z_c {best.z_c:.4f} m: {best.energy:.3f} J "
              f"({100 * (best.energy / free_energy - 1):+.3f} % against the free optimum)")
    for entry in near_region(m, free_energy):
        if entry["cells"]:
            print(f"  within {100 * NEAR_OPTIMUM:.0f} % of the free optimum: {entry['cells']} "
                  f"cells, x_c {entry['x_c_m'][0]:.3f}-{entry['x_c_m'][1]:.3f} m, z_c "
                  f"{entry['z_c_m'][0]:.3f}-{entry['z_c_m'][1]:.3f} m")


def main() -> None:
    parser = argparse.ArgumentParser(description="Benchmarks placement maps.")
    add_task_argument(parser)
    parser.add_argument("--points", type=int, default=41, help="cells per axis (default 41)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="local processes, and the LocalCluster's workers (default: all "
                             "cores)")
    parser.add_argument("--x-c", type=_range, help="A:B:N (default: the start box, --points)")
    parser.add_argument("--z-c", type=_range, help="A:B:N (default: the start box, --points)")
    parser.add_argument("--dask", action="store_true",
                        help="also on a Dask LocalCluster, compared cell by cell")
    args = parser.parse_args()
    task = load_task(args.task)
    box = {v.name: np.linspace(v.start_lower, v.start_upper, args.points)
           for v in task.placement}
    x_c = args.x_c if args.x_c is not None else box["x_c"]
    z_c = args.z_c if args.z_c is not None else box["z_c"]
    with Sweeper(Backend(args.jobs)) as sweeper:
        free = plan(task, sweeper)
        alpha = np.array([free.placement.alpha])
        print(f"{task.name}: free optimum {free.energy:.4f} J, alpha "
              f"{np.degrees(free.placement.alpha):.2f} deg; maps {len(x_c)} x {len(z_c)} over "
              f"x_c {x_c[0]:.3f}-{x_c[-1]:.3f} m, z_c {z_c[0]:.3f}-{z_c[-1]:.3f} m on "
              f"{sweeper.backend.describe()}")
        constant = placement_map(task, MapProfile.CONSTANT, free.placement, alpha, x_c, z_c,
                                 sweeper, free.lap_time)
        _report(f"constant speed, lap {free.lap_time:.3f} s", constant, free.energy)
        optimised = placement_map(task, MapProfile.OPTIMISED, free.placement, alpha, x_c, z_c,
                                  sweeper)
        _report("profile optimised per cell", optimised, free.energy)
    if args.dask:
        from distributed import LocalCluster  # the cluster extra, only when asked for
        with LocalCluster(n_workers=args.jobs, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            with Sweeper(Backend(scheduler=cluster.scheduler_address)) as sweeper:
                on_dask = placement_map(task, MapProfile.OPTIMISED, free.placement, alpha,
                                        x_c, z_c, sweeper)
        same = (np.array_equal(on_dask.grid("energy"), optimised.grid("energy"), equal_nan=True)
                and [c.reasons for c in on_dask.flat()] == [c.reasons for c in optimised.flat()])
        _report(f"the same on a Dask LocalCluster of {args.jobs} workers", on_dask, free.energy)
        print(f"  equal to the local pool's cell by cell: {'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
