"""The execution side's settings files: execution.yaml (controller, plant
error, baselines, simulation, RAPID, yearly figures), robustness.yaml (the
Monte Carlo spread) and friction.yaml (the friction experiment and its
identification) -- one reader and its checks each.

The execution and Monte Carlo settings are read into the schemas their
modules define (execution/settings.py, execution/robustness.py); the
friction experiment is converted to SI (execution/friction_experiment.py's
:class:`~irb_drake.execution.friction_experiment.Experiment`).
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import GetIntegrationSchemes

from irb_drake.execution import friction_experiment, settings
from irb_drake.execution.dynamics_identification import IdentifyDynamicsData
from irb_drake.execution.friction_experiment import Experiment, IdentificationData
from irb_drake.execution.identification import JOINTS
from irb_drake.execution.settings import (
    BaselineLapTime,
    EconomicsBasis,
    ExecutionData,
    FrictionVelocity,
    Spread,
    loop_spectral_radius,
)
from irb_drake.formats.robot_file import JointFrictionData, check_joint_friction, joint_friction
from irb_drake.planning.studies.excitation import ExcitationData
from irb_drake.robot.typed_yaml import (
    NON_NEGATIVE,
    POSITIVE,
    Checker,
    Range,
    declared,
    load_checked,
)
from irb_drake.robot.units import si

DEFAULT_EXECUTION_FILE = Path(settings.__file__).resolve().parent / "execution.yaml"
DEFAULT_ROBUSTNESS_FILE = Path(settings.__file__).resolve().parent / "robustness.yaml"
DEFAULT_FRICTION_FILE = Path(friction_experiment.__file__).resolve().parent / "friction.yaml"
DEFAULT_DYNAMICS_FILE = Path(settings.__file__).resolve().parent / "dynamics.yaml"
# The largest spectral radius of a joint's sampled error loop the controller
# may have (execution/settings.py, loop_spectral_radius): an error shrinks
# by at least 1 % a sample, i.e. halves within 69 samples (0.28 s at 4 ms).
MAX_LOOP_RADIUS = 0.99
# Fields of an earlier execution.yaml, and where they are now.
EXECUTION_RENAMED = {"simulation.accuracy": "simulation.simulator.accuracy",
                     "simulation.max_step_s": "simulation.simulator.max_step_size"}


# ---------------------------------------------------------------- execution.yaml


def load_execution(filename: "str | Path" = DEFAULT_EXECUTION_FILE) -> ExecutionData:
    """Reads and validates an execution settings file.

    Raises:
        ConfigError: one line naming the file and field.
    """
    return load_checked(ExecutionData, filename, _check_execution, renamed=EXECUTION_RENAMED)


def _check_loop(c: settings.ControllerData, check: Checker) -> None:
    """Each joint's gains, with the period and the delay, make an error die
    out (MAX_LOOP_RADIUS); the error names the damping gain that would."""
    for i, (kp, kd) in enumerate(zip(c.kp_1_s2, c.kd_1_s)):
        radius = loop_spectral_radius(kp, kd, c.period_s, c.delay_samples)
        if radius <= MAX_LOOP_RADIUS:
            continue
        # The best damping at this kp: scanned up to twice the critical 2 sqrt(kp).
        kds = np.linspace(0.0, 4.0 * np.sqrt(kp) + 1.0, 801)
        radii = [loop_spectral_radius(kp, k, c.period_s, c.delay_samples) for k in kds]
        best = int(np.argmin(radii))
        hint = (f"at this kp, kd_1_s[{i}] = {kds[best]:.1f} gives {radii[best]:.4f}"
                if radii[best] <= MAX_LOOP_RADIUS else "lower kp_1_s2 or the delay")
        check.fail(f"controller.kd_1_s[{i}]",
                   f"kp_1_s2 {kp:g} and kd_1_s {kd:g} with period_s {c.period_s:g} and "
                   f"delay_samples {c.delay_samples} make the sampled loop unstable (spectral "
                   f"radius {radius:.4f} > {MAX_LOOP_RADIUS}): {hint}")


def _check_execution(data: ExecutionData, check: Checker) -> None:
    """What relates the execution settings' fields to each other (each
    field's own range is declared on it, execution/settings.py)."""
    c = data.controller
    for name in ("kp_1_s2", "kd_1_s"):
        values = getattr(c, name)
        # Joints 1-3 (the three-joint model's), or all six axes (an arm6 run needs them).
        if len(values) not in (3, 6):
            check.fail(f"controller.{name}", f"must have 3 or 6 entries (joints 1-3, or all six "
                                             f"axes), got {len(values)}")
        if len(values) != len(c.kd_1_s if name == "kp_1_s2" else c.kp_1_s2):
            check.fail(f"controller.{name}", "kp_1_s2 and kd_1_s must have as many entries")
    _check_loop(c, check)
    check.one_of("controller.friction_velocity", c.friction_velocity, FrictionVelocity)
    check.one_of("baseline.lap_time", data.baseline.lap_time, BaselineLapTime)
    s = data.simulation
    sim = s.simulator
    check.one_of("simulation.simulator.integration_scheme", sim.integration_scheme,
                 tuple(GetIntegrationSchemes()))
    check.within("simulation.simulator.accuracy", sim.accuracy, 1e-10, 0.1)
    check.within("simulation.simulator.max_step_size", sim.max_step_size, 1e-5, 1.0)
    if not sim.use_error_control:
        check.fail("simulation.simulator.use_error_control", "must be true (a stall is told by "
                                                             "the error control's steps)")
    check.within("simulation.simulator.start_time", sim.start_time, 0.0, 0.0)
    check.within("simulation.simulator.target_realtime_rate", sim.target_realtime_rate, 0.0,
                 0.0)
    if not s.min_step_s < sim.max_step_size:
        check.fail("simulation.min_step_s", f"must be < simulation.simulator.max_step_size = "
                   f"{sim.max_step_size:g}, got {s.min_step_s:g}")
    r = data.rapid
    for name in ("speed", "zone", "tool"):
        if not getattr(r, name).isidentifier():
            check.fail(f"rapid.{name}", f"must be a RAPID identifier, got {getattr(r, name)!r}")
    if not r.zones_mm:
        check.fail("rapid.zones_mm", "must name at least one zone")
    for name in r.zones_mm:
        if not name.isidentifier():
            check.fail(f"rapid.zones_mm.{name}", "must be a RAPID identifier")
    check.one_of("rapid.zone", r.zone, tuple(r.zones_mm))
    check.one_of("economics.basis", data.economics.basis, EconomicsBasis)

