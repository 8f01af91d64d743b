"""Execution settings (irb_drake/execution/execution.yaml): their schema.

Controller gains, period and delay; the plant's model error; the ABB
baseline; the simulation; the RAPID export; the report's yearly figures.
formats/settings_files.py reads and checks the file.
"""

import copyreg
import dataclasses
import enum

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from irb_drake.robot.data import Friction
from irb_drake.robot.typed_yaml import NON_NEGATIVE, POSITIVE, ConfigError, Range, declared

# The ranges of what a controller and a simulation of it can be (declared on
# the fields below): an arm controller samples every 0.1-100 ms with a delay
# of a few samples; gains beyond these make the sampled loop diverge at any
# period a controller has; an integrator asked for an accuracy finer than
# 1e-10 or for steps below 10 us (or logging every microsecond) runs for hours
# without a word.
HOURS_IN_A_LEAP_YEAR = 366 * 24   # the most operating hours a year can have


def _simulator_config(fields: dict) -> SimulatorConfig:
    return SimulatorConfig(**fields)


# Drake's SimulatorConfig does not pickle, and a sweep sends the settings to
# its workers (planning/optimiser/sweep.py): pickled by its fields.
copyreg.pickle(SimulatorConfig, lambda config: (_simulator_config, (
    {f.name: getattr(config, f.name) for f in SimulatorConfig.__fields__},)))


class FrictionVelocity(enum.Enum):
    """The velocity at which the controller evaluates its friction model."""
    MEASURED = "measured"     # the measured q_dot, predicted over the delay (the method's)
    REFERENCE = "reference"   # phi' theta_dot of the reference: a feed-forward


class EconomicsBasis(enum.Enum):
    """How the comparison's yearly energy, cost and CO2 are computed."""
    OWN_POWER = "own_power"                # each motion's own mean power x operating hours
    THESIS_REFERENCE = "thesis_reference"  # the thesis's 300 kWh a day given to the flat
                                           # baseline, the others scaled by mean power


class BaselineLapTime(enum.Enum):
    PLAN = "plan"     # the optimised plan's own lap time
    FIXED = "fixed"   # baseline.lap_time_s


@dataclasses.dataclass
class ControllerData:
    period_s: float = declared(0.0, Range(1e-4, 0.1))
    delay_samples: int = declared(0, Range(0, 50))
    kp_1_s2: list[float] = declared([], Range(0.0, 1e6))
    kd_1_s: list[float] = declared([], Range(0.0, 1e4))
    friction_velocity: str = "measured"
    time_keeping_gain: float = declared(0.0, Range(0.0, 1.0))


@dataclasses.dataclass
class PlantData:
    mass_scale: float = declared(1.0, POSITIVE)
    friction_scale: float = declared(1.0, NON_NEGATIVE)


@dataclasses.dataclass
class BaselineData:
    lap_time: str = "plan"
    lap_time_s: float = declared(0.0, Range(1e-2, 3600.0))
    ramps: bool = False
    ramp_time_s: float = declared(0.0, Range(1e-3, 60.0))


@dataclasses.dataclass
class SimulationData:
    stiction_velocity_rad_s: float = declared(0.0, Range(1e-6, 1.0))
    # The integrator: Drake's own settings (scheme, largest step [s], accuracy),
    # applied by ApplySimulatorConfig (execution/diagram.py).
    simulator: SimulatorConfig = dataclasses.field(default_factory=SimulatorConfig)
    min_step_s: float = declared(0.0, Range(1e-12, 1e-2))
    log_period_s: float = declared(0.0, Range(1e-4, 1.0))
    lap_window_tolerance_s: float = declared(0.0, Range(0.0, 10.0))


@dataclasses.dataclass
class RapidData:
    speed: str = ""
    zone: str = ""
    tool: str = ""
    tool_tilt_deg: float = declared(0.0, Range(0.0, 60.0))
    chord_tolerance_mm: float = declared(0.0, POSITIVE)
    joint_chord_tolerance_deg: float = declared(0.0, Range(0.01, 10.0))
    # The controller's predefined zones: name -> TCP zone radius [mm].
    zones_mm: dict[str, float] = declared({}, POSITIVE)


@dataclasses.dataclass
class EconomicsData:
    basis: str = "own_power"
    operating_hours_per_year: float = declared(0.0, Range(0.0, HOURS_IN_A_LEAP_YEAR))
    price_nok_per_kwh: float = declared(0.0, POSITIVE)
    co2_kg_per_kwh: float = declared(0.0, NON_NEGATIVE)
    reference_kwh_per_day: float = declared(0.0, POSITIVE)
    reference_co2_t_per_year: float = declared(0.0, POSITIVE)


