"""The friction experiment, simulated: constant-speed runs of each joint
logged the way an IRC5 logs them, for scripts/identify_friction.py.

Settings (irb_drake/execution/friction.yaml, :func:`load_friction_settings`):
the simulated robot's friction -- on purpose not the data file's -- the
experiment plan and what a log looks like. The plan is the thesis's: each
of joints 1-3 in turn, the others resting at a pose, at each of a
log-spaced set of speeds a run one way and a run back, each speed change a
cosine ramp. Logged every controller sample: the state and the torque
(:func:`run_joint`), with white torque noise (as velRaw and trqRefFlt on
the real robot).
"""


import dataclasses
from pathlib import Path

import numpy as np

from irb_drake.execution.identification import JOINTS, LOG_BLOCK, JointLog
from irb_drake.robot.cache import grid_dynamics
from irb_drake.robot.data import (
    Friction,
    JointFrictionData,
    RobotModel,
    check_joint_friction,
    joint_friction,
)
from irb_drake.robot.friction import FrictionModel, friction_torque
from irb_drake.robot.typed_yaml import Checker, load_typed

DEFAULT_FRICTION_FILE = Path(__file__).resolve().parent / "friction.yaml"


@dataclasses.dataclass
class SpeedsData:
    min: float = 0.0
    max: float = 0.0
    count: int = 0


@dataclasses.dataclass
class ExperimentData:
    robot_friction: list[JointFrictionData] = dataclasses.field(default_factory=list)
    pose_deg: list[float] = dataclasses.field(default_factory=list)
    speeds_rad_s: SpeedsData = dataclasses.field(default_factory=SpeedsData)
    steady_s: float = 0.0
    travel_deg: float = 0.0
    ramp_s: float = 0.0
    log_period_s: float = 0.0
    torque_noise_Nm: float = 0.0
    seed: int = 0

    @property
    def speeds(self) -> np.ndarray:
        """The plan's speeds [rad/s], log-spaced, slowest first."""
        s = self.speeds_rad_s
        return np.geomspace(s.min, s.max, s.count)


@dataclasses.dataclass
class IdentificationData:
    still_speed_rad_s: float = 0.0
    steady_acceleration_rad_s2: float = 0.0
    speed_tolerance: float = 0.0
    min_steady_s: float = 0.0
    min_runs_per_direction: int = 0


@dataclasses.dataclass
class FrictionStudyData:
    experiment: ExperimentData = dataclasses.field(default_factory=ExperimentData)
    identification: IdentificationData = dataclasses.field(default_factory=IdentificationData)


def load_friction_settings(filename: "str | Path" = DEFAULT_FRICTION_FILE
                           ) -> FrictionStudyData:
    """Reads and validates the friction settings.

    Raises:
        ConfigError: one line naming the file and field.
    """
    data = load_typed(FrictionStudyData, filename)
    check = Checker(filename)
    e = data.experiment
    check.length("experiment.robot_friction", e.robot_friction, JOINTS)
    check_joint_friction(check, "experiment.robot_friction", e.robot_friction)
    check.length("experiment.pose_deg", e.pose_deg, JOINTS)
    check.positive("experiment.speeds_rad_s.min", e.speeds_rad_s.min)
    check.ordered("experiment.speeds_rad_s.min", e.speeds_rad_s.min,
                  "experiment.speeds_rad_s.max", e.speeds_rad_s.max)
    if e.speeds_rad_s.count < 2:
        check.fail("experiment.speeds_rad_s.count", f"must be >= 2, got {e.speeds_rad_s.count}")
    for name in ("steady_s", "travel_deg", "ramp_s", "log_period_s"):
        check.positive(f"experiment.{name}", getattr(e, name))
    check.non_negative("experiment.torque_noise_Nm", e.torque_noise_Nm)
    i = data.identification
    for name in ("still_speed_rad_s", "steady_acceleration_rad_s2", "speed_tolerance",
                 "min_steady_s"):
        check.positive(f"identification.{name}", getattr(i, name))
    if i.min_runs_per_direction < 2:
        check.fail("identification.min_runs_per_direction",
                   f"must be >= 2, got {i.min_runs_per_direction}")
    return data


def experiment_friction(settings: ExperimentData, like: Friction) -> Friction:
    """The simulated robot's friction (``like``'s smoothing and penalty kept)."""
    return dataclasses.replace(like, **joint_friction(settings.robot_friction))


# ------------------------------------------------------------------ the plan


