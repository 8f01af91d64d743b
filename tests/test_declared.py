"""Units and ranges declared once on the files' fields: every declared range,
broken in a file, is refused in one line naming the field; a field's unit is
its name's, both ways."""

import dataclasses
import math
import typing

import numpy as np
import pytest
import yaml

from irb_drake.formats.settings_files import DEFAULT_EXECUTION_FILE, load_execution
from irb_drake.formats.task_file import DEFAULTS_FILE, TaskData, load_task
from irb_drake.execution.settings import ExecutionData
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.robot.units import file_value, scale_of, si

MINIMAL = {"name": "declared", "path": {"kind": "circle", "radius_mm": 150.0},
           "lap_time_s": {"min_s": 9.0, "max_s": 10.0}}


def _declared(schema, where=()):
    """(path, Range, the field's type) of every field of ``schema`` with a
    declared range, at any depth (not into lists of sections)."""
    hints = typing.get_type_hints(schema)
    for f in dataclasses.fields(schema):
        hint = hints[f.name]
        inner = (next(a for a in typing.get_args(hint) if a is not type(None))
                 if typing.get_origin(hint) is typing.Union else hint)
        if dataclasses.is_dataclass(inner):
            yield from _declared(inner, where + (f.name,))
        elif "range" in f.metadata:
            yield where + (f.name,), f.metadata["range"], inner


def _breaking(values, kind):
    """A value just outside ``values`` (a Range) of a field of type ``kind``."""
    if math.isfinite(values.high):
        bad = values.high + (1 if kind is int or kind == list[int] else abs(values.high) + 1.0)
    elif math.isfinite(values.low):
        bad = values.low - 1 if kind is int else values.low - abs(values.low) - 1.0
    else:
        bad = None   # only finiteness: a number YAML reads as infinite
    if bad is None:
        return float("inf")
    return int(bad) if kind is int else float(bad)


def _in(raw: dict, path: tuple, value) -> dict:
    node = raw
    for key in path[:-1]:
        node = node.setdefault(key, {})
    node[path[-1]] = value
    return raw


TASK_FIELDS = list(_declared(TaskData))
EXECUTION_FIELDS = list(_declared(ExecutionData))


def test_the_files_declare_their_ranges():
    """The schemas do declare (a test of the tests' walk, and a count that a
    field removed from the declarations would change)."""
    assert len(TASK_FIELDS) >= 40 and len(EXECUTION_FIELDS) >= 20
    names = {".".join(p) for p, _, _ in TASK_FIELDS}
    assert {"solver.starts", "collision.tool_radius_mm", "tool.lead_deg",
            "placement.alpha_deg.lower", "limits.jerk_bound_rad_s3"} <= names


@pytest.mark.parametrize("path, values, kind", TASK_FIELDS, ids=lambda x: ".".join(x)
                         if isinstance(x, tuple) else None)
def test_every_declared_range_of_a_task_file_is_kept(tmp_path, path, values, kind):
    bad = _breaking(values, kind)
    defaults = yaml.safe_load(DEFAULTS_FILE.read_text())
    default = defaults
    for key in path:
        default = default.get(key, None) if isinstance(default, dict) else None
    value = [bad] if isinstance(default, list) or typing.get_origin(kind) is list else bad
    raw = _in(yaml.safe_load(yaml.safe_dump(MINIMAL)), path, value)
    if path[0] == "placement":   # a variable's bound: its value and start box follow it
        raw["placement"][path[1]]["free"] = True
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as refused:
        load_task(str(tmp_path / "task.yaml"))
    message = str(refused.value)
    assert "\n" not in message
    assert f": {'.'.join(path)}" in message, message


@pytest.mark.parametrize("path, values, kind", EXECUTION_FIELDS, ids=lambda x: ".".join(x)
                         if isinstance(x, tuple) else None)
