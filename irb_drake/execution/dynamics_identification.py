"""The six-joint arm's inertial parameters and friction from excitation logs
(docs/method.md §7).

A log holds t [s], q [rad] and the commanded torque tau [N m] of all six
joints (:data:`LOG_COLUMNS`; velocities and accelerations too, or derived
here). The estimate:

1. **Derivatives** (:func:`samples`): q, q_dot, q_ddot from a
   Savitzky-Golay filter (a local polynomial fit in a window centred on each
   sample: zero phase, so the derivatives stay in step with the torque),
   then every ``decimate``-th sample.
2. **The regressor**: tau = Y pi + friction, Y from the plant
   (robot/regressor.py), pi the ten parameters of each link 1-6 and of the
   tool; friction per joint Fc sign(q_dot) + Fv q_dot plus the prior's
   Stribeck excess (Fs - Fc) exp(-(q_dot/ws)^2) sign(q_dot) -- CHOICE: Fs and
   ws need the slow constant-speed runs of ``identify-friction``; an
   excitation run passes through zero speed too fast for them, so they stay
   the prior's, and samples slower than ``friction_min_speed`` are left out
   of the joint's rows.
3. **Base parameters** (:func:`base_parameters`): the columns of Y that are
   independent for every motion of this arm, from Y at random states; each
   other parameter is a fixed combination of them. A base parameter is what
   any log can determine; the rest only in those combinations.
4. **Weights**: each joint's rows divided by the RMS residual of an
   unweighted least-squares fit of the base parameters (so a noisy joint
   does not drown a quiet one).
5. **Physically consistent estimate** (:func:`identify_dynamics`): the
   weighted least squares plus a small pull towards the prior model
   (``prior_weight``, relative to the data's own scale), subject to each
   body's pseudo-inertia being positive definite (a semidefinite program in
   Drake's MathematicalProgram, solved by Clarabel, which ships with pip's
   drake). What the log cannot see -- the combinations outside the base
   parameters, and base parameters it excites too little -- comes from the
   prior, never a wild value; the poorly excited ones are named.
"""

import dataclasses
from pathlib import Path

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from irb_drake.execution.identification import (
    IdentificationError,
    UnidentifiableLogs,
    read_table,
)
from irb_drake.robot.data import RobotModel
from irb_drake.robot.plant import PAYLOAD_BODY
from irb_drake.robot.regressor import (
    BaseParameters,
    Regressor,
    base_parameters,
    pseudo_inertia,
    spatial_inertia,
)
from irb_drake.robot.tool import Tool
from irb_drake.robot.typed_yaml import POSITIVE, Range, declared

JOINTS = 6
LOG_COLUMNS = (("t_s",) + tuple(f"q{j}_rad" for j in range(1, JOINTS + 1))
               + tuple(f"tau{j}_Nm" for j in range(1, JOINTS + 1)))
# Optional columns: given, they are used instead of the filter's derivatives.
RATE_COLUMNS = (tuple(f"q_dot{j}_rad_s" for j in range(1, JOINTS + 1))
                + tuple(f"q_ddot{j}_rad_s2" for j in range(1, JOINTS + 1)))


@dataclasses.dataclass
class IdentifyDynamicsData:
    """How logs are turned into a model (dynamics.yaml's ``identification``)."""
    filter_window_s: float = declared(0.0, POSITIVE)
    filter_order: int = declared(0, Range(2, 6))
    decimate: int = declared(0, Range(1))
    friction_min_speed_rad_s: float = declared(0.0, POSITIVE)
    min_duration_s: float = declared(0.0, POSITIVE)
    min_travel_deg: float = declared(0.0, POSITIVE)
    clipped_fraction: float = declared(0.0, Range(0.0, 1.0, above=True))
    saturated_fraction: float = declared(0.0, Range(0.0, 1.0, above=True))
    gap_factor: float = declared(0.0, Range(1.0, above=True))
    prior_weight: float = declared(0.0, POSITIVE)
    pseudo_inertia_margin: float = declared(0.0, POSITIVE)
    poorly_identified_relative_std: float = declared(0.0, POSITIVE)