# ---------------------------------------------------------------- robustness.yaml


@dataclasses.dataclass
class MassesData:
    relative_std: float = declared(0.0, NON_NEGATIVE)


@dataclasses.dataclass
class ComData:
    std_mm: float = declared(0.0, NON_NEGATIVE)


@dataclasses.dataclass
class FrictionSpreadData:
    scale_log_std: float = declared(0.0, NON_NEGATIVE)
    parameter_relative_std: float = declared(0.0, NON_NEGATIVE)


@dataclasses.dataclass
class PayloadSpreadData:
    min_kg: float = declared(0.0, NON_NEGATIVE)
    max_kg: float = declared(0.0)


@dataclasses.dataclass
class RobustnessData:
    masses: MassesData = dataclasses.field(default_factory=MassesData)
    com: ComData = dataclasses.field(default_factory=ComData)
    friction: FrictionSpreadData = dataclasses.field(default_factory=FrictionSpreadData)
    payload: PayloadSpreadData = dataclasses.field(default_factory=PayloadSpreadData)
    laps: int = declared(0, Range(1))
    seed: int = 0


def load_robustness(filename: "str | Path" = DEFAULT_ROBUSTNESS_FILE) -> Spread:
    """Reads and validates the Monte Carlo settings.

    Raises:
        ConfigError: one line naming the file and field.
    """
    data = load_checked(RobustnessData, filename, _check_robustness)
    return Spread(mass_relative_std=data.masses.relative_std, com_std=si(data.com, "std_mm"),
                  friction_scale_log_std=data.friction.scale_log_std,
                  friction_parameter_relative_std=data.friction.parameter_relative_std,
                  payload_min=data.payload.min_kg, payload_max=data.payload.max_kg,
                  laps=data.laps, seed=data.seed)


def _check_robustness(data: RobustnessData, check: Checker) -> None:
    check.ordered("payload.min_kg", data.payload.min_kg, "payload.max_kg", data.payload.max_kg)

# ---------------------------------------------------------------- friction.yaml


@dataclasses.dataclass
class SpeedsData:
    min: float = declared(0.0, POSITIVE)
    max: float = declared(0.0)
    count: int = declared(0, Range(2))