def test_every_declared_range_of_the_execution_settings_is_kept(tmp_path, path, values, kind):
    raw = yaml.safe_load(DEFAULT_EXECUTION_FILE.read_text())
    current = raw
    for key in path:
        current = current[key]
    bad = _breaking(values, kind)
    if isinstance(current, list):
        value = [bad] * len(current)
    elif isinstance(current, dict):
        value = {name: bad for name in current}
    else:
        value = bad
    _in(raw, path, value)
    (tmp_path / "execution.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError) as refused:
        load_execution(tmp_path / "execution.yaml")
    message = str(refused.value)
    assert "\n" not in message and f": {'.'.join(path)}" in message, message


def test_a_field_s_unit_is_its_name_s_both_ways():
    """_mm fields are millimetres, _deg degrees, every other SI; si and
    file_value are each other's inverse (hand-checked values)."""
    @dataclasses.dataclass
    class Section:
        radius_mm: float = 150.0
        lead_deg: float = 30.0
        rpy_deg: list = dataclasses.field(default_factory=lambda: [0.0, 90.0, -180.0])
        lap_s: float = 9.5
        speed_rad_s: float = 0.1
    s = Section()
    assert si(s, "radius_mm") == pytest.approx(0.150)
    assert si(s, "lead_deg") == pytest.approx(math.pi / 6)
    assert si(s, "rpy_deg") == pytest.approx([0.0, math.pi / 2, -math.pi])
    assert si(s, "lap_s") == 9.5 and si(s, "speed_rad_s") == 0.1
    assert scale_of("x_c_m") == 1.0 and scale_of("q5_margin_deg") == math.pi / 180
    for name in ("radius_mm", "lead_deg", "rpy_deg", "lap_s"):
        assert file_value(name, si(s, name)) == pytest.approx(getattr(s, name))
    assert file_value("size_mm", np.array([0.8, 0.6])) == pytest.approx([800.0, 600.0])


def test_a_box_turned_a_billion_degrees_is_refused(tmp_path):
    raw = dict(MINIMAL, model="arm6", cell={"boxes": [
        {"name": "table", "size_mm": [800, 600, 40], "centre_mm": [700, 0, -320],
         "rpy_deg": [0, 0, 1e9]}]})
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match=r"cell\.boxes\[0\]\.rpy_deg\[2\]: must be in "
                                          r"\[-360.0, 360.0\], got 1000000000"):
        load_task(str(tmp_path / "task.yaml"))


@pytest.mark.parametrize("path, field", [
    ({"kind": "circle", "radius_mm": 1e-6}, "path.radius_mm"),
    ({"kind": "rounded_polygon", "vertices_mm": [[0, 0], [0.029, 0], [0.029, 0.02]],
      "corner_radius_mm": 0.001}, "path.vertices_mm"),
])
def test_a_path_smaller_than_a_millimetre_is_refused(tmp_path, path, field):
    """A 1e-6 mm circle and a 29 um triangle were planned at 0.000 J: below a
    millimetre across a lap is no bead, refused naming the path's field."""
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(dict(MINIMAL, path=path)))
    with pytest.raises(ConfigError, match=rf"{field}: the path is .* mm across, less than 1 mm"):
        load_task(str(tmp_path / "task.yaml"))
    ok = dict(MINIMAL, path={"kind": "circle", "radius_mm": 1.0})   # 2 mm across: a bead
    (tmp_path / "ok.yaml").write_text(yaml.safe_dump(ok))
    assert load_task(str(tmp_path / "ok.yaml")).path.length() == pytest.approx(2e-3 * math.pi)


def test_ten_thousand_boxes_are_refused_at_once(tmp_path):
    box = {"name": "b", "size_mm": [10, 10, 10], "centre_mm": [900, 0, 0]}
    boxes = [dict(box, name=f"b{k}") for k in range(10_000)]
    (tmp_path / "task.yaml").write_text(yaml.safe_dump(dict(MINIMAL, model="arm6",
                                                            cell={"boxes": boxes})))
    with pytest.raises(ConfigError, match=r"cell\.boxes: 10000 boxes, more than 100"):
        load_task(str(tmp_path / "task.yaml"))
