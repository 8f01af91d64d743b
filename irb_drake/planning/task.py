"""A planning task as a YAML file: schema, validation, conversion to SI.

The shipped tasks (irb_drake/planning/tasks/*.yaml) are the reference cases of
docs/method.md §4.4; ``load_task`` takes a shipped name or a file path. Every field of the
schema must be present, so that a task file says everything it means.
"""

import dataclasses
import enum
import math
from pathlib import Path
from typing import Optional

import numpy as np

from irb_drake.planning.energy import POWER_MODELS, PowerModel
from irb_drake.planning.paths import Path as TcpPath
from irb_drake.planning.paths import PathError, Placement, make_path
from irb_drake.planning.profiles import Profile, ProfileKind
from irb_drake.robot.collision import QUERY_DISTANCE
from irb_drake.robot.data import DEFAULT_ROBOT_FILE, RobotModel, load_robot
from irb_drake.robot.kinematics import BRANCHES
from irb_drake.robot.typed_yaml import Checker, ConfigError, load_typed

TASKS_DIR = Path(__file__).resolve().parent / "tasks"
DEFAULT_TASK = "circle_r15"


class SolverName(enum.Enum):
    IPOPT = "ipopt"
    SNOPT = "snopt"


class Objective(enum.Enum):
    """What a plan minimises: the energy per lap (the method's), or the lap time."""
    ENERGY = "energy"
    TIME = "time"


class OptimiserFriction(enum.Enum):
    """The friction model an energy plan is optimised with (docs/method.md §4.3).

    Both search the placement with the low-velocity-penalised friction; the
    default then re-optimises the profile at that placement for the true
    energy and delivers the least true energy among that stage, the
    penalised optimum and constant speed across the lap window."""
    TRUE_ENERGY = "true_energy"
    PENALISED = "penalised"    # the thesis's (5.1.2): the penalised optimum as it is


# The smallest number of coefficients per profile kind (a spline needs its
# four-knot support to fit in one lap).
_MIN_ORDER = {ProfileKind.FOURIER: 1, ProfileKind.SPLINE: 4}
# A spline profile's grids need this many points per knot to see each
# coefficient's bump (a coarser grid leaves directions the cost cannot see).
SPLINE_POINTS_PER_KNOT = 2.5


SOLVERS = tuple(s.value for s in SolverName)
OBJECTIVES = tuple(o.value for o in Objective)
OPTIMISER_FRICTIONS = tuple(f.value for f in OptimiserFriction)
# Unset in a task file (earlier files do not have them): these.
DEFAULT_OPTIMISER_FRICTION = OptimiserFriction.TRUE_ENERGY
# |.| ~ sqrt(x^2 + d^2) in the true-energy stage [W]: within d of |x| a joint,
# so a lap of T seconds is off by at most 3 d T (0.08 J at 26 s). The search's
# power.smoothing_W (0.1 W) adds ~d a joint for every second a joint's power
# is near zero, which makes slow laps look dearer than they are (measured on
# rectangle_glue: its true-energy stage ends at 24 s with 0.1 W, at 26 s, 0.3 J
# cheaper, with 1e-3 W and with 1e-5 W alike).
DEFAULT_TRUE_ENERGY_SMOOTHING_W = 1e-3
PROFILE_KINDS = tuple(k.value for k in ProfileKind)

# Placement variables in the file, in paths.PLACEMENT_NAMES order: name in the file,
# SI name, file unit -> SI.
_PLACEMENT_FIELDS = (("alpha_deg", "alpha", math.pi / 180), ("beta_deg", "beta", math.pi / 180),
                     ("gamma_deg", "gamma", math.pi / 180),
                     ("x_c_m", "x_c", 1.0), ("y_c_m", "y_c", 1.0), ("z_c_m", "z_c", 1.0))


class TaskError(ConfigError):
    """A task file is wrong; one line naming the file and the field."""


# ---------------------------------------------------------------- file schema


