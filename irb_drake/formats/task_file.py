"""The task file: schema, checks, units, and its reading into a
:class:`~irb_drake.planning.problem.task.Task` (SI).

The shipped tasks (irb_drake/planning/tasks/*.yaml) are the reference cases of
docs/method.md §4.4; :func:`load_task` takes a shipped name or a file path.
A task file gives its name, path and lap window, and any other field it
wants otherwise than DEFAULTS_FILE (task_defaults.yaml) says. The ``path`` section is read by its
kind's :class:`PathReader` (millimetres and a contour's CSV file here, SI
points past it).
"""

import copy
import dataclasses
import functools
import math
import re
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot
from irb_drake.formats.tool_file import load_tool
from irb_drake.planning.problem.arm import ARMS, DEFAULT_ARM
from irb_drake.planning.problem.energy import POWER_MODELS, PowerModel
from irb_drake.planning.problem.paths import BEND_SAMPLES, Circle, Contour
from irb_drake.planning.problem.paths import Path as TcpPath
from irb_drake.planning.problem.paths import PathError, RoundedPolygon, Spline
from irb_drake.planning.problem.placement import (
    COORDINATES,
    PlacementSpace,
    PlacementVariable,
    placement_from_record,
)
from irb_drake.planning.problem.profiles import Profile, ProfileKind, periodic_grid
from irb_drake.planning.problem.task import (
    SPLINE_POINTS_PER_KNOT,
    LapWindow,
    Objective,
    OptimiserFriction,
    SolverName,
    SolverSettings,
    Task,
    TaskError,
    least_spline_points,
    order_problem,
)
from irb_drake.robot.cell_collision import WORKPIECE
from irb_drake.robot.collision import QUERY_DISTANCE
from irb_drake.robot.data import MODELS_DIR, RobotModel
from irb_drake.robot.kinematics import BRANCHES
from irb_drake.robot.tool import Tool
from irb_drake.robot.typed_yaml import (
    NON_NEGATIVE,
    POSITIVE,
    Checker,
    ConfigError,
    Range,
    declared,
    file_digest,
    load_checked,
    load_typed,
    read_csv_rows,
)
from irb_drake.robot.units import MM, file_value, scale_of, si

TASKS_DIR = Path(__file__).resolve().parents[1] / "planning" / "tasks"
#: every field a task file may leave out, and its value then
DEFAULTS_FILE = Path(__file__).resolve().parent / "task_defaults.yaml"
# The tool section's ranges: a tool axis leaning 60 deg or more off the
# normal no longer works the surface, and a q5 margin of 90 deg or more
# leaves the wrist no room (q5 itself stays within +-115 deg).
MAX_LEAD_DEG = 60.0
MAX_Q5_MARGIN_DEG = 90.0
DEFAULT_TASK = "circle_r15"

SOLVERS = tuple(s.value for s in SolverName)
OBJECTIVES = tuple(o.value for o in Objective)
OPTIMISER_FRICTIONS = tuple(f.value for f in OptimiserFriction)
PROFILE_KINDS = tuple(k.value for k in ProfileKind)
#: a task's name names its results folder: a plain identifier
TASK_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
# The most points a path section may list, so that a careless file is refused
# at once rather than computed for minutes (measured on 2 cores: the polygon's
# crossing check is O(n^2), 0.17 s at 200 vertices; the spline's system 0.6 s
# at 1000 waypoints). Longer point lists are contours (contour_csv).
MAX_VERTICES = 200
MAX_WAYPOINTS = 1000
# The smallest a path may be across [m]: below a millimetre a lap is no bead
# (the arm repeats to 0.02 mm), and the planner makes nothing of it (a 1e-6 mm
# circle "planned" at 0.000 J).
MIN_PATH_SIZE = 1e-3
# The most fixed boxes a cell may have: each is a signed-distance pair with
# every link and the tool at every grid point (10 000 took 6 GB and minutes).
MAX_BOXES = 100
# The refinement grid's bend weight: at most this many times denser at the
# tightest bend than the mean curvature asks (Path.bend_grid); beyond, the
# straights are left with too few points to see their own peaks.
MAX_BEND_WEIGHT = 10.0
# An optimality tolerance above this is no optimum (1e300 "plans" 53.7 J
# against the 52.2 J one).
MAX_SOLVER_TOLERANCE = 1e-2