@dataclasses.dataclass(frozen=True)
class DynamicsLog:
    """One log: (N,) times [s], (N, 6) q [rad] and tau [N m]; q_dot [rad/s]
    and q_ddot [rad/s^2] where the log gives them."""
    name: str
    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    q_dot: np.ndarray | None = None
    q_ddot: np.ndarray | None = None


def write_dynamics_log(log: DynamicsLog, path: Path) -> None:
    """The log as CSV (:data:`LOG_COLUMNS`, and the rates where it has them)."""
    columns = [log.t[:, None], log.q, log.tau]
    header = list(LOG_COLUMNS)
    if log.q_dot is not None:
        columns += [log.q_dot, log.q_ddot]
        header += list(RATE_COLUMNS)
    rows = np.hstack(columns)
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for row in rows:
            f.write(",".join(f"{x:.9g}" for x in row) + "\n")


def read_dynamics_log(path: "str | Path") -> DynamicsLog:
    """A CSV log (:data:`LOG_COLUMNS` in any order, :data:`RATE_COLUMNS`
    optional, other columns ignored).

    Raises:
        IdentificationError: a missing file or column, a value not a finite
            number, times that do not increase (one line each).
    """
    path = Path(path)
    data, wanted = read_table(path, LOG_COLUMNS, RATE_COLUMNS)
    rates = len(wanted) > len(LOG_COLUMNS)
    if len(data) < 3:
        raise IdentificationError(f"{path}: needs at least 3 rows")
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise IdentificationError(f"{path}: row {row + 2}: {wanted[col]} is not a finite number")
    if np.any(np.diff(data[:, 0]) <= 0):
        k = int(np.argmax(np.diff(data[:, 0]) <= 0))
        raise IdentificationError(f"{path}: t_s does not increase at row {k + 3}")
    n = JOINTS
    q, tau = data[:, 1:1 + n], data[:, 1 + n:1 + 2 * n]
    q_dot = data[:, 1 + 2 * n:1 + 3 * n] if rates else None
    q_ddot = data[:, 1 + 3 * n:] if rates else None
    return DynamicsLog(path.stem, data[:, 0], q, tau, q_dot, q_ddot)


def check_log(log: DynamicsLog, model: RobotModel, settings: IdentifyDynamicsData) -> None:
    """Refuses, in one line saying what is missing, a log that cannot
    identify: too short, a joint that does not move, a torque column of
    zeros, torque held at its peak (clipped) or at ``model``'s torque bound
    (saturated), uneven sampling."""
    duration = log.t[-1] - log.t[0]
    if duration < settings.min_duration_s:
        raise UnidentifiableLogs(f"{log.name}: {duration:.3g} s of log; identification needs "
                                 f"at least {settings.min_duration_s:g} s of excitation")
    dt = np.diff(log.t)
    if dt.max() > settings.gap_factor * np.median(dt):
        k = int(np.argmax(dt))
        raise UnidentifiableLogs(f"{log.name}: a gap of {dt[k]:.3g} s at t = {log.t[k]:.3f} s "
                                 f"(samples every {np.median(dt):.3g} s): the derivatives "
                                 f"need an evenly sampled log")
    travel = np.degrees(log.q.max(axis=0) - log.q.min(axis=0))
    for j in range(JOINTS):
        if travel[j] < settings.min_travel_deg:
            raise UnidentifiableLogs(
                f"{log.name}: joint {j + 1} moves {travel[j]:.3g} deg; every joint must move "
                f"at least {settings.min_travel_deg:g} deg (run the designed excitation)")
        tau = log.tau[:, j]
        if not np.any(tau != 0):
            raise UnidentifiableLogs(f"{log.name}: tau{j + 1}_Nm is all zeros (the torque "
                                     f"signal was not logged)")
        if j < len(model.torque_max):
            bound = min(model.torque_max[j], -model.torque_min[j])
            if np.max(np.abs(tau)) >= settings.saturated_fraction * bound:
                raise UnidentifiableLogs(
                    f"{log.name}: tau{j + 1}_Nm reaches {np.max(np.abs(tau)):.4g} N m, the "
                    f"drive's bound ({bound:.4g} N m): saturated torque is not the arm's "
                    f"(lower the excitation's speed or torque_fraction)")
        peak = np.max(np.abs(tau))
        held = np.mean(np.abs(np.abs(tau) - peak) <= 1e-9 * max(peak, 1.0))
        if held > settings.clipped_fraction:
            raise UnidentifiableLogs(
                f"{log.name}: tau{j + 1}_Nm sits at {peak:.4g} N m for {100 * held:.1f} % of "
                f"the log: clipped or saturated torque cannot identify (lower the excitation's "
                f"speed, or log the unfiltered reference)")


