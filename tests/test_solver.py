"""The solver layer (planning/optimiser/solver.py): left-out rows, re-solves and the
variable scaling, each against the solve of the whole program."""

import dataclasses

import numpy as np
import pytest

from irb_drake.planning.optimiser.program import GridProgram
from irb_drake.planning.optimiser.solver import curvature_scale, solve, solve_once, violated
from irb_drake.robot.friction import FrictionModel


def _start(task):
    """The search's best screened start for ``task`` (30-point grid)."""
    from irb_drake.planning.studies.benchmark import screened_starts
    return screened_starts(task, 1)[0]



def test_a_solve_without_the_idle_collision_rows_finds_the_whole_programs_optimum(task):
    """circle_r15 from its search start: every pair stays beyond the query
    distance, so the collision rows are left out; the solve ends where the
    solve of the whole program does."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    plants = GridPlants.for_task(task)
    z0 = _start(task)
    program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    assert program.idle_constraints(z0) == {"collision"}
    scale = curvature_scale(program, z0)
    lazy = solve(program, z0, scale=scale)
    whole = solve_once(GridProgram(task, plants.search, task.solver.grid_points,
                                   plants.collision), z0, scale=scale)
    assert lazy.success and whole.success
    assert lazy.z == pytest.approx(whole.z, abs=1e-7)
    assert not violated(program, lazy.z, program.rows_of({"collision"}))


def test_a_collision_the_reduced_solve_runs_into_is_solved_again_with_it(task):
    """A 100 mm tool and a 120 mm clearance: the start is clear of everything
    (collision idle) but the optimum without the collision rows brings the
    tool to 95 mm of the arm; the whole program is then solved from there, to
    the optimum of the whole program, at the clearance."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    tight = dataclasses.replace(task, arm=dataclasses.replace(task.arm, tool_radius=0.1),
                                clearance=0.12)
    plants = GridPlants.for_task(tight)
    z0 = _start(tight)
    program = GridProgram(tight, plants.search, tight.solver.grid_points, plants.collision)
    idle = program.idle_constraints(z0)
    assert idle == {"collision"}
    scale = curvature_scale(program, z0)
    reduced = solve_once(program.without(idle), z0, scale=scale)
    assert violated(program, reduced.z, program.rows_of(idle))
    lazy = solve(program, z0, scale=scale)
    whole = solve_once(GridProgram(tight, plants.search, tight.solver.grid_points,
                                   plants.collision), z0, scale=scale)
    assert lazy.success and not violated(program, lazy.z, program.rows_of(idle))
    clearance = program.laps(lazy.z, (FrictionModel.SMOOTH,))[FrictionModel.SMOOTH].clearance
    assert np.min(clearance) == pytest.approx(0.12, abs=1e-6)
    assert lazy.cost == pytest.approx(whole.cost, rel=1e-8)
    assert lazy.evaluations > reduced.evaluations


def test_a_warm_start_keeps_only_the_rows_near_their_bounds(task):
    """From the search grid's optimum, the refinement's solve with only the
    two-sided rows within a tenth of their range of a bound (and every
    one-sided row) ends where the solve of every row does."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    from irb_drake.planning.optimiser.search import WARM_START_ROWS, solve_start
    plants = GridPlants.for_task(task)
    coarse = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    start = solve_start(coarse, _start(task))
    fine = GridProgram(task, plants.refine, task.solver.refine_grid_points, plants.collision)
    kept = fine.near_rows(start.z, WARM_START_ROWS)
    two_sided = np.isfinite(fine.stacked_bounds().upper - fine.stacked_bounds().lower)
    assert kept[~two_sided].all() and kept[two_sided].sum() < 0.2 * two_sided.sum()
    warm = solve(fine, start.z, scale=start.scale, near=WARM_START_ROWS)
    every = solve_once(GridProgram(task, plants.refine, task.solver.refine_grid_points,
                                   plants.collision), start.z, scale=start.scale)
    assert warm.success and every.success
    assert warm.cost == pytest.approx(every.cost, rel=1e-10)
    assert warm.z == pytest.approx(every.z, abs=1e-6)


def test_rows_left_out_that_end_violated_are_solved_again_with_every_row(task):
    """From the constant-speed start, the acceleration rows are far from
    their bounds but two are active at the optimum: a solve with only the
    near rows ends violating them, and the whole program is solved again
    from there, to the optimum of every row."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    plants = GridPlants.for_task(task)
    z0 = _start(task)
    program = GridProgram(task, plants.search, task.solver.grid_points, plants.collision)
    scale = curvature_scale(program, z0)
    kept = program.near_rows(z0, 0.1)
    acceleration = program.rows_of({"joint_acceleration"})
    assert not kept[acceleration].any()
    left_out = ~kept | program.rows_of(program.idle_constraints(z0))
    reduced = GridProgram(task, plants.search, task.solver.grid_points, plants.collision,
                          program.idle_constraints(z0))
    first = solve_once(reduced, z0, scale=scale,
                       rows=kept[~program.rows_of(program.idle_constraints(z0))])
    assert violated(program, first.z, left_out)
    again = solve(program, z0, scale=scale, near=0.1)
    every = solve_once(GridProgram(task, plants.search, task.solver.grid_points,
                                   plants.collision), z0, scale=scale)
    assert again.success and not violated(program, again.z, np.ones_like(kept))
    assert again.cost == pytest.approx(every.cost, rel=1e-8)
    assert again.evaluations > first.evaluations


