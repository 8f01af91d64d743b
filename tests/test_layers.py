"""The subpackages' imports point one way: robot <- planning <- execution <-
formats <- output <- workflow <- commands (each may use the ones before it,
never one after); the planner runs only where the workflow or a study asks
for it, and the file formats know no simulator."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "irb_drake"
ORDER = ("robot", "planning", "execution", "formats", "output", "workflow", "commands")


# What formats/ may read of execution/: its settings and data types, none of
# the simulator (the Diagram, the controller, the motions, the Monte Carlo).
EXECUTION_DATA = {"settings", "identification", "friction_experiment",
                  "dynamics_identification"}


def _imported_modules(file: Path) -> set[str]:
    """The irb_drake modules ``file`` imports from (any import, anywhere in it)."""
    modules = set()
    for node in ast.walk(ast.parse(file.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        modules |= {name for name in names if name.startswith("irb_drake.")}
    return modules


def _imported_layers(file: Path) -> set[str]:
    """The irb_drake subpackages ``file`` imports from."""
    return {parts[1] for parts in (m.split(".") for m in _imported_modules(file))
            if len(parts) > 1 and parts[1] in ORDER}


def test_every_import_points_to_its_own_layer_or_one_before_it():
    wrong = []
    for rank, layer in enumerate(ORDER):
        for file in sorted((PACKAGE / layer).rglob("*.py")):
            after = {other for other in _imported_layers(file) if ORDER.index(other) > rank}
            if after:
                wrong.append(f"{file.relative_to(PACKAGE)} imports {sorted(after)}")
    assert not wrong, wrong


def test_the_check_sees_an_import_that_points_back(tmp_path):
    """The checker itself: a planning module importing output is caught."""
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from irb_drake.output.files import ResultFolder\n")
    assert _imported_layers(bad) == {"output"}


def test_the_planner_is_run_by_the_workflow_not_by_execution_or_output():
    """No module of execution/ or output/ imports the search (planning/
    search.py): what plans first, or plans a baseline, is workflow/'s."""
    wrong = [f"{file.relative_to(PACKAGE)}" for layer in ("execution", "output")
             for file in sorted((PACKAGE / layer).rglob("*.py"))
             if any(m == "irb_drake.planning.optimiser.search" or m.startswith("irb_drake.planning.optimiser.search.")
                    for m in _imported_modules(file))]
    assert not wrong, wrong


def test_the_file_formats_import_no_simulator():
    """formats/ reads of execution/ only its settings and data modules."""
    wrong = [f"{file.relative_to(PACKAGE)} imports {m}"
             for file in sorted((PACKAGE / "formats").rglob("*.py"))
             for m in sorted(_imported_modules(file))
             if m.startswith("irb_drake.execution.") and m.split(".")[2] not in EXECUTION_DATA]
    assert not wrong, wrong


PLANNING = ("problem", "optimiser", "studies")


def test_planning_s_parts_point_one_way():
    """Inside planning/: problem <- optimiser <- studies (the problem knows no
    solver, the solver no study)."""
    wrong = []
    for rank, part in enumerate(PLANNING):
        for file in sorted((PACKAGE / "planning" / part).rglob("*.py")):
            later = {m.split(".")[2] for m in _imported_modules(file)
                     if m.startswith("irb_drake.planning.") and m.split(".")[2] in PLANNING
                     and PLANNING.index(m.split(".")[2]) > rank}
            if later:
                wrong.append(f"{file.relative_to(PACKAGE)} imports {sorted(later)}")
    assert not wrong, wrong
    assert not [f for f in (PACKAGE / "planning").glob("*.py") if f.name != "__init__.py"]
