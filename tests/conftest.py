"""Shared fixtures: the robot data, plants and dynamics are built once."""

import contextlib
import io
import runpy
import subprocess
import sys
from pathlib import Path

import pytest

from irb_drake.formats.robot_file import load_robot
from irb_drake.robot.dynamics import Dynamics, GridDynamics
from irb_drake.robot.plant import make_robot


@pytest.fixture(scope="session")
def model():
    return load_robot()


@pytest.fixture(scope="session")
def planning_robot(model):
    return make_robot(model, "planning3")


@pytest.fixture(scope="session")
def arm_robot(model):
    return make_robot(model, "arm6")


@pytest.fixture(scope="session")
def dynamics(planning_robot):
    return Dynamics(planning_robot)


@pytest.fixture(scope="session")
def grid_dynamics(model):
    """The batched plant, 40 arms: grids of any size are evaluated in blocks."""
    return GridDynamics(model, 40)


@pytest.fixture(scope="session")
def task():
    from irb_drake.formats.task_file import load_task
    return load_task("circle_r15")


@pytest.fixture(scope="session")
def task6():
    """circle_r15 with the six-axis cell's arm (model arm6, the default tool and cell)."""
    from irb_drake.formats.task_file import load_task
    return load_task("circle_r15", model="arm6")


@pytest.fixture(scope="session")
def circle_r15_plan(task):
    """circle_r15 planned with the shipped settings, once for the session."""
    from irb_drake.planning.optimiser.search import plan
    return plan(task)


@pytest.fixture(scope="session")
def circle_r15_folder(tmp_path_factory, circle_r15_plan):
    """The result set ``optimize`` writes for circle_r15 with the shipped
    settings (the session's plan, written once); copy it before writing
    into it (:func:`copy_results`)."""
    from irb_drake.output.plan_report import write_results
    from irb_drake.workflow.plans import plan_folder
    from irb_drake.output import files
    out = tmp_path_factory.mktemp("circle_r15") / "circle"
    write_results(circle_r15_plan, plan_folder(out, circle_r15_plan.task))
    files.release_claims()   # as optimize's process would at its end
    return out


def copy_results(folder, to):
    """A copy of the result set ``folder`` at ``to`` (marker included)."""
    import shutil
    shutil.copytree(folder, to)
    return to


# A placement and constant-speed lap that satisfy every circle_r15 constraint
# (checked in test_program.py); the constraint tests violate it on purpose.
REFERENCE_PLACEMENT = dict(alpha=0.65, x_c=0.65, z_c=0.42)
REFERENCE_LAP_TIME = 9.5


def set_field(path, value):
    """A mutation of raw YAML data: the field at ``path`` (keys/indices) := value
    (a section a short task file leaves out is added with that field alone)."""
    def mutate(raw):
        node = raw
        for key in path[:-1]:
            node = node.setdefault(key, {}) if isinstance(key, str) else node[key]
        node[path[-1]] = value
    return mutate


def delete_field(path):
    """A mutation of raw YAML data: the field at ``path`` removed."""
    def mutate(raw):
        node = raw
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return mutate


SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def run_in_process(script, *args):
    """scripts/<script> with ``args``, run in this process as ``__main__``
    (runpy): its exit code and what it printed, as subprocess.run gives
    them. For runs that end early -- --help, bad input -- where a fresh
    process would spend a second and a half importing Drake again; a run
    that plans, is signalled or killed goes through a real process."""
    out, err, argv = io.StringIO(), io.StringIO(), sys.argv
    sys.argv = [str(SCRIPTS / script), *map(str, args)]
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            runpy.run_path(str(SCRIPTS / script), run_name="__main__")
        code = 0
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
    finally:
        sys.argv = argv
        # What a run put in place is a process's record (its interrupted
        # line); this process's next command starts with none.
        from irb_drake.output import files
        files._PUT_IN_PLACE.clear()
        files.release_claims()   # as the run's own process would at its end
    return subprocess.CompletedProcess(sys.argv, code, out.getvalue(), err.getvalue())


# A two-bead planning3 work cycle small enough to plan in a few seconds
# (tests/test_cycle.py, tests/test_cycle_execution.py).
TWO_HOLES = {"name": "two_holes", "home_deg": [0.0, 10.0, 10.0],
             "cycle_time_s": {"min_s": 5.0, "max_s": 30.0},
             "task": {"solver": {"screen_samples": 120, "starts": 2}},
             "beads": [{"name": "left", "path": {"kind": "circle", "radius_mm": 60.0},
                        "offset_mm": [-90.0, 0.0], "lap_time_s": {"min_s": 5.0, "max_s": 6.0}},
                       {"name": "right", "path": {"kind": "circle", "radius_mm": 60.0},
                        "offset_mm": [90.0, 0.0], "lap_time_s": {"min_s": 5.0, "max_s": 6.0}}]}


@pytest.fixture(scope="session")
def two_holes(tmp_path_factory):
    """TWO_HOLES planned by ``irb-drake cycle --html`` into a folder, once per
    test process (about 9 s): (its cycle file, the folder). Tests that write
    into the folder write only beside the plan (execution/, comparison.*)."""
    import yaml
    root = tmp_path_factory.mktemp("two_holes")
    source = root / "two_holes.yaml"
    source.write_text(yaml.safe_dump(TWO_HOLES, sort_keys=False))
    out = root / "out"
    done = run_in_process("cycle.py", "--cycle", source, "--out", out, "--jobs", "1", "--html")
    assert done.returncode == 0, done.stderr
    return source, out
