"""benchmarks/reproduction.py on a tiny scale: its runs, tables and figures, and its resume."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "reproduction.py"


def _script():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("reproduction", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["reproduction"] = module
    spec.loader.exec_module(module)
    return module


def test_plan_covers_every_backend_and_the_issue_points() -> None:
    """Each backend has its runs; the points go 0 to 1 by 0.1 with 0.05 steps in between."""
    runs = _script().plan()
    assert {r.backend for r in runs} == {"rft", "mujoco", "drake"}
    for run in runs:
        tenths = [round(i / 10, 2) for i in range(11)]
        assert set(tenths) <= {round(p, 2) for p in run.points}, run.name
        assert any(round(p % 0.1, 3) == 0.05 for p in run.points), run.name
    assert len({r.name for r in runs}) == len(runs)
    for run in runs:
        stated = f"backends.{run.backend}.start_ramp_cycles=1" in run.overrides()
        assert stated == (run.backend != "rft"), run.name


def test_points_cut_keeps_the_ends() -> None:
    golden = _script().plan(points=2)[0]
    assert golden.points == (0.0, 1.5)
    assert golden.overrides() == ["sweep.axes.0.values=[0, 1.5]"]


@pytest.mark.slow
def test_tiny_rft_reproduction_writes_tables_figures_and_resumes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """2 trials x 2 points of the RFT golden run: its tables and figures; a rerun skips it."""
    script = _script()
    runs_dir, images_dir = tmp_path / "runs", tmp_path / "images"
    argv = ["--only", "rft", "--rft-trials", "2", "--points", "2", "--skip", "rft_fig5_family"]
    argv += ["--runs-dir", str(runs_dir), "--images-dir", str(images_dir)]
    assert script.main(argv) == 0
    first = capsys.readouterr().out

    tables = (images_dir / "tables.md").read_text()
    assert tables in first
    assert "## rft_golden (rft, rft_golden.yaml)" in tables
    assert "sweep.axes.0.values=[0, 1.5] --backend rft --trials 2" in tables
    rows = [line for line in tables.splitlines() if line.startswith("| golden |")]
    assert len(rows) == 2
    figures = {p.name for p in (images_dir / "rft_golden").iterdir()}
    for name in ("fig2b_travel", "fig2c_msd", "fig4b_drag_landscape", "fig6c_power_ratio"):
        assert f"{name}.png" in figures
    assert not any(name.endswith(".svg") for name in figures)
    timings = json.loads((runs_dir / "timings.json").read_text())
    assert len(timings["rft_golden"]["invocations"]) == 1
    assert timings["rft_golden"]["wall_s"] > 0

    assert script.main(argv) == 0
    second = capsys.readouterr().out
    assert "[rft_golden] finished (2 trials per point): skipped" in second
    again = json.loads((runs_dir / "timings.json").read_text())
    assert again["rft_golden"]["invocations"] == timings["rft_golden"]["invocations"]


@pytest.mark.slow
def test_tiny_rft_family_draws_fig5(tmp_path: Path) -> None:
    """The beta x Gamma/Delta grid at 2 trials x 2 points gives the Fig. 5 family figure."""
    script = _script()
    argv = ["--only", "rft", "--rft-trials", "2", "--points", "2", "--skip", "rft_golden"]
    argv += ["--runs-dir", str(tmp_path / "runs"), "--images-dir", str(tmp_path / "images")]
    assert script.main(argv) == 0
    assert (tmp_path / "images" / "rft_fig5_family" / "fig5_family.png").exists()
    tables = (tmp_path / "images" / "tables.md").read_text()
    rows = [line for line in tables.splitlines() if line.startswith(("| golden", "| 1/2", "| 2/3"))]
    assert len(rows) == 6


def test_a_split_run_has_one_directory_and_command_per_point(tmp_path: Path) -> None:
    """The multibody golden sweeps are stored a point at a time, with the published runs' seed."""
    script = _script()
    golden = next(r for r in script.plan() if r.name == "aa_golden_drake")
    assert golden.split
    parts = golden.part_dirs(tmp_path)
    assert [p.name for p in parts][:3] == ["h0", "h0.1", "h0.2"]
    assert len(parts) == len(golden.points)
    command = " ".join(golden.command(100, 1, tmp_path, 0.35))
    assert "sweep.axes.0.values=[0.35]" in command
    assert f"trials.seed={script.MULTIBODY_SEED}" in command
    assert script.DRAKE_STEP in command  # the published runs' step, whatever the default
    assert command.endswith(f"--out {tmp_path}/aa_golden_drake/h0.35 --no-progress")
    split = {r.name for r in script.plan() if r.split}
    assert split == {f"aa_golden{s}_{b}" for s in ("", "_torque") for b in ("drake", "mujoco")}


