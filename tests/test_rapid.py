"""The exported RAPID module, parsed by a grammar of the tests' own
(rapid_grammar.py) and checked from its written numbers alone: structure and
declarations, MoveC pairs, moves tangent where a MoveC meets a neighbour,
zones within half of the moves they join, \\T adding up to the lap, a lap
loop without a stop, names of the task's own."""

import math

import numpy as np
import pytest

from irb_drake.execution.motions import HORIZONTAL, SAME_PLANE, horizontal
from irb_drake.formats.settings_files import load_execution
from irb_drake.formats.task_file import load_task
from irb_drake.output.rapid import RapidStyle, move_times, rapid_module, rapid_prefix
from irb_drake.planning.problem.placement import Placement

from conftest import REFERENCE_PLACEMENT
from rapid_grammar import IDENTIFIER, Call, Move, ParseError, While, parse, robtarget_position

PLACEMENTS = {
    "circle_r15": Placement(**REFERENCE_PLACEMENT),
    "rectangle_glue": Placement(alpha=1.04, beta=1.56, x_c=0.665, z_c=0.585),
    "figure_eight": Placement(alpha=0.81, x_c=0.627, z_c=0.49),
}
LAP_TIME = 12.345678
# Positions are written to 1 um: tangents from them agree to about 1e-4 rad.
TANGENT_TOLERANCE = math.radians(0.05)


def _style() -> RapidStyle:
    r = load_execution().rapid
    return RapidStyle.of(r)


@pytest.fixture(scope="module")
def modules():
    """name -> (module text, its parse) of the three shapes, two baselines each."""
    out = {}
    for name, placement in PLACEMENTS.items():
        task = load_task(name)
        text = rapid_module(task.robot, task.path,
                            {SAME_PLANE: placement, HORIZONTAL: horizontal(placement)},
                            _style(), LAP_TIME, rapid_prefix(task.name))
        out[name] = (text, parse(text))
    return out


def _circle(a, m, b):
    """Centre and unit normal of the circle through a, m, b (independent of the package)."""
    ab, am = b - a, m - a
    n = np.cross(am, ab)
    centre = a + (np.cross(n, am) * (ab @ ab) + np.cross(ab, n) * (am @ am)) / (2 * (n @ n))
    return centre, n / np.linalg.norm(n)


def _geometry(module, body):
    """Per move of a lap procedure: (start direction, end direction, length [mm])."""
    out = []
    moves = [s for s in body if isinstance(s, Move)]
    position = robtarget_position
    start = position(module, moves[-1].targets[-1])      # the lap starts where it ends
    for move in moves:
        end = position(module, move.targets[-1])
        if move.instruction == "MoveL":
            d = (end - start) / np.linalg.norm(end - start)
            out.append((d, d, float(np.linalg.norm(end - start))))
        else:
            via = position(module, move.targets[0])
            centre, n = _circle(start, via, end)
            t0, t1 = np.cross(n, start - centre), np.cross(n, end - centre)
            a, b = start - centre, end - centre
            turn = math.atan2(np.cross(a, b) @ n, a @ b) % (2 * math.pi)
            out.append((t0 / np.linalg.norm(t0), t1 / np.linalg.norm(t1),
                        float(np.linalg.norm(a) * turn)))
        start = end
    return moves, out


@pytest.mark.parametrize("name", list(PLACEMENTS))
def test_every_declared_and_used_name_is_there(modules, name):
    _, module = modules[name]
    prefix = rapid_prefix(name)
    assert module.name.startswith(prefix)
    for declared in list(module.declarations) + list(module.procedures):
        assert IDENTIFIER.fullmatch(declared) and len(declared) <= 32, declared
        assert declared == "main" or prefix in declared, declared
    zones = set(load_execution().rapid.zones_mm) | {"fine"}
    for proc, body in module.procedures.items():
        for statement in body + [s for w in body if isinstance(w, While) for s in w.body]:
            if isinstance(statement, Move):
                for target in statement.targets:
                    assert module.declarations[target][1] == "robtarget"
                assert module.declarations[statement.wobj][:2] == ("PERS", "wobjdata")
                assert statement.zone in zones
                assert len(statement.targets) == (2 if statement.instruction == "MoveC" else 1)
            elif isinstance(statement, Call):
                assert statement.name in module.procedures


