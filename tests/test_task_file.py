"""Short task files: a name, a path and a lap window; every other field from
the shipped defaults (formats/task_defaults.yaml), a section giving only
what it changes."""

import dataclasses
import typing

import numpy as np
import pytest
import yaml

from irb_drake.formats.result_file import task_record
from irb_drake.formats.task_file import DEFAULTS_FILE, TASKS_DIR, TaskData, load_task
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.problem.task import TaskError

MINIMAL = """name: my_circle
path: {kind: circle, radius_mm: 150.0}
lap_time_s: {min_s: 9.0, max_s: 10.0}
"""


def _write(tmp_path, text: str, name: str = "task.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _missing(schema, raw, where="") -> list[str]:
    """The fields of ``schema`` that ``raw`` leaves out, at any depth (an
    Optional one, whose absence means none, aside)."""
    out = []
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        key = f"{where}{f.name}"
        optional = type(None) in typing.get_args(hints[f.name])
        if f.name not in raw and not optional:
            out.append(key)
        elif dataclasses.is_dataclass(hints[f.name]) and isinstance(raw[f.name], dict):
            out += _missing(hints[f.name], raw[f.name], key + ".")
    return out


def test_the_defaults_file_gives_every_field_but_a_tasks_own():
    """Nothing a task leaves out comes from a placeholder in the code."""
    raw = yaml.safe_load(DEFAULTS_FILE.read_text())
    assert sorted(_missing(TaskData, raw)) == sorted(TaskData.REQUIRED)


def test_a_minimal_task_is_the_full_file_it_stands_for(tmp_path):
    """The three-line file and the file that writes out every default load to
    the same task: the same record (every setting) and the same placement
    space, start boxes included (the circle's in-plane turn fixed)."""
    full = yaml.safe_load(DEFAULTS_FILE.read_text()) | yaml.safe_load(MINIMAL)
    full["placement"]["beta_deg"]["free"] = False
    short = load_task(str(_write(tmp_path, MINIMAL)))
    written = load_task(str(_write(tmp_path, yaml.safe_dump(full), "full.yaml")))
    assert task_record(short) == task_record(written)
    assert short.placement == written.placement
    assert [v.name for v in short.placement if v.free] == ["alpha", "x_c", "z_c"]
    shape = load_task(str(_write(tmp_path, MINIMAL.replace(
        "{kind: circle, radius_mm: 150.0}", "{kind: spline, waypoints_mm: [[150, 0], [0, 100], "
        "[-150, 0], [0, -100]]}"), "shape.yaml")))
    assert [v.name for v in shape.placement if v.free] == ["alpha", "beta", "x_c", "z_c"]


def test_a_partial_section_keeps_the_defaults_it_leaves_out(tmp_path):
    task = load_task(str(_write(tmp_path, MINIMAL + "placement: {alpha_deg: {free: false, "
                                "value: 30}}\nsolver: {starts: 2}\n")))
    alpha = task.placement["alpha"]
    assert not alpha.free and alpha.value == pytest.approx(np.radians(30))
    assert (alpha.lower, alpha.upper) == pytest.approx((0.0, np.radians(90)))
    defaults = load_task(str(_write(tmp_path, MINIMAL, "plain.yaml")))
    assert task.solver == dataclasses.replace(defaults.solver, starts=2)
    assert [v for v in task.placement if v.name != "alpha"] == \
        [v for v in defaults.placement if v.name != "alpha"]


@pytest.mark.parametrize("text, named", [
    (MINIMAL + "solver: {stars: 2}\n", "solver.stars: unknown field"),
    (MINIMAL.replace("lap_time_s: {min_s: 9.0, max_s: 10.0}\n", ""), "lap_time_s: missing field"),
    (MINIMAL.replace(", max_s: 10.0", ""), "lap_time_s.max_s: missing field"),
    (MINIMAL.replace("kind: circle, ", ""), "path.kind: missing field"),
    (MINIMAL.replace("name: my_circle\n", ""), "name: missing field"),
    (MINIMAL + "power: {true_energy_smoothing_W: null}\n",
     "power.true_energy_smoothing_W: expected a number"),
])
def test_what_a_short_file_may_not_leave_out_or_add(tmp_path, text, named):
    with pytest.raises(TaskError) as refused:
        load_task(str(_write(tmp_path, text)))
    assert named in str(refused.value) and "\n" not in str(refused.value)


def test_an_arm_reads_its_own_sections_and_refuses_another_arm_s(tmp_path):
    """planning3 holds no tool and has no cell: a planning3 task whose cell
    or tool section says anything but the defaults is refused in one line
    naming the section and the arm that reads it (and a missing tool file
    is no error of a task that loads no tool); with model arm6 the same
    sections are read; a file giving the defaults' sections as they are
    loads with either arm."""
    box = "cell: {boxes: [{name: t, size_mm: [100, 100, 100], centre_mm: [900, 0, 0]}]}\n"
    for section in (box, "tool: {file: absent.yaml}\n", "tool: {lead_deg: 10}\n"):
        with pytest.raises(TaskError) as refused:
            load_task(str(_write(tmp_path, MINIMAL + section)))
        name = section.split(":")[0]
        assert f"{name}: read by model arm6 only, and this task is model planning3" in str(
            refused.value) and "\n" not in str(refused.value)
    boxed = load_task(str(_write(tmp_path, MINIMAL + "model: arm6\n" + box)))
    assert [b.name for b in boxed.arm.cell.boxes] == ["t"]
    assert boxed.arm.cell.boxes[0].X_world.translation() == pytest.approx([0.9, 0.0, 0.0])
    defaults = yaml.safe_load(DEFAULTS_FILE.read_text())
    sections = yaml.safe_dump({"tool": defaults["tool"], "cell": defaults["cell"]})
    for model in ("planning3", "arm6"):
        loaded = load_task(str(_write(tmp_path, MINIMAL + f"model: {model}\n" + sections)))
        assert loaded.arm.name == model


def test_every_shipped_task_is_short():
    """The shipped tasks give what is theirs: no field equal to its default."""
    defaults = yaml.safe_load(DEFAULTS_FILE.read_text())

    def same(raw, base, where=""):
        for key, value in raw.items():
            if isinstance(value, dict) and isinstance(base.get(key), dict):
                yield from same(value, base[key], f"{where}{key}.")
            elif key in base and base[key] == value:
                yield where + key
    for path in TASKS_DIR.glob("*.yaml"):
        assert list(same(yaml.safe_load(path.read_text()), defaults)) == [], path.name


@pytest.mark.slow
def test_a_d_shape_of_our_own_plans_with_the_defaults(tmp_path):
    """A D of seven vertices (350 x 250 mm, 35 mm corners, its curved side's
    corners gentle), written as three lines, plans feasibly with every
    default, and the delivered plan spends no more true energy than the best
    constant-speed lap at its placement."""
    text = """name: d_shape
path:
  kind: rounded_polygon
  corner_radius_mm: 35.0
  vertices_mm: [[-175, -125], [87.5, -108.3], [151.6, -62.5], [175, 0], [151.6, 62.5],
                [87.5, 108.3], [-175, 125]]
lap_time_s: {min_s: 16.0, max_s: 18.0}
"""
    result = plan(load_task(str(_write(tmp_path, text))))
    assert result.feasible
    assert result.energy <= result.best_constant_speed.energy + 1e-9


STAR = """name: star
path: {kind: rounded_polygon, corner_radius_mm: 15.0,
       vertices_mm: [[150, 0], [46, 34], [46, 143], [-18, 56], [-121, 88], [-57, 0],
                     [-121, -88], [-18, -56], [46, -143], [46, -34]]}
lap_time_s: {min_s: 14.0, max_s: 16.0}
solver: {starts: 1}
"""


@pytest.mark.slow
def test_a_shape_the_five_cosines_cannot_plan_is_planned_with_a_spline_profile(tmp_path):
    """A ten-pointed star with 15 mm corners: the five-cosine profile cannot
    slow down at each of its corners (joint acceleration over its bound on
    the dense grid), so optimize says so in one line and plans it again with
    the 24-knot spline profile: feasible, its result recording the spline,
    and no dearer than the best constant-speed lap at its placement."""
    from conftest import run_in_process
    out = tmp_path / "out"
    done = run_in_process("optimize.py", "--task", _write(tmp_path, STAR), "--out", out,
                          "--jobs", 1)
    assert done.returncode == 0, done.stdout + done.stderr
    (line,) = [x for x in done.stdout.splitlines() if x.startswith("profile")]
    assert "joint_acceleration" in line and "24-knot spline" in line
    result = yaml.safe_load((out / "result.yaml").read_text())
    assert result["feasible"] is True
    assert result["task_as_loaded"]["profile"] == {"kind": "spline", "order": 24}
    assert len(result["coefficients"]) == 24
    best = result["best_constant_speed"]
    assert best is None or result["energy_J"] <= best["energy_J"]


def test_the_free_form_knots_are_none_or_a_spline_s_order(tmp_path):
    """solver.free_form_knots: 0 turns the replanning of a too-smooth Fourier
    plan off; 3 knots are no spline profile (it needs 4): one line naming
    the field."""
    head = STAR.replace("solver: {starts: 1}\n", "")
    off = load_task(str(_write(tmp_path, head + "solver: {free_form_knots: 0}\n")))
    assert off.solver.free_form_knots == 0
    with pytest.raises(TaskError, match=r"solver\.free_form_knots: 0 \(never\) or .* >= 4"):
        load_task(str(_write(tmp_path, head + "solver: {free_form_knots: 3}\n")))


def test_the_record_gives_back_every_field_a_task_file_sets(tmp_path):
    """A task setting a value other than the default in every section it can
    (an arm6 task with its tool and cell, a current placement): each field it
    gives is in task_as_loaded with its value, in the file's units -- the
    record is the loaded data written back, not a list of fields that a new
    one could miss; a planning3 task records no tool or cell."""
    given = {
        "name": "recorded", "description": "every section",
        "path": {"kind": "circle", "radius_mm": 120.0},
        "lap_time_s": {"min_s": 8.0, "max_s": 11.0},
        "model": "arm6", "objective": "energy", "optimiser_friction": "penalised",
        "profile": {"kind": "spline", "order": 12},
        "power": {"model": "regenerative", "regenerative_efficiency": 0.7, "smoothing_W": 0.2,
                  "true_energy_smoothing_W": 0.002},
        "placement": {"alpha_deg": {"free": False, "value": 20.0, "lower": -10.0,
                                    "upper": 80.0, "start_lower": 0.0, "start_upper": 60.0}},
        "current_placement": {"alpha_deg": 10.0, "beta_deg": 5.0, "gamma_deg": 0.0,
                              "x_c_m": 0.7, "y_c_m": 0.05, "z_c_m": 0.3, "spin_deg": 0.0},
        "limits": {"min_path_speed_rad_s": 0.2, "jerk_bound_rad_s3": [40.0, 30.0, 50.0],
                   "reach_min_m": 0.3, "reach_max_m": 1.0, "elbow": "elbow_up"},
        "collision": {"tool_radius_mm": 25.0, "clearance_mm": 12.0},
        "tool": {"lead_deg": 7.5, "q5_margin_deg": 8.0, "wrist_flip": True},
        "cell": {"workpiece_margin_mm": 15.0, "workpiece_thickness_mm": 6.0,
                 "boxes": [{"name": "table", "size_mm": [800.0, 600.0, 40.0],
                            "centre_mm": [900.0, 0.0, -320.0], "rpy_deg": [0.0, 0.0, 30.0]}]},
        "solver": {"starts": 2, "seed": 7, "grid_points": 40, "refine_grid_points": 70},
    }
    record = task_record(load_task(str(_write(tmp_path, yaml.safe_dump(given)))))

    def contains(recorded, written, where):
        if isinstance(written, dict):
            for key, value in written.items():
                assert key in recorded, f"{where}.{key}"
                contains(recorded[key], value, f"{where}.{key}")
        elif isinstance(written, list) and written and isinstance(written[0], dict):
            for k, (r, w) in enumerate(zip(recorded, written)):
                contains(r, w, f"{where}[{k}]")
        else:
            assert recorded == pytest.approx(written), where

    for section, value in given.items():
        contains(record[section], value, section)
    assert record["tool"]["file"].endswith("glue_gun_1_5kg.yaml")   # resolved, as loaded
    flat = load_task(str(_write(tmp_path, MINIMAL, "flat.yaml")))
    assert "tool" not in task_record(flat) and "cell" not in task_record(flat)