@dataclasses.dataclass
class PathData:
    """``kind`` and that kind's fields (paths.PATH_KINDS[kind].FIELDS), no others."""
    kind: str = "circle"
    radius_mm: Optional[float] = None
    vertices_mm: Optional[list[list[float]]] = None
    corner_radius_mm: Optional[float] = None
    waypoints_mm: Optional[list[list[float]]] = None
    file: Optional[str] = None
    tolerance_mm: Optional[float] = None


@dataclasses.dataclass
class LapTimeData:
    min_s: float = 0.0
    max_s: float = 0.0


@dataclasses.dataclass
class ProfileData:
    kind: str = "fourier"
    order: int = 0


@dataclasses.dataclass
class PowerData:
    model: str = "abs_per_joint"
    regenerative_efficiency: float = 0.0
    smoothing_W: float = 0.0
    # |.| smoothing of the true-energy stage; unset: DEFAULT_TRUE_ENERGY_SMOOTHING_W.
    true_energy_smoothing_W: Optional[float] = None


@dataclasses.dataclass
class PlacementVariableData:
    free: bool = False
    value: float = 0.0
    lower: float = 0.0
    upper: float = 0.0
    start_lower: float = 0.0
    start_upper: float = 0.0


@dataclasses.dataclass
class PlacementData:
    alpha_deg: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)
    beta_deg: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)
    gamma_deg: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)
    x_c_m: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)
    y_c_m: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)
    z_c_m: PlacementVariableData = dataclasses.field(default_factory=PlacementVariableData)


@dataclasses.dataclass
class PlacementValuesData:
    """One placement in result.yaml's keys and units (degrees, metres)."""
    alpha_deg: float = 0.0
    beta_deg: float = 0.0
    gamma_deg: float = 0.0
    x_c_m: float = 0.0
    y_c_m: float = 0.0
    z_c_m: float = 0.0


@dataclasses.dataclass
class LimitsData:
    min_path_speed_rad_s: float = 0.0
    jerk_bound_rad_s3: list[float] = dataclasses.field(default_factory=list)
    reach_min_m: float = 0.0
    reach_max_m: float = 0.0
    elbow: str = "elbow_up"


@dataclasses.dataclass
class CollisionData:
    tool_radius_mm: float = 0.0
    clearance_mm: float = 0.0


@dataclasses.dataclass
class SolverData:
    name: str = "ipopt"
    screen_samples: int = 0
    starts: int = 0
    seed: int = 0
    grid_points: int = 0
    refine_grid_points: int = 0
    check_factor: int = 0
    report_grid_points: int = 0
    max_iterations: int = 0
    tolerance: float = 0.0
    # The start solves only rank the starts (search.py): a looser tolerance
    # may do for them; unset, they solve to ``tolerance`` too.
    start_tolerance: Optional[float] = None
    lbfgs_history: int = 0
    back_off_rounds: int = 0

    def tolerance_of_starts(self) -> float:
        """The optimality tolerance of the start solves."""
        return self.tolerance if self.start_tolerance is None else self.start_tolerance


@dataclasses.dataclass
class TaskData:
    name: str = ""
    description: str = ""
    robot_file: str = ""
    path: PathData = dataclasses.field(default_factory=PathData)
    lap_time_s: LapTimeData = dataclasses.field(default_factory=LapTimeData)
    objective: str = "energy"
    # true_energy or penalised (OptimiserFriction); unset: true_energy.
    optimiser_friction: Optional[str] = None
    profile: ProfileData = dataclasses.field(default_factory=ProfileData)
    power: PowerData = dataclasses.field(default_factory=PowerData)
    placement: PlacementData = dataclasses.field(default_factory=PlacementData)
    # Where the cell holds the part today, if the user says so: a third
    # baseline for compare.py ("what my cell does today").
    current_placement: Optional[PlacementValuesData] = None
    limits: LimitsData = dataclasses.field(default_factory=LimitsData)
    collision: CollisionData = dataclasses.field(default_factory=CollisionData)
    solver: SolverData = dataclasses.field(default_factory=SolverData)


# ------------------------------------------------------------------ SI task