@dataclasses.dataclass(frozen=True)
class Samples:
    """States and torques [SI] (N, 6) the estimate is made from."""
    q: np.ndarray
    q_dot: np.ndarray
    q_ddot: np.ndarray
    tau: np.ndarray


def _savitzky_golay(window: int, order: int, dt: float) -> np.ndarray:
    """(3, window) weights that give the value, first and second derivative
    at a window's centre of the least-squares polynomial of ``order``."""
    half = window // 2
    x = np.arange(-half, half + 1) * dt
    V = np.vander(x, order + 1, increasing=True)
    P = np.linalg.pinv(V)             # coefficients of 1, x, x^2 ... from the window
    return np.vstack([P[0], P[1], 2.0 * P[2]])


def samples(log: DynamicsLog, settings: IdentifyDynamicsData) -> Samples:
    """The log's states and torques, filtered (module docstring, step 1),
    the filter's half window cut from each end, decimated."""
    dt = float(np.median(np.diff(log.t)))
    window = 2 * max(int(round(settings.filter_window_s / dt / 2)), settings.filter_order) + 1
    weights = _savitzky_golay(window, settings.filter_order, dt)

    def filtered(x: np.ndarray, row: int) -> np.ndarray:
        # valid-mode correlation: sample k of the output is centred on k + window // 2
        return np.stack([np.correlate(x[:, j], weights[row], mode="valid")
                         for j in range(x.shape[1])], axis=1)

    inner = slice(window // 2, len(log.t) - window // 2)
    keep = slice(None, None, settings.decimate)
    if log.q_dot is not None:
        q, q_dot, q_ddot = log.q[inner], log.q_dot[inner], log.q_ddot[inner]
    else:
        q, q_dot, q_ddot = (filtered(log.q, r) for r in range(3))
    # CHOICE: tau is not filtered: the least squares averages its noise, and a
    # filter would smear the Coulomb step at every reversal over its window.
    tau = log.tau[inner]
    return Samples(q[keep], q_dot[keep], q_ddot[keep], tau[keep])


@dataclasses.dataclass(frozen=True)
class DynamicsIdentification:
    """The estimate (SI): ``pi`` of every body of ``bodies`` (robot/
    regressor.py's order), Coulomb and viscous friction per joint, the base
    parameters with their standard deviations, the fit's torque RMS per
    joint where it moves [N m] (:func:`moving_rms`), and the base parameters
    the logs barely excite (taken from the prior)."""
    bodies: tuple
    pi: np.ndarray
    Fc: np.ndarray
    Fv: np.ndarray
    base: BaseParameters
    beta: np.ndarray
    beta_std: np.ndarray
    beta_prior: np.ndarray
    rms: np.ndarray
    torque_range: np.ndarray
    poorly_identified: tuple
    samples: int

    def body(self, name: str) -> np.ndarray:
        """pi_b of the body called ``name``."""
        k = [b.name for b in self.bodies].index(name)
        return self.pi[10 * k:10 * k + 10]

    def tool(self, like: Tool) -> Tool | None:
        """The identified tool: ``like``'s TCP with the estimate's mass and
        centre of mass (None without a tool body)."""
        if PAYLOAD_BODY not in [b.name for b in self.bodies]:
            return None
        pi = self.body(PAYLOAD_BODY)
        return dataclasses.replace(like, mass=float(pi[0]), com=pi[1:4] / pi[0])


def _friction_columns(v: np.ndarray) -> np.ndarray:
    """(N, 6, 12): joint j's Fc and Fv columns (sign(v_j), v_j) in its rows."""
    N = len(v)
    F = np.zeros((N, JOINTS, 2 * JOINTS))
    for j in range(JOINTS):
        F[:, j, 2 * j] = np.sign(v[:, j])
        F[:, j, 2 * j + 1] = v[:, j]
    return F


def _stribeck_excess(model: RobotModel, v: np.ndarray) -> np.ndarray:
    """The prior's (Fs - Fc) exp(-(v/ws)^2) sign(v), (N, 6) [N m]."""
    fr = model.friction.over(JOINTS)
    return (fr.Fs - fr.Fc) * np.exp(-(v / fr.ws) ** 2) * np.sign(v)


def predict(identification: DynamicsIdentification, model: RobotModel,
            regressor: Regressor, s: Samples) -> np.ndarray:
    """tau [N m] (N, 6) the identified model gives for the states of ``s``."""
    Y = regressor(s.q, s.q_dot, s.q_ddot)
    F = _friction_columns(s.q_dot)
    f = np.column_stack([identification.Fc, identification.Fv]).reshape(-1)
    return Y @ identification.pi + F @ f + _stribeck_excess(model, s.q_dot)


def identify_dynamics(model: RobotModel, regressor: Regressor, logs: list[DynamicsLog],
                      settings: IdentifyDynamicsData) -> DynamicsIdentification:
    """The physically consistent estimate from ``logs`` (module docstring),
    ``model`` the prior (the robot file the logs' robot was thought to be,
    with the tool the regressor carries).

    Raises:
        UnidentifiableLogs: a log that cannot identify (check_log), or no
            consistent estimate (the solver's own words).
    """
    for log in logs:
        check_log(log, model, settings)
    parts = [samples(log, settings) for log in logs]
    s = Samples(*(np.concatenate([getattr(p, f.name) for p in parts])
                  for f in dataclasses.fields(Samples)))
    Y = regressor(s.q, s.q_dot, s.q_ddot)                       # (N, 6, p)
    F = _friction_columns(s.q_dot)                              # (N, 6, 12)
    y = s.tau - _stribeck_excess(model, s.q_dot)
    # A joint's rows near zero speed are left out (module docstring, step 2).
    keep = np.abs(s.q_dot) >= settings.friction_min_speed_rad_s     # (N, 6)
    A_all = np.concatenate([Y, F], axis=2)
    base = base_parameters(regressor, model)
    p = Y.shape[2]
    rms, weights = _weights(A_all, y, keep, base, p)
    rows = [A_all[keep[:, j], j] / weights[j] for j in range(JOINTS)]
    targets = [y[keep[:, j], j] / weights[j] for j in range(JOINTS)]
    A, b = np.vstack(rows), np.concatenate(targets)
    prior = np.concatenate([regressor.prior, _prior_friction(model)])
    x = _consistent_estimate(A, b, prior, len(regressor.bodies), settings)
    pi, friction = x[:p], x[p:].reshape(JOINTS, 2)
    beta, beta_std = _base_statistics(A, b, base, x, p)
    beta_prior = base.of(regressor.prior)
    relative = beta_std / np.maximum(np.abs(beta), 1e-12)
    poorly = tuple(base.names[i] for i in np.flatnonzero(
        relative > settings.poorly_identified_relative_std))
    identification = DynamicsIdentification(
        bodies=regressor.bodies, pi=pi, Fc=friction[:, 0], Fv=friction[:, 1], base=base,
        beta=beta, beta_std=beta_std, beta_prior=beta_prior, rms=np.zeros(JOINTS),
        torque_range=np.ptp(s.tau, axis=0), poorly_identified=poorly, samples=len(s.q))
    residual = predict(identification, model, regressor, s) - s.tau
    return dataclasses.replace(identification, rms=moving_rms(residual, s, settings))


def moving_rms(residual: np.ndarray, s: Samples, settings: IdentifyDynamicsData) -> np.ndarray:
    """RMS [N m] per joint of ``residual`` (N, 6) over the samples where that
    joint moves at ``friction_min_speed`` or faster: where the model's
    friction is defined (at rest a joint holds anything within its static
    friction)."""
    moving = np.abs(s.q_dot) >= settings.friction_min_speed_rad_s
    return np.array([np.sqrt(np.mean(residual[moving[:, j], j] ** 2)) for j in range(JOINTS)])


def _prior_friction(model: RobotModel) -> np.ndarray:
    fr = model.friction.over(JOINTS)
    return np.column_stack([fr.Fc, fr.Fv]).reshape(-1)


def _weights(A_all: np.ndarray, y: np.ndarray, keep: np.ndarray, base: BaseParameters,
             p: int) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's RMS residual of the unweighted base-parameter least
    squares (module docstring, step 4): the rows' weights [N m]."""
    columns = np.concatenate([base.independent, p + np.arange(2 * JOINTS)])
    A = np.vstack([A_all[keep[:, j], j][:, columns] for j in range(JOINTS)])
    b = np.concatenate([y[keep[:, j], j] for j in range(JOINTS)])
    x, *_ = np.linalg.lstsq(A, b, rcond=None)
    residual = b - A @ x
    counts = np.concatenate([[0], np.cumsum(keep.sum(axis=0))])
    rms = np.array([np.sqrt(np.mean(residual[counts[j]:counts[j + 1]] ** 2))
                    for j in range(JOINTS)])
    return rms, np.maximum(rms, 1e-6 * max(rms.max(), 1e-12))


def _consistent_estimate(A: np.ndarray, b: np.ndarray, prior: np.ndarray, bodies: int,
                         settings: IdentifyDynamicsData) -> np.ndarray:
    """argmin |A x - b|^2 + w |D (x - prior)|^2 subject to every body's
    pseudo-inertia >= margin I and every friction coefficient >= 0 (module
    docstring, step 5); D scales each parameter by its column's norm, at
    least their mean, and w = prior_weight:
    the pull is the same small fraction of each parameter's own information,
    and holds at the prior what the data do not see."""
    # The least squares through R of A's QR (p x p instead of rows x p).
    R = np.linalg.qr(np.column_stack([A, b]), mode="r")
    n = A.shape[1]
    Ra, c = R[:n, :n], R[:n, n]
    # A parameter the data barely see (a column of rounding: link 1's mass) is
    # pulled as hard as one of average information, so that it stays the prior's.
    information = np.linalg.norm(A, axis=0) ** 2
    pull = settings.prior_weight * np.maximum(information, information.mean())
    H = Ra.T @ Ra + np.diag(pull)
    g = Ra.T @ c + pull * prior
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(n, "x")
    # 0.5 x' (2H) x - 2 g' x: the cost above less a constant.
    prog.AddQuadraticCost(2.0 * H, -2.0 * g, x, is_convex=True)
    # Friction resists motion: Coulomb and viscous coefficients are >= 0.
    prog.AddBoundingBoxConstraint(0.0, np.inf, x[10 * bodies:])
    margin = settings.pseudo_inertia_margin * np.eye(4)
    # numpy raises spurious floating-point flags building symbolic expressions.
    with np.errstate(all="ignore"):
        for k in range(bodies):
            prog.AddPositiveSemidefiniteConstraint(pseudo_inertia(x[10 * k:10 * k + 10])
                                                   - margin)
    result = ClarabelSolver().Solve(prog)
    if not result.is_success():
        raise UnidentifiableLogs(f"the physically consistent estimate failed: Clarabel says "
                                 f"{result.get_solution_result()}")
    estimate = result.GetSolution(x)
    for k in range(bodies):
        try:
            spatial_inertia(estimate[10 * k:10 * k + 10])
        except RuntimeError as e:
            raise UnidentifiableLogs(f"body {k + 1}'s estimate is not physically valid "
                                     f"({str(e).splitlines()[0]})") from None
    return estimate


def _base_statistics(A: np.ndarray, b: np.ndarray, base: BaseParameters, x: np.ndarray,
                     p: int) -> tuple[np.ndarray, np.ndarray]:
    """The base parameters of the estimate x and their standard deviations
    from the weighted least squares of the base parameters (and friction):
    sigma^2 (A_b' A_b)^-1, sigma^2 the residual variance."""
    columns = np.concatenate([base.independent, p + np.arange(2 * JOINTS)])
    Ab = A[:, columns]
    residual = b - A @ x
    dof = max(len(b) - len(columns), 1)
    sigma2 = float(residual @ residual) / dof
    covariance = sigma2 * np.linalg.pinv(Ab.T @ Ab)
    r = len(base.independent)
    return base.of(x[:p]), np.sqrt(np.maximum(np.diag(covariance)[:r], 0.0))

