"""A work cycle's bead order and its time split (docs/method.md §8): pure
arithmetic on the moves' energy tables, no robot in it.

**The time split.** Each move (air, approach, retract) can take one of its
durations, each with its energy (nan: a duration it cannot keep its limits
at); the beads take their planned laps. :func:`split` picks one duration per
move so that the moves fit the time the cycle's window leaves them, at the
least energy in all: exact on the tables, by dynamic programming over time
in steps of :data:`TIME_STEP` (each duration rounded up to a whole step, so
the split never overruns the window). A cycle shorter than the window's
shortest waits at home, at rest: no energy with the power models of
energy.py.

**The order.** A bead is closed: it starts and ends at its start point, so
its direction changes only its own energy and the order only the air moves.
Up to :data:`EXHAUSTIVE_BEADS` beads every order is split and the least
energy kept; beyond, a heuristic: the nearest neighbour by each air move's
least energy from home, then 2-opt and or-opt moves (a run of the order
reversed, one bead moved elsewhere) while one lowers the split's energy.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

TIME_STEP = 0.05          # [s] the time split's grid
EXHAUSTIVE_BEADS = 6      # 6! = 720 orders split exhaustively; more: the heuristic


@dataclasses.dataclass(frozen=True)
class MoveTable:
    """One move's choices: durations (D,) [s] and their energies (D,) [J]
    (nan where the move breaks a limit at that duration); ``points``, its
    path's B-spline control points (n, m) [rad], carried along for the
    segment that runs it (None: a move of no length)."""
    durations: np.ndarray
    energies: np.ndarray
    points: np.ndarray | None = None

    def least(self) -> float:
        """Its least energy at any duration [J] (inf if none is feasible)."""
        feasible = self.energies[np.isfinite(self.energies)]
        return float(feasible.min()) if feasible.size else math.inf


@dataclasses.dataclass(frozen=True)
class Split:
    """The chosen duration index of each move, and their energy and time in all."""
    choice: tuple[int, ...]
    energy: float                # [J]
    time: float                  # [s]


def split(moves: list[MoveTable], budget: float) -> Split | None:
    """The least-energy choice of one duration per move with the sum of
    durations at most ``budget`` [s] (None: no feasible choice fits)."""
    steps = int(math.floor(budget / TIME_STEP + 1e-9))
    if steps < 0:
        return None
    # best[k]: least energy of the moves so far in k steps; back[m][k]: move
    # m's duration there.
    best = np.full(steps + 1, math.inf)
    best[0] = 0.0
    back = []
    for move in moves:
        cost = np.ceil(move.durations / TIME_STEP - 1e-9).astype(int)
        options = np.full((len(cost), steps + 1), math.inf)
        for d, (c, e) in enumerate(zip(cost, move.energies)):
            if np.isfinite(e) and c <= steps:
                options[d, c:] = best[:steps + 1 - c] + e
        back.append(np.argmin(options, axis=0))
        best = options.min(axis=0)
    if not np.isfinite(best).any():
        return None
    k = int(np.argmin(best))
    energy, choice = float(best[k]), []
    for move, pick in zip(reversed(moves), reversed(back)):
        d = int(pick[k])
        choice.append(d)
        k -= int(np.ceil(move.durations[d] / TIME_STEP - 1e-9))
    choice.reverse()
    return Split(tuple(choice), energy,
                 float(sum(m.durations[d] for m, d in zip(moves, choice))))


def tour_moves(order: tuple[int, ...], home_to: list, between: dict, to_home: list,
               approach: list, retract: list) -> list:
    """The moves of the cycle that runs the beads in ``order``: home to the
    first's approach point, down, (the bead), up, on to the next one's
    approach point, ..., home; each a :class:`MoveTable` from the tables
    ``home_to[i]``, ``between[i, j]`` (bead i's retract point to bead j's
    approach point), ``to_home[i]``, ``approach[i]``, ``retract[i]``."""
    moves = [home_to[order[0]]]
    for k, i in enumerate(order):
        moves += [approach[i], retract[i]]
        moves.append(between[i, order[k + 1]] if k + 1 < len(order) else to_home[i])
    return moves


def best_order(count: int, tables: dict, budget: float
               ) -> tuple[tuple[int, ...], Split] | None:
    """The order of ``count`` beads whose split spends least (exhaustive up
    to EXHAUSTIVE_BEADS beads, else :func:`heuristic_order`), and its split
    (None: no order fits ``budget`` [s]). ``tables``: :func:`tour_moves`'s
    keyword arguments."""
    orders = (itertools.permutations(range(count)) if count <= EXHAUSTIVE_BEADS
              else [heuristic_order(count, tables, budget)])
    best = None
    for order in orders:
        chosen = split(tour_moves(order, **tables), budget)
        if chosen is not None and (best is None or chosen.energy < best[1].energy):
            best = (tuple(order), chosen)
    return best


def heuristic_order(count: int, tables: dict, budget: float) -> tuple[int, ...]:
    """The nearest-neighbour order by least move energy from home, then
    improved while a 2-opt move (a run of the order reversed) or an or-opt
    move (one bead taken out and put elsewhere) lowers the split's energy
    within ``budget`` [s]."""
    def cost(order) -> float:
        chosen = split(tour_moves(tuple(order), **tables), budget)
        return math.inf if chosen is None else chosen.energy
    left, order = set(range(count)), []
    while left:
        here = [tables["home_to"][i].least() if not order
                else tables["between"][order[-1], i].least() for i in sorted(left)]
        order.append(sorted(left)[int(np.argmin(here))])
        left.remove(order[-1])
    current = cost(order)
    improved = True
    while improved:
        improved = False
        trials = [order[:a] + order[a:b + 1][::-1] + order[b + 1:]
                  for a, b in itertools.combinations(range(count), 2)]
        trials += [order[:a] + order[a + 1:b + 1] + [order[a]] + order[b + 1:] if a < b else
                   order[:b] + [order[a]] + order[b:a] + order[a + 1:]
                   for a in range(count) for b in range(count) if a != b]
        for trial in trials:
            value = cost(trial)
            if value < current - 1e-12:
                order, current, improved = trial, value, True
                break
    return tuple(order)
