"""``python -m irb_drake <command> [options]``: the command line (irb_drake/commands)."""

import sys

from irb_drake.commands import main

sys.exit(main())