# ---------------------------------------------------------------- path section


def _points(field: str, values, dims: tuple, most: int | None = None) -> np.ndarray:
    """A list of points [mm] as an (n, 3) array [m] (2-D points get z = 0),
    at most ``most`` of them."""
    if most is not None and len(values) > most:
        raise PathError(field, f"{len(values)} points, more than {most} (for more, give the "
                        f"points as a contour_csv)")
    rows = []
    for i, v in enumerate(values):
        if len(v) not in dims:
            raise PathError(f"{field}[{i}]", f"needs {' or '.join(map(str, dims))} "
                            f"coordinates, got {len(v)}")
        if not np.all(np.isfinite(v)):
            raise PathError(f"{field}[{i}]", f"must be finite, got {list(v)}")
        rows.append(list(v) + [0.0] * (3 - len(v)))
    return np.array(rows, float).reshape(-1, 3) * MM


def read_contour(file: Path, tolerance: float) -> np.ndarray:
    """The loop of a contour CSV (rows x, y, z [mm]; '#' comment lines and a
    header before the data allowed) in metres, its closing row (within
    ``tolerance`` [m] of the first) dropped."""
    try:
        lines = read_csv_rows(file)
    except ConfigError as e:
        raise PathError("file", str(e)) from None
    rows = []
    for number, row in enumerate(lines, start=1):
        if not row or all(not cell.strip() for cell in row) or row[0].lstrip().startswith("#"):
            continue
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            if rows:
                raise PathError("file", f"{file}: row {number} is not three numbers: "
                                f"{','.join(row)[:80]}") from None
            continue   # a header
        if len(values) != 3 or not np.all(np.isfinite(values)):
            raise PathError("file", f"{file}: row {number} must be three finite numbers "
                            f"x, y, z [mm], got {','.join(row)[:80]}")
        rows.append(values)
    if len(rows) < 4:
        raise PathError("file", f"{file}: needs at least 3 points and the closing row, "
                        f"got {len(rows)} rows")
    gap = np.linalg.norm(np.subtract(rows[-1], rows[0])) * MM
    if gap > tolerance:
        raise PathError("file", f"{file}: the loop does not close: the last row is "
                        f"{gap / MM:.3f} mm from the first (tolerance {tolerance / MM:g} mm)")
    return _points("file", rows[:-1], (3,))


@dataclasses.dataclass(frozen=True)
class PathReader:
    """One path kind in a task file: its ``fields`` (name -> type); ``read``
    (fields as the file gives them, the task file's folder) -> the SI path;
    ``parameters``: the path's constructor argument -> the field it comes
    from (for errors); ``derived``: what the record adds to the fields (a
    contour's fit)."""
    fields: dict
    read: Callable[[dict, Path], TcpPath]
    parameters: dict
    derived: Callable[[TcpPath], dict] = lambda path: {}


def _read_contour(fields: dict, folder: Path) -> Contour:
    tolerance = fields["tolerance_mm"] * scale_of("tolerance_mm")
    if not (np.isfinite(tolerance) and tolerance > 0):
        raise PathError("tolerance_mm", f"must be > 0, got {fields['tolerance_mm']}")
    file = Path(fields["file"])
    return Contour(read_contour(file if file.is_absolute() else folder / file, tolerance),
                   tolerance)


#: path.kind -> its reader; a new kind is its class in planning/problem/paths.py and one entry here
PATH_READERS = {
    Circle.kind: PathReader({"radius_mm": float},
                            lambda f, folder: Circle(f["radius_mm"] * scale_of("radius_mm")),
                            {"radius": "radius_mm"}),
    RoundedPolygon.kind: PathReader(
        {"vertices_mm": list[list[float]], "corner_radius_mm": float},
        lambda f, folder: RoundedPolygon(
            _points("vertices_mm", f["vertices_mm"], (2,), MAX_VERTICES),
            f["corner_radius_mm"] * scale_of("corner_radius_mm")),
        {"vertices": "vertices_mm", "corner_radius": "corner_radius_mm"}),
    Spline.kind: PathReader({"waypoints_mm": list[list[float]]},
                            lambda f, folder: Spline(_points("waypoints_mm", f["waypoints_mm"],
                                                             (2, 3), MAX_WAYPOINTS)),
                            {"waypoints": "waypoints_mm"}),
    Contour.kind: PathReader({"file": str, "tolerance_mm": float}, _read_contour,
                             {"points": "file", "tolerance": "tolerance_mm"},
                             lambda path: {"points": len(path.points),
                                           "fit_deviation_mm": file_value("fit_deviation_mm",
                                                                          path.fit_deviation)}),
}