@pytest.mark.parametrize("name", list(PLACEMENTS))
def test_laps_loop_without_a_stop_and_main_runs_the_first(modules, name):
    _, module = modules[name]
    prefix = rapid_prefix(name)
    for baseline in ("same_plane", "horizontal"):
        run, lap = module.procedures[f"{prefix}_{baseline}"], module.procedures[
            f"{prefix}_{baseline}_lap"]
        assert isinstance(run[0], Move) and run[0].instruction == "MoveJ" and \
            run[0].zone == "fine"
        assert isinstance(run[1], While) and [s.name for s in run[1].body] == [
            f"{prefix}_{baseline}_lap"]
        assert all(isinstance(s, Move) and s.instruction != "MoveJ" and s.zone != "fine"
                   for s in lap)
        # The lap ends at the target the run starts from.
        assert lap[-1].targets[-1] == run[0].targets[0]
    assert [s.name for s in module.procedures["main"]] == [f"{prefix}_same_plane"]


@pytest.mark.parametrize("name", list(PLACEMENTS))
def test_moves_are_tangent_where_an_arc_meets_a_neighbour(modules, name):
    _, module = modules[name]
    body = module.procedures[f"{rapid_prefix(name)}_same_plane_lap"]
    moves, geometry = _geometry(module, body)
    arcs = 0
    for k, move in enumerate(moves):
        following = moves[(k + 1) % len(moves)]
        if "MoveC" not in (move.instruction, following.instruction):
            continue
        arcs += 1
        end_direction, start_direction = geometry[k][1], geometry[(k + 1) % len(moves)][0]
        angle = math.acos(min(1.0, float(end_direction @ start_direction)))
        assert angle < TANGENT_TOLERANCE, (k, math.degrees(angle))
    assert arcs >= (2 if name != "figure_eight" else 0)


@pytest.mark.parametrize("name", list(PLACEMENTS))
def test_times_add_up_to_the_lap_and_zones_fit_their_moves(modules, name):
    _, module = modules[name]
    radius = {name: r for name, r in load_execution().rapid.zones_mm.items()}
    for baseline in ("same_plane", "horizontal"):
        moves, geometry = _geometry(module, module.procedures[
            f"{rapid_prefix(name)}_{baseline}_lap"])
        times = np.array([m.time for m in moves])
        assert abs(times.sum() - LAP_TIME) <= 1e-4 + 1e-9
        lengths = np.array([g[2] for g in geometry])
        # Constant TCP speed: each time is its move's share of the lap.
        assert times == pytest.approx(lengths / lengths.sum() * LAP_TIME, abs=1e-4)
        for k, move in enumerate(moves):
            shorter = min(lengths[k], lengths[(k + 1) % len(lengths)])
            assert radius[move.zone] <= shorter / 2 + 1e-6, (k, move.zone, shorter)


def test_cumulative_rounding_keeps_the_sum():
    """Eleven equal moves of 12.345678 s: each share rounded alone would add
    up to 12.3453 (0.4 ms short); the rounded cumulative times add up to the lap."""
    times = move_times(np.ones(11), LAP_TIME)
    assert round(float(np.sum(np.round(np.full(11, LAP_TIME / 11), 4))), 4) != round(LAP_TIME, 4)
    assert abs(times.sum() - LAP_TIME) <= 0.5e-4
    assert np.all(np.abs(times - LAP_TIME / 11) <= 1e-4)


def test_two_tasks_share_no_name_and_one_can_leave_out_main(modules):
    (_, circle), (_, rectangle) = modules["circle_r15"], modules["rectangle_glue"]
    names = lambda m: set(m.declarations) | set(m.procedures) | {m.name}  # noqa: E731
    assert names(circle) & names(rectangle) == {"main"}
    task = load_task("rectangle_glue")
    text = rapid_module(task.robot, task.path, {SAME_PLANE: PLACEMENTS["rectangle_glue"]},
                        _style(), LAP_TIME, rapid_prefix(task.name), with_main=False)
    assert "main" not in parse(text).procedures


def test_the_grammar_refuses_what_rapid_would():
    with pytest.raises(ParseError, match="line 2"):
        parse("MODULE m\n    MoveC p1, v100, z10, tool0;\nENDMODULE\n")   # MoveC needs two
    with pytest.raises(ParseError, match="longer than 32"):
        parse("MODULE " + "a" * 33 + "\nENDMODULE\n")
    with pytest.raises(ParseError, match="declared twice"):
        parse("MODULE m\n    CONST num x:=1;\n    CONST num x:=2;\nENDMODULE\n")
