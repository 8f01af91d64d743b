"""Plans the energy-optimal placement and velocity profile of a task.

    python scripts/optimize.py [--task NAME|FILE] [--out DIR] [--starts N]
                               [--seed S] [--solver ipopt|snopt] [--jobs J]

Writes DIR/result.yaml, DIR/trajectory.csv and plots (default DIR:
results/<task>/). Exit 0: a feasible plan; 1: no feasible plan (earlier
results are left as they were); 2: bad input.
"""

import argparse
import os
import sys
from pathlib import Path

from irb_drake.output.plan_report import progress_line, summary, write_results
from irb_drake.planning.search import PlanningError, plan
from irb_drake.planning.task import (
    DEFAULT_TASK,
    SOLVERS,
    TaskError,
    load_task,
    with_overrides,
)


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default=DEFAULT_TASK, help="shipped task name or YAML file")
    parser.add_argument("--out", type=Path, help="output directory (default results/<task>)")
    parser.add_argument("--starts", type=positive_int, help="number of random starts")
    parser.add_argument("--seed", type=int, help="seed of the random starts")
    parser.add_argument("--solver", choices=SOLVERS)
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help="parallel processes for the starts (default: all cores)")
    args = parser.parse_args()
    try:
        task = with_overrides(load_task(args.task), starts=args.starts, seed=args.seed,
                              name=args.solver)
        out = args.out or Path("results") / task.name
        result = plan(task, jobs=args.jobs, progress=lambda r, n: print(progress_line(r, n),
                                                                        flush=True))
    except TaskError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except PlanningError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(summary(result))
    if not result.feasible:
        print(f"error: the plan violates a constraint on the dense grid; nothing written "
              f"to {out}", file=sys.stderr)
        return 1
    write_results(result, out)
    print(f"wrote {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