def read_path(kind: str, fields: dict, folder: Path) -> tuple[TcpPath, dict]:
    """The path of a task's ``path`` section and its record (the kind, its
    fields as given and what the kind derives): ``fields`` as the file gives
    them (mm; every one of the kind's fields, no other), ``folder`` the task
    file's.

    Raises:
        PathError: naming the field.
    """
    if kind not in PATH_READERS:
        raise PathError("kind", f"must be one of {tuple(PATH_READERS)}, got {kind!r}")
    reader = PATH_READERS[kind]
    for name, value in fields.items():
        if value is None and name in reader.fields:
            raise PathError(name, f"missing: a {kind} needs {', '.join(reader.fields)}")
        if value is not None and name not in reader.fields:
            raise PathError(name, f"not a field of kind {kind} (which takes "
                            f"{', '.join(reader.fields)})")
    try:
        path = reader.read(fields, folder)
    except PathError as e:
        # A parameter of the path ("vertices", "vertices[2]") -> its field.
        base, bracket, index = e.parameter.partition("[")
        field = reader.parameters.get(base, base) + bracket + index
        if e.parameter == "points" and field == "file":   # name the CSV file
            raise PathError(field, f"{fields['file']}: {e.message}") from None
        raise PathError(field, e.message) from None
    size = float(np.ptp(path.local(periodic_grid(BEND_SAMPLES)).p, axis=0).max())
    if size < MIN_PATH_SIZE:
        raise PathError(next(iter(reader.fields)), f"the path is {file_value('size_mm', size):.3g} "
                        f"mm across, less than {file_value('size_mm', MIN_PATH_SIZE):g} mm: "
                        f"no bead (a millimetre unit taken for a metre?)")
    given = {name: fields[name] for name in reader.fields}
    return path, {"kind": kind, **given, **reader.derived(path)}


# ---------------------------------------------------------------- file schema


# ``kind`` and every kind's fields, each Optional: a kind takes its own
# (PATH_READERS[kind].fields), no others (read_path checks).
_PATH_FIELDS = {name: kind for reader in PATH_READERS.values()
                for name, kind in reader.fields.items()}
PathData = dataclasses.make_dataclass(
    "PathData", [("kind", str, dataclasses.field(default="circle"))]
    + [(name, Optional[kind], dataclasses.field(default=None))
       for name, kind in _PATH_FIELDS.items()])
PathData.__doc__ = "A task's path section: its kind and that kind's fields."
PathData.__module__ = __name__   # pickled with the task (a sweep's jobs)
PathData.REQUIRED = ("kind",)


@dataclasses.dataclass
class LapTimeData:
    REQUIRED = ("min_s", "max_s")   # of a task file (the defaults have no window)
    min_s: float = declared(0.0, POSITIVE)
    max_s: float = declared(0.0)


@dataclasses.dataclass
class ProfileData:
    kind: str = "fourier"
    order: int = 0


@dataclasses.dataclass
class PowerData:
    model: str = "abs_per_joint"
    regenerative_efficiency: float = declared(0.0, Range(0.0, 1.0))
    smoothing_W: float = declared(0.0, POSITIVE)
    # |.| smoothing of the true-energy stage
    true_energy_smoothing_W: float = declared(0.0, POSITIVE)


@dataclasses.dataclass
class PlacementVariableData:
    # None: free unless the path is a circle (_free_by_default).
    free: Optional[bool] = None
    value: float = declared(0.0)
    lower: float = declared(0.0)
    upper: float = declared(0.0)
    start_lower: float = declared(0.0)
    start_upper: float = declared(0.0)


# One field per placement variable (placement.COORDINATES: alpha_deg .. z_c_m),
# generated so that the variables are declared once, by Placement's fields.
PlacementData = dataclasses.make_dataclass("PlacementData", [
    (c.key, PlacementVariableData, dataclasses.field(default_factory=PlacementVariableData))
    for c in COORDINATES.values()])
