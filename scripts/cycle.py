"""``irb-drake cycle`` from the checkout: ``python scripts/cycle.py [options]``
runs it with the same options; what it does is irb_drake/commands/cycle.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("cycle"))
