"""The documentation stands alone and covers what the code does."""

import re
from pathlib import Path

from irb_drake.formats.task_file import PATH_READERS, TASKS_DIR
from irb_drake.planning.problem.constraints import REGISTRY

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
METHOD = (ROOT / "docs" / "method.md").read_text()


def test_readme_and_docs_point_nowhere_outside_the_repository():
    for text in (README, METHOD):
        assert "../shared" not in text and "SPEC.md" not in text
    # The package, its data and scripts cite docs/method.md, which a clone has.
    for folder in ("irb_drake", "scripts", "models", "tests"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".yaml", ".urdf") and path.name != "test_docs.py":
                text = path.read_text()
                assert "SPEC" not in text and "../shared" not in text, path
    # Every local link or figure the README names exists in the repository
    # (the figures of each feature among them).
    named = set(re.findall(r"\(docs/[\w.\-]+\)", README))
    for name in ("docs/method.md", "docs/circle_r15_path_3d.png", "docs/circle_r15_joints.png",
                 "docs/circle_r15_power.png", "docs/circle_r15_comparison.png",
                 "docs/circle_r15_execution.png", "docs/circle_r15_animation.png",
                 "docs/circle_r15_map.png", "docs/circle_r15_pareto.png",
                 "docs/friction_fit.png", "docs/circle_r15_robustness.png"):
        assert f"({name})" in named, name
    for name in named:
        assert (ROOT / name[1:-1]).is_file(), name


def test_method_documents_every_constraint_and_path_kind():
    for constraint in REGISTRY:
        assert f"`{constraint.name}`" in METHOD, constraint.name
    for kind in PATH_READERS:
        assert kind in METHOD


def test_readme_lists_every_shipped_task_and_script():
    for task in TASKS_DIR.glob("*.yaml"):
        assert f"`{task.stem}`" in README, task.stem
    for script in (ROOT / "scripts").glob("*.py"):
        assert f"scripts/{script.name}" in README, script.name
