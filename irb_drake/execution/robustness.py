"""Monte Carlo robustness: the plan and both baselines executed on robots
that differ from the data file the plan was made with.

Settings (irb_drake/execution/robustness.yaml, read by formats/settings_files.py):
per sample, each link's mass (with its inertia) and centre of mass, the
friction of joints 1-3 (a common log-normal factor times a factor per
parameter) and a payload at the TCP are drawn. All samples are drawn up
front from the seed, in the parent process, so that the sample statistics
are the same on every sweep backend (one job per sample, sweep.py). Each
sample executes the three motions (motions.py) on the drawn robot -- the
controller keeps the data file's model -- and measures executed energy per
lap and per second, lap time, RMS and largest TCP error and how far the
commanded torque exceeds its bounds.
"""

import dataclasses
import math

import numpy as np

from irb_drake.execution.diagram import Motion, SimulationStalled, execute
from irb_drake.execution.identification import JOINTS, PARAMETERS
from irb_drake.execution.motions import OPTIMISED
from irb_drake.execution.settings import ExecutionData, Spread
from irb_drake.planning.optimiser.sweep import ProgressCallback, Sweeper
from irb_drake.planning.problem.task import Task
from irb_drake.robot.data import RobotModel

QUANTITIES = ("energy_per_lap", "energy_per_second", "lap_time", "rms_tcp_error",
              "max_tcp_error", "torque_excess")
UNITS = {"energy_per_lap": "J", "energy_per_second": "W", "lap_time": "s",
         "rms_tcp_error": "m", "max_tcp_error": "m", "torque_excess": "N m"}


@dataclasses.dataclass(frozen=True)
class Sample:
    """One drawn robot: factors on the data file's values (SI)."""
    index: int
    mass_scale: np.ndarray          # (JOINTS,) per moving link
    com_offset: np.ndarray          # (JOINTS, 3) per moving link [m]
    friction_scale: float           # the common factor (on Fs, Fc and Fv)
    friction_factors: np.ndarray    # (JOINTS, len(PARAMETERS)) per joint and parameter
    payload: float                  # [kg]


def draw_samples(settings: Spread, count: int, seed: int | None = None) -> list[Sample]:
    """``count`` samples from ``seed`` (default the settings')."""
    rng = np.random.default_rng(settings.seed if seed is None else seed)
    samples = []
    for k in range(count):
        samples.append(Sample(
            index=k,
            mass_scale=1 + settings.mass_relative_std * rng.standard_normal(JOINTS),
            com_offset=settings.com_std * rng.standard_normal((JOINTS, 3)),
            friction_scale=float(np.exp(settings.friction_scale_log_std
                                        * rng.standard_normal())),
            friction_factors=1 + settings.friction_parameter_relative_std
            * rng.standard_normal((JOINTS, len(PARAMETERS))),
            payload=float(rng.uniform(settings.payload_min, settings.payload_max))))
    return samples


def perturbed(model: RobotModel, sample: Sample) -> RobotModel:
    """The data file's robot with the sample's masses, c.o.m., friction and payload."""
    links = tuple(dataclasses.replace(link, mass=link.mass * s, com=link.com + d,
                                      inertia=link.inertia * s)
                  for link, s, d in zip(model.links, sample.mass_scale, sample.com_offset))
    # The common factor scales the torques, not the Stribeck velocity.
    factors = {name: sample.friction_factors[:, i] * (1.0 if name == "ws"
                                                      else sample.friction_scale)
               for i, name in enumerate(PARAMETERS)}
    friction = dataclasses.replace(model.friction, **{
        name: getattr(model.friction, name) * k for name, k in factors.items()})
    return dataclasses.replace(model, links=links, friction=friction,
                               payload_mass=model.payload_mass + sample.payload)


@dataclasses.dataclass(frozen=True)
class Measure:
    """One motion executed on one sample (SI; nan where no lap completed)."""
    motion: str
    energy_per_lap: float
    energy_per_second: float
    lap_time: float
    rms_tcp_error: float
    max_tcp_error: float
    torque_excess: float            # the largest over joints 1-3 [N m]
    stalled: bool = False           # the simulation stalled (diagram.SimulationStalled)


def run_sample(task: Task, settings: ExecutionData, motions: list[Motion], sample: Sample,
               laps: int) -> list[Measure]:
    """A sweep job: every motion executed on the sample's robot."""
    robot = perturbed(task.robot, sample)
    out = []
    for motion in motions:
        try:
            done = execute(task, settings, motion, laps, robot_model=robot)
        except SimulationStalled:
            # No measure: left out of the statistics, counted as stalled.
            out.append(Measure(motion.name, *[math.nan] * len(QUANTITIES), stalled=True))
            continue
        out.append(Measure(motion.name, done.mean_energy_per_lap, done.energy_per_second,
                           done.mean_lap_time, done.rms_tcp_error, done.max_tcp_error,
                           float(np.max(done.torque_excess))))
    return out


def monte_carlo(task: Task, settings: ExecutionData, motions: list[Motion],
                samples: list[Sample], laps: int, sweeper: Sweeper,
                progress: ProgressCallback | None = None) -> list[list[Measure]]:
    """Every sample's measures, in sample order, on ``sweeper``."""
    return sweeper.map(run_sample, [(task, settings, motions, s, laps) for s in samples],
                       progress)


def _stats(values: np.ndarray) -> dict:
    values = values[np.isfinite(values)]
    if not len(values):
        return {"count": 0}
    p5, p50, p95 = np.percentile(values, [5, 50, 95])
    return {"count": int(len(values)), "mean": float(values.mean()),
            "std": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
            "p5": float(p5), "median": float(p50), "p95": float(p95),
            "min": float(values.min()), "max": float(values.max())}


def saving(results: list[list[Measure]], against: str, quantity: str) -> np.ndarray:
    """Per sample, how much less the optimised motion spends than ``against``
    [%] in ``quantity`` (energy_per_lap or energy_per_second)."""
    out = []
    for measures in results:
        by = {m.motion: m for m in measures}
        mine, theirs = getattr(by[OPTIMISED], quantity), getattr(by[against], quantity)
        out.append(100 * (1 - mine / theirs))
    return np.array(out)


def summary(results: list[list[Measure]]) -> dict:
    """Per motion and quantity the sample statistics; the optimised motion's
    savings against each baseline and how often it beats it."""
    names = [m.motion for m in results[0]]
    out = {"motions": {}, "savings_percent": {}}
    for k, name in enumerate(names):
        out["motions"][name] = {
            f"{q}_{UNITS[q].replace(' ', '')}": _stats(np.array([getattr(r[k], q)
                                                                 for r in results]))
            for q in QUANTITIES} | {"stalled": sum(r[k].stalled for r in results)}
    for against in names[1:]:
        for quantity in ("energy_per_lap", "energy_per_second"):
            values = saving(results, against, quantity)
            finite = values[np.isfinite(values)]
            out["savings_percent"][f"vs_{against}_{quantity}"] = {
                **_stats(values), "beats_fraction": float(np.mean(finite > 0))
                if len(finite) else float("nan")}
    return out
