"""The command line as a user meets it: real subprocesses, exit codes, stderr text."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


def undulate(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "undulate.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd or ROOT,
        timeout=120,
    )


def test_version():
    result = undulate("--version")
    assert result.returncode == 0
    assert result.stdout.startswith("undulate ")


def test_validate_prints_the_resolved_scenario_with_overrides():
    result = undulate("validate", "scenarios/aa_golden.yaml", "terrain.beta=2/3", "trials.count=5")
    assert result.returncode == 0, result.stderr
    resolved = yaml.safe_load(result.stdout)
    assert resolved["terrain"]["beta"] == pytest.approx(2 / 3)
    assert resolved["trials"]["count"] == 5
    assert resolved["robot"]["hardware_servo"]["kp_firmware"] == 8.5  # defaults filled in
    assert resolved["sweep"]["axes"][0]["parameter"] == "terrain.perturbing_top_height_d"


@pytest.mark.parametrize(
    ("content", "args", "fragment"),
    [
        ("terrain:\n  kind: [aubry\n", [], "malformed YAML"),
        ("robot:\n  n_joint: 9\n", [], "robot.n_joint: Extra inputs are not permitted"),
        (
            "terrain:\n  boulder_diameter_m: -0.01\n",
            [],
            "terrain.boulder_diameter_m: Input should be greater than 0",
        ),
        ("terrain:\n  perturbing_top_height_d: 1.4\n", [], "terrain.perturbing_top_height_d"),
        (
            "robot:\n  n_joints: 0\n",
            [],
            "robot.n_joints: Input should be greater than or equal to 1",
        ),
        ("terrain:\n  kind: lava\n", [], "unknown terrain 'lava'"),
        (
            "gait:\n  amplitude_deg: wide\n",
            [],
            "gait.amplitude_deg: Input should be a valid number",
        ),
        ("{}\n", ["trials.count=zero"], "trials.count: Input should be a valid integer"),
        ("backends:\n  warp: {}\n", [], "backends.warp: unknown backend 'warp'"),
    ],
)
def test_bad_input_is_one_message_exit_2_no_traceback(tmp_path, content, args, fragment):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    before = sorted(p.name for p in tmp_path.iterdir())
    result = undulate("validate", path, *args, cwd=tmp_path)
    assert result.returncode == 2
    assert fragment in result.stderr
    assert str(path) in result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


def test_plugins_lists_every_kind_with_its_source():
    result = undulate("plugins")
    assert result.returncode == 0, result.stderr
    for word in [
        "backends",
        "terrains",
        "gaits",
        "controllers",
        "termination_rules",
        "aubry_andre",
        "serpenoid",
        "pd_position",
        "trapped",
        "built-in",
    ]:
        assert word in result.stdout


GOLDEN = ROOT / "scenarios" / "aa_golden.yaml"


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        (
            ["sweep.axes.0.values=[0.0,1.5]"],
            "sweep point 1 (terrain.perturbing_top_height_d=1.5): "
            "terrain.perturbing_top_height_d: Input should be less than or equal to 1",
        ),
        (["sweep.axes.0.parameter=terrain.nope"], "terrain.nope: Extra inputs are not permitted"),
        (
            [
                "sweep={mode: zip, axes: [{parameter: terrain.beta, values: [0.5]}, "
                "{parameter: terrain.perturbing_top_height_d, values: [0.1, 0.2]}]}"
            ],
            "zip mode needs every axis to have the same number of values "
            "(got terrain.beta: 1, terrain.perturbing_top_height_d: 2)",
        ),
        (["sweep.axes.0.values=[.nan]"], "(terrain.perturbing_top_height_d=nan)"),
        (["recording.rate_Hz=1e12"], "the plan cannot fit: 48 trials (3 configuration(s))"),
        (["gait.cycles=1000000000"], "× 1,000,000,000,001 samples"),
        (["trials.count=1000000000"], "3,000,000,000 trials"),
    ],
)
def test_validate_checks_every_sweep_point_and_the_size_as_run_does(tmp_path, overrides, fragment):
    for command in (["validate", GOLDEN], ["run", GOLDEN, "--out", tmp_path / "run"]):
        result = undulate(*command, *overrides, cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        assert fragment in result.stderr
        assert str(GOLDEN) in result.stderr or "plan cannot fit" in result.stderr
        assert "got None" not in result.stderr and "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "run").exists()


def test_help_and_plugins_import_no_numerical_library():
    code = (
        "import sys, undulate.cli; "
        "print(sorted(m for m in ('scipy', 'pandas', 'numpy', 'pydantic', 'undulate.api', "
        "'undulate.backends.rft', 'undulate_mujoco', 'rich.markdown') if m in sys.modules))"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "[]", result.stdout + result.stderr


def _per_config(with_joints):
    """A per-configuration table of two sweep points, with awkward numbers and gaps."""
    import pandas as pd

    frame = {
        "config_index": [0, 1],
        "terrain.perturbing_top_height_d": [0.0, 0.65],
        "n_trials": [1000, 1000],
        "n_failed": [0, 12],
        "D_per_period_mean_lambda": [0.0476, -0.00123],
        "D_per_period_std_lambda": [0.0123, 0.000456],
        "termination_probability": [0.0, 0.987],
        "msd_exponent": [2.91, float("nan")],
        "alpha": [20.0, 1.37],
        "P_broad_over_P0_mean": [1.34, 17.7],
    }
    if with_joints:
        frame |= {
            "tracking_rms_error_mean_rad": [0.241, 0.449],
            "tracking_lag_mean_s": [0.361, 0.183],
            "gait_frequency_mean_Hz": [0.318, 0.954],
        }
    return pd.DataFrame(frame)


def test_the_summary_fits_80_columns_with_every_digit_and_the_same_columns():
    from rich.console import Console

    from undulate import api, cli

    rendered = {}
    for with_joints in (False, True):
        tables = api.summary_tables(_per_config(with_joints), "golden")
        console = Console(width=80, record=True, color_system=None)
        for table in tables:
            console.print(cli._rich_table(table.title, table.headers, table.rows))
        text = console.export_text()
        assert max(len(line) for line in text.splitlines()) <= 80
        for value in ("0.0476", "-0.00123", "0.000456", "0.987", "≥ 20", "1.37", "1000", "—"):
            assert value in text, value
        assert "…" not in text
        rendered[with_joints] = [t.headers for t in tables]
    assert rendered[False] == rendered[True]  # every backend gets the same columns
    headers = " ".join(h for table in rendered[True] for h in table)
    for unit in ("D/period [λ]", "RMS [rad]", "lag [s]", "[Hz]", "h/d"):
        assert unit in headers


def test_the_msd_exponent_is_shown_to_two_decimals_so_round_off_reads_zero():
    from undulate.viz.summary import cell

    shown = [cell(v, "msd_exponent") for v in (2.0312, 6.8e-31, -0.004, -0.0512, float("nan"))]
    assert shown == ["2.03", "0.00", "0.00", "-0.05", "—"]
    assert cell(6.8e-31, "D_per_period_mean_lambda") == "6.8e-31"