@dataclasses.dataclass(frozen=True)
class PlacementVariable:
    """One placement variable in SI: fixed at ``value`` or free in [lower, upper]."""
    name: str
    file_field: str
    free: bool
    value: float
    lower: float
    upper: float
    start_lower: float
    start_upper: float


@dataclasses.dataclass(frozen=True)
class Task:
    """A validated task in SI units."""
    name: str
    description: str
    source: str
    robot: RobotModel
    robot_file: str
    path: TcpPath
    t_min: float
    t_max: float
    objective: Objective
    optimiser_friction: OptimiserFriction
    profile: Profile
    power: PowerModel
    power_smoothing: float
    true_energy_smoothing: float   # [W], the true-energy stage's |.| smoothing
    placement: tuple           # PlacementVariable, in paths.PLACEMENT_NAMES order
    current_placement: Placement | None   # the cell's placement today, if given
    min_path_speed: float
    jerk_bound: np.ndarray | None
    reach_min: float
    reach_max: float
    elbow: str
    tool_radius: float          # [m]
    clearance: float            # [m]
    solver: SolverData

    @property
    def free_names(self) -> tuple:
        return tuple(v.name for v in self.placement if v.free)

    @property
    def solver_name(self) -> SolverName:
        return SolverName(self.solver.name)


def task_file(name_or_file: str) -> Path:
    """The shipped task called ``name_or_file``, or that path."""
    shipped = TASKS_DIR / f"{name_or_file}.yaml"
    return shipped if shipped.is_file() else Path(name_or_file)


def shipped_tasks() -> list[str]:
    return sorted(p.stem for p in TASKS_DIR.glob("*.yaml"))


def load_task(name_or_file: str = DEFAULT_TASK) -> Task:
    """Reads and validates a task (a shipped name or a YAML path).

    Raises:
        TaskError: one line naming the file and the field.
    """
    path = task_file(name_or_file)
    if not path.is_file():
        raise TaskError(f"{name_or_file}: no such task file, and not a shipped task "
                        f"({', '.join(shipped_tasks())})")
    try:
        data = load_typed(TaskData, path)
    except ConfigError as e:
        raise TaskError(str(e)) from None
    check = _TaskChecker(path)
    _validate(data, check)
    robot_file = Path(data.robot_file) if data.robot_file else DEFAULT_ROBOT_FILE
    if data.robot_file and not robot_file.is_absolute():
        robot_file = path.parent / robot_file
    try:
        robot = load_robot(robot_file)
    except ConfigError as e:
        raise TaskError(f"{path}: robot_file: {e}") from None
    try:
        tcp_path = make_path(data.path.kind, {
            f.name: getattr(data.path, f.name) for f in dataclasses.fields(PathData)
            if f.name != "kind"}, path.parent)
    except PathError as e:
        raise TaskError(f"{path}: path.{e}") from None
    return _to_si(data, path, robot, robot_file, tcp_path)


class _TaskChecker(Checker):
    def fail(self, field, message):
        raise TaskError(f"{self.filename}: {field}: {message}")


