"""Friction identification from constant-speed logs (docs/method.md §2.4 model).

A log holds, per controller sample, t [s] and per joint 1-3 q [rad], q_dot
[rad/s] and the commanded torque tau [N m] (:data:`LOG_COLUMNS`; what an
IRC5 logs as velRaw and trqRefFlt). At constant speed q_ddot = 0, so the
torque is the rigid-body part at (q, q_dot, 0) -- gravity, and centrifugal
terms of the other joints -- plus friction: the plant's inverse dynamics
(robot/dynamics.py, gravity included) is subtracted sample by sample, and
what is left of the moving joint's torque is its friction.

1. **Steady runs** (:func:`steady_runs`): stretches where one of joints
   1-3 moves, the others rest, its acceleration is small and its speed stays
   near the stretch's median; each run gives one point (mean speed, mean
   friction torque).
2. **The fit** (:func:`fit`): per joint, the least squares of the runs'
   friction against tau_f = (Fc + (Fs - Fc) exp(-(v/ws)^2)) sign(v) + Fv v
   as a Drake ``MathematicalProgram`` (a symbolic cost, solved by the
   solver Drake picks), once with both directions mirrored together -- the
   symmetric model the planner uses -- and once per direction where that
   direction has enough runs. The Stribeck velocity enters through
   u = ws / (the slowest run's speed), of order one, for the solver's scaling.
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
from pydrake.solvers import MathematicalProgram, Solve
from pydrake.symbolic import exp

from irb_drake.robot.cache import grid_dynamics
from irb_drake.robot.data import Friction, RobotModel
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.friction import FrictionModel, friction_torque
from irb_drake.robot.typed_yaml import ConfigError, read_csv_rows

JOINTS = 3
# A log's columns, each named with its unit (as trajectory.csv's).
LOG_COLUMNS = (("t_s",) + tuple(f"q{j}_rad" for j in range(1, JOINTS + 1))
               + tuple(f"q_dot{j}_rad_s" for j in range(1, JOINTS + 1))
               + tuple(f"tau{j}_Nm" for j in range(1, JOINTS + 1)))
PARAMETERS = ("Fs", "Fc", "Fv", "ws")
LOG_BLOCK = 256     # log samples per inverse-dynamics call of the grid plant
# The fit's range of u = ws / (the slowest run's speed): from a twentieth of
# the slowest run (a Stribeck hump no run resolves) to ten times the fastest
# (no hump at all). It only keeps the exponent finite: the fits of the
# shipped experiment end far inside it, at u = 2.3-5.5.
STRIBECK_RATIO_LOWER = 0.05
STRIBECK_FASTEST_FACTOR = 10.0


class UnidentifiableLogs(RuntimeError):
    """Logs that do not determine the friction model: too narrow a range of
    speeds, or a fit no joint has (one line, saying what to record instead)."""


class IdentificationError(ConfigError):
    """A log cannot be read, or holds too little to fit (one line: which, why)."""


@dataclasses.dataclass(frozen=True)
class JointLog:
    """One log: (N,) times [s] and (N, 3) q [rad], q_dot [rad/s], tau [N m]."""
    name: str
    t: np.ndarray
    q: np.ndarray
    q_dot: np.ndarray
    tau: np.ndarray


def write_log(log: JointLog, path: Path) -> None:
    """The log as CSV with the header :data:`LOG_COLUMNS` (SI units)."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(LOG_COLUMNS)
        for row in np.column_stack([log.t, log.q, log.q_dot, log.tau]):
            writer.writerow([f"{x:.9g}" for x in row])


def read_table(path: "str | Path", columns: tuple, optional: tuple = ()
               ) -> tuple[np.ndarray, tuple]:
    """The numeric table of a CSV log: its ``columns`` (any order, other
    columns ignored), and ``optional`` too where the file has all of them;
    (rows (N, c), the columns read).

    Raises:
        IdentificationError: a missing file or column, a value no number (one line).
    """
    path = Path(path)
    try:
        rows = read_csv_rows(path)
    except ConfigError as e:
        raise IdentificationError(str(e)) from None
    if not rows:
        raise IdentificationError(f"{path}: empty")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        raise IdentificationError(f"{path}: missing column(s) {', '.join(missing)} "
                                  f"(needs {', '.join(columns)})")
    wanted = tuple(columns) + (tuple(optional) if all(c in header for c in optional) else ())
    index = [header.index(c) for c in wanted]
    try:
        data = np.array([[float(row[i]) for i in index] for row in rows[1:] if row], dtype=float)
    except (ValueError, IndexError) as e:
        raise IdentificationError(f"{path}: a row is not numeric ({e})") from None
    return data.reshape(-1, len(wanted)), wanted


