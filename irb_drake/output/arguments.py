"""Command-line argument types shared by the scripts (argparse ``type=``)."""

import argparse


def positive_int(text: str) -> int:
    """An integer >= 1 (a count: starts, jobs, knots)."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value
