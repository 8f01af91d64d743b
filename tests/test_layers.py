"""The subpackages' imports point one way: robot <- planning <- execution <-
formats <- output <- commands (each may use the ones before it, never one
after)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "irb_drake"
ORDER = ("robot", "planning", "execution", "formats", "output", "commands")


def _imported_layers(file: Path) -> set[str]:
    """The irb_drake subpackages ``file`` imports from (any import, anywhere in it)."""
    layers = set()
    for node in ast.walk(ast.parse(file.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "irb_drake" and len(parts) > 1 and parts[1] in ORDER:
                layers.add(parts[1])
    return layers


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
