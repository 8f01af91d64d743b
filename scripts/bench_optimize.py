"""Benchmarks the planner on a task (default circle_r15) and prints its figures.

    python scripts/bench_optimize.py [--task NAME|FILE] [--repeats K] [--no-baseline]
    python scripts/bench_optimize.py --table [NAME|FILE ...] [--jobs J] [--repeats K]
    python scripts/bench_optimize.py --models [NAME|FILE ...] [--jobs J] [--repeats K]
    python scripts/bench_optimize.py --cells [FILE ...] [--jobs J] [--repeats K]

Prints: one local solve on the search grid (median, from the search's own
screened starts and from 8 seed-style random starts); the whole search
(screening to the verified plan with its true energy); the full default
``scripts/optimize.py`` run, process start and plots included; how one solve
grows with grid points and with Fourier terms; and, side by side, the
seed-style baseline -- SLSQP with forward-difference gradients of a float-only
vectorised evaluation of the same problem, 8 seeded starts -- with the ratio
of its 8-start time to the whole search. The baseline needs scipy
(``pip install -e ".[bench]"``).

With ``--table``: one line per task (default every shipped task, circles
and shapes side by side): the search time with the local solves on
``--jobs`` processes and the full default run's wall time, each the median
of ``--repeats``, and the plan's true energy.

With ``--models``: per task, the plan of the method's three joints
(``model: planning3``) beside that of all six with the task's tool
(``model: arm6``, docs/method.md §6): each search time (median of
``--repeats``) and their ratio, the true energy, the wrist's share of it
and where the optimum puts the task.

With ``--cells``: per six-axis cell whose box binds (default the three of
docs/cells/: a guard over the free optimum's wrist, a post beside its
forearm, a table under its path), the default search against the best of
:data:`CELL_STARTS` starts: each energy and the gap, the default search
time (median of ``--repeats``), the default full run's wall time, the
slowest single start of either search and how many starts solved.
"""

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from irb_drake.commands.arguments import (
    add_task_argument,
    exit_codes,
    positive_int,
)
from irb_drake.formats.task_file import load_task, shipped_tasks
from irb_drake.planning.optimiser.evaluation import Delivered, GridPlants
from irb_drake.planning.optimiser.program import GridProgram
from irb_drake.planning.optimiser.search import PlanningError, plan
from irb_drake.planning.optimiser.sweep import Backend, Sweeper
from irb_drake.planning.problem.arm import ARMS
from irb_drake.planning.problem.task import TaskError, with_overrides
from irb_drake.planning.studies import benchmark as bench

BASELINE_STARTS = 8
CELL_STARTS = 24     # the --cells reference: the best of this many starts
CELLS = Path(__file__).resolve().parent.parent / "docs" / "cells"


def _solve_line(label: str, timings: list) -> str:
    return (f"{label}: median {bench.median(t.wall_time for t in timings):.3f} s over "
            f"{len(timings)} (min {min(t.wall_time for t in timings):.3f}, max "
            f"{max(t.wall_time for t in timings):.3f}); evaluations median "
            f"{bench.median(t.evaluations for t in timings):.0f}, iterations median "
            f"{bench.median(t.iterations or 0 for t in timings):.0f}")


def _full_run(task: str, *options: str) -> float:
    """Wall time of ``scripts/optimize.py --task task`` in a fresh process [s]
    (process start, imports, search, plots and files)."""
    script = Path(__file__).resolve().parent / "optimize.py"
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, str(script), "--task", task, "--out",
                        str(Path(tmp) / "out"), *options], check=True, capture_output=True)
        return time.perf_counter() - start


def _table(tasks: list[str], jobs: int, repeats: int) -> None:
    """Per task, local solves on ``jobs`` processes: the search and full-run
    times, and the delivered plan against its candidates (the README's
    shipped-task table)."""
    loaded = [load_task(name) for name in tasks]   # a bad file fails before any run
    print(f"{'task':22s} {'search [s]':>10s} {'full run [s]':>12s}  {'delivered':>19s}  "
          f"{'as':18s} {'penalised [J]':>13s}  {'best constant speed':>22s}  feasible"
          f"   (median of {repeats}, --jobs {jobs})")
    with Sweeper(Backend(jobs=jobs)) as sweeper:
        for name, task in zip(tasks, loaded):
            plans = [plan(task, sweeper) for _ in range(repeats)]
            walls = [_full_run(name, "--jobs", str(jobs)) for _ in range(repeats)]
            p = plans[0]
            best = p.best_constant_speed
            constant = (f"{best.energy:.3f} J at {best.lap_time:.2f} s" if best
                        else "none keeps every limit")
            penalised = p.candidates.get(Delivered.PENALISED_OPTIMUM, float("nan"))
            print(f"{task.name:22s} {bench.median(q.search_time for q in plans):10.2f} "
                  f"{bench.median(walls):12.2f}  {p.energy:9.3f} J at {p.lap_time:5.2f} s  "
                  f"{p.delivered.value if p.delivered else '-':18s} {penalised:13.3f}  "
                  f"{constant:>22s}  {p.feasible}", flush=True)


