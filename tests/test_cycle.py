"""Work cycles (issue 33, first part): the cycle file and its one-line
errors, the beads put on the part, and the part's placement for all beads."""

import dataclasses
import math
import re

from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from conftest import TWO_HOLES
from irb_drake.formats.cycle_file import CycleError, cycle_file, load_cycle
from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.studies.cycle import Direction, bead_tasks, place_part

DEMO = yaml.safe_load(cycle_file("demo_part").read_text())


def _write(tmp_path, raw: dict, name: str = "cycle.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return str(path)


def test_the_demo_cycle_puts_each_bead_on_the_part_with_one_placement_space():
    """Three beads, one placement space (beta free: the part turns in its
    plane though two beads are circles); each bead's points are its own
    shape's moved by its offset in the part's plane; home in radians."""
    cycle = load_cycle()
    assert [b.name for b in cycle.beads] == ["outer", "hole_left", "hole_right"]
    spaces = {b.task.placement for b in cycle.beads}
    assert len(spaces) == 1 and "beta" in cycle.beads[1].task.free_names
    hole = cycle.bead("hole_left").task.path
    theta = np.linspace(0.0, 2 * np.pi, 7)
    circle = 0.025 * np.stack([np.cos(theta), np.sin(theta), 0 * theta], axis=1)
    np.testing.assert_allclose(hole.local(theta).p, circle + [-0.08, 0.0, 0.0], atol=1e-15)
    assert cycle.home[4] == pytest.approx(np.radians(30.0))
    assert (cycle.approach, cycle.retract, cycle.ramp) == (0.05, 0.05, 0.5)
    assert cycle.window.min == 25.0 and cycle.window.max == 40.0


@pytest.mark.parametrize("change, named", [
    (lambda r: r["beads"][1].update(speed=3), r"beads\[1\]\.speed: not a bead's field"),
    (lambda r: r["beads"][2].update(name="hole_left"),
     r"beads\[2\]\.name: 'hole_left' is the name of beads\[1\] too"),
    (lambda r: r["task"].update(path={"kind": "circle", "radius_mm": 5}),
     r"task\.path: a bead's own field"),
    (lambda r: r.update(home_deg=[0, 0, 0]), r"home_deg: must have 6 entries, got 3"),
    (lambda r: r.update(home_deg=[0, 0, 0, 0, 150, 0]), r"home_deg\[4\]: 150 is outside"),
    (lambda r: r["beads"][0].update(offset_mm=[3000, 0]), r"beads\[0\]\.offset_mm: must be "
                                                          r"within \+-2000 mm"),
    (lambda r: r.update(cycle_time_s={"min_s": 40, "max_s": 20}), r"cycle_time_s"),
    (lambda r: r["beads"][1]["path"].update(radius_mm=-5), r"beads\[1\]\.path\.radius_mm"),
    (lambda r: r["task"].update(model="arm7"), r"task\.model"),
    (lambda r: r.update(beads=[]), r"beads: must list at least one bead"),
    (lambda r: r.update(approach_mm=900), r"approach_mm"),
    (lambda r: r.update(ramp_s=0.0), r"ramp_s"),
    (lambda r: r.update(ramp_s=4.0), r"ramp_s: 4 s is longer than the shortest lap of "
                                     r"beads\[1\] \(hole_left, 3 s\)"),
])
def test_a_wrong_cycle_file_is_one_line_naming_the_field(tmp_path, change, named):
    raw = yaml.safe_load(yaml.safe_dump(DEMO))
    change(raw)
    with pytest.raises(CycleError, match=named) as e:
        load_cycle(_write(tmp_path, raw))
    assert "\n" not in str(e.value) and str(tmp_path) in str(e.value)


def test_a_one_bead_cycle_places_its_part_near_the_free_optimum_of_its_task(tmp_path):
    """A cycle of circle_r15's circle alone: the part's placement from the
    screened candidates (placement held, profile optimised) lands within 2 %
    of the search's free optimum of the same task, and not below it by more
    than the grids' difference."""
    raw = {"name": "one", "home_deg": [0, 0, 0], "cycle_time_s": {"min_s": 9, "max_s": 20},
           "task": {"placement": {"beta_deg": {"free": False}}},
           "beads": [{"name": "circle", "path": {"kind": "circle", "radius_mm": 150.0},
                      "lap_time_s": {"min_s": 9.0, "max_s": 10.0}}]}
    cycle = load_cycle(_write(tmp_path, raw))
    free = plan(load_task("circle_r15"))
    part = place_part(cycle)
    assert part.best is not None
    assert free.energy * (1 - 2e-3) <= part.best.energy <= free.energy * 1.02


# ---------------------------------------------------------------- air moves


@pytest.fixture(scope="module")
def home_move():
    """The demo's move from home to the outer bead's start at a placement
    the part study finds (held here), and that task and placement."""
    from irb_drake.planning.problem.placement import Placement
    from irb_drake.planning.studies.air_moves import plan_path
    from irb_drake.planning.studies.cycle import bead_start
    cycle = load_cycle()
    task = cycle.beads[0].task
    placement = Placement(alpha=0.6216, beta=-1.5724, x_c=0.7006, z_c=0.3872)
    return task, placement, plan_path(task, placement, cycle.home, bead_start(task, placement))


def test_an_air_move_runs_from_rest_to_rest_inside_the_range_and_clear(home_move):
    """The path starts and ends at its configurations at rest; every point
    of it sampled 2000 times (its program held 24) lies inside the joint
    range and keeps the task's clearance from every watched pair."""
    task, placement, move = home_move
    d1 = move.path.MakeDerivative(1)
    np.testing.assert_allclose(move.path.value(0.0).ravel(), move.start, atol=1e-9)
    np.testing.assert_allclose(move.path.value(1.0).ravel(), move.end, atol=1e-9)
    np.testing.assert_allclose(d1.value(0.0).ravel(), 0.0, atol=1e-9)
    np.testing.assert_allclose(d1.value(1.0).ravel(), 0.0, atol=1e-9)
    _, r, _, _ = move.samples(2000)
    lower, upper = task.arm.joint_range(task.robot)
    assert np.all(r >= lower - 1e-9) and np.all(r <= upper + 1e-9)
    assert task.arm.collision(task).clearances(r, placement).min() >= task.clearance - 1e-4
    back = move.reversed()
    np.testing.assert_allclose(back.path.value(0.3).ravel(), move.path.value(0.7).ravel(),
                               atol=1e-12)


def test_a_frictionless_lossless_air_move_spends_its_potential_energy(home_move):
    """With no friction and the regenerative power model at efficiency 1
    (P = sum tau q_dot), a rest-to-rest move's energy is the change of
    potential energy between its ends (the plant's own CalcPotentialEnergy,
    an independent computation), at any duration."""
    import dataclasses

    from irb_drake.planning.problem.energy import PowerModel
    from irb_drake.planning.studies.air_moves import timings
    task, placement, move = home_move
    f = task.robot.friction
    still = dataclasses.replace(f, Fs=0 * f.Fs, Fc=0 * f.Fc, Fv=0 * f.Fv,
                                penalty_torque=0 * f.penalty_torque)
    ideal = dataclasses.replace(task, robot=dataclasses.replace(task.robot, friction=still),
                                power=PowerModel("regenerative", 1.0))
    robot = task.arm.robot(task.robot)
    context = robot.plant.CreateDefaultContext()

    def potential(q):
        robot.plant.SetPositions(context, q)
        return robot.plant.CalcPotentialEnergy(context)
    change = potential(move.end) - potential(move.start)
    assert abs(change) > 1.0
    for t in timings(ideal, placement, move, (1.5, 4.0)):
        assert t.energy == pytest.approx(change, rel=2e-3)


# ------------------------------------------------------- order and time split


def _tables(rng, count: int):
    from irb_drake.planning.studies.cycle_order import MoveTable

    def table():
        durations = np.sort(rng.uniform(0.3, 3.0, 4))
        energies = rng.uniform(2.0, 30.0, 4)
        energies[rng.random(4) < 0.15] = np.nan      # a duration breaking a limit
        return MoveTable(durations, energies)
    return dict(home_to=[table() for _ in range(count)], to_home=[table() for _ in range(count)],
                approach=[table() for _ in range(count)], retract=[table() for _ in range(count)],
                between={(i, j): table() for i in range(count) for j in range(count) if i != j})


def test_the_time_split_is_the_least_energy_choice_that_fits():
    """cycle_order.split against every choice enumerated: the same least
    energy among those whose durations, each rounded up to the time step,
    fit the budget; never over the budget."""
    import itertools

    from irb_drake.planning.studies.cycle_order import TIME_STEP, split, tour_moves
    rng = np.random.default_rng(7)
    for _ in range(5):
        tables = _tables(rng, 2)
        moves = tour_moves((0, 1), **tables)
        budget = 7.0
        got = split(moves, budget)
        best = np.inf
        for choice in itertools.product(range(4), repeat=len(moves)):
            energy = sum(m.energies[d] for m, d in zip(moves, choice))
            steps = sum(math.ceil(m.durations[d] / TIME_STEP - 1e-9)
                        for m, d in zip(moves, choice))
            if np.isfinite(energy) and steps * TIME_STEP <= budget + 1e-9:
                best = min(best, energy)
        if np.isfinite(best):
            assert got.energy == pytest.approx(best) and got.time <= budget
        else:
            assert got is None


def test_the_heuristic_order_on_seven_beads_against_every_order():
    """On random seven-bead cycles the heuristic order (nearest neighbour,
    2-opt and or-opt on the split's energy) is never below the exhaustive
    optimum over 5040 orders (a check of both) and within 5 % of it on
    average (measured on 6 such cycles: 1.0 % on average, 3.0 % at most)."""
    import itertools

    from irb_drake.planning.studies.cycle_order import heuristic_order, split, tour_moves
    rng = np.random.default_rng(3)
    gaps = []
    for _ in range(3):
        tables = _tables(rng, 7)
        cost = {o: split(tour_moves(o, **tables), 30.0) for o in
                itertools.permutations(range(7))}
        best = min(c.energy for c in cost.values() if c is not None)
        mine = cost[heuristic_order(7, tables, 30.0)]
        assert mine is not None and mine.energy >= best - 1e-9
        gaps.append(mine.energy / best - 1)
    assert np.mean(gaps) < 0.05


def test_a_cycle_shorter_than_its_window_waits_at_home_at_no_energy():
    """_segments: the moves and laps of an order with their chosen durations,
    in the order run, and a wait at home making up the window's shortest."""
    from irb_drake.planning.studies.cycle import (
        BeadProfile,
        PartCandidate,
        SegmentKind,
        _segments,
    )
    from irb_drake.planning.studies.cycle_order import MoveTable, Split

    def move(seconds):
        return MoveTable(np.array([seconds, 2 * seconds]), np.array([3.0, 2.0]))
    tables = dict(home_to=[move(1.0), move(1.5)], to_home=[move(1.0), move(2.0)],
                  approach=[move(0.5), move(0.5)], retract=[move(0.5), move(0.5)],
                  between={(0, 1): move(1.2), (1, 0): move(1.3)})
    beads = (BeadProfile("a", Direction.FORWARD, 10.0, 5.0, ()),
             BeadProfile("b", Direction.REVERSE, 12.0, 6.0, ()))
    best = PartCandidate(None, beads)
    chosen = Split((0, 1, 0, 0, 1, 0, 0), 0.0, 0.0)
    # Each bead's lap from rest to rest: its lap time plus a 0.5 s ramp.
    laps = {"a": SimpleNamespace(duration=5.5, energy=10.1),
            "b": SimpleNamespace(duration=6.5, energy=12.1)}
    out = _segments((1, 0), chosen, ["a", "b"], best, laps, tables, 30.0)
    assert [s.name for s in out] == ["home -> b", "b approach", "b", "b retract", "b -> a",
                                     "a approach", "a", "a retract", "a -> home",
                                     "wait at home"]
    durations = [1.5, 1.0, 6.5, 0.5, 1.3, 1.0, 5.5, 0.5, 1.0]
    assert [s.duration for s in out[:-1]] == pytest.approx(durations)
    assert [s.energy for s in out if s.kind is SegmentKind.BEAD] == [12.1, 10.1]
    assert [s.profile for s in out if s.kind is SegmentKind.BEAD] == [beads[1], beads[0]]
    assert out[-1].kind is SegmentKind.WAIT and out[-1].energy == 0.0
    assert sum(s.duration for s in out) == pytest.approx(30.0)
    assert len(_segments((1, 0), chosen, ["a", "b"], best, laps, tables, 10.0)) == 9


# ------------------------------------------------------------- the cycle


@pytest.mark.slow
def test_the_demo_cycle_plans_within_every_limit_and_its_window(tmp_path):
    """plan_cycle on the demo (25-35 s on one core). The part study's best
    is the least of its feasible candidates; at the placement the cycle runs
    at (of least energy in all among those tried) every bead's profile,
    re-evaluated on its own (the true energy on the report grid, every limit
    on the dense grid), keeps every limit and costs what the study says.
    The cycle: every segment with a finite energy, the beads once each,
    inside the window, the order's energy at most the user's order's."""
    from irb_drake.planning.studies.cycle import SegmentKind, plan_cycle
    cycle = load_cycle()
    plan = plan_cycle(cycle)
    part, chosen = plan.part, plan.chosen
    assert part.best is not None and part.best.feasible
    assert all(part.best.energy <= c.energy for c in part.candidates if c.feasible)
    assert chosen.feasible and chosen in (part.best, *part.candidates)
    for bead, profile, forward, reverse in zip(cycle.beads, chosen.beads,
                                                bead_tasks(cycle, Direction.FORWARD),
                                                bead_tasks(cycle, Direction.REVERSE)):
        task = forward if profile.direction is Direction.FORWARD else reverse
        again = evaluate_plan(task, chosen.placement, profile.coefficients)
        assert again.feasible, (bead.name, again.checks)
        assert again.energy == pytest.approx(profile.energy, rel=2e-3)
        assert task.lap_window.contains(again.lap_time, 1e-6)
    beads = [s for s in plan.segments if s.kind is SegmentKind.BEAD]
    assert sorted(s.name for s in beads) == sorted(b.name for b in cycle.beads)
    # Each bead from rest to rest lasts its lap and one ramp, and its ramps
    # (at lower speed) change its energy by little.
    for s in beads:
        assert s.duration == pytest.approx(s.profile.lap_time + cycle.ramp, abs=1e-3)
        assert s.energy == pytest.approx(s.profile.energy, rel=5e-3)
    assert all(np.isfinite(s.energy) and s.duration > 0 for s in plan.segments)
    assert cycle.window.min - 1e-9 <= plan.cycle_time <= cycle.window.max + 1e-9
    assert plan.energy <= plan.user_energy + 1e-9
    assert plan.segments[0].name.startswith("home") and plan.segments[-1].name.endswith("home")
    # The estimate that ranks the placements (straight joint lines for the moves).
    from irb_drake.planning.studies.cycle import estimated_energy
    assert estimated_energy(cycle, chosen) == pytest.approx(plan.user_energy, rel=0.03)
    found = _check_baselines(cycle, plan)
    _check_rapid(cycle, plan, found, tmp_path)


def _check_baselines(cycle, plan):
    """The programmer's cycle of the demo at the plan's placement and at a
    flat one: both motions the arm can make, to the plan's cycle time; each
    bead's segment the constant-speed lap at the plan's lap time (its energy
    by evaluate_plan of the one-term profile, an independent evaluation);
    the plan spends less than the programmer at its own placement; the
    saving's parts add up to the whole."""
    from irb_drake.planning.studies.cycle import SegmentKind
    from irb_drake.planning.studies.cycle_baseline import (
        FLAT_PLACEMENT,
        SAME_PLACEMENT,
        baselines,
        savings,
    )
    found = baselines(cycle, plan)
    same, flat = found[SAME_PLACEMENT], found[FLAT_PLACEMENT]
    assert same.feasible and flat.feasible
    assert same.placement == plan.chosen.placement
    assert flat.placement.alpha == 0.0 and flat.placement.gamma == 0.0
    for b in (same, flat):
        assert b.cycle_time == pytest.approx(plan.cycle_time)
    laps = {p.name: p.lap_time for p in plan.chosen.beads}
    for s in same.segments:
        if s.kind is SegmentKind.BEAD:
            task = cycle.bead(s.name).task
            lap = evaluate_plan(task, same.placement, task.profile.constant(laps[s.name]))
            assert s.profile.energy == pytest.approx(lap.energy, rel=1e-9)
            assert s.energy == pytest.approx(lap.energy, rel=5e-3)
            assert s.duration == pytest.approx(laps[s.name] + cycle.ramp, abs=1e-3)
    assert plan.energy < same.energy < flat.energy
    saved = savings(plan, found)
    assert saved["bead_profiles_J"] + saved["moves_J"] + saved["order_J"] == pytest.approx(
        saved["against_programmer_same_placement_J"])
    assert saved["placement_J"] + saved["against_programmer_same_placement_J"] == pytest.approx(
        saved["against_programmer_flat_placement_J"])
    assert saved["against_programmer_same_placement_J"] == pytest.approx(same.energy
                                                                         - plan.energy)
    return found


def _check_rapid(cycle, plan, found, tmp_path):
    """export-rapid of the demo's folder: one module the RAPID grammar reads
    (tests/rapid_grammar.py), its cycle procedure home first, then every
    segment in the plan's order; each move's joint targets on its planned
    path with \\T adding up to its duration, their chords within the
    settings' joint tolerance of it, the last where the next segment
    starts (the bead's start, by the planner's own IK); each bead's
    procedure a lap in its lap time from its start (the path's start in the
    part's frame, the work object the part's placement) back to it at a fine
    point; the joint table the planned motion every controller sample."""
    from rapid_grammar import Call, Move, parse

    from irb_drake.output.cycle_report import write_cycle
    from irb_drake.output.files import ResultFolder
    from irb_drake.formats.settings_files import load_execution
    from irb_drake.output.rapid import move_targets
    from irb_drake.planning.studies.air_moves import AirPath
    from irb_drake.planning.studies.cycle import SegmentKind, bead_start, run_task
    from conftest import run_in_process
    out = tmp_path / "demo"
    write_cycle(cycle, plan, found, ResultFolder(out).claim())
    done = run_in_process("export_rapid.py", "--result", out)
    assert done.returncode == 0, done.stderr
    module = parse((out / "cycle.mod").read_text())
    tolerance = np.radians(load_execution().rapid.joint_chord_tolerance_deg)
    n = len(cycle.home)
    steps = module.procedures["demo_part_cycle"]
    assert isinstance(steps[0], Move) and steps[0].targets == ["demo_part_home"]
    np.testing.assert_allclose(module.declarations["demo_part_home"][2][0],
                               np.degrees(cycle.home), atol=1e-4)
    wobj = module.declarations["wobj_demo_part"][2]
    placement = plan.chosen.placement
    np.testing.assert_allclose(wobj[3][0], np.asarray(placement.centre(), float) * 1e3,
                               atol=1e-3)
    rest, calls = list(steps[1:]), []
    for k, s in enumerate(plan.segments):
        if s.kind is SegmentKind.BEAD:
            call = rest.pop(0)
            assert isinstance(call, Call)
            calls.append(s.name)
            task = run_task(cycle.bead(s.name).task, s.profile.direction)
            lap = module.procedures[call.name]
            assert sum(m.time for m in lap) == pytest.approx(s.profile.lap_time, abs=1e-3)
            assert lap[-1].zone == "fine" and lap[-1].wobj == "wobj_demo_part"
            first = module.declarations[lap[-1].targets[-1]][2][0]    # the lap ends at its start
            np.testing.assert_allclose(first, task.path.local(np.zeros(1)).p[0] * 1e3,
                                       atol=1e-3)
        elif s.points is not None:
            path = AirPath.of(s.points).path
            count = move_targets(path, tolerance)
            moves = [rest.pop(0) for _ in range(count)]
            assert sum(m.time for m in moves) == pytest.approx(s.duration, abs=1e-3)
            assert moves[-1].zone == "fine" and all(m.zone != "fine" for m in moves[:-1])
            for j, m in enumerate(moves, start=1):
                joints = module.declarations[m.targets[0]][2][0]
                np.testing.assert_allclose(joints, np.degrees(path.value(j / count).ravel()),
                                           atol=1e-4)
            # The chords between the targets stay within the tolerance of the path.
            x = np.linspace(0.0, 1.0, 3001)
            knots = np.linspace(0.0, 1.0, count + 1)
            at = np.array([path.value(v).ravel() for v in knots])
            planned = np.array([path.value(v).ravel() for v in x])
            chords = np.column_stack([np.interp(x, knots, at[:, j]) for j in range(n)])
            assert np.max(np.abs(chords - planned)) <= 1.01 * tolerance
            following = plan.segments[k + 1] if k + 1 < len(plan.segments) else None
            if following is not None and following.kind is SegmentKind.BEAD:
                task = run_task(cycle.bead(following.name).task, following.profile.direction)
                np.testing.assert_allclose(joints, np.degrees(bead_start(task, placement)),
                                           atol=1e-3)
    assert calls == list(plan.order) and all(not isinstance(r, Move) for r in rest)
    table = np.loadtxt(out / "cycle_joint_table.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[0, 1:1 + n], np.degrees(cycle.home), atol=1e-9)
    np.testing.assert_allclose(table[:, 1:1 + n], np.degrees(table[:, 1 + n:1 + 2 * n]))
    assert table[-1, 0] == pytest.approx(plan.cycle_time, abs=1e-6)


def test_movej_is_the_straight_joint_line_from_rest_to_rest():
    from irb_drake.planning.studies.air_moves import AirPath
    start = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.4])
    end = np.array([0.6, 0.1, -0.2, 0.3, 0.2, 0.4])
    move = AirPath.line(start, end)
    s, r, dr, _ = move.samples(200)
    along = (r - start) @ (end - start) / np.dot(end - start, end - start)
    np.testing.assert_allclose(r, start + along[:, None] * (end - start), atol=1e-12)
    assert np.all(np.diff(along) >= -1e-12) and along[0] == pytest.approx(0.0, abs=1e-12)
    assert along[-1] == pytest.approx(1.0)
    np.testing.assert_allclose(dr[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(move.samples(200)[3][[0, -1]], 0.0, atol=1e-9)


# ---------------------------------------------------------------- the command

@pytest.mark.xdist_group("two_holes")   # with tests/test_cycle_execution.py: one plan
def test_the_cycle_command_writes_its_set_and_refuses_what_it_cannot_plan(two_holes, tmp_path):
    """irb-drake cycle on a two-bead planning3 cycle (conftest.two_holes):
    exit 0, cycle.yaml's energy the sum of its segments, inside the window,
    each bead once, the waterfall and the recording beside it. A window too
    short for the moves: exit 1, one line naming cycle_time_s, the earlier
    set untouched. A wrong field: exit 2, one line, nothing written."""
    import shutil

    from conftest import run_in_process
    _, planned = two_holes
    out = tmp_path / "out"
    shutil.copytree(planned, out, ignore=shutil.ignore_patterns("execution", "comparison.*"))
    assert "set_animation" in (out / "animation.html").read_text()
    record = yaml.safe_load((out / "cycle.yaml").read_text())
    # Each move's path in the file: it starts where the one before it ended
    # (a bead starts and ends at its start point), at home first and last.
    paths = [np.radians(s["control_points_deg"]) for s in record["segments"]
             if "control_points_deg" in s]
    np.testing.assert_allclose(paths[0][:, 0], np.radians(TWO_HOLES["home_deg"]), atol=1e-7)
    np.testing.assert_allclose(paths[-1][:, -1], np.radians(TWO_HOLES["home_deg"]), atol=1e-7)
    for before, after in zip(paths, paths[1:]):
        np.testing.assert_allclose(after[:, 0], before[:, -1], atol=1e-7)
    assert record["feasible"] and sorted(record["order"]) == ["left", "right"]
    assert record["energy_J"] == pytest.approx(sum(s["energy_J"] for s in record["segments"]))
    assert 5.0 <= record["cycle_time_s"] <= 30.0 + 1e-9
    assert record["cycle_time_s"] == pytest.approx(sum(s["duration_s"]
                                                       for s in record["segments"]))
    assert record["energy_J"] <= record["user_order"]["energy_J"] + 1e-9
    assert set(record["baselines"]) == {"programmer_same_placement", "programmer_flat_placement"}
    assert [s["name"] for s in record["segments"] if s["kind"] == "bead"] == record["order"]
    assert record["segments"][-1]["name"].endswith("-> home")
    assert (out / "waterfall.png").stat().st_size > 0
    # The same cycle file with a window too short: its folder (the copy now
    # the plan of that file) is left as it was.
    short = _write(tmp_path, dict(TWO_HOLES, cycle_time_s={"min_s": 5.0, "max_s": 12.5}))
    (out / "cycle.yaml").write_text(yaml.safe_dump(dict(record, cycle_file=short),
                                                   sort_keys=False))
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    done = run_in_process("cycle.py", "--cycle", short, "--out", out, "--jobs", "1")
    assert done.returncode == 1 and done.stderr.count("\n") == 1
    assert "cycle_time_s" in done.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # Another cycle file's folder, or a task's plan: refused before any work.
    other = dict(TWO_HOLES, name="other")
    done = run_in_process("cycle.py", "--cycle", _write(tmp_path, other, "other.yaml"), "--out",
                          out)
    assert done.returncode == 2 and "holds the plan of" in done.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    from irb_drake.output.files import MARKER
    task_folder = tmp_path / "task"
    task_folder.mkdir()
    (task_folder / MARKER).write_text("")
    (task_folder / "result.yaml").write_text("a plan")
    done = run_in_process("cycle.py", "--cycle", _write(tmp_path, TWO_HOLES), "--out", task_folder)
    assert done.returncode == 2 and "holds a task's plan" in done.stderr
    assert (task_folder / "result.yaml").read_text() == "a plan"
    wrong = dict(TWO_HOLES, beads=[dict(TWO_HOLES["beads"][0], speed=1)])
    done = run_in_process("cycle.py", "--cycle", _write(tmp_path, wrong), "--out",
                          tmp_path / "none")
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "beads[0].speed" in done.stderr and not (tmp_path / "none").exists()


@pytest.mark.parametrize("change, named", [
    # Beads 3 m apart: more than the arm reaches across.
    (lambda r: (r["beads"][0].update(offset_mm=[-1500.0, 0.0]),
                r["beads"][1].update(offset_mm=[1500.0, 0.0])),
     r"beads: no placement of the 120 screened reaches every bead at once"),
    # A post through the part wherever the start box puts it, six axes.
    (lambda r: (r["task"].update(model="arm6", cell={"boxes": [
        {"name": "post", "size_mm": [100, 100, 2000], "centre_mm": [700, 0, 0]}]}),
        r.update(home_deg=[0, 0, 0, 0, 30, 0])),
     r"no placement of the part tried lets every bead keep every limit \(left: collision; "
     r"right: collision\)"),
])
def test_a_cycle_no_placement_serves_is_one_line_and_exit_1(tmp_path, change, named):
    from conftest import run_in_process
    raw = yaml.safe_load(yaml.safe_dump(TWO_HOLES))
    change(raw)
    done = run_in_process("cycle.py", "--cycle", _write(tmp_path, raw), "--out",
                          tmp_path / "out", "--jobs", "1")
    assert done.returncode == 1 and done.stderr.count("\n") == 1, done.stderr
    assert re.search(named, done.stderr) and not (tmp_path / "out").exists()


@pytest.mark.xdist_group("two_holes")
def test_the_cycle_s_motion_runs_home_to_home_through_every_segment(two_holes):
    """cycle_motion of the two-bead cycle (its plan read back from its
    folder, conftest.two_holes): from home back home in the plan's
    cycle time, every step as the joint speed bounds allow (no jump between
    segments), at rest where each segment starts (rest to rest: the beads
    too), its speeds and accelerations those of its positions (central
    differences inside each segment), and during each bead the TCP (the
    arm's forward kinematics) on that bead's path at the part's placement,
    starting at its start."""
    from irb_drake.formats.cycle_result_file import read_cycle
    from irb_drake.planning.studies.cycle import SegmentKind, cycle_motion
    record = read_cycle(two_holes[1])
    cycle, plan, placement = record.cycle, record.plan, record.plan.placement
    step = 0.01
    motion = cycle_motion(cycle, placement, plan.segments, step)
    t, q = motion.t, motion.q
    firsts = np.flatnonzero(np.diff(motion.segment, prepend=-1))
    np.testing.assert_allclose(motion.q_dot[firsts], 0.0, atol=1e-9)
    np.testing.assert_allclose(motion.q_dot[-1], 0.0, atol=1e-9)
    # (Every 2 ms: the central differences' error falls as the step squared,
    # 4e-3 rad/s on the short approach moves at 10 ms.)
    fine = cycle_motion(cycle, placement, plan.segments, 0.002)
    k = np.flatnonzero(fine.segment[:-2] == fine.segment[2:]) + 1
    dt = (fine.t[k + 1] - fine.t[k - 1])[:, None]
    np.testing.assert_allclose((fine.q[k + 1] - fine.q[k - 1]) / dt, fine.q_dot[k], atol=3e-4)
    # (q_ddot by the trapezoid rule: the cubic moves' jerk jumps at knots.)
    for segment in np.unique(fine.segment):
        inside = fine.segment == segment
        v, a = fine.q_dot[inside], fine.q_ddot[inside]
        steps = 0.5 * (a[1:] + a[:-1]) * np.diff(fine.t[inside])[:, None]
        np.testing.assert_allclose(v[0] + np.cumsum(steps, axis=0), v[1:], atol=3e-4)
    np.testing.assert_allclose(q[0], cycle.home, atol=1e-9)
    np.testing.assert_allclose(q[-1], cycle.home, atol=1e-9)
    assert t[-1] == pytest.approx(plan.cycle_time) and np.all(np.diff(t) > 0)
    speed = cycle.beads[0].task.robot.speed_bounds(q.shape[1])
    assert np.all(np.abs(np.diff(q, axis=0)) <= 1.01 * speed * np.diff(t)[:, None] + 1e-9)
    start = 0.0
    for s in plan.segments:
        if s.kind is SegmentKind.BEAD:
            task = cycle.bead(s.name).task
            if s.profile.direction is Direction.REVERSE:
                task = dataclasses.replace(task, path=task.path.reversed())
            inside = (t >= start - 1e-12) & (t < start + s.duration)
            theta = np.linspace(0.0, 2 * np.pi, 4001)
            curve = task.path.tcp(theta, placement).p
            tcp = task.arm.path(task, theta[:1]).tcp_position(q[inside])
            gap = np.min(np.linalg.norm(tcp[:, None, :] - curve[None, :, :], axis=2), axis=1)
            assert gap.max() < 1e-4, (s.name, gap.max())
            np.testing.assert_allclose(tcp[0], curve[0], atol=1e-9)
        start += s.duration


def test_every_bead_of_the_demo_keeps_clear_of_the_whole_part():
    """The six-axis cell's workpiece of each demo bead is the whole part: the
    plate under the holes is the one under the outer bead (the part's
    outline, 300 x 200 mm, and the margin), not the hole's own 50 mm square;
    the hole's own would leave the rest of the part out of the collision
    model of its lap and of the moves."""
    from irb_drake.planning.problem.cell import _plate_box
    cycle = load_cycle()
    outer, left, right = (b.task for b in cycle.beads)
    margin = outer.arm.cell.workpiece_margin
    size, centre = _plate_box(outer)
    np.testing.assert_allclose(size[:2], [0.3 + 2 * margin, 0.2 + 2 * margin], atol=1e-6)
    for hole in (left, right):
        np.testing.assert_allclose(_plate_box(hole)[0], size)
        np.testing.assert_allclose(_plate_box(hole)[1], centre, atol=1e-12)
        alone = dataclasses.replace(hole, arm=dataclasses.replace(
            hole.arm, cell=dataclasses.replace(hole.arm.cell, part_bounds=None)))
        np.testing.assert_allclose(_plate_box(alone)[0][:2], 0.05 + 2 * margin, atol=1e-6)


def test_a_move_re_planned_with_the_model_s_energy_keeps_its_limits_and_spends_less(home_move):
    """refine of the demo's first move at twice its shortest time: at rest
    and without acceleration at both ends, inside the joint range and the
    clearance on 2000 points, within the speed and torque bounds, and its
    true energy below the kinematic path's -- that energy (air_moves.timings)
    against an independent sum of |tau q_dot| with the full plant's inverse
    dynamics at 2000 points."""
    from irb_drake.planning.studies.air_moves import least_duration, refine, timings
    from irb_drake.robot.dynamics import Dynamics
    from irb_drake.robot.friction import FrictionModel
    task, placement, move = home_move
    duration = 2.0 * least_duration(task, move)
    new = refine(task, placement, move, duration)
    assert new is not move
    s, r, dr, ddr = new.samples(2000)
    np.testing.assert_allclose(r[[0, -1]], [move.start, move.end], atol=1e-12)
    np.testing.assert_allclose(dr[[0, -1]], 0.0, atol=1e-9)
    np.testing.assert_allclose(ddr[[0, -1]], 0.0, atol=1e-6)
    lower, upper = task.arm.joint_range(task.robot)
    assert np.all(r >= lower - 1e-12) and np.all(r <= upper + 1e-12)
    assert task.arm.collision(task).clearances(r, placement).min() >= task.clearance - 1e-4
    before, after = (timings(task, placement, m, [duration])[0] for m in (move, new))
    assert after.feasible(task.clearance) and after.energy < before.energy
    dynamics = Dynamics(task.arm.robot(task.robot))
    v, a = dr / duration, ddr / duration ** 2
    tau = np.array([dynamics.inverse_dynamics(q, w, x, FrictionModel.EXACT)
                    for q, w, x in zip(r, v, a)])
    p = np.abs(tau * v).sum(axis=1)
    energy = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(s * duration)))
    assert after.energy == pytest.approx(energy, rel=5e-3)