PlacementData.__doc__ = "Each placement variable: free in a range, or fixed at a value."
PlacementData.__module__ = __name__

PlacementValuesData = dataclasses.make_dataclass("PlacementValuesData", [
    (c.key, float, declared(0.0)) for c in COORDINATES.values()])
PlacementValuesData.__doc__ = "One placement in files' keys and units (degrees, metres)."
PlacementValuesData.__module__ = __name__


@dataclasses.dataclass
class LimitsData:
    min_path_speed_rad_s: float = declared(0.0, POSITIVE)
    # None, or one per joint 1-3 or per joint of the arm (load_task checks, once it has the arm).
    jerk_bound_rad_s3: list[float] = declared([], POSITIVE)
    reach_min_m: float = declared(0.0, NON_NEGATIVE)
    reach_max_m: float = declared(0.0)
    elbow: str = "elbow_up"


@dataclasses.dataclass
class CollisionData:
    tool_radius_mm: float = declared(0.0, POSITIVE)
    clearance_mm: float = declared(0.0, NON_NEGATIVE)


@dataclasses.dataclass
class BoxData:
    """A fixed box of the cell, in the robot's base frame."""
    name: str = ""
    size_mm: list[float] = declared([], POSITIVE)
    centre_mm: list[float] = declared([])
    # A turn beyond a whole one in either sense is a typing error, not a pose.
    rpy_deg: list[float] = declared([0.0, 0.0, 0.0], Range(-360.0, 360.0))


@dataclasses.dataclass
class ToolSectionData:
    """The six-axis cell's tool and how it is held (docs/method.md §6)."""
    file: str = ""
    lead_deg: float = declared(0.0, Range(-MAX_LEAD_DEG, MAX_LEAD_DEG))
    q5_margin_deg: float = declared(0.0, Range(0.0, MAX_Q5_MARGIN_DEG))
    wrist_flip: bool = False
    tip_mm: float = declared(0.0, NON_NEGATIVE)


@dataclasses.dataclass
class CellData:
    """The six-axis cell's obstacles (docs/method.md §6.5)."""
    workpiece_margin_mm: float = declared(0.0, NON_NEGATIVE)
    workpiece_thickness_mm: float = declared(0.0, POSITIVE)
    boxes: list[BoxData] = dataclasses.field(default_factory=list)


# The solver section's ranges (inclusive), a real computer's: the largest grids
# and samples are ~10x the shipped tasks' and still fit in memory and minutes.
@dataclasses.dataclass
class SolverData:
    name: str = "ipopt"
    screen_samples: int = declared(0, Range(1, 100_000))
    starts: int = declared(0, Range(1, 100))
    seed: int = declared(0, Range(0, 2 ** 32 - 1))
    grid_points: int = declared(0, Range(8, 2000))
    refine_grid_points: int = declared(0, Range(8, 5000))
    check_factor: int = declared(0, Range(1, 100))
    report_grid_points: int = declared(0, Range(8, 100_000))
    max_iterations: int = declared(0, Range(1, 100_000))
    stall_iterations: int = declared(0, Range(1, 100_000))
    back_off_iterations: int = declared(0, Range(1, 100_000))
    tolerance: float = declared(0.0, Range(0.0, MAX_SOLVER_TOLERANCE, above=True))
    # The start solves only rank the starts (search.py): a looser tolerance
    # may do for them; unset, they solve to ``tolerance`` too.
    start_tolerance: Optional[float] = declared(None, Range(0.0, MAX_SOLVER_TOLERANCE,
                                                            above=True))
    lbfgs_history: int = declared(0, Range(1, 1000))
    back_off_rounds: int = declared(0, Range(0, 20))
    bend_weight: float = declared(0.0, Range(0.0, MAX_BEND_WEIGHT))
    free_form_knots: int = declared(0, Range(0, 1000))