def _cells(files: list[str], jobs: int, repeats: int) -> None:
    """Per cell file, the default search against the best of CELL_STARTS starts
    (the module docstring's --cells)."""
    loaded = [load_task(f) for f in files]   # a bad file fails before any run
    print(f"{'cell':22s} {'default [J]':>11s} {'best of ' + str(CELL_STARTS) + ' [J]':>16s} "
          f"{'gap':>7s} {'search [s]':>10s} {'full run [s]':>12s} {'slowest start [s]':>17s}  "
          f"solved   (median of {repeats}, --jobs {jobs})")
    with Sweeper(Backend(jobs=jobs)) as sweeper:
        for name, task in zip(files, loaded):
            plans = [plan(task, sweeper) for _ in range(repeats)]
            best = plan(with_overrides(task, starts=CELL_STARTS), sweeper)
            walls = [_full_run(name, "--jobs", str(jobs)) for _ in range(repeats)]
            p = plans[0]
            slowest = max(r.wall_time for q in plans + [best] for r in q.starts)
            print(f"{task.name:22s} {p.energy:11.3f} {best.energy:16.3f} "
                  f"{100 * (p.energy / best.energy - 1):6.2f}% "
                  f"{bench.median(q.search_time for q in plans):10.2f} "
                  f"{bench.median(walls):12.2f} {slowest:17.2f}  "
                  f"{sum(r.success for r in p.starts)}/{len(p.starts)}, "
                  f"{sum(r.success for r in best.starts)}/{len(best.starts)}"
                  f"{'' if p.feasible and best.feasible else '  INFEASIBLE'}", flush=True)


def _placement_text(p) -> str:
    """alpha, beta, gamma [deg], the centre [m] and the tool's spin [deg]
    of a placement, briefly."""
    return (f"{math.degrees(p.alpha):6.1f} {math.degrees(p.beta):6.1f} "
            f"{math.degrees(p.gamma):6.1f} deg ({p.x_c:.3f}, {p.y_c:.3f}, {p.z_c:.3f}) m, "
            f"spin {math.degrees(p.spin):.1f} deg")


