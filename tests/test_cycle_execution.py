"""A cycle's folder executed (issue 33): the planned cycle and the
programmer's run in the Diagram segment by segment (execution/cycle_run.py),
and simulate / compare / export-rapid of a cycle's folder."""

import hashlib

import numpy as np
import pytest
import yaml

from conftest import run_in_process
from irb_drake.formats.cycle_result_file import PLANNED, read_cycle
from irb_drake.robot.typed_yaml import ConfigError

# The tests of the two-bead cycle's folder share one worker (its plan, once).
pytestmark = pytest.mark.xdist_group("two_holes")


def _digests(folder):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.iterdir()) if p.is_file()}


def test_the_folder_reads_back_as_the_cycle_it_planned(two_holes):
    """read_cycle gives the segments cycle.yaml lists: the same energies and
    times, the plan and both programmer's cycles."""
    _, out = two_holes
    record = read_cycle(out)
    raw = yaml.safe_load((out / "cycle.yaml").read_text())
    assert record.plan.name == PLANNED
    assert record.plan.energy == pytest.approx(raw["energy_J"], rel=1e-12)
    assert record.plan.cycle_time == pytest.approx(raw["cycle_time_s"], rel=1e-12)
    assert [b.name for b in record.baselines] == [n for n, b in raw["baselines"].items()
                                                  if b["feasible"]]


def test_the_executed_cycle_spends_what_was_planned_and_tracks_each_segment(two_holes):
    """simulate of the folder: the planned cycle executed by the nominal
    plant spends its planned energy within 2 % in all and 5 % in every
    segment (the model's sum against the simulated plant's meter,
    independent computations) and keeps the TCP within 1.5 mm of the
    planned one; cycle.yaml is left as
    it was, execution/ holds the set."""
    _, out = two_holes
    before = _digests(out)
    done = run_in_process("simulate.py", "--result", out)
    assert done.returncode == 0, done.stderr
    assert _digests(out)["cycle.yaml"] == before["cycle.yaml"]
    record = yaml.safe_load((out / "execution" / "execution.yaml").read_text())
    plan = record["cycles"][PLANNED]
    assert plan["energy_J"] == pytest.approx(plan["planned_energy_J"], rel=0.02)
    assert plan["max_tcp_error_mm"] < 1.5 and not plan["torque_bound_exceeded"]
    # (A segment within 5 %: the 0.3 s approach moves, at their bounds, are
    # where the controller's 12 ms delay shows most, 3.1 % on this cycle.)
    for s in plan["segments"]:
        assert s["energy_J"] == pytest.approx(s["planned_energy_J"], rel=0.05, abs=0.05), s
    assert plan["cycle_time_s"] == pytest.approx(
        yaml.safe_load((out / "cycle.yaml").read_text())["cycle_time_s"], abs=0.005)
    assert {f"log_{n}.csv" for n in record["cycles"]} <= set(
        p.name for p in (out / "execution").iterdir())
    assert (out / "execution" / "tracking.png").stat().st_size > 0


def test_compare_of_a_cycle_folder_breaks_the_executed_saving_down(two_holes):
    """compare of the folder: the saving against each programmer's cycle is
    the difference of the executed energies, its beads' and moves' parts
    adding up to it."""
    _, out = two_holes
    done = run_in_process("compare.py", "--result", out)
    assert done.returncode == 0, done.stderr
    table = yaml.safe_load((out / "comparison.yaml").read_text())
    plan = table["motions"][PLANNED]
    assert set(table["savings"]) == set(table["motions"]) - {PLANNED}
    for name, s in table["savings"].items():
        assert s["executed_J"] == pytest.approx(
            table["motions"][name]["executed_energy_J"] - plan["executed_energy_J"])
        assert s["beads_J"] + s["moves_J"] == pytest.approx(s["executed_J"])
        assert s["executed_J"] > 0
    assert (out / "comparison.png").stat().st_size > 0