def test_a_movej_through_zones_passes_near_its_points_without_stopping():
    """AirPath.through: at rest without acceleration at its ends, and within
    a sixth of the control step before each point between (the clamped
    uniform cubic basis: the curve at a knot is (c_(i-1) + 4 c_i + c_(i+1))
    / 6), where it does not stop."""
    from irb_drake.planning.studies.air_moves import AirPath
    rng = np.random.default_rng(3)
    for count in (1, 2):
        points = list(rng.uniform(-1.0, 1.0, (count + 2, 6)))
        move = AirPath.through(points)
        s, r, dr, ddr = move.samples(4001)
        np.testing.assert_allclose(r[[0, -1]], [points[0], points[-1]], atol=1e-12)
        np.testing.assert_allclose(dr[[0, -1]], 0.0, atol=1e-9)
        np.testing.assert_allclose(ddr[[0, -1]], 0.0, atol=1e-6)
        c = move.points()
        for v in points[1:-1]:
            i = next(k for k in range(c.shape[1]) if np.allclose(c[:, k], v))  # its first copy
            gap = np.min(np.linalg.norm(r - v, axis=1))
            assert gap <= np.linalg.norm(c[:, i - 1] - v) / 6 + 1e-3
            nearest = np.argmin(np.linalg.norm(r - v, axis=1))
            assert np.linalg.norm(dr[nearest]) > 0.1        # it flies through


