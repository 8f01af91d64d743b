"""``irb-drake identify-dynamics`` from the checkout: ``python scripts/identify_dynamics.py [options]``
runs it with the same options; what it does is irb_drake/commands/identify_dynamics.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("identify-dynamics"))
