"""The sweep backends: the same results, job by job, in this process, on a
local pool and on a Dask cluster; dead workers' jobs retried; the progress
line; placement maps equal on every backend."""

import dataclasses
import io
import os
import sys
import uuid
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
from distributed import LocalCluster

from irb_drake.output.progress import ProgressLine
from irb_drake.planning.optimiser import sweep
from irb_drake.planning.optimiser.sweep import RETRIES, Backend, BackendError, Sweeper, SweepError
from irb_drake.planning.problem.placement import Placement
from irb_drake.planning.studies.placement_map import MapProfile, placement_map

# Dask workers unpickle this module's job functions by value: they need not
# import the test module.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

ITEMS = [(k,) for k in range(12)]


def _cube_root(k: int) -> float:
    return float(np.cbrt(k + 0.5))


def _record_run(folder: str, k: int) -> None:
    Path(folder, f"{k}-{uuid.uuid4().hex}").touch()


def _dies_once(folder: str, k: int, victim: int) -> float:
    """A job whose process dies the first time it runs job ``victim``."""
    _record_run(folder, k)
    marker = Path(folder, "died")
    if k == victim and not marker.exists():
        marker.touch()
        os._exit(1)
    return _cube_root(k)


def _always_dies(folder: str, k: int) -> float:
    os._exit(1)


def _runs(folder: Path) -> list[int]:
    counts = [0] * len(ITEMS)
    for f in folder.iterdir():
        if f.name != "died":
            counts[int(f.name.split("-")[0])] += 1
    return counts


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as c:
        yield c


def _expected():
    return [_cube_root(k) for (k,) in ITEMS]


def test_local_pool_keeps_item_order_and_counts_progress():
    seen = []
    with Sweeper(Backend(jobs=2)) as sweeper:
        results = sweeper.map(_cube_root, ITEMS, lambda done, total, r: seen.append(
            (done, total, r)))
    assert results == _expected()
    assert [d for d, _, _ in seen] == list(range(1, len(ITEMS) + 1))
    assert {t for _, t, _ in seen} == {len(ITEMS)}
    assert sorted(r for _, _, r in seen) == sorted(_expected())


def test_dask_cluster_gives_the_same_results(cluster):
    with Sweeper(Backend(scheduler=cluster.scheduler_address)) as sweeper:
        assert sweeper.map(_cube_root, ITEMS) == _expected()


@pytest.mark.parametrize("where", ["local", "dask"])
def test_a_dead_worker_costs_only_its_jobs(tmp_path, cluster, where):
    """Job 5's process dies the first time: the sweep completes with every
    result, job 5 ran twice, and jobs finished before the death ran once."""
    backend = Backend(jobs=2) if where == "local" else Backend(
        scheduler=cluster.scheduler_address)
    with Sweeper(backend) as sweeper:
        results = sweeper.map(_dies_once, [(str(tmp_path), k, 5) for (k,) in ITEMS])
    assert results == _expected()
    runs = _runs(tmp_path)
    assert runs[5] == 2
    assert min(runs) == 1 and sum(runs) < 2 * len(ITEMS)


def test_a_job_whose_worker_always_dies_fails_after_the_retries(tmp_path):
    with Sweeper(Backend(jobs=2)) as sweeper:
        with pytest.raises(SweepError, match=f"died {RETRIES + 1} times"):
            sweeper.map(_always_dies, [(str(tmp_path), 0)])


def test_no_scheduler_at_the_address_is_one_clear_error(monkeypatch):
    # The client gives up after CONNECT_TIMEOUT_S; a second is as clear here.
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(BackendError, match="no Dask scheduler answers"):
        Sweeper(Backend(scheduler="tcp://127.0.0.1:9"))


def test_map_is_identical_cell_by_cell_on_every_backend(task, cluster):
    """A 3 x 3 optimised map (warm-started rows) in this process, on two local
    processes and on the Dask cluster: the same energies, lap times and reasons."""
    base = Placement()
    grid = dict(alpha=np.radians([38.0]), x_c=np.linspace(0.45, 0.75, 3),
                z_c=np.linspace(0.0, 0.5, 3))
    maps = []
    for backend in (Backend(), Backend(jobs=2), Backend(scheduler=cluster.scheduler_address)):
        with Sweeper(backend) as sweeper:
            maps.append(placement_map(task, MapProfile.OPTIMISED, base, grid["alpha"],
                                      grid["x_c"], grid["z_c"], sweeper))
    first = maps[0]
    assert any(c.feasible for c in first.flat()) and any(not c.feasible for c in first.flat())
    for other in maps[1:]:
        assert np.array_equal(other.grid("energy"), first.grid("energy"), equal_nan=True)
        assert np.array_equal(other.grid("lap_time"), first.grid("lap_time"), equal_nan=True)
        assert [c.reasons for c in other.flat()] == [c.reasons for c in first.flat()]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_line_plain_every_five_percent_and_in_place_on_a_terminal():
    log = io.StringIO()
    line = ProgressLine("map", stream=log)
    for done in range(1, 201):
        line(done, 200)
    lines = log.getvalue().splitlines()
    assert len(lines) == 20
    assert lines[0].startswith("map: 10/200 cells (5 %)")
    assert lines[-1].startswith("map: 200/200 cells (100 %)") and lines[-1].endswith("0 s left")
    terminal = _Terminal()
    line = ProgressLine("map", stream=terminal)
    for done in range(1, 11):
        line(done, 10)
    text = terminal.getvalue()
    assert text.count("\r") == 10 and text.count("\n") == 1 and text.endswith("\n")


def test_search_on_the_cluster_finds_the_same_plan(task, cluster):
    """The multi-start search's local solves on Dask workers: the same plan."""
    from irb_drake.planning.optimiser.search import plan
    two = dataclasses.replace(task, solver=dataclasses.replace(task.solver, starts=2))
    here = plan(two)
    with Sweeper(Backend(scheduler=cluster.scheduler_address)) as sweeper:
        there = plan(two, sweeper)
    assert there.energy == here.energy
    assert np.array_equal(there.coefficients, here.coefficients)
    assert [r.cost for r in there.starts] == [r.cost for r in here.starts]


def test_a_map_completes_when_a_worker_dies_mid_sweep(task, tmp_path, monkeypatch):
    """A forked worker dies on its first try at one cell: the map still
    completes, equal cell by cell to the undisturbed map."""
    from irb_drake.planning.studies import placement_map as module
    grid = (np.radians([38.0]), np.linspace(0.5, 0.8, 3), np.linspace(0.2, 0.5, 3))
    calm = placement_map(task, MapProfile.CONSTANT, Placement(), *grid, Sweeper(), 9.5)
    constant_cell = module._constant_cell
    marker = tmp_path / "died"

    def dies_once(task, plants, placement, lap_time):
        if placement.z_c == grid[2][1] and placement.x_c == grid[1][2] \
                and not marker.exists():
            marker.touch()
            os._exit(1)
        return constant_cell(task, plants, placement, lap_time)
    # The pool forks after this: its workers run the patched module.
    monkeypatch.setattr(module, "_constant_cell", dies_once)
    with Sweeper(Backend(jobs=2)) as sweeper:
        shaken = placement_map(task, MapProfile.CONSTANT, Placement(), *grid, sweeper, 9.5)
    assert marker.exists()
    assert np.array_equal(shaken.grid("energy"), calm.grid("energy"), equal_nan=True)
    assert [c.reasons for c in shaken.flat()] == [c.reasons for c in calm.flat()]
