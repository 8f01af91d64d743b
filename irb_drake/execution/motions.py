"""The three motions of a task executed and measured (SPEC 4.2-4.3).

Reads a plan's result.yaml, builds the optimised motion and the two ABB
baselines (same plane, horizontal), executes each in the Diagram of
diagram.py; and the comparison of SPEC 4.3. Writing the results is
output/execution_report.py's.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import yaml

from irb_drake.execution.baseline import HORIZONTAL, SAME_PLANE, TimeLaw, baseline_placements
from irb_drake.execution.diagram import Execution, Motion
from irb_drake.execution.settings import ExecutionData, baseline_lap_time
from irb_drake.planning.energy import PowerModel
from irb_drake.planning.evaluation import sample_plan
from irb_drake.planning.paths import Placement
from irb_drake.planning.program import grid_dynamics
from irb_drake.planning.task import Task, placement_from_record
from irb_drake.robot.typed_yaml import ConfigError

OPTIMISED = "optimised"
MOTIONS = (OPTIMISED, SAME_PLANE, HORIZONTAL)
# Executed energy is measured the thesis's way, whatever the task's power model.
EXECUTED_POWER = PowerModel("abs_per_joint")


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    """What execution needs of a result.yaml."""
    placement: Placement
    coefficients: np.ndarray
    lap_time: float                  # [s]
    energy: float                    # true energy per lap [J]


def load_plan_record(result_dir: Path) -> PlanRecord:
    """The plan of ``result_dir``/result.yaml.

    Raises:
        ConfigError: the file is missing or lacks a field.
    """
    path = Path(result_dir) / "result.yaml"
    if not path.is_file():
        raise ConfigError(f"{path}: file not found (run scripts/optimize.py first)")
    try:
        raw = yaml.safe_load(path.read_text())
        return PlanRecord(
            placement=placement_from_record(raw["placement"]),
            coefficients=np.array(raw["coefficients"], float),
            lap_time=float(raw["lap_time_s"]),
            energy=float(raw["energy_J"]))
    except (KeyError, TypeError, ValueError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: not a result of scripts/optimize.py ({e})") from None


def motions(task: Task, settings: ExecutionData, plan: PlanRecord, laps: int) -> list[Motion]:
    """The optimised motion and the two baselines, with planned energies per
    lap (true model, abs_per_joint, on the task's report grid)."""
    dynamics = grid_dynamics(task.robot, task.solver.refine_grid_points)
    n = task.solver.report_grid_points
    b = settings.baseline
    planned = sample_plan(task, plan.placement, plan.coefficients, n, dynamics)
    result = [Motion(OPTIMISED, plan.placement, planned.energy(EXECUTED_POWER),
                     planned.lap_time, coefficients=plan.coefficients)]
    lap = baseline_lap_time(settings, float(planned.lap_time))
    law = TimeLaw(lap, laps, b.ramps, b.ramp_time_s)
    constant = task.profile.constant(lap)
    for name, placement in baseline_placements(plan.placement).items():
        energy = sample_plan(task, placement, constant, n, dynamics).energy(EXECUTED_POWER)
        result.append(Motion(name, placement, energy, lap, law=law))
    return result


# --------------------------------------------------------------- comparison


def comparison(settings: ExecutionData, executions: list[Execution]) -> dict:
    """SPEC 4.3: planned and executed energy per lap, lap time and mean power
    of each motion; savings of the optimised motion per lap and per second;
    yearly cost and CO2 scaled from the horizontal baseline by mean power
    (energy per second), so that motions of different lap times compare per
    unit of working time."""
    eco = settings.economics
    yearly_cost = eco.reference_kwh_per_day * 365 * eco.price_nok_per_kwh
    by_name = {e.name: e for e in executions}
    rows = {}
    reference = by_name[HORIZONTAL]
    for kind in KINDS:
        ref_power = _power(reference, kind)
        for e in executions:
            energy, lap, watts = _energy(e, kind), _lap_time(e, kind), _power(e, kind)
            rows.setdefault(e.name, {})[kind] = {
                "energy_J": energy,
                "lap_time_s": lap,
                "power_W": watts,
                "yearly_cost_NOK": yearly_cost * watts / ref_power,
                "co2_t_per_year": eco.reference_co2_t_per_year * watts / ref_power,
            }
    opt = by_name[OPTIMISED]
    savings = {f"vs_{name}": {
        f"{kind}_{unit}": 100 * (1 - measure(opt, kind) / measure(by_name[name], kind))
        for kind in KINDS for unit, measure in (("per_lap", _energy), ("per_second", _power))}
        for name in (SAME_PLANE, HORIZONTAL)}
    return {"motions": rows, "savings_percent": savings,
            "baseline_lap_time": settings.baseline.lap_time,
            "reference": {"kwh_per_day": eco.reference_kwh_per_day,
                          "price_nok_per_kwh": eco.price_nok_per_kwh,
                          "yearly_cost_NOK": yearly_cost,
                          "co2_t_per_year": eco.reference_co2_t_per_year,
                          "scaled_from": HORIZONTAL, "scaled_by": "power_W"}}


KINDS = ("planned", "executed")


def _energy(e: Execution, kind: str) -> float:
    """Energy per lap [J]."""
    return float(e.planned_energy) if kind == "planned" else e.mean_energy_per_lap


def _lap_time(e: Execution, kind: str) -> float:
    return float(e.planned_lap_time) if kind == "planned" else e.mean_lap_time


def _power(e: Execution, kind: str) -> float:
    """Mean power [W]: energy per lap over lap time."""
    return _energy(e, kind) / _lap_time(e, kind)
