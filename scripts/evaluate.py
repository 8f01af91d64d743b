"""``irb-drake evaluate`` from the checkout: ``python scripts/evaluate.py [options]``
runs it with the same options; what it does is irb_drake/commands/evaluate.py's."""

import sys

from irb_drake.commands.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
