"""Work cycles (issue 33, first part): the cycle file and its one-line
errors, the beads put on the part, and the part's placement for all beads."""

import numpy as np
import pytest
import yaml

from irb_drake.formats.cycle_file import CycleError, cycle_file, load_cycle
from irb_drake.formats.task_file import load_task
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.studies.cycle import Direction, bead_tasks, place_part

DEMO = yaml.safe_load(cycle_file("demo_part").read_text())


def _write(tmp_path, raw: dict):
    path = tmp_path / "cycle.yaml"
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
    assert (cycle.approach, cycle.retract) == (0.05, 0.05)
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
])
def test_a_wrong_cycle_file_is_one_line_naming_the_field(tmp_path, change, named):
    raw = yaml.safe_load(yaml.safe_dump(DEMO))
    change(raw)
    with pytest.raises(CycleError, match=named) as e:
        load_cycle(_write(tmp_path, raw))
    assert "\n" not in str(e.value) and str(tmp_path) in str(e.value)


@pytest.fixture(scope="module")
def demo_part():
    # 20 s on one core (the polish's composite solves, three back-off rounds).
    cycle = load_cycle()
    return cycle, place_part(cycle)


@pytest.mark.slow
def test_the_part_s_placement_serves_every_bead_within_every_limit(demo_part):
    """The demo's part placement: every bead's profile there, re-evaluated
    on its own (the true energy on the report grid, every limit on the
    dense grid), keeps every limit and costs what the study says; the best
    is the least of the feasible candidates and the sum of its beads."""
    cycle, part = demo_part
    best = part.best
    assert best is not None and best.feasible
    for bead, profile, forward, reverse in zip(cycle.beads, best.beads,
                                                bead_tasks(cycle, Direction.FORWARD),
                                                bead_tasks(cycle, Direction.REVERSE)):
        task = forward if profile.direction is Direction.FORWARD else reverse
        again = evaluate_plan(task, best.placement, profile.coefficients)
        assert again.feasible, (bead.name, again.checks)
        assert again.energy == pytest.approx(profile.energy, rel=2e-3)
        assert task.lap_window.contains(again.lap_time, 1e-6)
    assert best.energy == pytest.approx(sum(b.energy for b in best.beads))
    assert all(best.energy <= c.energy for c in part.candidates if c.feasible)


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
