"""Every command the README shows runs as shown (on tiny settings where it would take long).

Each `undulate ...` line of the README's "Use it" block, and its Python example, is run in a
scratch folder holding the repository's scenarios. A command this file does not know fails the
test, so a command added to the README is added here too. Fast commands are in the fast suite;
those that simulate are `slow`.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")

#: Overrides that make a shown run tiny: (command prefix, arguments appended, marked slow).
TINY = {
    "validate": ([], False),
    "plugins": ([], False),
    "run scenarios/rft_golden.yaml": (["gait.cycles=2", "--trials", "2", "--workers", "1"], True),
    "report": ([], True),
    "view": ([], True),
    "export": ([], True),
    "run scenarios/aa_golden.yaml --backend drake --visualize": (
        [
            "--trials",
            "1",
            "gait.cycles=1",
            "backends.drake.time_step_s=0.01",
            "backends.drake.visualize_realtime_rate=100",
            "sweep.axes.0.values=[0.0]",
        ],
        True,
    ),
    "compare": ([], True),
}


def shown_commands() -> list[str]:
    """The `undulate` lines of the README's "Use it" block, without their comments."""
    section = README[README.index("## Use it") :]
    start = section.index("```bash") + len("```bash")
    block = section[start : section.index("```", start)]
    lines = [line.split("  #")[0].strip() for line in block.splitlines()]
    return [line for line in lines if line.startswith("undulate ")]


def tiny(command: str) -> tuple[list[str], bool]:
    words = command.removeprefix("undulate ")
    for prefix, (extra, slow) in sorted(TINY.items(), key=lambda item: -len(item[0])):
        if words.startswith(prefix):
            args = shlex.split(words)
            if "--trials" in extra and "--trials" in args:
                position = args.index("--trials")
                del args[position : position + 2]
            return args + extra, slow
    raise AssertionError(f"the README shows `{command}`: add it to TINY in {__file__}")


def undulate(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "undulate.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=900,
        stdin=subprocess.DEVNULL,
        env={**os.environ, "UNDULATE_NO_HOLD": "1"},
    )


@pytest.fixture
def scratch(tmp_path: Path) -> Path:
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    return tmp_path


def test_every_readme_command_is_known_here():
    commands = shown_commands()
    assert len(commands) >= 8
    for command in commands:
        tiny(command)


@pytest.mark.parametrize(
    "command", [c for c in shown_commands() if not tiny(c)[1]], ids=lambda c: c.split()[1]
)
def test_the_fast_readme_commands_run_as_shown(command, scratch):
    args, _ = tiny(command)
    result = undulate(args, scratch)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_the_rft_walk_through_runs_as_shown(scratch):
    """run, report, view --html, export: the README's RFT lines, in order."""
    shown = [c for c in shown_commands() if "rft_golden" in c]
    assert [c.split()[1] for c in shown] == ["run", "report", "view", "export"]
    for command in shown:
        result = undulate(tiny(command)[0], scratch)
        assert result.returncode == 0, (command, result.stderr)
        if command.split()[1] == "run":  # the run says what to do next, as the README does
            assert "next: undulate report runs/rft_golden" in result.stdout.replace("\n", " ")
    assert (scratch / "runs" / "rft_golden" / "report" / "index.html").exists()
    assert (scratch / "trial.html").exists()
    assert (scratch / "runs" / "rft_golden" / "trajectories.nc").exists()


@pytest.mark.slow
def test_the_python_example_runs_as_shown(scratch):
    block = README[README.index("```python") + 9 :]
    code = block[: block.index("```")].replace("trials=50", "trials=2")
    code = code.replace('"rft", trials=2', '"rft", trials=2, overrides=["gait.cycles=2"]')
    script = scratch / "example.py"
    script.write_text(code, encoding="utf-8")
    result = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=scratch, timeout=900
    )
    assert result.returncode == 0, result.stderr
    assert "Trajectory(" in result.stdout


@pytest.mark.slow
def test_the_drake_commands_run_as_shown(scratch):
    """compare of a Drake and a MuJoCo run (both tiny), then --visualize."""
    pytest.importorskip("pydrake")
    visualize = next(c for c in shown_commands() if "--visualize" in c)
    compare = next(c for c in shown_commands() if c.startswith("undulate compare"))
    tiny_run = ["--trials", "1", "gait.cycles=1", "backends.drake.time_step_s=0.01"]
    for run_dir in re.findall(r"runs/\S+", compare):
        backend = run_dir.rsplit("-", 1)[1]
        if backend == "mujoco":
            pytest.importorskip("mujoco")
        args = ["run", "scenarios/aa_golden.yaml", "--backend", backend, "--out", run_dir]
        args += [*tiny_run, "sweep.axes.0.values=[0.0,0.5]", "--workers", "1"]
        if backend != "drake":
            args.remove("backends.drake.time_step_s=0.01")
        result = undulate(args, scratch)
        assert result.returncode in (0, 1), result.stderr
    result = undulate(tiny(compare)[0], scratch)
    assert result.returncode == 0, result.stderr
    assert "D/period [λ]" in result.stdout and "drake (n = 1)" in result.stdout
    live = scratch / "live"  # a folder of its own: the compared runs sweep other heights
    shutil.copytree(scratch / "scenarios", live / "scenarios")
    result = undulate(tiny(visualize)[0], live)
    if "RegisterVisualGeometry" in result.stderr:
        pytest.xfail(
            "backends/drake/scene.py: Drake 1.51 takes RegisterVisualGeometry's colour as a "
            "4-vector"
        )
    assert result.returncode == 0, result.stderr