def _models(tasks: list[str], jobs: int, repeats: int) -> None:
    """Per task, its plan with each arm side by side (the README's six-axis
    table: each arm's search time over the first arm's); an arm with no plan
    says why in its row."""
    # Every task with every arm, loaded first: a bad file fails before any run.
    loaded = [[load_task(name, model=arm) for arm in ARMS] for name in tasks]
    print(f"{'task':22s} {'model':9s} {'search [s]':>10s} {'ratio':>6s} {'energy [J]':>11s} "
          f"{'wrist':>6s}  placement (alpha beta gamma, centre)   (median of {repeats}, "
          f"--jobs {jobs})")
    with Sweeper(Backend(jobs=jobs)) as sweeper:
        for cases in loaded:
            first = None
            for case in cases:
                name = case.arm.name
                try:
                    plans = [plan(case, sweeper) for _ in range(repeats)]
                except (TaskError, PlanningError) as e:
                    print(f"{case.name:22s} {name:9s} no plan: {e}", flush=True)
                    continue
                p, search = plans[0], bench.median(q.search_time for q in plans)
                ratio = f"{search / first:6.2f}" if first else " " * 6
                first = first or search
                # The joints past the positioning ones: the wrist.
                wrist = (p.energy_per_joint[case.robot.num_positioning_joints:].sum()
                         / p.energy_per_joint.sum())
                print(f"{case.name:22s} {name:9s} {search:10.2f} {ratio} {p.energy:11.3f} "
                      f"{100 * wrist:5.2f}%  {_placement_text(p.placement)}"
                      f"{'' if p.feasible else '  INFEASIBLE'}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(
        description="Benchmarks the planner on a task and prints its figures.")
    add_task_argument(parser)
    parser.add_argument("--repeats", type=positive_int, default=3,
                        help="runs of the whole search and of the full run (default 3)")
    parser.add_argument("--no-baseline", action="store_true",
                        help="skip the SLSQP baseline (which needs scipy)")
    parser.add_argument("--table", nargs="*", metavar="NAME|FILE",
                        help="only the search and full-run times of these tasks and their "
                             "delivered plans (none named: every shipped task)")
    parser.add_argument("--jobs", type=positive_int, default=2,
                        help="local processes for the local solves of --table, --models and "
                             "--cells (default 2)")
    parser.add_argument("--models", nargs="*", metavar="NAME|FILE",
                        help="only the search times, energies and placements of these tasks "
                             "planned in each model, planning3 and arm6 (none named: every "
                             "shipped task)")
    parser.add_argument("--cells", nargs="*", metavar="FILE",
                        help="only the default search against the best of "
                             f"{CELL_STARTS} starts on these six-axis cells with a binding "
                             "box (none named: the three of docs/cells/)")
    args = parser.parse_args()
    if args.cells is not None:
        with exit_codes(bad_input=(TaskError,), failed=(PlanningError,)):
            _cells(args.cells or sorted(str(f) for f in CELLS.glob("*.yaml")), args.jobs,
                   args.repeats)
        return
    if args.models is not None:
        with exit_codes(bad_input=(TaskError,)):
            _models(args.models or shipped_tasks(), args.jobs, args.repeats)
        return
    if args.table is not None:
        with exit_codes(bad_input=(TaskError,), failed=(PlanningError,)):
            _table(args.table or shipped_tasks(), args.jobs, args.repeats)
        return
    task = load_task(args.task)
    s = task.solver
    print(f"task {task.name}, solver {s.name}, search grid {s.grid_points}, refinement grid "
          f"{s.refine_grid_points}, {s.screen_samples} placements screened, {s.starts} start(s)")

    program = GridProgram(task, GridPlants.for_task(task).search, s.grid_points)
    screened = bench.screened_starts(task, 4)
    print(_solve_line("one local solve, screened starts",
                      [bench.time_local_solve(program, z) for z in screened]))
    seeded = bench.seed_style_starts(program, s.seed, BASELINE_STARTS)
    print(_solve_line("one local solve, seed-style starts",
                      [bench.time_local_solve(program, z) for z in seeded]))

    plans = [plan(task) for _ in range(args.repeats)]
    search = bench.median(p.search_time for p in plans)
    print(f"search time: median {search:.3f} s over {args.repeats} runs (min "
          f"{min(p.search_time for p in plans):.3f}); energy "
          f"{plans[0].energy:.6f} J per lap (true model), feasible {plans[0].feasible}")

    walls = [_full_run(args.task) for _ in range(args.repeats)]
    print(f"full default run: median {bench.median(walls):.2f} s over {args.repeats} "
          f"(min {min(walls):.2f}; process start, imports, search, plots and files)")

    by_points, by_terms = bench.growth(task, screened[0])
    print("growth with grid points (one solve, same start):")
    for n, t in by_points:
        print(f"  {n:4d} points  {t.wall_time:7.3f} s  {t.evaluations:4d} evaluations  "
              f"{1e3 * t.wall_time / max(t.evaluations, 1):6.2f} ms each")
    print("growth with Fourier terms (one solve, same start):")
    for n, t in by_terms:
        print(f"  {n:4d} terms   {t.wall_time:7.3f} s  {t.evaluations:4d} evaluations  "
              f"{1e3 * t.wall_time / max(t.evaluations, 1):6.2f} ms each")

    for k in (1, 6):
        p = plan(with_overrides(task, starts=k))
        print(f"reliability, {k} start(s): energy {p.energy:.6f} J; start costs "
              + ", ".join(f"{r.cost:.6f}" for r in p.starts))

    if args.no_baseline:
        return
    results = [bench.slsqp_solve(program, z) for z in seeded]
    total = sum(t.wall_time for _, t in results)
    checked = [bench.true_energy(task, program, z) for z, t in results if t.success]
    best = min(e for e, _ in checked)
    same = sum(abs(e / plans[0].energy - 1) <= 1e-3 for e, _ in checked)
    dense = sum(ok for _, ok in checked)
    print(f"seed-style baseline (SLSQP, forward differences, float): {BASELINE_STARTS} starts "
          f"in {total:.3f} s ({total / BASELINE_STARTS:.3f} s a start, "
          f"{bench.median(t.evaluations for _, t in results):.0f} evaluations median); "
          f"best true energy {best:.6f} J; {same}/{BASELINE_STARTS} starts within 0.1 % of "
          f"the search's {plans[0].energy:.6f} J; {dense}/{BASELINE_STARTS} feasible on the "
          f"dense grid (it has no refinement)")
    print(f"ratio baseline 8-start time / whole search: {total / search:.2f}")


if __name__ == "__main__":
    main()