@dataclasses.dataclass
class TaskData:
    """A task file: its own name, path and lap window; everything else as
    DEFAULTS_FILE says, unless it says otherwise (typed_yaml.load_typed)."""
    REQUIRED = ("name", "path", "lap_time_s")
    name: str = ""
    description: str = ""
    robot_file: str = ""
    path: PathData = dataclasses.field(default_factory=PathData)
    lap_time_s: LapTimeData = dataclasses.field(default_factory=LapTimeData)
    model: str = DEFAULT_ARM   # an arm of planning/problem/arm.py's ARMS
    objective: str = "energy"
    optimiser_friction: str = "true_energy"   # or penalised (OptimiserFriction)
    profile: ProfileData = dataclasses.field(default_factory=ProfileData)
    power: PowerData = dataclasses.field(default_factory=PowerData)
    placement: PlacementData = dataclasses.field(default_factory=PlacementData)
    # Where the cell holds the part today, if the user says so: a third
    # baseline for compare.py ("what my cell does today").
    current_placement: Optional[PlacementValuesData] = None
    limits: LimitsData = dataclasses.field(default_factory=LimitsData)
    collision: CollisionData = dataclasses.field(default_factory=CollisionData)
    tool: ToolSectionData = dataclasses.field(default_factory=ToolSectionData)
    cell: CellData = dataclasses.field(default_factory=CellData)
    solver: SolverData = dataclasses.field(default_factory=SolverData)


def _validate_cell(cell: CellData, check: Checker) -> None:
    if len(cell.boxes) > MAX_BOXES:
        check.fail("cell.boxes", f"{len(cell.boxes)} boxes, more than {MAX_BOXES} (each is "
                                 f"watched against every link at every grid point)")
    names = set()
    for i, box in enumerate(cell.boxes):
        f = f"cell.boxes[{i}]"
        if not box.name.strip() or box.name in names | {WORKPIECE}:
            check.fail(f"{f}.name", f"must be a name of its own (not empty, not {WORKPIECE!r}, "
                                    f"not another box's), got {box.name!r}")
        names.add(box.name)
        for field in ("size_mm", "centre_mm", "rpy_deg"):
            check.length(f"{f}.{field}", getattr(box, field), 3)


# ---------------------------------------------------------------- reading


def task_file(name_or_file: str) -> Path:
    """The shipped task called ``name_or_file``, or that path."""
    shipped = TASKS_DIR / f"{name_or_file}.yaml"
    return shipped if shipped.is_file() else Path(name_or_file)


def shipped_tasks() -> list[str]:
    return sorted(p.stem for p in TASKS_DIR.glob("*.yaml"))


@functools.cache
def _defaults() -> TaskData:
    try:
        return load_typed(TaskData, DEFAULTS_FILE, defaults=TaskData(), required=False)
    except ConfigError as e:
        raise TaskError(str(e)) from None


def task_defaults() -> TaskData:
    """What a task file leaves out (DEFAULTS_FILE), a fresh copy each call."""
    return copy.deepcopy(_defaults())


def _free_by_default(kind: str) -> bool:
    """Whether a placement variable given as free: null is free on a path of
    ``kind``: always, but the in-plane turn of a circle (the only
    null in DEFAULTS_FILE) -- a turn in its plane moves no point off it."""
    return kind != Circle.kind


def load_task(name_or_file: str = DEFAULT_TASK, model: str | None = None) -> Task:
    """Reads and validates a task (a shipped name or a YAML path); given
    ``model``, with that arm in place of the file's (benchmarks, tests).

    Raises:
        TaskError: one line naming the file and the field.
    """
    path = task_file(name_or_file)
    if not path.is_file():
        raise TaskError(f"{name_or_file}: no such task file, and not a shipped task "
                        f"({', '.join(shipped_tasks())})")
    return task_from(path, model=model)


