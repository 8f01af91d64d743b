"""result.yaml: a plan's record -- its one writer (:func:`result_text`) and
its one reader (:func:`read_plan`).

Units at this edge: the placement's angles in degrees and its centre in
metres (placement.COORDINATES), lengths of the task echo in millimetres,
energies in J, times in s.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import platform
from pathlib import Path

import numpy as np
import yaml

from irb_drake.planning.optimiser.evaluation import (
    ConstantLap,
    Delivered,
    Plan,
    PlanRecord,
    check_grid_points,
)
from irb_drake.planning.optimiser.solver import LocalResult
from irb_drake.planning.problem.arm import ARMS, DEFAULT_ARM
from irb_drake.planning.problem.constraints import UNITS
from irb_drake.planning.problem.placement import (
    PLACEMENT_NAMES,
    PlacementVariable,
    placement_from_record,
    placement_record,
)
from irb_drake.planning.problem.profiles import periodic_grid, sample
from irb_drake.planning.problem.task import Task
from irb_drake.robot.typed_yaml import ConfigError, read_text
from irb_drake.robot.units import file_value

RESULT_FILE = "result.yaml"


def versions() -> dict:
    """The versions a file was written with: irb_drake, drake, numpy, python."""
    def version(package):
        try:
            return importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"
    return {"irb_drake": version("irb_drake"), "drake": version("drake"),
            "numpy": version("numpy"), "python": platform.python_version()}


def _local(r: LocalResult) -> dict:
    return {"index": r.index + 1, "solver": r.solver, "status": r.status.value,
            "detail": r.detail, "success": bool(r.success), "iterations": r.iterations,
            "evaluations": r.evaluations, "wall_time_s": round(r.wall_time, 3),
            "cost": float(r.cost), "cost_unit": r.minimised.unit if r.minimised else None,
            "cost_is": r.minimised.label if r.minimised else None,
            # The feasibility phase a start began with (its iterations are counted above).
            "feasibility_phase_iterations": (r.feasibility.iterations if r.feasibility
                                             else None)}


def _constant_lap(lap: ConstantLap | None) -> dict | None:
    """The best constant-speed lap in the window, or None (none keeps every limit)."""
    if lap is None:
        return None
    return {"lap_time_s": lap.lap_time, "energy_J": lap.energy}


def result_dict(plan: Plan) -> dict:
    """The content of result.yaml (plain types)."""
    task, p = plan.task, plan.placement
    s = task.solver
    return {
        "task": task.name,
        "task_file": str(Path(task.source).resolve()),
        # What the plan was made from, by content: a result is refused once one changed.
        "inputs": {role: {"file": file, "sha256": digest}
                   for role, (file, digest) in task.inputs.items()},
        "task_as_loaded": task_record(task),
        # What of the robot file the energies rest on is assumed, not data (its `assumed`).
        "assumed": list(task.robot.assumed),
        "power_model": {"name": task.power.name, "efficiency": float(task.power.efficiency)},
        "placement": placement_record(p),
        "free_placement": list(task.free_names),
        "coefficients": [float(a) for a in plan.coefficients],
        "lap_time_s": float(plan.lap_time),
        "energy_J": float(plan.energy),
        "energy_per_joint_J": [float(e) for e in plan.energy_per_joint],
        "energy_penalised_J": float(plan.energy_penalised),
        "optimiser_friction": task.optimiser_friction.value,
        "delivered": plan.delivered.value if plan.delivered else None,
        "candidates_J": {k.value: float(e) for k, e in plan.candidates.items()},
        "energy_constant_speed_J": float(plan.energy_constant_speed),
        "constant_speed_violates": list(plan.constant_speed_violates),
        "best_constant_speed": _constant_lap(plan.best_constant_speed),
        "feasible": bool(plan.feasible),
        "max_violation": {n: {"value": float(c.max_violation), "unit": UNITS[n]}
                          for n, c in plan.checks.items()},
        "worst_margin": {n: {"value": float(c.worst_margin), "unit": UNITS[n],
                             **({"where": c.detail} if c.detail else {})}
                         for n, c in plan.checks.items()},
        "grids": {"search": s.grid_points,
                  # the grid of the last round that solved (the plan's)
                  "refinement": next((r.grid_points for r in reversed(plan.refinements)
                                      if r.success), s.refine_grid_points),
                  "check": check_grid_points(task), "report": s.report_grid_points},
        "solver": {
            "name": s.name.value, "seed": s.seed,
            "best_start": plan.best_start + 1 if plan.best_start >= 0 else None,
            "starts": [_local(r) for r in plan.starts],
            "refinement": [_local(r) for r in plan.refinements],
            "true_energy_stage": [_local(r) for r in plan.true_energy_rounds],
        },
        "versions": versions(),
    }


def task_record(task: Task) -> dict:
    """The task as it was loaded, every default filled in, in the task file's
    units: the file's data written back field by field (so that every field a
    section declares is recorded), with the sections of other arms left out;
    the path as its kind gives it; the settings the planner may change after
    loading -- the lap window (ended at the least path speed), the placement
    space, the profile, the objective and the solver settings (command-line
    options, a replanned profile) -- as the task that was planned has them;
    and the robot's limits beside them."""
    model = task.robot
    n = task.joints

    def variable(v: PlacementVariable) -> dict:
        c = v.coordinate
        return {"free": bool(v.free), "value": c.to_file(v.value),
                "lower": c.to_file(v.lower), "upper": c.to_file(v.upper),
                "start_lower": c.to_file(v.start_lower), "start_upper": c.to_file(v.start_upper)}

    loaded = dataclasses.asdict(task.given)
    others = {s for arm in ARMS.values() for s in arm.sections} - set(task.arm.sections)
    return {key: value for key, value in loaded.items()
            if key not in others and key != "robot_file"} | {
        "model": task.arm.name,
        "path": task.path_record,
        "lap_time_s": task.lap_window.record(),
        "objective": task.objective.value,
        "profile": task.profile.record(),
        "placement": {v.coordinate.key: variable(v) for v in task.placement},
        "solver": dataclasses.asdict(task.solver) | {"name": task.solver.name.value},
        "robot": {
            "file": str(Path(task.robot_file).resolve()),
            "name": model.name,
            "joint_range_deg": [file_value("joint_range_deg", pair) for pair in
                                zip(model.q_lower[:n], model.q_upper[:n])],
            "speed_limit_rad_s": [float(x) for x in model.speed_bounds(n)],
            "acceleration_bound_rad_s2": [float(x) for x in model.accel_bound],
            "torque_bounds_Nm": [[float(a), float(b)] for a, b in
                                 zip(model.torque_min, model.torque_max)],
            "payload_kg": float(model.payload_mass),
        },
    }


