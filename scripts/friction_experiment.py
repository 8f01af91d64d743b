"""``irb-drake friction-experiment`` from the checkout: ``python scripts/friction_experiment.py [options]``
runs it with the same options; what it does is irb_drake/commands/friction_experiment.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("friction-experiment"))