def _validate(data: TaskData, check: Checker) -> None:
    lap = data.lap_time_s
    check.positive("lap_time_s.min_s", lap.min_s)
    check.ordered("lap_time_s.min_s", lap.min_s, "lap_time_s.max_s", lap.max_s)
    limits = data.limits
    check.positive("limits.min_path_speed_rad_s", limits.min_path_speed_rad_s)
    slowest = 2 * math.pi / limits.min_path_speed_rad_s
    if lap.min_s >= slowest:
        check.fail("lap_time_s", f"window [{lap.min_s}, {lap.max_s}] s is empty: with "
                   f"theta_dot >= {limits.min_path_speed_rad_s} rad/s a lap takes "
                   f"less than {slowest:.2f} s")
    check.one_of("objective", data.objective, OBJECTIVES)
    if data.optimiser_friction is not None:
        check.one_of("optimiser_friction", data.optimiser_friction, OPTIMISER_FRICTIONS)
    check.one_of("profile.kind", data.profile.kind, PROFILE_KINDS)
    problem = _order_problem(Profile(ProfileKind(data.profile.kind), data.profile.order))
    if problem:
        check.fail("profile.order", problem)
    check.one_of("power.model", data.power.model, POWER_MODELS)
    check.within("power.regenerative_efficiency", data.power.regenerative_efficiency, 0.0, 1.0)
    check.positive("power.smoothing_W", data.power.smoothing_W)
    if data.power.true_energy_smoothing_W is not None:
        check.positive("power.true_energy_smoothing_W", data.power.true_energy_smoothing_W)
    for file_field, _, _ in _PLACEMENT_FIELDS:
        v = getattr(data.placement, file_field)
        f = f"placement.{file_field}"
        for name in ("value", "lower", "upper", "start_lower", "start_upper"):
            check.finite(f"{f}.{name}", getattr(v, name))
        check.ordered(f"{f}.lower", v.lower, f"{f}.upper", v.upper)
        if v.free:
            check.ordered(f"{f}.start_lower", v.start_lower, f"{f}.start_upper", v.start_upper)
            check.within(f"{f}.start_lower", v.start_lower, v.lower, v.upper)
            check.within(f"{f}.start_upper", v.start_upper, v.lower, v.upper)
        else:
            check.within(f"{f}.value", v.value, v.lower, v.upper)
    if data.current_placement is not None:
        for f in dataclasses.fields(PlacementValuesData):
            check.finite(f"current_placement.{f.name}", getattr(data.current_placement, f.name))
    check.finite("limits.jerk_bound_rad_s3", limits.jerk_bound_rad_s3)
    if limits.jerk_bound_rad_s3:
        check.length("limits.jerk_bound_rad_s3", limits.jerk_bound_rad_s3, 3)
        for i, j in enumerate(limits.jerk_bound_rad_s3):
            check.positive(f"limits.jerk_bound_rad_s3[{i}]", j)
    check.non_negative("limits.reach_min_m", limits.reach_min_m)
    check.ordered("limits.reach_min_m", limits.reach_min_m, "limits.reach_max_m",
                  limits.reach_max_m)
    check.one_of("limits.elbow", limits.elbow, BRANCHES)
    check.positive("collision.tool_radius_mm", data.collision.tool_radius_mm)
    check.non_negative("collision.clearance_mm", data.collision.clearance_mm)
    # The clearance query reads every pair farther apart than this as that far.
    if data.collision.clearance_mm >= QUERY_DISTANCE * 1e3:
        check.fail("collision.clearance_mm", f"must be < {QUERY_DISTANCE * 1e3:g} (the "
                   f"collision model's query distance), got {data.collision.clearance_mm:g}")
    s = data.solver
    check.one_of("solver.name", s.name, SOLVERS)
    for name, low in (("screen_samples", 1), ("starts", 1), ("grid_points", 8),
                      ("refine_grid_points", 8),
                      ("check_factor", 1), ("report_grid_points", 8),
                      ("max_iterations", 1), ("lbfgs_history", 1), ("back_off_rounds", 0)):
        if getattr(s, name) < low:
            check.fail(f"solver.{name}", f"must be >= {low}, got {getattr(s, name)}")
    check.positive("solver.tolerance", s.tolerance)
    if s.start_tolerance is not None:
        check.positive("solver.start_tolerance", s.start_tolerance)
    if data.profile.kind == ProfileKind.SPLINE.value:
        least = math.ceil(SPLINE_POINTS_PER_KNOT * data.profile.order)
        for name in ("grid_points", "refine_grid_points"):
            if getattr(s, name) < least:
                check.fail(f"solver.{name}", f"must be >= {least} for a spline profile of "
                           f"{data.profile.order} knots ({SPLINE_POINTS_PER_KNOT:g} a knot), "
                           f"got {getattr(s, name)}")


