"""Identifies the friction of joints 1-3 from constant-speed logs and writes
a robot data file with it.

    python scripts/identify_friction.py LOG [LOG ...] --out ROBOT.yaml [--robot FILE]
                                        [--settings FILE] [--report DIR]

Each LOG is a CSV of t_s, q1_rad..q3_rad, q_dot1_rad_s..q_dot3_rad_s,
tau1_Nm..tau3_Nm (extra columns ignored). Gravity and the other rigid-body terms
are removed through the plant of the robot data file (default: the
package's); the steady runs are fitted to the docs/method.md §2.4 model by least
squares (both directions together, and each direction alone where it has
enough runs). Writes ROBOT.yaml -- the data file with friction.joints
replaced, its comments kept -- only if it is new or was written by this
script, and DIR/friction_fit.yaml and DIR/friction_fit.png (default DIR:
results/friction_fit), each atomically. Exit 0 done; 1 the logs do not
determine the model (their speeds do not reach the Stribeck region and a
decade above it, or the fit is of no joint: no Coulomb friction, static
below Coulomb, more than the drive's torque, a residual far above the noise;
nothing is written); 2 bad input (a log, a fit with too few runs, a file it
may not replace).
"""

import argparse
import sys
import tempfile
from pathlib import Path

import yaml

from irb_drake.commands.arguments import RESULTS, exit_codes, writing
from irb_drake.execution.identification import UnidentifiableLogs, identify, read_log
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot, robot_file_text
from irb_drake.formats.settings_files import DEFAULT_FRICTION_FILE, load_friction_study
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.friction_report import check_robot_target, fit_dict, plot_fit
from irb_drake.robot.typed_yaml import ConfigError


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Identifies the friction of joints 1-3 from constant-speed logs and "
                    "writes a robot data file with it.")
    parser.add_argument("logs", nargs="+", type=Path, metavar="LOG",
                        help="CSV logs: t_s, q1_rad.., q_dot1_rad_s.., tau1_Nm..")
    parser.add_argument("--out", type=Path, required=True,
                        help="the robot data file to write (new, or written by this script)")
    parser.add_argument("--robot", type=Path, default=DEFAULT_ROBOT_FILE,
                        help="the robot data file the logs' robot is (default: the package's)")
    parser.add_argument("--settings", default=str(DEFAULT_FRICTION_FILE),
                        help="friction settings: what a steady run is (default: the "
                             "package's friction.yaml)")
    parser.add_argument("--report", type=Path, default=RESULTS / "friction_fit",
                        help="folder of friction_fit.yaml and .png (default "
                             "results/friction_fit)")
    args = parser.parse_args()
    # IdentificationError is a ConfigError (exit 2); logs that do not determine
    # the model are a run that could not finish (exit 1): no file is written.
    with exit_codes(bad_input=(ConfigError, OutputError), failed=(UnidentifiableLogs,)):
        settings = load_friction_study(args.settings).identification
        model = load_robot(args.robot)
        check_robot_target(args.out)
        report = ResultFolder(args.report).claim()
        logs = [read_log(path) for path in args.logs]
        result = identify(model, logs, settings)
        names = [str(p) for p in args.logs]
        text = robot_file_text(args.robot, result, names)
    print(f"{len(result.runs)} steady runs in {len(logs)} log(s)")
    print("joint  direction   Fs [N m]  Fc [N m]  Fv [N m s/rad]  ws [rad/s]  RMS [N m]  runs")
    for fit in sorted(result.symmetric + result.per_direction,
                      key=lambda f: (f.joint, -abs(f.direction), -f.direction)):
        direction = {0: "both", 1: "positive", -1: "negative"}[fit.direction]
        print(f"{fit.joint + 1:5d}  {direction:9s}  {fit.Fs:8.3f}  {fit.Fc:8.3f}  "
              f"{fit.Fv:14.3f}  {fit.ws:10.5f}  {fit.rms:9.4f}  {fit.runs:4d}")
    with tempfile.TemporaryDirectory() as scratch:   # the file must load before it is written
        trial = Path(scratch) / args.out.name
        trial.write_text(text)
        try:
            load_robot(trial)
        except ConfigError as e:
            print(f"error: the identified robot file does not load, nothing written: {e}",
                  file=sys.stderr)
            return 1
    with exit_codes(bad_input=(OutputError,)):
        args.out.parent.mkdir(parents=True, exist_ok=True)   # a new --out folder is made
        ResultFolder(args.out.parent).write_text(args.out.name, text)
    with writing(report):
        report.write_text("friction_fit.yaml", yaml.safe_dump(
            fit_dict(result, model.friction, names, args.out.resolve()), sort_keys=False))
        report.write_with("friction_fit.png", lambda path: plot_fit(result, model.friction, path))
    print(f"wrote {args.out} and {report.path}/friction_fit.yaml, friction_fit.png")
    return 0
