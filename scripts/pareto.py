"""``irb-drake pareto`` from the checkout: ``python scripts/pareto.py [options]``
runs it with the same options; what it does is irb_drake/commands/pareto.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("pareto"))