def test_tables_keep_the_numbers_of_runs_stored_elsewhere(tmp_path: Path) -> None:
    """Redrawing with only some runs at hand keeps the other runs' published rows."""
    script = _script()
    previous = "\n".join(
        [
            "# Reproduction tables",
            "",
            "| run | paper figures | trials per point | wall [s] | command |",
            "|---|---|---|---|---|",
            "| aa_golden_mujoco | 2A-C | 100 | 6603.8 | `undulate run ...` |",
            "",
            "## aa_golden_mujoco (mujoco, aa_golden.yaml)",
            "",
            "| β | h/d | n |",
            "| golden | 0 | 100 |",
        ]
    )
    text = script.tables(script.plan(), tmp_path, previous)
    assert "| aa_golden_mujoco | 2A-C | 100 | 6603.8 | `undulate run ...` |" in text
    assert "## aa_golden_mujoco (mujoco, aa_golden.yaml)\n\n| β | h/d | n |\n| golden | 0 |" in text
    assert "rft_golden" not in text


@pytest.mark.slow
def test_a_split_run_runs_its_points_apart_and_reads_them_as_one(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two points of a split RFT run: two run directories, one table, a resume that skips, and
    one point extended on its own."""
    script = _script()
    run = script.PlannedRun(
        "tiny", "rft", "rft_golden.yaml", 0, (0.0, 1.0), (0.0,), "-", split=True
    )
    runs_dir = tmp_path / "runs"
    assert script.execute(run, 2, 1, runs_dir)
    assert all((d / "run.json").exists() for d in run.part_dirs(runs_dir))
    table = script.run_table(run, script.load(run, runs_dir))
    rows = [line for line in table.splitlines() if "| golden |" in line]
    assert [row.split(" | ")[1] for row in rows] == ["0", "1"]
    timings = json.loads((runs_dir / "timings.json").read_text())["tiny"]
    assert len(timings["invocations"]) == 2
    assert "values=[<h/d>]" in timings["command"] and "tiny/h<h/d>" in timings["command"]
    capsys.readouterr()
    assert not script.execute(run, 2, 1, runs_dir)
    assert "[tiny/h1] finished (2 trials per point): skipped" in capsys.readouterr().out
    # one point extended to more trials: the summary row gives the range of counts
    assert script.execute(dataclasses.replace(run, points=(1.0,)), 3, 1, runs_dir)
    assert "| tiny | - | 2-3 |" in script.tables([run], runs_dir)


def test_the_drake_family_figure_reads_the_golden_curve_from_the_published_table() -> None:
    """The golden Drake rows of docs/reproduction.md, all 15 heights, as the figure draws them."""
    path = SCRIPT.with_name("drake_fig5_family.py")
    spec = importlib.util.spec_from_file_location("drake_fig5_family", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    golden = module.golden_from_table(module.TABLES)
    heights = golden["terrain.perturbing_top_height_d"].tolist()
    assert heights == [0, 0.1, 0.2, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8, 0.9, 1]
    first = golden.iloc[0]
    assert first["D_per_period_mean_lambda"] == 0.988 and first["n_D_per_period"] == 100
    assert first["D_per_period_std_lambda"] == pytest.approx(0.001 * 10)