def test_a_programmer_s_cycle_that_spends_less_is_delivered_instead():
    """cycle_baseline.delivered: the planned cycle, unless the programmer's
    at its placement is one the arm can make and spends less; then that one,
    marked, its beads the order (never worse than what a programmer writes)."""
    from irb_drake.planning.problem.placement import Placement
    from irb_drake.planning.studies.cycle import CyclePlan, Segment, SegmentKind
    from irb_drake.planning.studies.cycle_baseline import (
        FLAT_PLACEMENT,
        SAME_PLACEMENT,
        CycleBaseline,
        delivered,
    )
    planned = (Segment(SegmentKind.AIR, "home -> b", 1.0, 20.0),
               Segment(SegmentKind.BEAD, "b", 5.0, 10.0),
               Segment(SegmentKind.AIR, "b -> home", 1.0, 20.0))
    plan = CyclePlan(None, None, ("b",), planned, planned, 0.0)
    flat = CycleBaseline(FLAT_PLACEMENT, None, (), ("none",))
    for energy, breaks, expected in ((15.0, (), True), (60.0, (), False),
                                     (15.0, ("a: collision",), False)):
        moves = (Segment(SegmentKind.AIR, "home -> b", 1.0, energy),
                 Segment(SegmentKind.BEAD, "b", 5.0, 10.0),
                 Segment(SegmentKind.AIR, "b -> home", 1.0, energy))
        same = CycleBaseline(SAME_PLACEMENT, Placement(), moves, breaks)
        out = delivered(plan, {SAME_PLACEMENT: same, FLAT_PLACEMENT: flat})
        assert (out.delivered == SAME_PLACEMENT) is expected
        assert out.energy == (40.0 if expected else 50.0)
        assert out.energy <= plan.energy and out.order == ("b",)
