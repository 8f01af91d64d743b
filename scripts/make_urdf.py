"""Regenerates the URDFs in models/ from the robot data file.

    python scripts/make_urdf.py [--robot models/irb1600_6_12.yaml]
"""

import argparse
import sys

from irb_drake.commands.arguments import exit_codes
from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE, load_robot
from irb_drake.robot.typed_yaml import ConfigError
from irb_drake.robot.urdf import VARIANTS, make_urdf, urdf_path


def main() -> int:
    parser = argparse.ArgumentParser(
        description="Regenerates the URDFs in models/ from the robot data file.")
    parser.add_argument("--robot", default=str(DEFAULT_ROBOT_FILE),
                        help="robot data file (YAML)")
    args = parser.parse_args()
    with exit_codes(bad_input=(ConfigError,)):
        model = load_robot(args.robot)
    for variant in VARIANTS:
        path = urdf_path(variant)
        path.write_text(make_urdf(model, variant))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