@dataclasses.dataclass
class ExperimentData:
    robot_friction: list[JointFrictionData] = dataclasses.field(default_factory=list)
    pose_deg: list[float] = declared([])
    speeds_rad_s: SpeedsData = dataclasses.field(default_factory=SpeedsData)
    steady_s: float = declared(0.0, POSITIVE)
    travel_deg: float = declared(0.0, POSITIVE)
    ramp_s: float = declared(0.0, POSITIVE)
    log_period_s: float = declared(0.0, POSITIVE)
    torque_noise_Nm: float = declared(0.0, NON_NEGATIVE)
    seed: int = 0


@dataclasses.dataclass
class FrictionStudyData:
    experiment: ExperimentData = dataclasses.field(default_factory=ExperimentData)
    identification: IdentificationData = dataclasses.field(default_factory=IdentificationData)


@dataclasses.dataclass(frozen=True)
class FrictionStudy:
    """friction.yaml read: the experiment (SI) and how its logs are identified."""
    experiment: Experiment
    identification: IdentificationData


def load_friction_study(filename: "str | Path" = DEFAULT_FRICTION_FILE) -> FrictionStudy:
    """Reads and validates the friction settings, the experiment in SI.

    Raises:
        ConfigError: one line naming the file and field.
    """
    data = load_checked(FrictionStudyData, filename, _check_friction_study)
    e = data.experiment
    s = e.speeds_rad_s
    return FrictionStudy(
        experiment=Experiment(
            **joint_friction(e.robot_friction), pose=si(e, "pose_deg"),
            speeds=np.geomspace(s.min, s.max, s.count), steady=e.steady_s,
            travel=si(e, "travel_deg"), ramp=e.ramp_s, log_period=e.log_period_s,
            torque_noise=e.torque_noise_Nm, seed=e.seed),
        identification=data.identification)


def _check_friction_study(data: FrictionStudyData, check: Checker) -> None:
    e = data.experiment
    check.length("experiment.robot_friction", e.robot_friction, JOINTS)
    check_joint_friction(check, "experiment.robot_friction", e.robot_friction)
    check.length("experiment.pose_deg", e.pose_deg, JOINTS)
    check.ordered("experiment.speeds_rad_s.min", e.speeds_rad_s.min,
                  "experiment.speeds_rad_s.max", e.speeds_rad_s.max)
    i = data.identification
    for name in ("still_speed_rad_s", "steady_acceleration_rad_s2", "speed_tolerance",
                 "min_steady_s", "slowest_run_at_most_rad_s", "fastest_run_at_least_rad_s",
                 "residual_at_most_noise_times"):
        check.positive(f"identification.{name}", getattr(i, name))
    if i.min_runs_per_direction < 2:
        check.fail("identification.min_runs_per_direction",
                   f"must be >= 2, got {i.min_runs_per_direction}")


# ---------------------------------------------------------------- dynamics.yaml


@dataclasses.dataclass
class ExcitationSimulationData:
    """The simulated log of an excitation run on a "true robot"."""
    log_period_s: float = declared(0.0, POSITIVE)
    torque_noise_Nm: float = declared(0.0, NON_NEGATIVE)
    seed: int = declared(0, Range(0, 2 ** 32 - 1))


@dataclasses.dataclass
class DynamicsStudy:
    """dynamics.yaml: the excitation's design, its simulated log, the identification."""
    excitation: ExcitationData = dataclasses.field(default_factory=ExcitationData)
    simulation: ExcitationSimulationData = dataclasses.field(
        default_factory=ExcitationSimulationData)
    identification: IdentifyDynamicsData = dataclasses.field(
        default_factory=IdentifyDynamicsData)


def _check_dynamics_study(data: DynamicsStudy, check: Checker) -> None:
    e = data.excitation
    check.length("excitation.pose_deg", e.pose_deg, 6)
    check.finite("excitation.pose_deg", e.pose_deg)
    check.length("excitation.acceleration_rad_s2", e.acceleration_rad_s2, 6)
    for i, a in enumerate(e.acceleration_rad_s2):
        check.positive(f"excitation.acceleration_rad_s2[{i}]", a)


def load_dynamics_study(filename: "str | Path" = DEFAULT_DYNAMICS_FILE) -> DynamicsStudy:
    """Reads and validates the excitation and identification settings.

    Raises:
        ConfigError: one line naming the file and field.
    """
    return load_checked(DynamicsStudy, filename, _check_dynamics_study)
