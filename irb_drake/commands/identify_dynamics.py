"""Identifies the six-joint arm's inertial parameters, friction and tool
from excitation logs and writes a robot data file with them
(docs/method.md §7, docs/user_guide.md "Identify your robot").

    irb-drake identify-dynamics LOG [LOG ...] --out ROBOT.yaml [--robot FILE]
                                [--tool FILE] [--validate LOG] [--settings FILE]
                                [--report DIR]

Each LOG is a CSV of t_s, q1_rad..q6_rad, tau1_Nm..tau6_Nm (joint side),
with q_dot1_rad_s.. and q_ddot1_rad_s2.. optional. The robot file (default
the package's) and the tool file (default the glue gun) are the prior: what
the logs cannot determine is taken from them, and named. Writes ROBOT.yaml
(new, or written by this command) and DIR/identification.yaml,
DIR/torque_fit.png (default DIR: results/identification). Exit 0 done; 1
the logs cannot identify (too short, a joint still, a torque column of
zeros, clipped torque, gaps) or no consistent estimate; 2 bad input.
"""

import argparse
import sys
import tempfile
from pathlib import Path

import yaml

from irb_drake.commands.arguments import RESULTS, exit_codes, writing
from irb_drake.execution.dynamics_identification import (
    identify_dynamics,
    predict,
    read_dynamics_log,
    samples,
)
from irb_drake.execution.identification import UnidentifiableLogs
from irb_drake.formats.robot_file import (
    DEFAULT_ROBOT_FILE,
    DYNAMICS_HEADER,
    identified_robot_text,
    load_robot,
)
from irb_drake.formats.settings_files import DEFAULT_DYNAMICS_FILE, load_dynamics_study
from irb_drake.formats.tool_file import DEFAULT_TOOL_FILE, load_tool, tool_file_text
from irb_drake.output.dynamics_report import identification_dict, plot_fit, torque_error
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.robot.regressor import Regressor
from irb_drake.robot.typed_yaml import ConfigError


def _check_target(path: Path) -> None:
    """Refuses to replace a file this command did not write."""
    if path.exists():
        first = path.read_text().splitlines()[:1] if path.is_file() else []
        if not first or not first[0].startswith(DYNAMICS_HEADER):
            raise OutputError(f"{path}: exists and was not written by identify-dynamics; "
                              f"refusing to replace it (choose another --out)")


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Identifies the six-joint dynamics (inertial parameters, friction, tool) "
                    "from excitation logs and writes a robot data file with them.")
    parser.add_argument("logs", nargs="+", type=Path, metavar="LOG",
                        help="CSV logs: t_s, q1_rad..q6_rad, tau1_Nm..tau6_Nm")
    parser.add_argument("--out", type=Path, required=True,
                        help="the robot data file to write (new, or written by this command)")
    parser.add_argument("--robot", type=Path, default=DEFAULT_ROBOT_FILE,
                        help="the prior robot data file (default: the package's)")
    parser.add_argument("--tool", type=Path, default=DEFAULT_TOOL_FILE,
                        help="the prior tool file: the tool on the flange during the logs")
    parser.add_argument("--validate", type=Path, metavar="LOG",
                        help="a log the estimate has not seen: its prediction error is reported")
    parser.add_argument("--settings", default=str(DEFAULT_DYNAMICS_FILE),
                        help="identification settings (default: the package's dynamics.yaml)")
    parser.add_argument("--report", type=Path, default=RESULTS / "identification",
                        help="folder of identification.yaml and torque_fit.png")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError), failed=(UnidentifiableLogs,)):
        settings = load_dynamics_study(args.settings).identification
        prior, tool = load_robot(args.robot), load_tool(args.tool)
        _check_target(args.out)
        _check_target(args.out.parent / f"{args.out.stem}_tool.yaml")
        report = ResultFolder(args.report).claim()
        logs = [read_dynamics_log(path) for path in args.logs]
        validation_log = read_dynamics_log(args.validate) if args.validate else None
        regressor = Regressor(prior, tool)
        result = identify_dynamics(prior, regressor, logs, settings)
        names = [str(p) for p in args.logs]
        assumed = ([f"Stribeck terms (Fs - Fc, ws) of every joint: {args.robot.name}'s "
                    f"(identify-friction's slow runs determine them)"]
                   + [f"poorly excited, taken from {args.robot.name}: {name}"
                      for name in result.poorly_identified])
        text = identified_robot_text(args.robot, prior, result, names, assumed)
        identified_tool = result.tool(tool)
        tool_name = f"{args.out.stem}_tool.yaml"    # checked above
        tool_text = tool_file_text(identified_tool, (
            f"Written by irb-drake identify-dynamics with {args.out.name}: the tool of the "
            f"logs,\nits mass and centre of mass identified, its TCP copied from "
            f"{args.tool.name}."))
        validation, shown = None, samples(logs[0], settings)
        if validation_log is not None:
            shown = samples(validation_log, settings)
            validation = {"log": str(args.validate), **torque_error(
                predict(result, prior, regressor, shown), shown, settings)}
    print(f"{result.samples} samples, {len(result.base.names)} base parameters, "
          f"{len(result.poorly_identified)} poorly excited (taken from the prior)")
    print("joint  fit RMS [N m]  [% of range]  Fc [N m]  Fv [N m s/rad]"
          + ("  validation [% of range]" if validation else ""))
    for j in range(len(result.rms)):
        share = 100 * result.rms[j] / result.torque_range[j]
        line = (f"{j + 1:5d}  {result.rms[j]:13.3f}  {share:12.2f}"
                f"  {result.Fc[j]:8.3f}  {result.Fv[j]:14.3f}")
        if validation:
            line += f"  {validation['rms_percent_of_range'][j]:24.2f}"
        print(line)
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
        args.out.parent.mkdir(parents=True, exist_ok=True)
        ResultFolder(args.out.parent).write_text(args.out.name, text)
        ResultFolder(args.out.parent).write_text(tool_name, tool_text)
    with writing(report):
        report.write_text("identification.yaml", yaml.safe_dump(
            identification_dict(result, names, args.out.resolve(), validation),
            sort_keys=False, width=120))
        report.write_with("torque_fit.png", lambda path: plot_fit(
            shown, predict(result, prior, regressor, shown), path,
            "validation log" if validation else "identification log"))
    print(f"wrote {args.out}, {args.out.parent / tool_name} (the tool: "
          f"{identified_tool.mass:.3f} kg) and {report.path}/identification.yaml, torque_fit.png")
    return 0