@dataclasses.dataclass(frozen=True)
class Piece:
    """The moving joint's speed from v0 to v1 [rad/s] over ``duration`` [s]
    by a cosine ramp (constant when v0 == v1), from time ``start``."""
    start: float
    duration: float
    v0: float
    v1: float

    def at(self, t: float) -> tuple[float, float, float]:
        """(displacement since the piece started, speed, acceleration) at time t."""
        tau = min(max(t - self.start, 0.0), self.duration)
        dv, T = self.v1 - self.v0, self.duration
        blend = 0.5 * (1 - np.cos(np.pi * tau / T))
        shift = self.v0 * tau + 0.5 * dv * (tau - T / np.pi * np.sin(np.pi * tau / T))
        return shift, self.v0 + dv * blend, 0.5 * dv * np.pi / T * np.sin(np.pi * tau / T)


def plan_pieces(settings: ExperimentData) -> list[Piece]:
    """One joint's plan: at each speed, ramp up, a run, ramp through zero to
    the run back, ramp down, with a rest of one ramp between speeds."""
    ramp = settings.ramp_s
    travel = np.radians(settings.travel_deg)
    pieces, t = [], 0.0

    def add(duration, v0, v1):
        nonlocal t
        pieces.append(Piece(t, duration, v0, v1))
        t += duration
    for v in settings.speeds:
        run = min(settings.steady_s, travel / v)
        add(ramp, 0.0, 0.0)
        add(ramp, 0.0, v)
        add(run, v, v)
        add(2 * ramp, v, -v)
        add(run, -v, -v)
        add(ramp, -v, 0.0)
    return pieces


class PlanReference:
    """The plan's motion of joint ``joint``, the others at the pose."""

    def __init__(self, pieces: list[Piece], pose: np.ndarray, joint: int):
        self._pieces = pieces
        self._starts = np.array([p.start for p in pieces])
        self._offsets = np.concatenate([[0.0], np.cumsum([p.at(p.start + p.duration)[0]
                                                          for p in pieces])])
        self._pose = np.asarray(pose, float)
        self._joint = joint

    @property
    def duration(self) -> float:
        last = self._pieces[-1]
        return last.start + last.duration

    def sample(self, t: float) -> tuple[float, float, float]:
        """(q, q_dot, q_ddot) of the moving joint at time t."""
        k = int(np.clip(np.searchsorted(self._starts, t, side="right") - 1, 0,
                        len(self._pieces) - 1))
        shift, v, a = self._pieces[k].at(t)
        return self._pose[self._joint] + self._offsets[k] + shift, v, a


# --------------------------------------------------------------- simulation


def run_joint(model: RobotModel, settings: ExperimentData, joint: int,
              rng: np.random.Generator) -> JointLog:
    """The plan for joint ``joint`` (0-based) on the simulated robot, logged
    every controller sample with torque noise.

    The robot follows the plan exactly (an ideal joint controller), so the
    torque it logs is what the simulated robot needs for that motion: the
    rigid-body torque of its Drake plant at (q, q_dot, q_ddot) plus its
    friction (docs/method.md §2.4, exact sign). CHOICE: a closed-loop simulation of the
    unregularised Stribeck curve is stiff (measured: 0.7x real time with
    sign regularised at 1e-4 rad/s); regularised as execution regularises it
    (0.01 rad/s) it would erase the very curve the logs are for.
    """
    true_robot = dataclasses.replace(model, friction=experiment_friction(settings,
                                                                         model.friction))
    reference = PlanReference(plan_pieces(settings), np.radians(settings.pose_deg), joint)
    t = np.arange(0.0, reference.duration, settings.log_period_s)
    motion = np.array([reference.sample(tk) for tk in t])      # (N, 3): q, q_dot, q_ddot
    n = len(settings.pose_deg)
    q = np.tile(np.radians(settings.pose_deg), (len(t), 1))
    q_dot, q_ddot = np.zeros_like(q), np.zeros_like(q)
    q[:, joint], q_dot[:, joint], q_ddot[:, joint] = motion.T
    tau = grid_dynamics(true_robot, LOG_BLOCK).inverse_dynamics(q, q_dot, q_ddot)
    tau[:, :n] += friction_torque(true_robot.friction, q_dot[:, :n], FrictionModel.EXACT,
                                  direction=q_ddot)
    tau = tau + rng.normal(0.0, settings.torque_noise_Nm, tau.shape)
    return JointLog(name=f"joint{joint + 1}", t=t, q=q, q_dot=q_dot, tau=tau)


def run_experiment(model: RobotModel, settings: ExperimentData) -> list[JointLog]:
    """The plan for each of joints 1-3, one log each (seeded noise)."""
    rng = np.random.default_rng(settings.seed)
    return [run_joint(model, settings, j, rng) for j in range(JOINTS)]