def _to_si(data: TaskData, path: Path, robot: RobotModel, robot_file: Path,
           tcp_path: TcpPath) -> Task:
    placement = []
    for file_field, name, scale in _PLACEMENT_FIELDS:
        v = getattr(data.placement, file_field)
        placement.append(PlacementVariable(
            name=name, file_field=f"placement.{file_field}", free=v.free,
            value=v.value * scale, lower=v.lower * scale, upper=v.upper * scale,
            start_lower=v.start_lower * scale, start_upper=v.start_upper * scale))
    jerk = data.limits.jerk_bound_rad_s3
    return Task(
        name=data.name, description=data.description, source=str(path), robot=robot,
        robot_file=str(robot_file),
        path=tcp_path,
        t_min=data.lap_time_s.min_s, t_max=data.lap_time_s.max_s,
        objective=Objective(data.objective),
        optimiser_friction=(DEFAULT_OPTIMISER_FRICTION if data.optimiser_friction is None
                            else OptimiserFriction(data.optimiser_friction)),
        profile=Profile(ProfileKind(data.profile.kind), data.profile.order),
        power=PowerModel(data.power.model, data.power.regenerative_efficiency),
        power_smoothing=data.power.smoothing_W,
        true_energy_smoothing=(DEFAULT_TRUE_ENERGY_SMOOTHING_W
                               if data.power.true_energy_smoothing_W is None
                               else data.power.true_energy_smoothing_W),
        placement=tuple(placement),
        current_placement=(None if data.current_placement is None else
                           placement_from_record(dataclasses.asdict(data.current_placement))),
        min_path_speed=data.limits.min_path_speed_rad_s,
        jerk_bound=np.array(jerk) if jerk else None,
        reach_min=data.limits.reach_min_m, reach_max=data.limits.reach_max_m,
        elbow=data.limits.elbow, tool_radius=data.collision.tool_radius_mm * 1e-3,
        clearance=data.collision.clearance_mm * 1e-3, solver=data.solver)


def placement_record(placement: Placement) -> dict:
    """The placement in the task file's names and units (degrees, metres)."""
    return {file_field: float(getattr(placement, name)) / scale
            for file_field, name, scale in _PLACEMENT_FIELDS}


def placement_from_record(record: dict) -> Placement:
    """The inverse of :func:`placement_record` (KeyError for a missing field)."""
    return Placement(**{name: float(record[file_field]) * scale
                        for file_field, name, scale in _PLACEMENT_FIELDS})


def file_value(variable: PlacementVariable, value: float) -> float:
    """A value of ``variable`` in the task file's unit (degrees or metres)."""
    scale = next(s for f, name, s in _PLACEMENT_FIELDS if name == variable.name)
    return value / scale


def _order_problem(profile: Profile) -> str | None:
    """What is wrong with the profile's number of coefficients, or None."""
    least = _MIN_ORDER[profile.kind]
    if profile.order < least:
        return (f"must be >= {least}, got {profile.order} (a {profile.kind.value} profile "
                f"needs order >= {least})")
    return None


def with_profile(task: Task, profile: Profile) -> Task:
    """The task with another profile, its grids raised where a spline needs
    more points (SPLINE_POINTS_PER_KNOT).

    Raises:
        TaskError: too few coefficients for the kind.
    """
    problem = _order_problem(profile)
    if problem:
        raise TaskError(f"profile.order: {problem}")
    s = task.solver
    if profile.kind is ProfileKind.SPLINE:
        least = math.ceil(SPLINE_POINTS_PER_KNOT * profile.order)
        s = dataclasses.replace(s, grid_points=max(s.grid_points, least),
                                refine_grid_points=max(s.refine_grid_points, 2 * least))
    return dataclasses.replace(task, profile=profile, solver=s)


def fixed_at(task: Task, placement: Placement) -> Task:
    """The task with every placement variable fixed at ``placement``."""
    return dataclasses.replace(task, placement=tuple(
        dataclasses.replace(v, free=False, value=float(getattr(placement, v.name)))
        for v in task.placement))


def with_overrides(task: Task, **solver_fields) -> Task:
    """The task with some solver fields replaced (command-line options)."""
    changes = {k: v for k, v in solver_fields.items() if v is not None}
    return dataclasses.replace(task, solver=dataclasses.replace(task.solver, **changes))
