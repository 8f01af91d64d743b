"""Command-line arguments shared by the scripts (argparse ``type=`` and groups)."""

import argparse
import os

from irb_drake.planning.sweep import Backend


def positive_int(text: str) -> int:
    """An integer >= 1 (a count: starts, jobs, knots)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_backend_arguments(parser: argparse.ArgumentParser, what: str) -> None:
    """--jobs and --scheduler: where the sweep of ``what`` runs (planning/sweep.py)."""
    parser.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                        help=f"local processes for the {what} (default: all cores)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help=f"run the {what} on the Dask cluster of this scheduler instead "
                             f"(needs the cluster extra)")


def backend(args: argparse.Namespace) -> Backend:
    """The sweep backend the parsed --jobs and --scheduler ask for."""
    return Backend(jobs=args.jobs, scheduler=args.scheduler)
