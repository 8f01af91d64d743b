"""The three motions of a task executed and measured (SPEC 4.2-4.3).

Reads a plan's result.yaml, builds the optimised motion and the two ABB
baselines (same plane, horizontal), executes each in the Diagram of
simulation.py and reports: execution.yaml, a CSV log per motion and a plot
of the three motions on shared axes. Also the comparison of SPEC 4.3.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import yaml

from irb_drake.baseline import TimeLaw, baseline_placements
from irb_drake.config import ConfigError
from irb_drake.dynamics import Dynamics
from irb_drake.energy import PowerModel
from irb_drake.execution_config import ExecutionData
from irb_drake.execution_plots import plot_executions
from irb_drake.paths import Placement
from irb_drake.planner import sample_plan
from irb_drake.plant import make_robot
from irb_drake.profiles import constant_speed
from irb_drake.report import atomic_directory, versions, write_table
from irb_drake.simulation import Execution, Motion
from irb_drake.task import Task

OPTIMISED = "optimised"
MOTIONS = (OPTIMISED, "abb_same_plane", "abb_horizontal")
# Executed energy is measured the thesis's way, whatever the task's power model.
EXECUTED_POWER = PowerModel("abs_per_joint")


@dataclasses.dataclass(frozen=True)
class PlanRecord:
    """What execution needs of a result.yaml."""
    placement: Placement
    coefficients: np.ndarray
    lap_time: float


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
        p = raw["placement"]
        return PlanRecord(
            placement=Placement(alpha=np.radians(p["alpha_deg"]), gamma=np.radians(p["gamma_deg"]),
                                x_c=float(p["x_c_m"]), y_c=float(p["y_c_m"]),
                                z_c=float(p["z_c_m"])),
            coefficients=np.array(raw["coefficients"], float),
            lap_time=float(raw["lap_time_s"]))
    except (KeyError, TypeError, ValueError, yaml.YAMLError) as e:
        raise ConfigError(f"{path}: not a result of scripts/optimize.py ({e})") from None


def motions(task: Task, settings: ExecutionData, plan: PlanRecord, laps: int) -> list[Motion]:
    """The optimised motion and the two baselines, with planned energies per
    lap (true model, abs_per_joint, on the task's report grid)."""
    dynamics = Dynamics(make_robot(task.robot))
    n = task.solver.report_grid_points
    b = settings.baseline
    law = TimeLaw(b.lap_time_s, laps, b.ramps, b.ramp_time_s)
    planned = sample_plan(task, plan.placement, plan.coefficients, n, dynamics)
    result = [Motion(OPTIMISED, plan.placement, planned.energy(EXECUTED_POWER),
                     planned.lap_time, coefficients=plan.coefficients)]
    constant = constant_speed(b.lap_time_s, 1)
    for name, placement in baseline_placements(plan.placement).items():
        energy = sample_plan(task, placement, constant, n, dynamics).energy(EXECUTED_POWER)
        result.append(Motion(name, placement, energy, b.lap_time_s, law=law))
    return result


def execution_dict(settings: ExecutionData, executions: list[Execution]) -> dict:
    """The content of execution.yaml."""
    out = {"plant": {"mass_scale": settings.plant.mass_scale,
                     "friction_scale": settings.plant.friction_scale},
           "power_model": EXECUTED_POWER.name, "motions": {}, "versions": versions()}
    for e in executions:
        per_lap = [float(x) for x in e.energy_per_lap]
        mean = float(np.mean(per_lap)) if per_lap else float("nan")
        out["motions"][e.name] = {
            "planned_energy_J": float(e.planned_energy),
            "executed_energy_per_lap_J": per_lap,
            "executed_energy_per_joint_J": [[float(x) for x in lap]
                                            for lap in e.energy_per_lap_per_joint],
            "energy_shift_percent": float(100 * (mean / e.planned_energy - 1)),
            "laps_completed": len(per_lap),
            "lap_end_times_s": [float(x) for x in e.lap_ends],
            "rms_tcp_error_mm": e.rms_tcp_error * 1e3,
            "max_tcp_error_mm": e.max_tcp_error * 1e3,
            "max_joint_error_rad": e.max_joint_error,
            "peak_torque_Nm": [float(x) for x in e.peak_torque],
            "torque_bound_exceeded": e.torque_bound_exceeded,
            "torque_excess_Nm": [float(x) for x in e.torque_excess],
            "wall_time_s": e.wall_time,
            "real_time_factor": e.real_time_factor,
        }
    return out


def log_table(e: Execution) -> tuple[list[str], np.ndarray]:
    """Header and rows of a motion's CSV log (SI)."""
    n = e.q.shape[1]
    header = ["t_s", "theta_rad"]
    header += [f"q{j + 1}_rad" for j in range(n)] + [f"q_dot{j + 1}_rad_s" for j in range(n)]
    header += [f"tau{j + 1}_Nm" for j in range(n)] + [f"power{j + 1}_W" for j in range(n)]
    header += [f"energy{j + 1}_J" for j in range(n)] + ["tcp_error_m"]
    rows = np.hstack([e.t[:, None], e.theta[:, None], e.q, e.q_dot, e.torque,
                      e.torque * e.q_dot, e.energy, e.tcp_error[:, None]])
    return header, rows


def write_execution(settings: ExecutionData, executions: list[Execution], out_dir: Path,
                    html: str | None = None) -> None:
    """execution.yaml, logs and plot into ``out_dir``/execution, atomically."""
    with atomic_directory(Path(out_dir) / "execution") as tmp:
        (tmp / "execution.yaml").write_text(
            yaml.safe_dump(execution_dict(settings, executions), sort_keys=False))
        for e in executions:
            write_table(tmp / f"log_{e.name}.csv", *log_table(e))
        plot_executions(executions, tmp / "execution.png")
        if html is not None:
            (tmp / "animation.html").write_text(html)


# --------------------------------------------------------------- comparison


def comparison(settings: ExecutionData, executions: list[Execution]) -> dict:
    """SPEC 4.3: planned and executed energy per lap, savings of the optimised
    motion, and yearly cost and CO2 scaled from the horizontal baseline."""
    eco = settings.economics
    yearly_cost = eco.reference_kwh_per_day * 365 * eco.price_nok_per_kwh
    by_name = {e.name: e for e in executions}
    rows = {}
    reference = by_name["abb_horizontal"]
    for kind in ("planned", "executed"):
        ref_energy = _energy(reference, kind)
        for e in executions:
            energy = _energy(e, kind)
            rows.setdefault(e.name, {})[kind] = {
                "energy_J": energy,
                "yearly_cost_NOK": yearly_cost * energy / ref_energy,
                "co2_t_per_year": eco.reference_co2_t_per_year * energy / ref_energy,
            }
    opt = by_name[OPTIMISED]
    savings = {f"vs_{name}": {kind: 100 * (1 - _energy(opt, kind) / _energy(by_name[name], kind))
                              for kind in ("planned", "executed")}
               for name in ("abb_same_plane", "abb_horizontal")}
    return {"motions": rows, "savings_percent": savings,
            "reference": {"kwh_per_day": eco.reference_kwh_per_day,
                          "price_nok_per_kwh": eco.price_nok_per_kwh,
                          "yearly_cost_NOK": yearly_cost,
                          "co2_t_per_year": eco.reference_co2_t_per_year,
                          "scaled_from": "abb_horizontal"}}


def _energy(e: Execution, kind: str) -> float:
    if kind == "planned":
        return float(e.planned_energy)
    return float(np.mean(e.energy_per_lap)) if len(e.energy_per_lap) else float("nan")


def comparison_table(table: dict) -> str:
    """The comparison as console text."""
    lines = [f"{'motion':16s} {'planned J':>10s} {'executed J':>11s} "
             f"{'NOK/year':>10s} {'t CO2/year':>11s}   (cost and CO2 from executed)"]
    for name, row in table["motions"].items():
        ex = row["executed"]
        lines.append(f"{name:16s} {row['planned']['energy_J']:10.3f} {ex['energy_J']:11.3f} "
                     f"{ex['yearly_cost_NOK']:10.0f} {ex['co2_t_per_year']:11.1f}")
    for name, s in table["savings_percent"].items():
        lines.append(f"savings {name:22s} planned {s['planned']:6.2f} %   "
                     f"executed {s['executed']:6.2f} %")
    return "\n".join(lines)
