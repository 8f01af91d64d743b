"""The comparison a plan ends with (docs/method.md §5.3).

Of the executed motions (the plan and each baseline the arm can make):
planned and executed energy per lap, lap time and mean power; the plan's
saving against each baseline per lap and per second; the saving broken
into steps, each a motion the arm can make (the waterfall: the flat
baseline -> the optimised placement at constant speed -> the optimised
profile -> the optimised lap time where it differs); yearly energy, cost
and CO2. Baselines the arm cannot make are listed with the limits they
break, never the base of a saving.
"""

from __future__ import annotations

from irb_drake.execution.diagram import Execution, Motion
from irb_drake.execution.motions import (
    FLAT_LEAST_ENERGY,
    HORIZONTAL,
    OPTIMISED,
    PROFILE_AT_BASELINE,
    SAME_PLANE,
    Baseline,
)
from irb_drake.execution.settings import EconomicsBasis, ExecutionData
from irb_drake.planning.problem.constraints import UNITS
from irb_drake.planning.problem.placement import placement_record

KINDS = ("planned", "executed")
# What the energy of the report is, for its yearly columns.
ENERGY_IS = ("mechanical energy at the joints (sum |tau_j q_dot_j| of the model): drive, "
             "motor and controller losses and standby power are not in it")
DAYS_PER_YEAR = 365.0


def energy(e: Execution, kind: str) -> float:
    """Energy per lap [J]."""
    return float(e.planned_energy) if kind == "planned" else e.mean_energy_per_lap


def lap_time(e: Execution, kind: str) -> float:
    """Lap time [s]."""
    return float(e.planned_lap_time) if kind == "planned" else e.mean_lap_time


def power(e: Execution, kind: str) -> float:
    """Mean power [W]: energy per lap over lap time."""
    return energy(e, kind) / lap_time(e, kind)


def flat_baseline(names) -> str | None:
    """The flat baseline among motion ``names``: around the plan's centre if
    the arm can make it, else the least-energy flat one; None if neither."""
    return next((n for n in (HORIZONTAL, FLAT_LEAST_ENERGY) if n in names), None)


def waterfall_steps(names) -> list[tuple[str, str]]:
    """(step, motion) of the waterfall among the executed motion ``names``:
    each step a motion the arm can make, from the flat baseline to the plan."""
    profile = "optimised profile"
    steps = [("flat baseline", flat_baseline(names)),
             ("optimised placement, constant speed", SAME_PLANE)]
    if PROFILE_AT_BASELINE in names:
        steps += [(profile, PROFILE_AT_BASELINE), ("optimised lap time", OPTIMISED)]
    else:
        steps.append((profile, OPTIMISED))
    return [(step, name) for step, name in steps if name in names]


def waterfall(by_name: dict, kind: str) -> dict:
    """The saving from the first step to the plan, step by step: each step's
    energy per lap [J] and mean power [W], and what it saves on the step
    before, in J and W and in % of the first step's energy per lap and per
    second (so the steps' % add up to the total's)."""
    steps = waterfall_steps(by_name)
    first = by_name[steps[0][1]]
    e0, p0 = energy(first, kind), power(first, kind)
    rows, before = [], None
    for step, name in steps:
        e, p = energy(by_name[name], kind), power(by_name[name], kind)
        row = {"step": step, "motion": name, "energy_J": e, "power_W": p}
        if before is not None:
            saved_j, saved_w = before[0] - e, before[1] - p
            row |= {"saving_J": saved_j, "saving_W": saved_w,
                    "saving_percent_per_lap": 100 * saved_j / e0,
                    "saving_percent_per_second": 100 * saved_w / p0}
        rows.append(row)
        before = (e, p)
    last = by_name[steps[-1][1]]
    total = {"saving_J": e0 - energy(last, kind), "saving_W": p0 - power(last, kind),
             "saving_percent_per_lap": 100 * (1 - energy(last, kind) / e0),
             "saving_percent_per_second": 100 * (1 - power(last, kind) / p0)}
    return {"steps": rows, "total": total}


