"""Outputs destroy nothing: result folders, per-file atomic writes, modes,
killed runs, and a result that says what it is a result of."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from irb_drake.formats.task_file import TASKS_DIR
from irb_drake.output.files import MARKER, OutputError, ResultFolder

from conftest import run_in_process

ROOT = Path(__file__).resolve().parent.parent


def _small_task(tmp_path, name="task.yaml", **solver):
    raw = yaml.safe_load((TASKS_DIR / "circle_r15.yaml").read_text())
    raw["solver"].update(dict(screen_samples=60, starts=1, grid_points=20,
                              refine_grid_points=30, report_grid_points=601), **solver)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(raw))
    return path


def _optimize(*args, umask=None, **kwargs):
    def preexec():
        if umask is not None:
            os.umask(umask)
        # A suite started in the background (no job control) inherits
        # Ctrl-C ignored, and Python keeps an ignored SIGINT ignored: the
        # run under test gets the terminal's default back.
        signal.signal(signal.SIGINT, signal.SIG_DFL)
    return subprocess.Popen([sys.executable, str(ROOT / "scripts" / "optimize.py"),
                             *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=preexec, **kwargs)


def _snapshot(folder: Path) -> dict:
    return {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_foreign_folder_with_content_is_refused(tmp_path):
    w = tmp_path / "w"
    w.mkdir()
    (w / "notes.txt").write_text("x\n")
    done = run_in_process("optimize.py", "--task", _small_task(tmp_path), "--out", w)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "did not make" in lines[0] and str(w) in lines[0]
    assert sorted(p.name for p in w.iterdir()) == ["notes.txt"]
    assert (w / "notes.txt").read_text() == "x\n"


@pytest.mark.slow
def test_an_empty_folder_is_adopted_and_modes_follow_the_umask(tmp_path):
    w = tmp_path / "w"
    w.mkdir(mode=0o700)
    done = _optimize("--task", _small_task(tmp_path), "--out", w, umask=0o027)
    out, err = done.communicate(timeout=300)
    assert done.returncode == 0, err
    for f in w.iterdir():
        assert f.stat().st_mode & 0o777 == 0o640, f.name   # 0666 less the umask 027
    fresh = tmp_path / "new" / "deeper"
    done = _optimize("--task", _small_task(tmp_path), "--out", fresh, umask=0o022)
    assert done.wait(timeout=300) == 0
    assert fresh.stat().st_mode & 0o777 == 0o755            # 0777 less the umask 022
    assert (fresh / "result.yaml").stat().st_mode & 0o777 == 0o644


@pytest.mark.slow
def test_optimize_replaces_only_its_own_files(tmp_path):
    out = tmp_path / "res"
    task = _small_task(tmp_path)
    assert run_in_process("optimize.py", "--task", task, "--out", out).returncode == 0
    # What the other scripts (and the user) put there stays, byte for byte.
    (out / "execution").mkdir()
    (out / "execution" / "animation.html").write_text("<html>earlier</html>")
    for name in ("comparison.yaml", "baseline.mod", "optimised_joint_table.csv", "mine.txt"):
        (out / name).write_text(f"earlier {name}\n")
    others = {k: v for k, v in _snapshot(out).items()
              if k.name not in ("result.yaml", "trajectory.csv") and k.suffix != ".png"}
    before = (out / "result.yaml").stat().st_mtime_ns
    assert run_in_process("optimize.py", "--task", task, "--out", out, "--seed", 5).returncode == 0
    after = _snapshot(out)
    assert all(after[k] == v for k, v in others.items())
    assert (out / "result.yaml").stat().st_mtime_ns > before


@pytest.mark.slow
def test_a_killed_run_leaves_earlier_results_and_no_temporary_files(tmp_path):
    out = tmp_path / "res"
    task = _small_task(tmp_path)
    assert run_in_process("optimize.py", "--task", task, "--out", out).returncode == 0
    before = _snapshot(out)
    # The same task file, now with a search that takes several seconds.
    _small_task(tmp_path, screen_samples=400, starts=10, grid_points=60)
    # Killed while importing, after screening, and in the middle of the solves.
    for lines_before_kill in (0, 1, 2):
        run = _optimize("--task", task, "--out", out, "--seed", 9, "--jobs", 1)
        if lines_before_kill == 0:
            time.sleep(0.3)
        for _ in range(lines_before_kill):
            run.stdout.readline()
        run.send_signal(signal.SIGKILL)
        run.wait(timeout=60)
        assert _snapshot(out) == before
        assert sorted(p.name for p in out.iterdir() if p.is_dir()) == []
        assert [p.name for p in out.iterdir() if p.name.startswith(".irb_drake-")] == []


@pytest.mark.slow
def test_a_kill_or_ctrl_c_while_writing_leaves_the_earlier_set_whole(tmp_path):
    """SIGKILL and Ctrl-C just after the summary -- in the write phase, which
    renders five plots (about a second) -- leave the earlier set byte for
    byte; Ctrl-C says so in one line, exit 130. The next run then replaces
    the set whole, leaving no staging copy or lock beside it."""
    out = tmp_path / "res"
    task = _small_task(tmp_path)
    assert run_in_process("optimize.py", "--task", task, "--out", out).returncode == 0
    before = _snapshot(out)
    unbuffered = dict(os.environ, PYTHONUNBUFFERED="1")   # the summary is seen when printed
    for seed, sig in ((11, signal.SIGKILL), (12, signal.SIGINT)):
        run = _optimize("--task", task, "--out", out, "--seed", seed, env=unbuffered)
        for line in run.stdout:
            if line.startswith("search time"):   # the summary's last line
                break
        run.send_signal(sig)
        _, err = run.communicate(timeout=60)
        assert run.returncode == (-signal.SIGKILL if sig == signal.SIGKILL else 130)
        if sig == signal.SIGINT:
            assert err.strip().splitlines() == ["interrupted: nothing written"]
        assert _snapshot(out) == before
    assert run_in_process("optimize.py", "--task", task, "--out", out, "--seed", 13).returncode == 0
    after = _snapshot(out)
    assert set(after) == set(before) and after[Path("result.yaml")] != before[Path("result.yaml")]
    assert "seed: 13" in after[Path("result.yaml")].decode()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res", "task.yaml"]


def test_ctrl_c_stops_the_search_with_one_line_and_exit_130(tmp_path):
    """Ctrl-C during the local solves stops them: the run ends there (no
    refinement, no summary), exit 130, one line, nothing written. How fast
    it stops is a wall-clock figure, not asserted here."""
    out = tmp_path / "res"
    # 24 starts: the whole search of 3 took 0.9 s, which a loaded machine can
    # finish before the signal is sent.
    run = _optimize("--task", _small_task(tmp_path, screen_samples=400, starts=24,
                                          grid_points=60),
                    "--out", out, "--jobs", 2)
    # Wait for the first start to end: the local solves are running, 23 to go.
    assert run.stdout.readline().startswith("screening")
    assert run.stdout.readline().startswith("start")
    run.send_signal(signal.SIGINT)
    out_text, err = run.communicate(timeout=30)
    assert "refinement" not in out_text and "search time" not in out_text
    assert run.returncode == 130
    assert err.strip().splitlines() == ["interrupted: nothing written"]
    assert not out.exists()


def _loading_drake(pid: int) -> bool:
    """Whether process ``pid`` has mapped a pydrake library: it is past the
    interpreter's start, in the package's imports (Linux's /proc)."""
    try:
        return "pydrake" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def test_ctrl_c_while_the_package_loads_is_one_line_and_exit_130(tmp_path):
    """Ctrl-C as soon as Drake's libraries load -- the command still
    importing (its import alone takes a second), before any of its own
    phases -- is the same one line and exit 130, from the script and from
    ``python -m``. (Not at a fixed instant: on a loaded machine half a
    second may not yet be past the interpreter's own start, where no Python
    code of the project runs. optimize: a command that fails fast on a
    missing result file, as simulate does, may be done before the signal.)"""
    for command in ([str(ROOT / "scripts" / "optimize.py")], ["-m", "irb_drake", "optimize"]):
        run = subprocess.Popen([sys.executable, *command, "--task", "circle_r15", "--out",
                                str(tmp_path / "out")],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        deadline = time.monotonic() + 30
        while not _loading_drake(run.pid) and time.monotonic() < deadline:
            time.sleep(0.005)
        run.send_signal(signal.SIGINT)
        _, err = run.communicate(timeout=60)
        assert run.returncode == 130, (command, err)
        assert err.strip().splitlines() == ["interrupted: nothing written"], command
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_during_a_command_s_imports_is_held_until_they_are_done(monkeypatch, capsys):
    """A SIGINT while the command's modules load (where pydrake's native
    initialisation would print its own critical line and stack) is held
    back: the import runs to its end, then the interrupt is one line and
    exit 130, and the command never starts."""
    import importlib
    import threading

    from irb_drake import commands
    loaded, started = [], []

    class Command:
        @staticmethod
        def main():
            started.append(True)
            return 0

    def import_module(name):
        # To this thread: the test process has other threads (a command's has
        # none before its imports, and the ones they start inherit the mask).
        signal.pthread_kill(threading.get_ident(), signal.SIGINT)
        sum(range(100_000))        # the rest of the import, after the signal
        loaded.append(name)
        return Command
    monkeypatch.setattr(importlib, "import_module", import_module)
    assert commands.run("optimize") == 130
    assert loaded == ["irb_drake.commands.optimize"] and not started
    assert capsys.readouterr().err.strip().splitlines() == ["interrupted: nothing written"]


def test_result_records_the_task_as_loaded(tmp_path):
    out = tmp_path / "res"
    task = _small_task(tmp_path)
    assert run_in_process("optimize.py", "--task", task, "--out", out).returncode == 0
    result = yaml.safe_load((out / "result.yaml").read_text())
    assert result["task_file"] == str(task.resolve())
    loaded = result["task_as_loaded"]
    assert loaded["path"] == {"kind": "circle", "radius_mm": 150.0}
    assert loaded["lap_time_s"] == {"min_s": 9.0, "max_s": 10.0}
    assert loaded["placement"]["alpha_deg"]["free"] is True
    assert [loaded["limits"][k] for k in ("reach_min_m", "reach_max_m")] == [0.345, 1.075]
    assert loaded["robot"]["acceleration_bound_rad_s2"] == [0.25, 0.1, 0.25]
    # What the file left out, filled in from formats/task_defaults.yaml: the
    # start box of x_c, and the solver settings it did not give.
    assert loaded["placement"]["x_c_m"]["start_lower"] == 0.4
    assert loaded["placement"]["x_c_m"]["start_upper"] == 1.0
    assert loaded["solver"]["seed"] == 1 and loaded["solver"]["back_off_rounds"] == 3
    assert loaded["solver"]["grid_points"] == 20 and loaded["solver"]["name"] == "snopt"


def test_two_task_files_of_one_name_do_not_share_a_folder(tmp_path):
    out = tmp_path / "res"
    first = _small_task(tmp_path, "a.yaml")
    second = _small_task(tmp_path, "b.yaml")   # also named circle_r15
    assert run_in_process("optimize.py", "--task", first, "--out", out).returncode == 0
    before = _snapshot(out)
    run = run_in_process("optimize.py", "--task", second, "--out", out)
    assert run.returncode == 2
    assert "holds the result of" in run.stderr and str(first.resolve()) in run.stderr
    assert _snapshot(out) == before


def test_result_folder_rules_directly(tmp_path):
    stray = tmp_path / "file"
    stray.write_text("x")
    with pytest.raises(OutputError, match="not a folder"):
        ResultFolder(stray).check()
    folder = ResultFolder(tmp_path / "new")
    with folder.replacing():
        folder.write_text("a.txt", "one")
        assert not folder.path.exists()        # nothing there until the set is whole
    assert (folder.path / MARKER).is_file() and (folder.path / "a.txt").read_text() == "one"
    # A leftover of a killed write is not carried into the next set; a user's file is.
    (folder.path / ".irb_drake-partial-xyz").write_text("half")
    (folder.path / "user.txt").write_text("keep")
    with folder.replacing():
        folder.write_text("b.txt", "two")
    assert sorted(p.name for p in folder.path.iterdir()) == [MARKER, "a.txt", "b.txt", "user.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "new"]   # no staging, no lock


def _names(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_an_interrupted_set_leaves_the_earlier_one_whole(tmp_path):
    folder = ResultFolder(tmp_path / "res")
    with folder.replacing():
        folder.write_text("result.yaml", "old")
        folder.sub("execution").write_text("log.csv", "old log")
    before = _names(folder.path)
    with pytest.raises(KeyboardInterrupt):
        with folder.replacing():
            folder.write_text("result.yaml", "new")
            folder.sub("execution").write_text("log.csv", "new log")
            raise KeyboardInterrupt
    assert _names(folder.path) == before
    with folder.replacing():
        folder.write_text("result.yaml", "new")
    after = _names(folder.path)
    assert after["result.yaml"] == b"new" and after["execution/log.csv"] == b"old log"


_HOLD = """
import os, sys, time
from irb_drake.output.files import ResultFolder
folder = ResultFolder(sys.argv[1])
with folder.replacing():
    folder.write_text("result.yaml", "half of a new set")
    print("inside", flush=True)
    if sys.argv[2] == "kill":
        os._exit(9)
    time.sleep(60)
"""


def test_a_folder_in_use_is_refused_and_a_killed_run_leaves_the_earlier_set(tmp_path):
    folder = ResultFolder(tmp_path / "res")
    with folder.replacing():
        folder.write_text("result.yaml", "old")
    before = _names(folder.path)
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(folder.path), "hold"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "inside"
        with pytest.raises(OutputError, match=f"another irb_drake run \\(pid {holder.pid}\\)"):
            ResultFolder(folder.path).check()
    finally:
        holder.kill()
        holder.wait(timeout=30)
    # Killed mid-set: the earlier set stands; the next run takes over the stale lock.
    killed = subprocess.run([sys.executable, "-c", _HOLD, str(folder.path), "kill"],
                            capture_output=True, text=True, timeout=60)
    assert killed.returncode == 9 and _names(folder.path) == before
    with folder.replacing():
        folder.write_text("result.yaml", "new")
    assert _names(folder.path)["result.yaml"] == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["res"]



def test_a_second_run_into_a_folder_in_use_is_refused_before_it_computes(tmp_path):
    """optimize claims its folder before any work: a second optimize into
    it, started while the first screens, is refused at once naming the
    first's pid, having run no search (no progress line); the first writes
    its set and exits 0, leaving no lock."""
    out = tmp_path / "res"
    first = _optimize("--task", _small_task(tmp_path, screen_samples=400, starts=3,
                                            grid_points=60), "--out", out, "--jobs", 1)
    assert first.stdout.readline().startswith("screening")
    second = run_in_process("optimize.py", "--task", _small_task(tmp_path, "b.yaml"),
                            "--out", out)
    assert second.returncode == 2 and second.stdout == ""
    assert second.stderr.strip().splitlines() == [
        f"error: {out}: another irb_drake run (pid {first.pid}) is writing it; wait for it "
        f"or choose another folder"]
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert (out / "result.yaml").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.yaml", "res", "task.yaml"]


def test_an_empty_or_dead_lock_is_taken_over(tmp_path):
    """A lock left empty (a run killed while taking it: os.kill(0, 0) would
    have named this process's group) or naming a dead process is stale: the
    next run claims the folder and writes."""
    for content in ("", "0\n", "999999999\n"):
        folder = ResultFolder(tmp_path / "res")
        (tmp_path / ".irb_drake-lock-res").write_text(content)
        folder.claim()
        with folder.replacing():
            folder.write_text("a.txt", content or "empty")
        assert (tmp_path / ".irb_drake-lock-res").read_text().strip() == str(os.getpid())
        from irb_drake.output import files
        files.release_claims()
        assert not (tmp_path / ".irb_drake-lock-res").exists()


def test_a_claim_that_writes_nothing_leaves_no_folder(tmp_path):
    """The folders a claim made to hold its lock are removed with it where
    nothing was written in them (a run that failed after claiming)."""
    from irb_drake.output import files
    ResultFolder(tmp_path / "a" / "b" / "res").claim()
    assert (tmp_path / "a" / "b" / ".irb_drake-lock-res").is_file()
    files.release_claims()
    assert list(tmp_path.iterdir()) == []


def test_the_solver_and_seed_options_are_the_task_file_s_fields(tmp_path):
    """--solver ipopt plans with IPOPT (it crashed on a string where the task
    holds the enum) and records it; --seed beyond what solver.seed may hold
    is refused in one line before any work, as the task file would be."""
    out = tmp_path / "res"
    done = run_in_process("optimize.py", "--task", _small_task(tmp_path), "--out", out,
                          "--solver", "ipopt")
    assert done.returncode == 0, done.stderr
    assert yaml.safe_load((out / "result.yaml").read_text())["task_as_loaded"]["solver"][
        "name"] == "ipopt"
    refused = run_in_process("optimize.py", "--task", _small_task(tmp_path), "--seed",
                             "99999999999", "--out", tmp_path / "other")
    assert refused.returncode == 2 and refused.stdout == ""
    assert "argument --seed: must be in [0, 4294967295], got 99999999999" in refused.stderr
    assert not (tmp_path / "other").exists()
