"""``irb-drake placement-map`` from the checkout: ``python scripts/placement_map.py [options]``
runs it with the same options; what it does is irb_drake/commands/placement_map.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("placement-map"))