def task_from(path: Path, text: str | None = None, model: str | None = None) -> Task:
    """The task of the task file ``path``, or of ``text`` read as if it
    were that file's (a work cycle's bead: formats/cycle_file.py): files it
    names are found beside ``path``, and ``path`` is what it was made from.

    Raises:
        TaskError: one line naming ``path`` and the field.
    """

    def validate(data: TaskData, check: Checker) -> None:
        if model is not None:
            data.model = model
        _validate(data, check)

    data = load_checked(TaskData, path, validate, TaskError, defaults=task_defaults(), text=text)
    if model is None:
        _check_arm_sections(data, path)
    robot_file = Path(data.robot_file) if data.robot_file else DEFAULT_ROBOT_FILE
    if data.robot_file and not robot_file.is_absolute():
        robot_file = path.parent / robot_file
    try:
        robot = load_robot(robot_file)
    except ConfigError as e:
        raise TaskError(f"{path}: robot_file: {e}") from None
    try:
        tcp_path, path_record = read_path(data.path.kind, {
            f.name: getattr(data.path, f.name) for f in dataclasses.fields(PathData)
            if f.name != "kind"}, path.parent)
    except PathError as e:
        raise TaskError(f"{path}: path.{e}") from None
    task = _to_si(data, path, robot, robot_file, tcp_path, path_record)
    if task.jerk_bound is not None and len(task.jerk_bound) not in (3, task.joints):
        raise TaskError(f"{path}: limits.jerk_bound_rad_s3: must have 3 entries (joints 1-3) "
                        f"or {task.joints} (every joint model {data.model} moves), got "
                        f"{len(task.jerk_bound)}")
    task.arm.check(task)
    files = {"task_file": path, "robot_file": robot_file}
    if task.arm.held is not None:   # the tool file, where the arm read one
        files["tool_file"] = Path(task.arm.held.file)
    return dataclasses.replace(task, inputs={role: (str(f.resolve()), file_digest(f))
                                             for role, f in files.items()})


def _check_arm_sections(data: TaskData, path: Path) -> None:
    """Refuses a section that only another arm than the task's reads, where
    it says anything but the defaults (it would be ignored).

    Raises:
        TaskError: naming the section and the arm that reads it.
    """
    defaults = _defaults()
    for name, arm in ARMS.items():
        for section in sorted(set(arm.sections) - set(ARMS[data.model].sections)):
            if getattr(data, section) != getattr(defaults, section):
                raise TaskError(f"{path}: {section}: read by model {name} only, and this task "
                                f"is model {data.model} (give model: {name}, or leave it out)")


def _tool_of(data: TaskData, path: Path) -> tuple[Tool, str]:
    """The tool file of the task file ``path`` (beside it, else one shipped
    in models/) read, and its resolved name, which ``data`` then records
    (the file the task was loaded with)."""
    tool_file = Path(data.tool.file)
    if not tool_file.is_absolute():
        tool_file = next((f for f in (path.parent / tool_file, MODELS_DIR / tool_file)
                          if f.is_file()), path.parent / tool_file)
    try:
        tool = load_tool(tool_file)
    except ConfigError as e:
        raise TaskError(f"{path}: tool.file: {e}") from None
    data.tool.file = str(tool_file.resolve())
    return tool, data.tool.file