@pytest.mark.parametrize("edit, named", [
    (lambda r: r["segments"][0].update(control_points_deg=[[0.0, 1.0]]),
     r"segments: .*control_points_deg must be 3 rows of 10"),
    (lambda r: r["segments"][2].update(coefficients=[1.0]), r"coefficients must be"),
    (lambda r: r["segments"][1].update(duration_s=float("nan")), r"duration_s and energy_J"),
    (lambda r: r.pop("placement"), r"placement: not as irb-drake cycle writes it"),
    (lambda r: r["inputs"]["cycle_file"].update(sha256="0" * 64), r"has changed since"),
])
def test_a_hand_edited_cycle_folder_is_one_line_and_exit_2(two_holes, tmp_path, edit, named):
    """A cycle.yaml edited by hand: each command that reads it says what is
    wrong in one line and exits 2, writing nothing."""
    import re
    import shutil
    _, out = two_holes
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    raw = yaml.safe_load((copy / "cycle.yaml").read_text())
    edit(raw)
    (copy / "cycle.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    before = _digests(copy)
    with pytest.raises(ConfigError, match=named):
        read_cycle(copy)
    for script in ("simulate.py", "compare.py"):
        done = run_in_process(script, "--result", copy)
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert re.search(named, done.stderr)
    assert _digests(copy) == before


def test_a_task_s_option_with_a_cycle_folder_is_refused(two_holes):
    _, out = two_holes
    done = run_in_process("simulate.py", "--result", out, "--laps", "3")
    assert done.returncode == 2 and "--laps: a task's option" in done.stderr
    done = run_in_process("compare.py", "--result", out, "--robustness", "5")
    assert done.returncode == 2 and "--robustness: a task's option" in done.stderr


def test_the_reference_spline_gives_q_q_dot_and_q_ddot_of_the_motion():
    """The Hermite spline the cycle's reference reads returns at its knots
    the motion's q and q_dot, and its derivative's lower rows q_ddot; between
    them a cubic motion exactly."""
    from irb_drake.execution.cycle_run import reference_selection, reference_spline
    from irb_drake.planning.studies.cycle import CycleMotion
    t = np.linspace(0.0, 2.0, 9)
    q = np.column_stack([t ** 3, 2 * t ** 2 - t])
    q_dot = np.column_stack([3 * t ** 2, 4 * t - 1])
    q_ddot = np.column_stack([6 * t, np.full_like(t, 4.0)])
    spline = reference_spline(CycleMotion(t, q, q_dot, q_ddot, np.zeros(len(t), int)))
    x = 0.37
    np.testing.assert_allclose(spline.value(x).ravel(), [x ** 3, 2 * x ** 2 - x, 3 * x ** 2,
                                                         4 * x - 1], atol=1e-12)
    d = spline.EvalDerivative(x, 1).ravel()
    np.testing.assert_allclose(d[2:], [6 * x, 4.0], atol=1e-12)
    stacked = np.concatenate([spline.value(x).ravel(), d])
    np.testing.assert_allclose(reference_selection(2) @ stacked,
                               [x ** 3, 2 * x ** 2 - x, 3 * x ** 2, 4 * x - 1, 6 * x, 4.0],
                               atol=1e-12)


def test_export_rapid_of_a_three_joint_cycle_says_why_not(two_holes):
    """A planning3 cycle plans no wrist angles for its moves: export-rapid
    says so in one line, exit 2, and writes nothing."""
    _, out = two_holes
    before = _digests(out)
    done = run_in_process("export_rapid.py", "--result", out)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "plans no wrist angles" in done.stderr and _digests(out) == before


def _edited(two_holes, tmp_path, edit):
    import shutil
    _, out = two_holes
    copy = tmp_path / "copy"
    # (What other tests may have written beside the plan is not copied.)
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("execution", "comparison.*"))
    raw = yaml.safe_load((copy / "cycle.yaml").read_text())
    edit(raw)
    (copy / "cycle.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    return copy


def _fastest_move(raw):
    """The planned cycle's first move taken in a third of its time."""
    raw["segments"][0]["duration_s"] /= 3


def test_a_cycle_edited_past_the_arm_s_limits_is_refused_unless_allowed(two_holes, tmp_path):
    """The first move of the planned cycle edited to a third of its time
    breaks the joint speed bound: simulate refuses it in one line naming the
    move and the limit (exit 2, nothing written); with --allow-infeasible it
    runs and execution.yaml says what it breaks. A move edited to start off
    where the segment before it ends, or not at rest, is refused too, and a
    bead whose profile runs backwards is no motion even when allowed (one
    line)."""
    copy = _edited(two_holes, tmp_path, _fastest_move)
    before = _digests(copy)
    done = run_in_process("simulate.py", "--result", copy)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "the planned cycle breaks home -> left: joint_speed" in done.stderr
    assert _digests(copy) == before and not (copy / "execution").exists()
    done = run_in_process("simulate.py", "--result", copy, "--allow-infeasible")
    assert done.returncode == 0, done.stderr
    record = yaml.safe_load((copy / "execution" / "execution.yaml").read_text())
    assert record["plan_breaks"][0].startswith("home -> left: joint_speed")

    def jump(raw):
        raw["segments"][0]["control_points_deg"][1][0] += 5.0
    done = run_in_process("compare.py", "--result", _edited(two_holes, tmp_path / "b", jump))
    assert done.returncode == 2 and "home -> left: starts 5 deg from where" in done.stderr
    assert "--allow-infeasible" not in done.stderr          # compare has no such option

    def not_at_rest(raw):               # its second control point off the first
        raw["segments"][0]["control_points_deg"][1][1] += 1.0
    done = run_in_process("simulate.py", "--result",
                          _edited(two_holes, tmp_path / "d", not_at_rest))
    assert done.returncode == 2 and "home -> left: does not start or end at rest" in done.stderr

    def reverse(raw):                   # a bead's profile that runs backwards: no motion
        raw["segments"][2]["coefficients"] = [-a for a in raw["segments"][2]["coefficients"]]
    copy = _edited(two_holes, tmp_path / "c", reverse)
    for allowed in ((), ("--allow-infeasible",)):
        done = run_in_process("simulate.py", "--result", copy, *allowed)
        assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
        assert "stops or reverses" in done.stderr and not (copy / "execution").exists()


def test_a_programmer_s_cycle_edited_past_the_limits_is_not_compared(two_holes, tmp_path):
    """A programmer's cycle in the folder that breaks a limit (its first
    move in a third of its time) is named with it and given no saving."""
    def edit(raw):
        _fastest_move(raw["baselines"]["programmer_same_placement"])
    copy = _edited(two_holes, tmp_path, edit)
    done = run_in_process("compare.py", "--result", copy)
    assert done.returncode == 0, done.stderr
    table = yaml.safe_load((copy / "comparison.yaml").read_text())
    assert "programmer_same_placement" not in table["savings"]
    assert table["not_compared"]["programmer_same_placement"][0].startswith(
        "home -> left: joint_speed")