def read_log(path: "str | Path") -> JointLog:
    """A CSV log (:data:`LOG_COLUMNS`, any order, extra columns ignored).

    Raises:
        IdentificationError: missing file or column, a non-numeric value,
            times that do not increase.
    """
    path = Path(path)
    data, _ = read_table(path, LOG_COLUMNS)
    if len(data) < 3 or not np.all(np.isfinite(data)):
        raise IdentificationError(f"{path}: needs at least 3 finite rows")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise IdentificationError(f"{path}: column {LOG_COLUMNS[0]} must increase")
    n = JOINTS
    return JointLog(path.stem, data[:, 0], data[:, 1:1 + n], data[:, 1 + n:1 + 2 * n],
                    data[:, 1 + 2 * n:])


@dataclasses.dataclass(frozen=True)
class Run:
    """A steady run: joint (0-based), mean speed [rad/s] (signed), mean
    friction torque [N m], its samples, the log it is from, the standard
    deviation of its friction samples [N m]."""
    joint: int
    speed: float
    friction: float
    samples: int
    log: str
    scatter: float = 0.0


def friction_residual(dynamics: GridDynamics, log: JointLog) -> np.ndarray:
    """tau - (rigid-body torque at (q, q_dot, 0)) per sample (N, 3) [N m]:
    the friction, wherever the acceleration is zero."""
    return log.tau - dynamics.inverse_dynamics(log.q, log.q_dot, np.zeros_like(log.q))


def steady_runs(dynamics: GridDynamics, log: JointLog, settings) -> list[Run]:
    """The steady runs of one log (``settings``: friction.yaml's identification)."""
    speed = np.abs(log.q_dot)
    moving = np.argmax(speed, axis=1)
    others = np.sort(speed, axis=1)[:, -2]
    accel = np.gradient(log.q_dot, log.t, axis=0)[np.arange(len(log.t)), moving]
    v = log.q_dot[np.arange(len(log.t)), moving]
    candidate = ((others < settings.still_speed_rad_s) & (speed.max(axis=1) >=
                 2 * settings.still_speed_rad_s)
                 & (np.abs(accel) < settings.steady_acceleration_rad_s2))
    residual = None
    runs = []
    start = 0
    N = len(log.t)
    while start < N:
        if not candidate[start]:
            start += 1
            continue
        stop = start
        while (stop + 1 < N and candidate[stop + 1] and moving[stop + 1] == moving[start]
               and np.sign(v[stop + 1]) == np.sign(v[start])):
            stop += 1
        rows = np.arange(start, stop + 1)
        median = np.median(v[rows])
        rows = rows[np.abs(v[rows] - median) <= settings.speed_tolerance * abs(median)]
        if len(rows) and log.t[rows[-1]] - log.t[rows[0]] >= settings.min_steady_s:
            if residual is None:
                residual = friction_residual(dynamics, log)
            j = int(moving[start])
            runs.append(Run(j, float(np.mean(v[rows])), float(np.mean(residual[rows, j])),
                            len(rows), log.name, float(np.std(residual[rows, j]))))
        start = stop + 1
    return runs


@dataclasses.dataclass(frozen=True)
class JointFit:
    """The fitted docs/method.md §2.4 parameters of one joint and direction (+1, -1;
    0: both mirrored together), SI; the fit's residual RMS over its runs."""
    joint: int
    direction: int
    Fs: float
    Fc: float
    Fv: float
    ws: float
    rms: float
    runs: int

    def torque(self, v: np.ndarray) -> np.ndarray:
        """The fitted tau_f at speeds v [rad/s]: robot/friction.py's exact variant."""
        # One joint's Friction; the exact variant reads neither smoothing nor penalty.
        joint = Friction(Fs=np.array([self.Fs]), Fc=np.array([self.Fc]),
                         Fv=np.array([self.Fv]), ws=np.array([self.ws]), smoothing=0.0,
                         penalty_speed=0.0, penalty_torque=np.zeros(1))
        return friction_torque(joint, np.asarray(v, float)[..., None], FrictionModel.EXACT)[..., 0]


