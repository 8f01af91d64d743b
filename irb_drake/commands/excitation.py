"""Designs the excitation run that identifies the six-joint dynamics
(docs/method.md §7.1, docs/user_guide.md "Identify your robot").

    irb-drake excitation [--task NAME|FILE] [--robot FILE] [--settings FILE]
                         [--pose-deg Q1,..,Q6] [--true-robot FILE] [--out DIR]

Periodic Fourier trajectories of all six joints, at rest at the settings'
pose at both ends, optimised for the condition number of the base-parameter
regressor inside every joint range, speed, acceleration, torque and
clearance limit of the task's cell (its boxes, the plinth, the floor, the
arm itself; the part off the table). Writes DIR/excitation.csv (t_s, q, q_dot,
q_ddot of each joint, every log period), DIR/excitation.mod (RAPID: MoveAbsJ
to joint targets; executed in the Diagram, its largest deviation from the
design per joint), DIR/excitation.yaml (condition number against the random
runs, the limits' margins, what to log) and
DIR/excitation.png. With --true-robot, the run is executed in the Diagram
on that robot file (its tool the file's payload) under its own controller
and logged as a controller would: DIR/excitation_log.csv, the input of
identify-dynamics.
Exit 0 done; 1 no feasible run, or a simulation that stalls; 2 bad input.
"""

import argparse
import dataclasses
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

from irb_drake.commands.arguments import (  # noqa: E402
    RESULTS,
    add_execution_argument,
    exit_codes,
    writing,
)
from irb_drake.execution.diagram import SimulationStalled  # noqa: E402
from irb_drake.execution.dynamics_identification import write_dynamics_log  # noqa: E402
from irb_drake.execution.excitation_run import run_excitation, run_targets  # noqa: E402
from irb_drake.formats.robot_file import load_robot  # noqa: E402
from irb_drake.formats.settings_files import (  # noqa: E402
    DEFAULT_DYNAMICS_FILE,
    load_dynamics_study,
    load_execution,
)
from irb_drake.formats.task_file import load_task  # noqa: E402
from irb_drake.output.files import OutputError, ResultFolder  # noqa: E402
from irb_drake.output.rapid import joint_run_module  # noqa: E402
from irb_drake.planning.studies.excitation import (  # noqa: E402
    ExcitationProblem,
    design,
    target_spacing,
)
from irb_drake.robot.cell_collision import CellCollision  # noqa: E402
from irb_drake.robot.plant import make_robot  # noqa: E402
from irb_drake.robot.regressor import Regressor, base_parameters  # noqa: E402
from irb_drake.robot.typed_yaml import ConfigError  # noqa: E402

