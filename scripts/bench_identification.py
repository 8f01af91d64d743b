"""The identification loop on a simulated robot, timed (docs/method.md §7).

The excitation designed (irb-drake excitation's own design, the package's
dynamics.yaml), executed on a "true robot" in the Diagram and logged, the
dynamics identified from that log, an unseen run predicted, and the energy
of a six-axis glue lap (circle_r15, planned with the prior) predicted.

    python scripts/bench_identification.py [--true-robot FILE] [--seed S]

The true robot is FILE (default models/simulated_true_robot.yaml) moved by
seed S (execution/excitation_run.py, moved_robot: masses and friction by up
to 20 %, centres of mass by up to 30 mm), so the run is on a robot no setting
was chosen on. Prints each stage's time, the
condition number against the random runs the design starts from, the
prediction error of the unseen run per joint (against its noiseless torque
and against its log), and the lap's energy by the true robot, the
identified model and the prior.
"""

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from irb_drake.execution.dynamics_identification import identify_dynamics, predict, samples
from irb_drake.execution.excitation_run import moved_robot, run_excitation
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, identified_robot_text, load_robot
from irb_drake.formats.settings_files import load_dynamics_study, load_execution
from irb_drake.formats.task_file import load_task
from irb_drake.output.dynamics_report import torque_error
from irb_drake.planning.optimiser.evaluation import evaluate_plan
from irb_drake.planning.optimiser.search import plan
from irb_drake.planning.studies.excitation import ExcitationProblem, design
from irb_drake.robot.cell_collision import CellCollision
from irb_drake.robot.data import MODELS_DIR
from irb_drake.robot.plant import make_robot
from irb_drake.robot.regressor import Regressor, base_parameters


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--true-robot", type=Path,
                        default=MODELS_DIR / "simulated_true_robot.yaml",
                        help="the robot file the true robot is moved from")
    parser.add_argument("--seed", type=int, default=7,
                        help="seed of the true robot's changes (and of the unseen run)")
    args = parser.parse_args()
    study = load_dynamics_study()
    task = load_task("circle_r15", model="arm6")
    prior, tool = task.robot, task.arm.tool.tool
    true = moved_robot(load_robot(args.true_robot), args.seed)
    e, sim, execution = study.excitation, study.simulation, load_execution()

    start = time.perf_counter()
    regressor = Regressor(prior, tool)
    problem = ExcitationProblem(prior, Regressor(prior, tool, e.grid_points),
                                base_parameters(regressor, prior), CellCollision(
                                    prior, tool, task.arm.tool_radius, task.arm.cell.boxes), e)
    designed = design(problem)
    excitation = designed.excitation
    print(f"design: {time.perf_counter() - start:.1f} s (with the plain random runs), condition "
          f"number {excitation.condition:.1f}, feasible on the dense grid: "
          f"{excitation.margins.feasible}")
    for name, runs in (("each joint scaled to its limits", designed.scaled),
                       ("scaled as a whole", designed.plain)):
        print(f"  {len(runs)} random feasible runs, {name}: best {min(runs):.1f} "
              f"({min(runs) / excitation.condition:.2f}x the design's), median "
              f"{np.median(runs):.1f}")

    def run(x, periods, seed):
        shape = dataclasses.replace(problem.shape, periods=periods)
        return run_excitation(shape, x, lambda: make_robot(true, "arm6"), execution,
                              sim.log_period_s, sim.torque_noise_Nm, seed)
    start = time.perf_counter()
    logged = run(excitation.x, e.periods, sim.seed)
    print(f"simulated run: {problem.shape.duration:g} s in {time.perf_counter() - start:.1f} s, "
          f"largest tracking error per joint [deg] "
          f"{np.round(np.degrees(logged.tracking_error), 3).tolist()}")
    start = time.perf_counter()
    identified = identify_dynamics(prior, regressor, [logged.log], study.identification)
    print(f"identification: {time.perf_counter() - start:.1f} s, {identified.samples} samples, "
          f"{len(identified.base.names)} base parameters, {len(identified.poorly_identified)} "
          f"poorly excited; fit RMS [N m] {np.round(identified.rms, 3).tolist()}")
    unseen = run(problem.random_feasible(np.random.default_rng(args.seed + 1)), 2, sim.seed + 1)
    for name, log in (("noiseless torque", unseen.noiseless), ("its log", unseen.log)):
        s = samples(log, study.identification)
        error = torque_error(predict(identified, prior, regressor, s), s, study.identification)
        print(f"unseen run against {name}: RMS % of range per joint "
              f"{np.round(error['rms_percent_of_range'], 2).tolist()} (every sample: "
              f"{np.round(error['rms_percent_of_range_every_sample'], 2).tolist()})")

    lap = plan(task)
    true_tool = dataclasses.replace(tool, mass=true.payload_mass, com=true.payload_com)
    path = Path(tempfile.mkdtemp()) / "identified.yaml"
    path.write_text(identified_robot_text(DEFAULT_ROBOT_FILE, prior, identified, ["run"], []))

    def energy(model, held):
        arm = dataclasses.replace(task.arm, tool=dataclasses.replace(task.arm.tool, tool=held))
        return evaluate_plan(dataclasses.replace(task, robot=model, arm=arm), lap.placement,
                             lap.coefficients).energy
    E_true = energy(true, true_tool)
    E_identified = energy(load_robot(path), identified.tool(tool))
    print(f"circle_r15 arm6 lap (planned with the prior): true robot {E_true:.2f} J, identified "
          f"{E_identified:.2f} J ({100 * (E_identified / E_true - 1):+.2f} %), prior "
          f"{lap.energy:.2f} J ({100 * (lap.energy / E_true - 1):+.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
