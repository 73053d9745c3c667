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
