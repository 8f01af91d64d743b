"""``irb-drake simulate`` from the checkout: ``python scripts/simulate.py [options]``
runs it with the same options; what it does is irb_drake/commands/simulate.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("simulate"))