def _validate(data: TaskData, check: Checker) -> None:
    """What relates a task's fields to each other (each field's own range is
    declared on it and checked before)."""
    if not TASK_NAME.fullmatch(data.name):
        check.fail("name", f"must be a plain identifier (letters, digits, _; it names the "
                   f"results folder), got {data.name!r}")
    lap = data.lap_time_s
    check.ordered("lap_time_s.min_s", lap.min_s, "lap_time_s.max_s", lap.max_s)
    limits = data.limits
    slowest = 2 * math.pi / limits.min_path_speed_rad_s
    if lap.min_s >= slowest:
        check.fail("lap_time_s", f"window [{lap.min_s}, {lap.max_s}] s is empty: with "
                   f"theta_dot >= {limits.min_path_speed_rad_s} rad/s a lap takes "
                   f"less than {slowest:.2f} s")
    check.one_of("objective", data.objective, OBJECTIVES)
    check.one_of("optimiser_friction", data.optimiser_friction, OPTIMISER_FRICTIONS)
    check.one_of("profile.kind", data.profile.kind, PROFILE_KINDS)
    problem = order_problem(Profile(ProfileKind(data.profile.kind), data.profile.order))
    if problem:
        check.fail("profile.order", problem)
    check.one_of("power.model", data.power.model, POWER_MODELS)
    for c in COORDINATES.values():
        v = getattr(data.placement, c.key)
        f = f"placement.{c.key}"
        check.ordered(f"{f}.lower", v.lower, f"{f}.upper", v.upper)
        if _is_free(v, data.path.kind):
            check.ordered(f"{f}.start_lower", v.start_lower, f"{f}.start_upper", v.start_upper)
            check.within(f"{f}.start_lower", v.start_lower, v.lower, v.upper)
            check.within(f"{f}.start_upper", v.start_upper, v.lower, v.upper)
        else:
            check.within(f"{f}.value", v.value, v.lower, v.upper)
    check.ordered("limits.reach_min_m", limits.reach_min_m, "limits.reach_max_m",
                  limits.reach_max_m)
    check.one_of("limits.elbow", limits.elbow, BRANCHES)
    check.one_of("model", data.model, tuple(ARMS))
    # The clearance query reads every pair farther apart than this as that far.
    if data.collision.clearance_mm >= QUERY_DISTANCE * 1e3:
        check.fail("collision.clearance_mm", f"must be < {QUERY_DISTANCE * 1e3:g} (the "
                   f"collision model's query distance), got {data.collision.clearance_mm:g}")
    if _is_free(data.placement.spin_deg, data.path.kind) and not ARMS[data.model].spins_tool:
        check.fail("placement.spin_deg", f"free only with an arm that holds a tool (model "
                   f"{data.model} has none to spin)")
    _validate_cell(data.cell, check)
    s = data.solver
    check.one_of("solver.name", s.name, SOLVERS)
    if s.free_form_knots:
        problem = order_problem(Profile(ProfileKind.SPLINE, s.free_form_knots))
        if problem:
            check.fail("solver.free_form_knots", f"0 (never) or a spline's order: {problem}")
    if data.profile.kind == ProfileKind.SPLINE.value:
        least = least_spline_points(data.profile.order)
        for name in ("grid_points", "refine_grid_points"):
            if getattr(s, name) < least:
                check.fail(f"solver.{name}", f"must be >= {least} for a spline profile of "
                           f"{data.profile.order} knots ({SPLINE_POINTS_PER_KNOT:g} a knot), "
                           f"got {getattr(s, name)}")


def _is_free(v: PlacementVariableData, kind: str) -> bool:
    return _free_by_default(kind) if v.free is None else v.free


def _to_si(data: TaskData, path: Path, robot: RobotModel, robot_file: Path,
           tcp_path: TcpPath, path_record: dict) -> Task:
    placement = []
    for name, c in COORDINATES.items():
        v = getattr(data.placement, c.key)
        placement.append(PlacementVariable(
            name=name, free=_is_free(v, data.path.kind), value=c.to_si(v.value),
            lower=c.to_si(v.lower), upper=c.to_si(v.upper),
            start_lower=c.to_si(v.start_lower), start_upper=c.to_si(v.start_upper)))
    jerk = data.limits.jerk_bound_rad_s3
    s = data.solver
    return Task(
        name=data.name, description=data.description, source=str(path), robot=robot,
        robot_file=str(robot_file),
        path=tcp_path, path_record=path_record,
        # No lap is slower than one at the least path speed (limits.min_path_speed_rad_s):
        # the window ends there (a window to 1e6 s is one to 62.8 s at 0.1 rad/s).
        lap_window=LapWindow(data.lap_time_s.min_s, min(
            data.lap_time_s.max_s, 2 * math.pi / data.limits.min_path_speed_rad_s)),
        arm=ARMS[data.model].from_file(data.limits, data.collision, data.tool, data.cell,
                                       lambda: _tool_of(data, path)),
        objective=Objective(data.objective),
        optimiser_friction=OptimiserFriction(data.optimiser_friction),
        profile=Profile(ProfileKind(data.profile.kind), data.profile.order),
        power=PowerModel(data.power.model, data.power.regenerative_efficiency),
        power_smoothing=data.power.smoothing_W,
        true_energy_smoothing=data.power.true_energy_smoothing_W,
        placement=PlacementSpace(tuple(placement)),
        current_placement=(None if data.current_placement is None else
                           placement_from_record(dataclasses.asdict(data.current_placement))),
        min_path_speed=data.limits.min_path_speed_rad_s,
        jerk_bound=np.array(jerk) if jerk else None,
        clearance=si(data.collision, "clearance_mm"),
        # The solver section's fields are SolverSettings', its name an enum there.
        solver=SolverSettings(**(dataclasses.asdict(s) | {"name": SolverName(s.name)})),
        given=data)



