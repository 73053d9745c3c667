"""A plugin author's path: entry points show up, and a broken one is a warning, not a crash.

The broken plugins here are real installed distributions: a dist-info folder on sys.path with an
entry_points.txt, which is what `pip install` leaves behind, so discovery goes through
importlib.metadata exactly as for the plugins under plugins/.
"""

from __future__ import annotations

import warnings

import pytest
from typer.testing import CliRunner

from undulate import registry
from undulate.scenario import ScenarioError, validate_scenario
from undulate.testing import ContractViolation, check_terrain


@pytest.fixture
def broken_distribution(tmp_path, monkeypatch):
    """Install `broken-plugin` whose terrain and metric entry points cannot be imported."""
    info = tmp_path / "broken_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: broken-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[undulate.terrains]\nbroken_terrain = no_such_module_xyz:Terrain\n\n"
        "[undulate.metrics]\nbroken_metric = no_such_module_xyz:metric\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    registry.refresh()
    yield
    monkeypatch.undo()
    registry.refresh()


def test_the_broken_entries_are_listed_and_named(broken_distribution):
    entry = next(e for e in registry.entries("terrains") if e.name == "broken_terrain")
    assert entry.source == "entry point (broken-plugin 0.1)"
    obj, problem = registry.try_load(entry)
    assert obj is None and "no_such_module_xyz" in problem


def test_the_rest_works_beside_a_broken_plugin(broken_distribution):
    scenario = validate_scenario({"terrain": {"kind": "aubry_andre"}}, "t")
    assert scenario.terrain.kind == "aubry_andre"
    with pytest.raises(ScenarioError, match="no_such_module_xyz|broken_terrain"):
        validate_scenario({"terrain": {"kind": "broken_terrain"}}, "t")


def test_the_metrics_skip_a_broken_metric_with_a_warning_naming_it(broken_distribution):
    from undulate.metrics import metric_plugins

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        names = [name for name, _ in metric_plugins()]
    assert "broken_metric" not in names
    assert any("broken_metric" in str(w.message) for w in caught)


def test_the_conformance_check_names_an_unimportable_plugin(broken_distribution):
    with pytest.raises(ContractViolation, match=r"\[terrains.import\].*no_such_module_xyz"):
        check_terrain("broken_terrain")


def test_undulate_plugins_lists_the_installed_plugins_and_flags_the_broken_one(
    broken_distribution,
):
    from undulate.cli import app

    result = CliRunner().invoke(app, ["plugins"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    broken = next(line for line in lines if "broken_terrain" in line)
    assert "broken-plugin 0.1" in broken and "BROKEN" in broken
    for name, dist in (
        ("mujoco", "undulate-mujoco"),
        ("anderson", "undulate-anderson"),
        ("quantum_aa", "undulate-quantum-aa"),
    ):
        if any(e.name == name for kind in registry.KINDS for e in registry.entries(kind)):
            line = next(line for line in lines if line.strip().startswith(name + " "))
            assert f"entry point ({dist}" in line and "BROKEN" not in line
