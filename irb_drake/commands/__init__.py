"""The command line: ``irb-drake <command> [options]`` (the console script a
pip install gives) and ``python -m irb_drake <command> [options]``.

Each command is a module here with a ``main() -> int`` that parses its own
options (scripts/<module>.py runs the same ``main`` from a checkout). This
is the top layer: it may use every other subpackage, and none uses it.
"""

import importlib
import signal
import sys

# command -> its module in this package
COMMANDS = {
    "optimize": "optimize",
    "evaluate": "evaluate",
    "simulate": "simulate",
    "compare": "compare",
    "export-rapid": "export_rapid",
    "pareto": "pareto",
    "placement-map": "placement_map",
    "friction-experiment": "friction_experiment",
    "identify-friction": "identify_friction",
    "excitation": "excitation",
    "identify-dynamics": "identify_dynamics",
    "robustness": "robustness",
    "plot-paths": "plot_paths",
    "cycle": "cycle",
}
PROGRAM = "irb-drake"


def usage() -> str:
    return (f"usage: {PROGRAM} <command> [options]   ({PROGRAM} <command> --help for its "
            f"options)\ncommands: {', '.join(COMMANDS)}")


def main(argv: list[str] | None = None) -> int:
    """Runs the command named first in ``argv`` (default the process's
    arguments) with the rest as its options; its exit code. No command or
    ``--help``: the usage (exit 0 for --help, 2 otherwise); an unknown
    command: one error line, exit 2."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(usage(), file=sys.stdout if argv else sys.stderr)
        return 0 if argv else 2
    name, options = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"error: unknown command {name!r}; one of {', '.join(COMMANDS)}",
              file=sys.stderr)
        return 2
    # Each command's argparse reads its options and its name from sys.argv.
    sys.argv = [f"{PROGRAM} {name}", *options]
    return run(name)


def run(name: str) -> int:
    """Imports command ``name`` (a key of COMMANDS) and runs its ``main``.
    Ctrl-C anywhere -- while Drake loads, between a command's phases -- ends
    with one line and exit 130, as it does inside them
    (commands/arguments.py, exit_codes)."""
    try:
        return _import(f"{__name__}.{COMMANDS[name]}").main()
    except KeyboardInterrupt:
        # Imported here: Ctrl-C may have come while the package was loading.
        from irb_drake.output.files import interrupted_line
        print(interrupted_line(), file=sys.stderr)
        return 130


def _import(module: str):
    """``module`` imported with Ctrl-C held back until it is loaded: a
    SIGINT while a compiled module initialises would leave pydrake printing
    its own critical line and stack (and pybind11 an ImportError); held, it
    arrives as one KeyboardInterrupt once the imports are done (about a
    second). Held for this thread: a command's process has no other before
    its imports, and the threads they start (numpy's) inherit the mask."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        return importlib.import_module(module)
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
