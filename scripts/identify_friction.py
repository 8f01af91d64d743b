"""``irb-drake identify-friction`` from the checkout: ``python scripts/identify_friction.py [options]``
runs it with the same options; what it does is irb_drake/commands/identify_friction.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("identify-friction"))
