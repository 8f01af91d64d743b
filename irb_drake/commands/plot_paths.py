"""Plots the shapes of tasks' paths in their own frames, one panel per task.

    python scripts/plot_paths.py [--task NAME|FILE ...] [--out DIR]

Writes DIR/paths.png atomically (default DIR results/paths; default tasks:
every shipped one). Exit 0 done; 2 bad input.
"""

import argparse
from pathlib import Path

from irb_drake.commands.arguments import RESULTS, exit_codes, writing
from irb_drake.formats.task_file import load_task, shipped_tasks
from irb_drake.output.files import OutputError, ResultFolder
from irb_drake.output.path_figure import plot_paths
from irb_drake.robot.typed_yaml import ConfigError


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Plots the shapes of tasks' paths in their own frames.")
    parser.add_argument("--task", nargs="+", default=None,
                        help="shipped task names or YAML files (default: every shipped task)")
    parser.add_argument("--out", type=Path, default=RESULTS / "paths",
                        help="output folder (default results/paths)")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError, OutputError)):
        tasks = [load_task(name) for name in (args.task or shipped_tasks())]
        folder = ResultFolder(args.out).claim()
    with writing(folder):
        written = folder.write_with("paths.png", lambda path: plot_paths(tasks, path))
    print(f"wrote {written}")
    return 0