def yearly(settings: ExecutionData, watts: float, reference_watts: float) -> dict:
    """Yearly energy [kWh], cost [NOK] and CO2 [kg] of a motion of mean power
    ``watts`` [W] (economics.basis of the settings; ``reference_watts``, the
    flat baseline's, for the thesis's reference scaling)."""
    eco = settings.economics
    if settings.economics_basis is EconomicsBasis.OWN_POWER:
        kwh = watts * eco.operating_hours_per_year / 1e3
        co2 = kwh * eco.co2_kg_per_kwh
    else:
        share = watts / reference_watts
        kwh = eco.reference_kwh_per_day * DAYS_PER_YEAR * share
        co2 = eco.reference_co2_t_per_year * 1e3 * share
    return {"yearly_energy_kWh": kwh, "yearly_cost_NOK": kwh * eco.price_nok_per_kwh,
            "yearly_co2_kg": co2}


def limits_record(checks: dict) -> dict:
    """Broken limits (limit -> Check) as the files record them: by how much,
    in which unit, and where (a pair, a point) where the check says."""
    return {n: {"value": float(c.max_violation), "unit": UNITS.get(n, ""),
                **({"where": c.detail} if c.detail else {})} for n, c in checks.items()}


def comparison(settings: ExecutionData, motions: list[Motion], executions: list[Execution],
               baselines: list[Baseline], roles: dict[str, str]) -> dict:
    """The comparison (plain types) of ``executions`` (of ``motions``, in
    order: the plan first); ``baselines`` as chosen (motions.choose_baselines),
    ``roles`` what the motions that are not baselines are."""
    by_name = {e.name: e for e in executions}
    flat = flat_baseline(by_name)
    reference = by_name[flat] if flat else by_name[OPTIMISED]
    why = {b.name: b.why for b in baselines} | roles
    info = {b.name: b.information for b in baselines}
    rows = {}
    for motion in motions:
        e = by_name[motion.name]
        row = {"what": why.get(motion.name, ""), "placement": placement_record(motion.placement),
               "lap_time_s": float(motion.planned_lap_time)}
        for kind in KINDS:
            watts = power(e, kind)
            row[kind] = {"energy_J": energy(e, kind), "lap_time_s": lap_time(e, kind),
                         "power_W": watts, **yearly(settings, watts, power(reference, kind))}
        if info.get(motion.name):
            row["breaks_planner_limits"] = limits_record(info[motion.name])
        rows[motion.name] = row
    opt = by_name[OPTIMISED]
    compared = [b.name for b in baselines if b.name in by_name]
    savings = {f"vs_{name}": {
        f"{kind}_{unit}": 100 * (1 - measure(opt, kind) / measure(by_name[name], kind))
        for kind in KINDS for unit, measure in (("per_lap", energy), ("per_second", power))}
        for name in compared}
    eco = settings.economics
    return {
        "motions": rows,
        "infeasible_baselines": {
            b.name: {"what": b.why, "placement": placement_record(b.placement),
                     "lap_time_s": float(b.lap_time), "breaks": limits_record(b.broken)}
            for b in baselines if not b.feasible},
        "savings_percent": savings,
        "waterfall": {kind: waterfall(by_name, kind) for kind in KINDS} if flat else None,
        "baseline_lap_time": settings.baseline.lap_time,
        "economics": {"basis": eco.basis, "energy_is": ENERGY_IS,
                      "operating_hours_per_year": eco.operating_hours_per_year,
                      "price_nok_per_kwh": eco.price_nok_per_kwh,
                      "co2_kg_per_kwh": eco.co2_kg_per_kwh,
                      **({"reference_kwh_per_day": eco.reference_kwh_per_day,
                          "reference_co2_t_per_year": eco.reference_co2_t_per_year,
                          "scaled_from": flat, "scaled_by": "power_W"}
                         if settings.economics_basis is EconomicsBasis.THESIS_REFERENCE
                         else {})},
    }
