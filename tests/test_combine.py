"""combine_runs reads a sweep run one point per run directory as the one sweep it is."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from undulate import api
from undulate.backends.rft import RFTBackend
from undulate.combine import combine_runs, join_split_sweeps
from undulate.metrics import TABLES_VERSION, build_tables
from undulate.scenario import load_scenario, trial_specs
from undulate.store import RunStore, write_tables
from undulate.viz.fig2b_travel import figure_travel
from undulate.viz.figure_base import FigureRun

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "rft_golden.yaml"
POINTS = (0.0, 0.5, 1.0)


def _run(out: Path, values: str, *extra: str) -> None:
    """What `undulate run` writes (shards, then tables), in this process: no worker start-up.

    Six trials per point: fewer than the alpha fit needs, which keeps the tables cheap.
    """
    overrides = [f"sweep.axes.0.values=[{values}]", "gait.cycles=4", "trials.count=6", *extra]
    scenario = load_scenario(SCENARIO, overrides)
    store = RunStore.open(out, scenario, backend=RFTBackend)
    for config in store.configurations:
        store.write_shard(config.index, RFTBackend().run_trials(config, trial_specs(config)))
    per_trial, per_config = build_tables(
        (c, store.trajectories(c.index)) for c in store.configurations
    )
    write_tables(per_trial, per_config, out)
    store.mark_tables_written(TABLES_VERSION)
    store.close()


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The sweep as one run, and as one run per point (given out of order)."""
    root = tmp_path_factory.mktemp("combine")
    whole = root / "whole"
    _run(whole, ", ".join(f"{v:g}" for v in POINTS))
    parts = {}
    for value in POINTS:
        parts[value] = root / "parts" / f"g{value:g}"
        _run(parts[value], f"{value:g}")
    return {"whole": whole, **{f"{v:g}": p for v, p in parts.items()}}


def _parts(runs: dict[str, Path]) -> list[Path]:
    return [runs["1"], runs["0"], runs["0.5"]]


def test_the_combined_tables_are_the_parts_in_the_order_of_the_swept_values(runs):
    combined = combine_runs(_parts(runs))
    column = "terrain.gamma_over_delta"
    assert [c.values[column] for c in combined.configurations] == list(POINTS)
    assert combined.per_config["config_index"].tolist() == [0, 1, 2]
    assert combined.per_config[column].tolist() == list(POINTS)
    for index, value in enumerate(POINTS):
        part = api.load(runs[f"{value:g}"]).per_config
        row = combined.per_config.iloc[index]
        assert row["D_per_period_mean_lambda"] == part["D_per_period_mean_lambda"].iloc[0]
    assert len(combined.per_trial) == 18
    assert combined.n_stored == combined.n_planned == 18
    assert combined.run_dir == runs["0"].parent


def test_a_configurations_trajectories_come_from_the_part_that_holds_it(runs):
    combined = combine_runs(_parts(runs))
    direct = api.load(runs["0.5"]).trajectory(0, 3)
    read = combined.trajectory(1, 3)
    np.testing.assert_array_equal(read.com_m, direct.com_m)
    assert read.attrs["config_index"] == 1
    assert [t.attrs["trial_index"] for t in combined.trajectories(2)] == list(range(6))


def test_metrics_recomputed_over_the_combination_agree_with_the_parts_tables(runs):
    combined = combine_runs(_parts(runs))
    per_trial, per_config = build_tables(combined.groups())
    pd.testing.assert_series_equal(
        per_config["D_per_period_mean_lambda"],
        combined.per_config["D_per_period_mean_lambda"],
        check_names=False,
    )
    assert per_trial["config_index"].tolist() == combined.per_trial["config_index"].tolist()


def test_the_figures_of_the_whole_sweep_draw_from_the_combination(runs):
    run = FigureRun(combine_runs(_parts(runs)), None)
    assert [c.index for c in run.chosen] == [0, 1, 2]
    figure = figure_travel(run)
    (axis, *_) = figure.axes
    x, y = axis.lines[0].get_data()
    assert list(x) == list(POINTS)
    assert list(y) == run.per_config["D_per_period_mean_lambda"].tolist()


def test_a_point_in_two_runs_is_refused_naming_both(runs):
    with pytest.raises(ValueError, match=r"in both .*whole.* and .*g0\.5"):
        combine_runs([runs["whole"], runs["0.5"]])


def test_runs_of_different_experiments_are_refused_naming_the_difference(runs, tmp_path):
    other = tmp_path / "other"
    _run(other, "0.25", "backends.rft.start_transient_cycles=2")
    with pytest.raises(ValueError, match=r"differ in backends\.rft"):
        combine_runs([runs["0"], other])
    shorter = tmp_path / "shorter"
    _run(shorter, "0.25", "gait.cycles=3")
    with pytest.raises(ValueError, match=r"differ in gait\.cycles"):
        combine_runs([runs["0"], shorter])


def test_compare_reads_a_backends_split_sweep_as_one_column(runs, tmp_path):
    """`undulate compare` of one-point runs: one column with every point, not one per run."""
    found = api.compare(_parts(runs), tmp_path / "compare")
    speed = found.table["D_per_period_mean_lambda"]
    assert list(speed.columns) == ["rft"]
    assert list(speed.index) == list(POINTS)
    expected = combine_runs(_parts(runs)).per_config["D_per_period_mean_lambda"].tolist()
    assert speed["rft"].tolist() == expected


def test_runs_of_one_backend_that_share_a_point_stay_apart(runs):
    joined = join_split_sweeps([api.load(runs["whole"]), api.load(runs["0.5"])])
    assert [type(r).__name__ for r in joined] == ["RunResults", "RunResults"]
    joined = join_split_sweeps([api.load(runs["0"]), api.load(runs["whole"]), api.load(runs["1"])])
    assert len(joined) == 3


@pytest.mark.slow
def test_one_report_of_the_whole_sweep_from_its_parts(runs, tmp_path):
    """`undulate report PART PART PART --out DIR`: one page, one table of every point."""
    page = api.report(_parts(runs), tmp_path / "report")
    text = page.read_text(encoding="utf-8")
    assert "runs combined" in text and str(runs["0.5"]) in text
    per_config = pd.read_csv(tmp_path / "report" / "per_config.csv")
    assert per_config["terrain.gamma_over_delta"].tolist() == list(POINTS)
    assert (tmp_path / "report" / "figures" / "fig2b_travel.png").exists()


def test_the_command_line_refuses_runs_that_do_not_make_one_sweep(runs, tmp_path):
    """`undulate report` of two runs holding the same point: one line naming both, exit 2."""
    result = subprocess.run(
        [sys.executable, "-m", "undulate.cli", "report", str(runs["whole"]), str(runs["0.5"])],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2, result.stderr
    assert "in both" in result.stderr and "Traceback" not in result.stderr