def test_the_curvature_scale_is_the_costs_second_difference_through_the_plant(task):
    """The scale's differences in the profile coefficients run along the
    start's joint path fixed once (closed-form torque, no plant call); they
    agree with second differences of the cost of whole laps, each computed
    anew through the IK and the plant."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    program = GridProgram(task, GridPlants.for_task(task).search, task.solver.grid_points)
    z0 = _start(task)

    def cost(z):
        return float(program.objective(program.laps(z)))

    step = 1e-4
    curvature = np.empty(program.nz)
    for i in range(program.nz):
        e = np.zeros(program.nz)
        e[i] = step
        curvature[i] = abs(cost(z0 + e) - 2 * cost(z0) + cost(z0 - e)) / step ** 2
    assert np.all(curvature > 1.0)   # no flat direction: the plain 1 / sqrt applies
    assert curvature_scale(program, z0, step) == pytest.approx(1 / np.sqrt(curvature), rel=1e-3)


def test_a_solve_reads_its_iterations_from_a_log_no_run_can_leave_behind(task, tmp_path,
                                                                        monkeypatch):
    """The solver's log is unlinked before the solver writes it: no log file
    of irb_drake's exists in the temporary folder during the solve (so a
    killed run leaves none), yet the iteration count is read from it, for
    both solvers."""
    import glob
    import tempfile

    from irb_drake.planning.optimiser.evaluation import GridPlants
    from irb_drake.planning.optimiser.program import GridProgram
    from irb_drake.planning.problem.task import SolverName
    # This test's own temporary folder: other workers' solves make theirs too.
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    plants = GridPlants.for_task(task)
    program = GridProgram(task, plants.search, task.solver.grid_points)
    seen = []
    evaluate = program.evaluate

    def watched(z):
        seen.append(len(glob.glob(f"{tmp_path}/irb_drake-solver-*")))
        return evaluate(z)
    program.evaluate = watched
    z0 = _start(task)
    for name in SolverName:
        result = solve_once(program, z0, solver=name)
        assert isinstance(result.iterations, int) and result.iterations > 0, name
    assert seen and max(seen) == 0 and not list(tmp_path.iterdir())


@pytest.mark.parametrize("name", ["snopt", "ipopt"])
def test_ctrl_c_in_the_solver_s_callback_is_ctrl_c_not_a_crashed_start(task, name, monkeypatch):
    """A KeyboardInterrupt raised in the program's evaluation on the solver's
    tenth call (Ctrl-C while SNOPT or IPOPT asks for the cost) comes out of
    the start's solve as a KeyboardInterrupt: Drake turns it into the
    solver's own error or a failed solve, which a start would otherwise
    record as crashed and the run go on."""
    from irb_drake.planning.optimiser.evaluation import GridPlants
    from irb_drake.planning.optimiser.program import GridProgram
    from irb_drake.planning.optimiser.search import solve_start
    from irb_drake.planning.problem.task import SolverName, with_overrides
    chosen = with_overrides(task, name=SolverName(name))
    plants = GridPlants.for_task(chosen)
    program = GridProgram(chosen, plants.search, chosen.solver.grid_points)
    z0 = _start(chosen)
    calls, evaluate = [], GridProgram.evaluate

    def interrupted(self, z):
        calls.append(1)
        if len(calls) == 10:
            raise KeyboardInterrupt
        return evaluate(self, z)
    # On the class: the solve runs on a program derived from this one (without
    # its idle rows).
    monkeypatch.setattr(GridProgram, "evaluate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        solve_start(program, z0)
    assert len(calls) == 10
