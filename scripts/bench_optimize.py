"""Benchmarks the planner on a task (default circle_r15) and prints:
the median wall time of one local solve (search grid), the full default run
(the search in parallel, refinement, dense check, true-energy evaluation),
the number of distinct cost/constraint evaluations, and the energy reached.

    python scripts/bench_optimize.py [--task NAME|FILE] [--solves K] [--jobs J]
"""

import argparse
import os
import statistics
import time

from irb_drake.planning.search import make_problem, plan, solve_local, start_points
from irb_drake.planning.task import DEFAULT_TASK, load_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=DEFAULT_TASK)
    parser.add_argument("--solves", type=int, default=7, help="local solves to time")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    task = load_task(args.task)
    problem = make_problem(task)
    local = [solve_local(problem, z0, i)
             for i, z0 in enumerate(start_points(problem, task.solver.seed, args.solves))]
    print(f"task {task.name}, solver {task.solver.name}, search grid {task.solver.grid_points}")
    print(f"one local solve:   median {statistics.median(r.wall_time for r in local):.3f} s "
          f"over {len(local)} starts (min {min(r.wall_time for r in local):.3f}, "
          f"max {max(r.wall_time for r in local):.3f})")
    print(f"  evaluations:     median {statistics.median(r.evaluations for r in local):.0f} "
          f"per solve; iterations median "
          f"{statistics.median(r.iterations or 0 for r in local):.0f}")
    start = time.perf_counter()
    result = plan(task, jobs=args.jobs)
    wall = time.perf_counter() - start
    evaluations = sum(r.evaluations for r in result.starts + result.refinements)
    print(f"full default run:  {wall:.2f} s with {args.jobs} jobs "
          f"({len(result.starts)} starts + {len(result.refinements)} refinement round(s))")
    print(f"  evaluations:     {evaluations} in all (one evaluation = cost and every "
          f"constraint with gradients at one point)")
    print(f"energy reached:    {result.energy:.3f} J per lap (true model), lap "
          f"{result.lap_time:.3f} s; constant speed at the same placement "
          f"{result.energy_constant_speed:.3f} J; feasible on dense grid: {result.feasible}")


if __name__ == "__main__":
    main()
