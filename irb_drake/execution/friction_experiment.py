"""The friction experiment, simulated: constant-speed runs of each joint
logged the way an IRC5 logs them, for scripts/identify_friction.py.

Settings (irb_drake/execution/friction.yaml, read by formats/settings_files.py):
the simulated robot's friction -- on purpose not the data file's -- the
experiment plan and what a log looks like. The plan is the thesis's: each
of joints 1-3 in turn, the others resting at a pose, at each of a
log-spaced set of speeds a run one way and a run back, each speed change a
cosine ramp. Logged every controller sample: the state and the torque
(:func:`run_joint`), with white torque noise (as velRaw and trqRefFlt on
the real robot).
"""


import dataclasses

import numpy as np

from irb_drake.execution.identification import JOINTS, LOG_BLOCK, JointLog
from irb_drake.robot.cache import grid_dynamics
from irb_drake.robot.data import Friction, RobotModel
from irb_drake.robot.friction import FrictionModel, friction_torque


@dataclasses.dataclass(frozen=True)
class Experiment:
    """The simulated friction experiment (SI)."""
    Fs: np.ndarray            # the simulated robot's friction per joint: [N m]
    Fc: np.ndarray            # [N m]
    Fv: np.ndarray            # [N m s/rad]
    ws: np.ndarray            # [rad/s]
    pose: np.ndarray          # the resting pose of every joint [rad]
    speeds: np.ndarray        # the runs' speeds [rad/s], slowest first
    steady: float             # [s] a run's steady part, at most
    travel: float             # [rad] a run's travel, at most
    ramp: float               # [s] each speed change's cosine ramp
    log_period: float         # [s]
    torque_noise: float       # [N m], standard deviation
    seed: int

    def friction(self, like: Friction) -> Friction:
        """The simulated robot's friction (``like``'s smoothing and penalty kept)."""
        return dataclasses.replace(like, Fs=self.Fs, Fc=self.Fc, Fv=self.Fv, ws=self.ws)


@dataclasses.dataclass
class IdentificationData:
    """How logs are read into steady runs (friction.yaml's ``identification``, SI)."""
    still_speed_rad_s: float = 0.0
    steady_acceleration_rad_s2: float = 0.0
    speed_tolerance: float = 0.0
    min_steady_s: float = 0.0
    min_runs_per_direction: int = 0
    # What the runs must cover, and how well the fit must match them.
    slowest_run_at_most_rad_s: float = 0.0
    fastest_run_at_least_rad_s: float = 0.0
    residual_at_most_noise_times: float = 0.0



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


def plan_pieces(settings: Experiment) -> list[Piece]:
    """One joint's plan: at each speed, ramp up, a run, ramp through zero to
    the run back, ramp down, with a rest of one ramp between speeds."""
    ramp = settings.ramp
    travel = settings.travel
    pieces, t = [], 0.0

    def add(duration, v0, v1):
        nonlocal t
        pieces.append(Piece(t, duration, v0, v1))
        t += duration
    for v in settings.speeds:
        run = min(settings.steady, travel / v)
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


def run_joint(model: RobotModel, settings: Experiment, joint: int,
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
    true_robot = dataclasses.replace(model, friction=settings.friction(model.friction))
    reference = PlanReference(plan_pieces(settings), settings.pose, joint)
    t = np.arange(0.0, reference.duration, settings.log_period)
    motion = np.array([reference.sample(tk) for tk in t])      # (N, 3): q, q_dot, q_ddot
    n = len(settings.pose)
    q = np.tile(settings.pose, (len(t), 1))
    q_dot, q_ddot = np.zeros_like(q), np.zeros_like(q)
    q[:, joint], q_dot[:, joint], q_ddot[:, joint] = motion.T
    tau = grid_dynamics(true_robot, LOG_BLOCK).inverse_dynamics(q, q_dot, q_ddot)
    tau[:, :n] += friction_torque(true_robot.friction, q_dot[:, :n], FrictionModel.EXACT,
                                  direction=q_ddot)
    tau = tau + rng.normal(0.0, settings.torque_noise, tau.shape)
    return JointLog(name=f"joint{joint + 1}", t=t, q=q, q_dot=q_dot, tau=tau)


def run_experiment(model: RobotModel, settings: Experiment) -> list[JointLog]:
    """The plan for each of joints 1-3, one log each (seeded noise)."""
    rng = np.random.default_rng(settings.seed)
    return [run_joint(model, settings, j, rng) for j in range(JOINTS)]
