"""``irb-drake plot-paths`` from the checkout: ``python scripts/plot_paths.py [options]``
runs it with the same options; what it does is irb_drake/commands/plot_paths.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("plot-paths"))