DEFAULT_CELL_TASK = "circle_r15"
# What to log on the controller, for docs/user_guide.md and excitation.yaml.
LOGGING = ("per axis 1-6, every controller sample (4.032 ms on an IRC5): the measured "
           "position and the torque reference (TuneMaster/Test Signal Viewer: 'position' "
           "and 'torque ref filtered'), converted to the joint side: q_joint = q_motor / "
           "ratio and tau_joint = tau_motor * ratio per axis with the gear ratios of "
           "the robot's documentation (axes 5 and 6 also uncoupled where the wrist "
           "couples them); written as t_s, q1_rad..q6_rad, tau1_Nm..tau6_Nm")


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Designs the six-joint excitation run for identify-dynamics.")
    parser.add_argument("--task", default=DEFAULT_CELL_TASK,
                        help=f"the task whose cell and tool the run keeps clear of "
                             f"(default {DEFAULT_CELL_TASK}, as the six-axis cell)")
    parser.add_argument("--robot", type=Path, help="robot data file (default: the task's)")
    parser.add_argument("--settings", default=str(DEFAULT_DYNAMICS_FILE),
                        help="the design's settings (default: the package's dynamics.yaml)")
    parser.add_argument("--pose-deg", type=_pose,
                        help="the pose the run starts and ends at rest at: six joint angles "
                             "[deg], comma-separated (default: the settings' pose_deg)")
    parser.add_argument("--true-robot", type=Path,
                        help="simulate the run on this robot file and log it")
    add_execution_argument(parser, " (the simulated controller)")
    parser.add_argument("--out", type=Path, default=RESULTS / "excitation",
                        help="output folder (default results/excitation)")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError)):
        study = load_dynamics_study(args.settings)
        if args.pose_deg is not None:
            study = dataclasses.replace(study, excitation=dataclasses.replace(
                study.excitation, pose_deg=args.pose_deg))
        task = load_task(args.task, model="arm6")
        prior = load_robot(args.robot) if args.robot else task.robot
        true = load_robot(args.true_robot) if args.true_robot else None
        execution = load_execution(args.execution)
        folder = ResultFolder(args.out).claim()
        arm = task.arm          # a CellArm: the task is loaded as arm6
        tool = arm.tool.tool
        settings = study.excitation
        collision = CellCollision(prior, tool, arm.tool_radius, arm.cell.boxes)
        full = Regressor(prior, tool)
        problem = ExcitationProblem(prior, Regressor(prior, tool, settings.grid_points),
                                    base_parameters(full, prior), collision, settings)
        pose = np.radians(settings.pose_deg)
        margin = np.radians(settings.joint_margin_deg)
        outside = (pose < prior.q_lower + margin) | (pose > prior.q_upper - margin)
        if outside.any():
            j = int(np.argmax(outside))
            low, high = np.degrees([prior.q_lower[j] + margin, prior.q_upper[j] - margin])
            raise ConfigError(f"the pose's joint {j + 1} at {settings.pose_deg[j]:g} deg is not "
                              f"within its range less joint_margin_deg ({low:g} to {high:g} deg)")
        start = collision.closest(pose[None, :])
        if start.clearance < problem.limits.clearance:
            raise ConfigError(f"the pose is {1e3 * start.clearance:.0f} mm from a collision "
                              f"({start.pair}); the run needs {settings.clearance_mm:g} mm")
        designed = design(problem)
        excitation, random = designed.excitation, designed.scaled
    if not excitation.margins.feasible or not np.any(excitation.x):
        print("error: no excitation run keeps every limit from this pose (move the pose "
              "away from the cell's boxes and the joint limits)", file=sys.stderr)
        return 1
    shape, x = excitation.shape, excitation.x
    t = _times(shape.duration, study.simulation.log_period_s)
    q, v, a = shape.states(x, t)
    spacing = target_spacing(settings, problem.limits.acceleration)
    target_times = _times(shape.duration, spacing)
    targets = shape.states(x, target_times)[0]
    # The module's targets run in the Diagram (on the true robot where given).
    with exit_codes(bad_input=(ConfigError,), failed=(SimulationStalled,)):
        executed = true or prior
        deviation = run_targets(shape, x, target_times, targets, lambda: make_robot(
            executed, "arm6", tool=None if true is not None else tool), execution,
            study.simulation.log_period_s)
    record = {
        "condition_number": excitation.condition,
        # Random feasible runs of the same length: each joint scaled to its own
        # limits (the design's start), and random coefficients scaled as a whole.
        "random_runs": {name: {"count": len(runs), "best_condition_number": float(min(runs)),
                               "median_condition_number": float(np.median(runs))}
                        for name, runs in (("joints_scaled", random),
                                           ("plain", designed.plain))},
        "base_parameters": len(problem.base.independent),
        "duration_s": shape.duration, "period_s": shape.period,
        "harmonics": shape.harmonics, "pose_deg": list(settings.pose_deg),
        "margins": {"joint_range_deg": np.degrees(excitation.margins.joint_range).tolist(),
                    "speed_rad_s": excitation.margins.speed.tolist(),
                    "acceleration_rad_s2": excitation.margins.acceleration.tolist(),
                    "torque_Nm": excitation.margins.torque.tolist(),
                    "clearance_mm": 1e3 * excitation.margins.clearance,
                    "closest_pair": excitation.margins.closest_pair},
        "rapid": {"targets": len(targets), "spacing_s": spacing,
                  "chord_error_at_most_deg": settings.rapid_chord_deg,
                  "zone": settings.rapid_zone,
                  # Simulated: the targets through a C2 spline (the controller's
                  # interpolation modelled), tracked by the Diagram's controller.
                  "simulated_deviation_deg": np.degrees(deviation).tolist(),
                  "simulated_on": str(args.true_robot) if true is not None else "the --robot"},
        "log": LOGGING,
        "assumed": list(prior.assumed),
    }
    run = None
    if true is not None:
        with exit_codes(bad_input=(ConfigError,), failed=(SimulationStalled,)):
            run = run_excitation(shape, x, lambda: make_robot(true, "arm6"), execution,
                                 study.simulation.log_period_s,
                                 study.simulation.torque_noise_Nm, study.simulation.seed)
        record["simulated"] = {"true_robot": str(args.true_robot),
                               "tracking_error_deg": np.degrees(run.tracking_error).tolist()}
    with writing(folder):
        header = ["t_s"] + [f"{name}{j}_{unit}" for name, unit in
                            (("q", "rad"), ("q_dot", "rad_s"), ("q_ddot", "rad_s2"))
                            for j in range(1, 7)]
        folder.write_text("excitation.csv", ",".join(header) + "\n" + "\n".join(
            ",".join(f"{value:.9g}" for value in row)
            for row in np.column_stack([t, q, v, a])) + "\n")
        folder.write_text("excitation.mod", joint_run_module(
            "Excite", targets, spacing, settings.rapid_zone))
        folder.write_text("excitation.yaml", yaml.safe_dump(record, sort_keys=False, width=100))
        folder.write_with("excitation.png", lambda path: _plot(t, q, path))
        if run is not None:
            folder.write_with("excitation_log.csv", lambda path: write_dynamics_log(run.log, path))
    print(f"excitation: condition number {excitation.condition:.1f}; the best of {len(random)} "
          f"random feasible runs: {min(random):.1f} with each joint scaled to its limits, "
          f"{min(designed.plain):.1f} scaled as a whole; {shape.duration:g} s; wrote "
          f"{folder.path}")
    return 0


def _pose(text: str) -> list[float]:
    """Six finite joint angles [deg], comma-separated."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected six numbers, got {text!r}") from None
    if len(values) != 6 or not np.all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"expected six finite numbers, got {text!r}")
    return values


def _times(duration: float, step: float) -> np.ndarray:
    """0, step, 2 step, ... and ``duration`` itself [s]: the run ends at rest at the pose."""
    t = np.arange(0.0, duration, step)
    return np.append(t[duration - t > 1e-9 * step], duration)


def _plot(t: np.ndarray, q: np.ndarray, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(9, 4))
    for j in range(q.shape[1]):
        ax.plot(t, np.degrees(q[:, j]), lw=0.8, label=f"q{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("joint [deg]")
    ax.legend(fontsize=7, ncol=6)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