def _initial_guess(speed: np.ndarray, torque: np.ndarray) -> np.ndarray:
    """Fs, Fc, Fv, ws to start the fit from (speed > 0): a line through the
    faster half of the runs gives Fc and Fv; the slowest run gives Fs; ws
    where the excess over the line has fallen to 1/e of Fs - Fc."""
    order = np.argsort(speed)
    fast = order[len(order) // 2:]
    Fv, Fc = np.polyfit(speed[fast], torque[fast], 1)
    Fs = max(torque[order[0]], Fc)
    excess = torque - (Fc + Fv * speed)
    below = speed[excess < (Fs - Fc) / np.e]
    ws = float(below.min()) if len(below) else float(speed.max())
    return np.array([Fs, Fc, Fv, ws])


def fit_runs(joint: int, direction: int, runs: list[Run]) -> JointFit:
    """The least-squares fit of ``runs`` (one joint; direction as JointFit's).

    Raises:
        IdentificationError: fewer runs than parameters, or the solver failed.
    """
    if len(runs) < len(PARAMETERS) + 1:
        raise IdentificationError(
            f"joint {joint + 1}: {len(runs)} steady runs, need at least "
            f"{len(PARAMETERS) + 1} at different speeds to fit {', '.join(PARAMETERS)}")
    # Mirrored: a run back (v < 0) is the run out at -v with -tau_f.
    speed = np.array([abs(r.speed) for r in runs])
    torque = np.array([np.sign(r.speed) * r.friction for r in runs])
    scale = float(speed.min())
    guess = _initial_guess(speed, torque)
    prog = MathematicalProgram()
    Fs, Fc, Fv, u = prog.NewContinuousVariables(4, "x")
    model = [Fc + (Fs - Fc) * exp(-(v / (u * scale)) ** 2) + Fv * v for v in speed]
    prog.AddCost(sum((m - t) ** 2 for m, t in zip(model, torque)))
    prog.AddBoundingBoxConstraint(0.0, np.inf, [Fs, Fc, Fv])
    prog.AddBoundingBoxConstraint(STRIBECK_RATIO_LOWER,
                                  STRIBECK_FASTEST_FACTOR * speed.max() / scale, u)
    result = Solve(prog, np.concatenate([guess[:3], [guess[3] / scale]]))
    if not result.is_success():
        raise IdentificationError(f"joint {joint + 1}: the least-squares fit failed "
                                  f"({result.get_solution_result().name})")
    x = result.GetSolution([Fs, Fc, Fv, u])
    fitted = JointFit(joint, direction, float(x[0]), float(x[1]), float(x[2]),
                      float(x[3] * scale), 0.0, len(runs))
    rms = float(np.sqrt(np.mean((fitted.torque(speed) - torque) ** 2)))
    return dataclasses.replace(fitted, rms=rms)


@dataclasses.dataclass(frozen=True)
class Identification:
    """Every joint's fit: ``symmetric`` (both directions together, the
    robot file's) and ``per_direction`` where a direction had enough runs."""
    symmetric: list[JointFit]
    per_direction: list[JointFit]
    runs: list[Run]


def _check_coverage(joint: int, runs: list[Run], settings) -> None:
    """Raises UnidentifiableLogs unless the runs reach the speeds the model
    needs (``settings``: friction.yaml's identification)."""
    speeds = [abs(r.speed) for r in runs]
    if min(speeds) > settings.slowest_run_at_most_rad_s or \
            max(speeds) < settings.fastest_run_at_least_rad_s:
        raise UnidentifiableLogs(
            f"joint {joint + 1}: the steady runs cover {min(speeds):.3g} to {max(speeds):.3g} "
            f"rad/s; the model needs runs at or below {settings.slowest_run_at_most_rad_s:g} "
            f"rad/s (the Stribeck region) and at or above "
            f"{settings.fastest_run_at_least_rad_s:g} rad/s: record runs across that range")


def _check_fit(fit: JointFit, runs: list[Run], model: RobotModel, settings) -> None:
    """Raises UnidentifiableLogs for a fit no joint has: no Coulomb
    friction, a static friction below it, friction beyond the drive's torque
    at full speed, or a residual far above the runs' noise."""
    limit = float(model.torque_max[fit.joint])
    noise = float(np.median([r.scatter / np.sqrt(r.samples) for r in runs]))
    problems = []
    if not fit.Fc > 0:
        problems.append("no Coulomb friction (Fc = 0: is the torque logged, with its sign?)")
    if fit.Fs < fit.Fc:
        problems.append(f"static friction Fs {fit.Fs:.3g} below Fc {fit.Fc:.3g} N m")
    if fit.torque(np.array([model.speed_limit[fit.joint]]))[0] > limit:
        problems.append(f"more friction at full speed than the drive's {limit:g} N m")
    if fit.rms > settings.residual_at_most_noise_times * max(noise, 1e-9):
        problems.append(f"the fit misses the runs by {fit.rms:.3g} N m RMS, "
                        f"{fit.rms / max(noise, 1e-9):.0f} times their noise ({noise:.2g} N m)")
    if problems:
        raise UnidentifiableLogs(f"joint {fit.joint + 1}: " + "; ".join(problems)
                                  + ": no robot file written")


def identify(model: RobotModel, logs: list[JointLog], settings) -> Identification:
    """The friction of joints 1-3 from ``logs`` (gravity removed through the
    plant of ``model``).

    Raises:
        IdentificationError: a joint has too few steady runs, or a fit failed.
        UnidentifiableLogs: a joint's runs do not cover the model's speeds, or
            its fit is of no joint (:func:`_check_fit`).
    """
    dynamics = grid_dynamics(model, LOG_BLOCK)
    runs = [r for log in logs for r in steady_runs(dynamics, log, settings)]
    symmetric, per_direction = [], []
    for j in range(JOINTS):
        mine = [r for r in runs if r.joint == j]
        if mine:
            _check_coverage(j, mine, settings)
        symmetric.append(fit_runs(j, 0, mine))
        _check_fit(symmetric[-1], mine, model, settings)
        for direction in (1, -1):
            one_way = [r for r in mine if np.sign(r.speed) == direction]
            if len(one_way) >= max(settings.min_runs_per_direction, len(PARAMETERS) + 1):
                per_direction.append(fit_runs(j, direction, one_way))
    return Identification(symmetric, per_direction, runs)
