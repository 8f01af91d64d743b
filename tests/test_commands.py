"""The command line: irb-drake / python -m irb_drake <command>, the same
commands as the checkout's scripts."""

import subprocess
import sys
from pathlib import Path

from irb_drake.commands import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
EVALUATE = ["--task", "circle_r15", "--alpha-deg", "37.8", "--x-c", "0.63", "--z-c", "0.43",
            "--coefficients", "1.4,0,-0.29,0.06,0.03"]


def _module(*args):
    return subprocess.run([sys.executable, "-m", "irb_drake", *args], capture_output=True,
                          text=True, timeout=300)


def test_every_command_has_its_script_and_each_script_its_command():
    scripts = {p.stem for p in (ROOT / "scripts").glob("*.py")
               if not p.stem.startswith("bench_") and p.stem != "make_urdf"}
    assert scripts == set(COMMANDS.values())
    for name, module in COMMANDS.items():
        assert name == module.replace("_", "-")
        text = (ROOT / "scripts" / f"{module}.py").read_text()
        assert f"sys.exit(run(\"{name}\"))" in text


def test_no_or_unknown_command_is_the_usage_or_one_error_line():
    bare = _module()
    assert bare.returncode == 2 and all(name in bare.stderr for name in COMMANDS)
    helped = _module("--help")
    assert helped.returncode == 0 and "usage: irb-drake <command>" in helped.stdout
    wrong = _module("optimise")
    assert wrong.returncode == 2
    (line,) = wrong.stderr.strip().splitlines()
    assert line.startswith("error: unknown command 'optimise'")


def test_the_module_runs_what_the_script_runs():
    """python -m irb_drake evaluate and scripts/evaluate.py: the same command,
    the same output, its options and name under irb-drake."""
    module = _module("evaluate", *EVALUATE)
    script = subprocess.run([sys.executable, str(ROOT / "scripts" / "evaluate.py"), *EVALUATE],
                            capture_output=True, text=True, timeout=300)
    assert module.returncode == script.returncode and module.returncode in (0, 1)
    assert module.stdout == script.stdout and "energy (true)" in module.stdout
    assert _module("evaluate", "--help").stdout.startswith("usage: irb-drake evaluate")
