"""A regular (non-editable) install: the wheel carries the robot files, the
shipped tasks, cycles and settings, and its irb-drake command plans from any folder."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    (path,) = out.glob("irb_drake-*.whl")
    return path


def test_wheel_carries_the_data_files(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in sorted((ROOT / "models").iterdir()):
        assert f"irb_drake/models/{f.name}" in names
    tasks = ROOT / "irb_drake" / "planning" / "tasks"
    for f in sorted(tasks.glob("*.yaml")) + sorted(tasks.glob("*.csv")):
        assert f"irb_drake/planning/tasks/{f.name}" in names
    for f in sorted((ROOT / "irb_drake" / "planning" / "cycles").glob("*.yaml")):
        assert f"irb_drake/planning/cycles/{f.name}" in names
    assert "irb_drake/execution/execution.yaml" in names


def test_installed_wheel_evaluates_a_plan_outside_the_repository(wheel, tmp_path):
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(site), str(wheel)], check=True, capture_output=True, timeout=600)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = dict(os.environ, PYTHONPATH=str(site))
    probe = ("import irb_drake, sys; from irb_drake.formats.robot_file import DEFAULT_ROBOT_FILE; "
             "print(irb_drake.__file__); print(DEFAULT_ROBOT_FILE)")
    done = subprocess.run([sys.executable, "-c", probe], cwd=work, env=env, capture_output=True,
                          text=True, timeout=120)
    package, robot_file = done.stdout.split()
    assert Path(package).is_relative_to(site) and Path(robot_file).is_relative_to(site)
    # The install's own command, no checkout involved.
    command = site / "bin" / "irb-drake"
    assert command.is_file()
    done = subprocess.run([str(command), "evaluate", "--task",
                           "circle_r15", "--alpha-deg", "37.8", "--x-c", "0.63", "--z-c", "0.43",
                           "--coefficients", "1.4,0,-0.29,0.06,0.03"],
                          cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode in (0, 1), done.stderr
    assert "lap time" in done.stdout and "energy (true)" in done.stdout
