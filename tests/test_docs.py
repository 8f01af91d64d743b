"""The documentation stands alone, is the size a newcomer reads, and covers
what the code does."""

import dataclasses
import re
from pathlib import Path

from irb_drake.commands import COMMANDS
from irb_drake.formats.task_file import PATH_READERS, TASKS_DIR
from irb_drake.planning.problem.arm import Arm
from irb_drake.planning.problem.constraints import REGISTRY

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
METHOD = (ROOT / "docs" / "method.md").read_text()
GUIDE = (ROOT / "docs" / "user_guide.md").read_text()
# The figures of each feature, in the user guide (beside it in docs/).
FIGURES = ("circle_r15_path_3d.png", "circle_r15_joints.png", "circle_r15_power.png",
           "circle_r15_comparison.png", "circle_r15_execution.png", "circle_r15_animation.png",
           "circle_r15_map.png", "circle_r15_pareto.png", "friction_fit.png",
           "circle_r15_robustness.png", "paths.png")


def test_readme_and_docs_point_nowhere_outside_the_repository():
    for text in (README, METHOD, GUIDE):
        assert "../shared" not in text and "SPEC.md" not in text
    # The package, its data and scripts cite docs/method.md, which a clone has.
    for folder in ("irb_drake", "scripts", "models", "tests"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".yaml", ".urdf") and path.name != "test_docs.py":
                text = path.read_text()
                assert "SPEC" not in text and "../shared" not in text, path


def test_every_local_link_and_figure_exists():
    """README's links from the top of the repository, the user guide's from docs/."""
    for text, folder in ((README, ROOT), (GUIDE, ROOT / "docs")):
        for name in re.findall(r"\]\(([\w./\-]+?)(?:#[\w\-]*)?\)", text):
            if not name.startswith("http"):
                assert (folder / name).is_file(), name
    for name in FIGURES:
        assert f"]({name})" in GUIDE, name


def test_the_readme_is_read_in_five_minutes():
    assert len(README.splitlines()) <= 250
    for link in ("docs/user_guide.md", "docs/method.md"):
        assert f"({link})" in README


def test_method_documents_every_constraint_and_path_kind():
    for constraint in REGISTRY:
        assert f"`{constraint.name}`" in METHOD, constraint.name
    for kind in PATH_READERS:
        assert kind in METHOD


def test_the_user_guide_lists_every_shipped_task_command_and_script():
    for task in TASKS_DIR.glob("*.yaml"):
        assert f"`{task.stem}`" in GUIDE, task.stem
    for command in COMMANDS:
        assert f"irb-drake {command}" in GUIDE, command
    commands = {module for module in COMMANDS.values()}
    for script in (ROOT / "scripts").glob("*.py"):
        if script.stem not in commands:
            assert f"scripts/{script.name}" in GUIDE, script.name


def test_the_user_guide_s_arm_table_is_the_arm_interface():
    """Every public member of planning/problem/arm.py's Arm -- its fields,
    class attributes, methods and properties -- is in the Arms table, and
    nothing else is."""
    table = GUIDE.split("## Arms", 1)[1].split("| member | what it gives |", 1)[1]
    rows = [line for line in table.split("\n\n", 1)[0].splitlines() if line.startswith("| `")]
    named = {n for row in rows for n in re.findall(r"`(\w+)`", row.split("|")[1])}
    members = {n for n in dir(Arm) if not n.startswith("_")}
    members |= {f.name for f in dataclasses.fields(Arm)}
    members |= set(Arm.__annotations__)
    assert named == members
