"""A work cycle: the beads of one part, placed once, and what joins them
(docs/method.md §8).

Each bead is a :class:`~irb_drake.planning.problem.task.Task` whose path is
an :class:`~irb_drake.planning.problem.paths.OnPart` (the bead's own shape,
turned and moved in the part's plane); every bead shares the part's
placement space, arm, cell and limits. Between the beads the robot moves
through the air: from ``home`` to the first bead's approach point, from a
bead's retract point to the next one's approach point, back home.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from irb_drake.planning.problem.paths import BEND_SAMPLES
from irb_drake.planning.problem.placement import PlacementSpace
from irb_drake.planning.problem.profiles import periodic_grid
from irb_drake.planning.problem.task import LapWindow, Task


@dataclasses.dataclass(frozen=True)
class Bead:
    """One bead of the part: its name and its task (path on the part, lap window)."""
    name: str
    task: Task


@dataclasses.dataclass(frozen=True)
class Cycle:
    """A validated work cycle in SI units."""
    name: str
    description: str
    source: str                  # the cycle file it was read from
    beads: tuple                 # Bead, in the user's order
    home: np.ndarray             # joint angles [rad], one per joint of the arm
    approach: float              # approach distance along the tool axis [m]
    retract: float               # retract distance along the tool axis [m]
    ramp: float                  # each bead's ramp from and to rest [s]
    window: LapWindow            # the whole cycle's time [s]

    @property
    def placement(self) -> PlacementSpace:
        """The part's placement space (every bead's)."""
        return self.beads[0].task.placement

    def bead(self, name: str) -> Bead:
        """The bead called ``name`` (KeyError: none is)."""
        for b in self.beads:
            if b.name == name:
                return b
        raise KeyError(f"no bead {name!r}")


def on_one_part(beads: tuple[Bead, ...]) -> tuple[Bead, ...]:
    """The beads, each task's arm among the whole part (Arm.on_part): the
    part spans every bead's outline, so that a lap and a move between the
    beads keep clear of all of it, not of their own bead's plate only."""
    outline = np.vstack([b.task.path.local(periodic_grid(BEND_SAMPLES)).p[:, :2]
                         for b in beads])
    bounds = (*map(float, outline.min(axis=0)), *map(float, outline.max(axis=0)))
    return tuple(Bead(b.name, dataclasses.replace(b.task, arm=b.task.arm.on_part(bounds)))
                 for b in beads)