def result_text(plan: Plan) -> str:
    """The text of result.yaml."""
    return yaml.safe_dump(result_dict(plan), sort_keys=False)


def read_plan(result_dir: Path, task: Task) -> PlanRecord:
    """The plan of ``task`` in ``result_dir``/result.yaml.

    Raises:
        ConfigError: the file is missing, lacks a field, holds a number that
            is not finite, or is the plan of another task file or of another
            profile (a hand-edited or mixed-up result).
    """
    path = Path(result_dir) / RESULT_FILE
    if not path.is_file():
        raise ConfigError(f"{path}: file not found (run irb-drake optimize first)")
    try:
        raw = yaml.load(read_text(path), Loader=yaml.SafeLoader)
        delivered = raw.get("delivered")
        record = PlanRecord(
            placement=placement_from_record(raw["placement"]),
            coefficients=np.array(raw["coefficients"], float).reshape(-1),
            lap_time=float(raw["lap_time_s"]),
            energy=float(raw["energy_J"]),
            delivered=None if delivered is None else Delivered(delivered))
        recorded = raw.get("task_file")
    except (KeyError, TypeError, ValueError, AttributeError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: not a result of irb-drake optimize ({e})") from None
    if recorded and Path(recorded).resolve() != Path(task.source).resolve():
        raise ConfigError(f"{path}: the plan of {recorded}, not of {task.source} (give the "
                          f"--task it was planned for, or plan this one)")
    values = [*record.coefficients, record.lap_time, record.energy,
              *(getattr(record.placement, name) for name in PLACEMENT_NAMES)]
    if not np.all(np.isfinite(values)) or record.lap_time <= 0:
        raise ConfigError(f"{path}: coefficients, lap_time_s, energy_J and placement must be "
                          f"finite, the lap time > 0")
    loaded = raw.get("task_as_loaded")
    # A result from before six-axis plans holds no model: it is the default arm's.
    model = loaded.get("model", DEFAULT_ARM) if isinstance(loaded, dict) else DEFAULT_ARM
    if model != task.arm.name:
        raise ConfigError(f"{path}: a plan of model {model}, but the task is model "
                          f"{task.arm.name} (give the task file it was planned with)")
    if len(record.coefficients) != task.profile.order:
        raise ConfigError(f"{path}: {len(record.coefficients)} coefficients, but the task's "
                          f"profile has {task.profile.order}")
    _check_inputs(path, raw.get("inputs"), task)
    _check_matches(path, record, task)
    return record


def _check_inputs(path: Path, recorded, task: Task) -> None:
    """Refuses a result made from a file (task, robot, tool) that has changed
    since: the plan is of what the file held then (a result from before
    results recorded their inputs is taken as it is).

    Raises:
        ConfigError: naming the file that changed.
    """
    if not isinstance(recorded, dict):
        return
    for role, (file, digest) in task.inputs.items():
        then = recorded.get(role)
        if isinstance(then, dict) and then.get("sha256") not in (None, digest):
            raise ConfigError(f"{path}: planned from another {role.replace('_', ' ')} "
                              f"({then.get('file')}); {file} has changed since: plan it again")


# How far a recorded lap time may be from the one its coefficients give
# (relative): the report grid's quadrature reproduces it to about 1e-15.
LAP_TIME_TOLERANCE = 1e-6


def _check_matches(path: Path, record: PlanRecord, task: Task) -> None:
    """Refuses a result that is not what its own numbers and its task say (a
    hand-edited file): a profile that stops or reverses, a lap time the
    coefficients do not give, a placement outside the task's placement space.

    Raises:
        ConfigError: naming the field.
    """
    profile = sample(task.profile.basis(periodic_grid(task.solver.report_grid_points)),
                     record.coefficients)
    if not np.all(profile.h > 0):
        raise ConfigError(f"{path}: coefficients: the profile stops or reverses (theta_dot "
                          f"{float(np.min(profile.h)):.3g} rad/s somewhere): no lap")
    if abs(profile.lap_time / record.lap_time - 1) > LAP_TIME_TOLERANCE:
        raise ConfigError(f"{path}: lap_time_s: {record.lap_time:g} s, but the coefficients "
                          f"give {profile.lap_time:.6g} s (the file was edited)")
    for v in task.placement:
        value, c = getattr(record.placement, v.name), v.coordinate
        if not v.free and abs(value - v.value) > 1e-9:
            raise ConfigError(f"{path}: placement.{c.key}: {c.to_file(value):g}, but the task "
                              f"holds it at {c.to_file(v.value):g}")
        if v.free and not v.lower - 1e-9 <= value <= v.upper + 1e-9:
            raise ConfigError(f"{path}: placement.{c.key}: {c.to_file(value):g} is outside "
                              f"the task's range [{c.to_file(v.lower):g}, "
                              f"{c.to_file(v.upper):g}]")


def recorded_task_file(result_dir: Path) -> str | None:
    """The task file result.yaml in ``result_dir`` says it is a plan of, or
    None (no result.yaml, or one that does not say)."""
    path = Path(result_dir) / RESULT_FILE
    if not path.is_file():
        return None
    try:
        return yaml.safe_load(path.read_text()).get("task_file")
    except (yaml.YAMLError, AttributeError):
        return None