@dataclasses.dataclass
class ExecutionData:
    controller: ControllerData = dataclasses.field(default_factory=ControllerData)
    plant: PlantData = dataclasses.field(default_factory=PlantData)
    baseline: BaselineData = dataclasses.field(default_factory=BaselineData)
    simulation: SimulationData = dataclasses.field(default_factory=SimulationData)
    rapid: RapidData = dataclasses.field(default_factory=RapidData)
    economics: EconomicsData = dataclasses.field(default_factory=EconomicsData)

    def gains(self, joints: int) -> tuple[np.ndarray, np.ndarray]:
        """Kp [1/s^2] and Kd [1/s] of joints 1..``joints``.

        Raises:
            ConfigError: the file gives fewer (an arm6 run needs all six).
        """
        c = self.controller
        if len(c.kp_1_s2) < joints:
            raise ConfigError(f"controller.kp_1_s2: {len(c.kp_1_s2)} gains, but the arm has "
                              f"{joints} joints (give all six axes' gains for an arm6 run)")
        return np.array(c.kp_1_s2[:joints]), np.array(c.kd_1_s[:joints])

    @property
    def friction_velocity(self) -> FrictionVelocity:
        return FrictionVelocity(self.controller.friction_velocity)

    @property
    def economics_basis(self) -> EconomicsBasis:
        return EconomicsBasis(self.economics.basis)

    @property
    def delay(self) -> float:
        """The input-output delay [s]."""
        return self.controller.delay_samples * self.controller.period_s


def baseline_lap_time(data: ExecutionData, plan_lap_time: float) -> float:
    """The ABB baseline's lap time [s] (baseline.lap_time in the settings)."""
    if BaselineLapTime(data.baseline.lap_time) is BaselineLapTime.PLAN:
        return plan_lap_time
    return data.baseline.lap_time_s


def execution_friction(friction: Friction, data: ExecutionData, scale: float = 1.0
                       ) -> Friction:
    """The friction of execution: the robot's, regularised at the stiction
    velocity (see execution/execution.yaml), Fs, Fc, Fv times ``scale``."""
    return dataclasses.replace(
        friction, Fs=friction.Fs * scale, Fc=friction.Fc * scale, Fv=friction.Fv * scale,
        smoothing=data.simulation.stiction_velocity_rad_s)


def with_plant_error(data: ExecutionData, mass_scale: float | None = None,
                     friction_scale: float | None = None) -> ExecutionData:
    """The settings with the plant's model-error factors replaced."""
    plant = dataclasses.replace(
        data.plant,
        **{k: v for k, v in (("mass_scale", mass_scale), ("friction_scale", friction_scale))
           if v is not None})
    return dataclasses.replace(data, plant=plant)


def loop_spectral_radius(kp: float, kd: float, period: float, delay_samples: int) -> float:
    """The spectral radius of one joint's sampled error loop under this law.

    With the inverse dynamics exact, the tracking error e = q - q_ref obeys
    e'' = u, where u is the commanded feedback acceleration, computed every
    sample T [s] from the state predicted over the delay D = d T,
    u_k = -Kp (e_k + D e'_k) - Kd e'_k (feedback_gain), and held over the
    sample d samples later (the DiscreteTimeDelay). Per sample, exactly:

        e_(k+1)  = e_k + T e'_k + T^2 / 2 u_(k-d)
        e'_(k+1) = e'_k + T u_(k-d)

    a linear map of (e_k, e'_k, u_(k-1), ..., u_(k-d)). An error decays when
    the map's spectral radius is below 1 (by that factor a sample); at 1 or
    above it never dies out or grows: the controller is unstable however
    well the plan is made. The prediction over the delay adds Kp D to the
    damping, which the delayed loop cannot take: Kp 1600 / Kd 80 at 4.032 ms
    and 3 samples gives 1.0022 (an error grows 1.7x a second).
    """
    delay = delay_samples * period
    gain = np.array([kp, kp * delay + kd])
    step = np.array([[1.0, period], [0.0, 1.0]])
    hold = np.array([period ** 2 / 2, period])
    size = 2 + delay_samples
    a = np.zeros((size, size))
    a[:2, :2] = step
    if delay_samples == 0:
        a[:2, :2] -= np.outer(hold, gain)
    else:
        # State (e, e', u_(k-1), ..., u_(k-d)): the oldest command acts now,
        # the newest, -gain (e, e'), enters the queue.
        a[:2, -1] = hold
        a[2, :2] = -gain
        a[3:, 2:-1] = np.eye(delay_samples - 1)
    return float(np.max(np.abs(np.linalg.eigvals(a))))


@dataclasses.dataclass(frozen=True)
class Spread:
    """How the Monte Carlo draws robots around the data file's (SI)."""
    mass_relative_std: float            # each link's mass (and inertia), relative
    com_std: float                      # each link's centre of mass, per axis [m]
    friction_scale_log_std: float       # the common friction factor's log
    friction_parameter_relative_std: float   # each joint's Fs, Fc, Fv, ws, relative
    payload_min: float                  # [kg], uniform in [min, max]
    payload_max: float                  # [kg]
    laps: int                           # laps each motion executes
    seed: int
