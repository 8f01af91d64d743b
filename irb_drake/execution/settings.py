"""Execution settings (irb_drake/execution/execution.yaml): schema and loading.

Controller gains, period and delay; the plant's model error; the ABB
baseline; the simulation; the RAPID export; the report's yearly figures.
"""

import dataclasses
import enum
from pathlib import Path

import numpy as np

from irb_drake.robot.data import Friction
from irb_drake.robot.typed_yaml import Checker, load_typed

DEFAULT_EXECUTION_FILE = Path(__file__).resolve().parent / "execution.yaml"
HOURS_IN_A_LEAP_YEAR = 366 * 24   # the most operating hours a year can have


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
    period_s: float = 0.0
    delay_samples: int = 0
    kp_1_s2: list[float] = dataclasses.field(default_factory=list)
    kd_1_s: list[float] = dataclasses.field(default_factory=list)
    friction_velocity: str = "measured"
    time_keeping_gain: float = 0.0


@dataclasses.dataclass
class PlantData:
    mass_scale: float = 1.0
    friction_scale: float = 1.0


@dataclasses.dataclass
class BaselineData:
    lap_time: str = "plan"
    lap_time_s: float = 0.0
    ramps: bool = False
    ramp_time_s: float = 0.0


@dataclasses.dataclass
class SimulationData:
    stiction_velocity_rad_s: float = 0.0
    accuracy: float = 0.0
    max_step_s: float = 0.0
    min_step_s: float = 0.0
    log_period_s: float = 0.0
    lap_window_tolerance_s: float = 0.0


@dataclasses.dataclass
class RapidData:
    speed: str = ""
    zone: str = ""
    tool: str = ""
    tool_tilt_deg: float = 0.0
    chord_tolerance_mm: float = 0.0


@dataclasses.dataclass
class EconomicsData:
    basis: str = "own_power"
    operating_hours_per_year: float = 0.0
    price_nok_per_kwh: float = 0.0
    co2_kg_per_kwh: float = 0.0
    reference_kwh_per_day: float = 0.0
    reference_co2_t_per_year: float = 0.0


@dataclasses.dataclass
class ExecutionData:
    controller: ControllerData = dataclasses.field(default_factory=ControllerData)
    plant: PlantData = dataclasses.field(default_factory=PlantData)
    baseline: BaselineData = dataclasses.field(default_factory=BaselineData)
    simulation: SimulationData = dataclasses.field(default_factory=SimulationData)
    rapid: RapidData = dataclasses.field(default_factory=RapidData)
    economics: EconomicsData = dataclasses.field(default_factory=EconomicsData)

    @property
    def kp(self) -> np.ndarray:
        return np.array(self.controller.kp_1_s2)

    @property
    def kd(self) -> np.ndarray:
        return np.array(self.controller.kd_1_s)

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


def load_execution(filename: "str | Path" = DEFAULT_EXECUTION_FILE) -> ExecutionData:
    """Reads and validates an execution settings file.

    Raises:
        ConfigError: one line naming the file and field.
    """
    data = load_typed(ExecutionData, filename)
    check = Checker(filename)
    c = data.controller
    check.positive("controller.period_s", c.period_s)
    if c.delay_samples < 0:
        check.fail("controller.delay_samples", f"must be >= 0, got {c.delay_samples}")
    for name in ("kp_1_s2", "kd_1_s"):
        values = getattr(c, name)
        check.length(f"controller.{name}", values, 3)
        for i, v in enumerate(values):
            check.non_negative(f"controller.{name}[{i}]", v)
    check.within("controller.time_keeping_gain", c.time_keeping_gain, 0.0, 1.0)
    check.one_of("controller.friction_velocity", c.friction_velocity, FrictionVelocity)
    check.positive("plant.mass_scale", data.plant.mass_scale)
    check.non_negative("plant.friction_scale", data.plant.friction_scale)
    check.one_of("baseline.lap_time", data.baseline.lap_time, BaselineLapTime)
    check.positive("baseline.lap_time_s", data.baseline.lap_time_s)
    check.positive("baseline.ramp_time_s", data.baseline.ramp_time_s)
    s = data.simulation
    check.positive("simulation.stiction_velocity_rad_s", s.stiction_velocity_rad_s)
    check.positive("simulation.accuracy", s.accuracy)
    check.positive("simulation.max_step_s", s.max_step_s)
    check.positive("simulation.min_step_s", s.min_step_s)
    if not s.min_step_s < s.max_step_s:
        check.fail("simulation.min_step_s", f"must be < simulation.max_step_s = "
                   f"{s.max_step_s:g}, got {s.min_step_s:g}")
    check.positive("simulation.log_period_s", s.log_period_s)
    check.non_negative("simulation.lap_window_tolerance_s", s.lap_window_tolerance_s)
    r = data.rapid
    check.within("rapid.tool_tilt_deg", r.tool_tilt_deg, 0.0, 60.0)
    check.positive("rapid.chord_tolerance_mm", r.chord_tolerance_mm)
    for name in ("speed", "zone", "tool"):
        if not getattr(r, name).isidentifier():
            check.fail(f"rapid.{name}", f"must be a RAPID identifier, got {getattr(r, name)!r}")
    e = data.economics
    check.one_of("economics.basis", e.basis, EconomicsBasis)
    check.within("economics.operating_hours_per_year", e.operating_hours_per_year, 0.0,
                 HOURS_IN_A_LEAP_YEAR)
    check.non_negative("economics.co2_kg_per_kwh", e.co2_kg_per_kwh)
    check.positive("economics.reference_kwh_per_day", e.reference_kwh_per_day)
    check.positive("economics.price_nok_per_kwh", e.price_nok_per_kwh)
    check.positive("economics.reference_co2_t_per_year", e.reference_co2_t_per_year)
    return data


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
