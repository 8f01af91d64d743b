"""``irb-drake export-rapid`` from the checkout: ``python scripts/export_rapid.py [options]``
runs it with the same options; what it does is irb_drake/commands/export_rapid.py's."""

import sys

from irb_drake.commands import run

if __name__ == "__main__":
    sys.exit(run("export-rapid"))
