"""Plants built once per process: every plan, map cell, report and sweep
worker of one process shares them.

A plant (Drake's MultibodyPlant with its contexts) is costly to build and the
same for every job of a sweep; :func:`cached` keeps one per key, per process
and thread (a forked sweep worker inherits what its parent built before the
pool started; planning/optimiser/sweep.py).
"""

from __future__ import annotations

import hashlib
import pickle
import threading
from typing import Any, Callable

from irb_drake.robot.collision import CollisionModel
from irb_drake.robot.data import RobotModel
from irb_drake.robot.dynamics import GridDynamics
from irb_drake.robot.tool import Tool

_LOCAL = threading.local()


def _store() -> dict:
    if not hasattr(_LOCAL, "store"):
        _LOCAL.store = {}
    return _LOCAL.store


def digest(*parts) -> str:
    """A key for :func:`cached`: the hash of the pickled ``parts`` (a robot
    model pickles to the same bytes in every process)."""
    return hashlib.sha1(pickle.dumps(parts)).hexdigest()


def cached(key: str, build: Callable[[], Any]) -> Any:
    """This process's (and thread's) object under ``key``, built on first use."""
    store = _store()
    if key not in store:
        store[key] = build()
    return store[key]


def grid_dynamics(model: RobotModel, instances: int, variant: str = "planning3",
                  tool: Tool | None = None) -> GridDynamics:
    """The grid plant of ``instances`` arms of ``model`` of ``variant``, with
    ``tool`` on each flange when given, built once per process."""
    return cached(digest("grid dynamics", model, instances, variant, tool),
                  lambda: GridDynamics(model, instances, variant, tool))


def collision_model(model: RobotModel, tool_radius: float) -> CollisionModel:
    """The collision model of ``model`` with a tool of ``tool_radius`` [m],
    built once per process."""
    return cached(digest("collision model", model, tool_radius),
                  lambda: CollisionModel(model, tool_radius))
