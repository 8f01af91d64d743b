"""Simulates the friction experiment: constant-speed runs of joints 1-3 on a
robot whose friction differs from the data file's, logged like an IRC5.

    python scripts/friction_experiment.py [--settings FILE] [--robot FILE] [--out DIR]

The experiment plan, the simulated robot's friction and the log's sample
time and torque noise are in the settings (default: the package's
friction.yaml); the rest of the robot is the data file's (default: the
package's). Writes DIR/joint1.csv, joint2.csv, joint3.csv (columns t_s,
q1_rad..q3_rad, q_dot1_rad_s..q_dot3_rad_s, tau1_Nm..tau3_Nm) and
DIR/experiment.yaml (the simulated friction and the plan), each atomically (default DIR:
results/friction_experiment). Exit 0 done; 2 bad input.
"""

import argparse
from pathlib import Path

import numpy as np
import yaml

from irb_drake.commands.arguments import RESULTS, exit_codes, writing
from irb_drake.execution.friction_experiment import run_experiment
from irb_drake.execution.identification import write_log
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, friction_row, load_robot
from irb_drake.formats.settings_files import DEFAULT_FRICTION_FILE, load_friction_study
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.robot.typed_yaml import ConfigError


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Simulates the friction experiment: constant-speed runs of joints 1-3, "
                    "logged like an IRC5.")
    parser.add_argument("--settings", default=str(DEFAULT_FRICTION_FILE),
                        help="friction settings: the simulated robot's friction, the plan, "
                             "the log (default: the package's friction.yaml)")
    parser.add_argument("--robot", default=str(DEFAULT_ROBOT_FILE),
                        help="robot data file of everything but the friction (default: the "
                             "package's)")
    parser.add_argument("--out", type=Path, default=RESULTS / "friction_experiment",
                        help="output folder (default results/friction_experiment)")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError)):
        settings = load_friction_study(args.settings).experiment
        model = load_robot(args.robot)
        folder = ResultFolder(args.out).claim()
    with exit_codes(bad_input=()):
        logs = run_experiment(model, settings)
    with writing(folder):
        for log in logs:
            folder.write_with(f"{log.name}.csv", lambda path, log=log: write_log(log, path))
            runs = 2 * len(settings.speeds)
            print(f"{log.name}.csv: {len(log.t)} samples, {log.t[-1]:.1f} s, {runs} runs")
        record = {"robot_file": str(Path(args.robot).resolve()),
                  "settings_file": str(Path(args.settings).resolve()),
                  "robot_friction": [friction_row(*row) for row in zip(
                      settings.Fs, settings.Fc, settings.Fv, settings.ws)],
                  "speeds_rad_s": [float(v) for v in settings.speeds],
                  "pose_deg": [float(v) for v in np.degrees(settings.pose)],
                  "log_period_s": settings.log_period,
                  "torque_noise_Nm": settings.torque_noise, "seed": settings.seed}
        folder.write_text("experiment.yaml", yaml.safe_dump(record, sort_keys=False))
    print(f"wrote {folder.path}/ (simulated friction: "
          + "; ".join(f"joint {j + 1} Fs {Fs:g} Fc {Fc:g} Fv {Fv:g} ws {ws:g}"
                      for j, (Fs, Fc, Fv, ws) in enumerate(zip(
                          settings.Fs, settings.Fc, settings.Fv, settings.ws)))
          + ")")
    return 0
