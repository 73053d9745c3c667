import sys
import types
import warnings
from importlib.metadata import EntryPoint, EntryPoints

import pytest

from undulate import registry
from undulate.terrain import AubryAndreTerrain, TerrainSpec


def test_builtins_resolve_lazily():
    assert registry.get("terrains", "aubry_andre") is AubryAndreTerrain
    assert "rft" in registry.names("backends")
    assert all(entry.source == "built-in" for entry in registry.entries("termination_rules"))


def test_a_builtin_name_is_found_without_reading_entry_points(monkeypatch):
    def unread():
        raise AssertionError("the installed entry points were read")

    monkeypatch.setattr(registry, "entry_points", unread)
    registry.refresh()
    try:
        assert registry.get("gaits", "serpenoid").__name__ == "SerpenoidGait"
        with pytest.raises(AssertionError, match="entry points were read"):
            registry.get("gaits", "slither")
    finally:
        registry.refresh()


def test_entry_points_are_read_once_for_every_kind(monkeypatch):
    calls = []

    def counted():
        calls.append("all")
        return EntryPoints([EntryPoint("extra", "x:y", "undulate.metrics")])

    monkeypatch.setattr(registry, "entry_points", counted)
    registry.refresh()
    try:
        for kind in registry.KINDS:
            registry.entries(kind)
        assert calls == ["all"]
        assert [e.name for e in registry.entries("metrics") if e.source != "built-in"] == ["extra"]
        assert all(e.source == "built-in" for e in registry.entries("terrains"))
    finally:
        registry.refresh()


def test_unknown_name_lists_known_ones():
    with pytest.raises(registry.UnknownPluginError) as caught:
        registry.get("gaits", "slither")
    assert "unknown gait 'slither'; known: serpenoid" in str(caught.value)


def test_unknown_kind():
    with pytest.raises(ValueError, match="unknown plugin kind"):
        registry.names("widgets")


def test_code_registration_and_builtin_names_are_protected():
    class Flat(TerrainSpec):
        kind: str = "flat_test"

        def layout(self, body_wavelength_m, rng=None):  # pragma: no cover - not called
            raise NotImplementedError

    registry.register("terrains", "flat_test", Flat)
    try:
        assert registry.get("terrains", "flat_test") is Flat
        assert registry.entries("terrains")[-1].source == "code"
    finally:
        registry.unregister("terrains", "flat_test")
    with pytest.raises(ValueError, match="taken by a built-in"):
        registry.register("terrains", "aubry_andre", Flat)


def _fake_entry_points(monkeypatch, points):
    def fake():
        return EntryPoints(points)

    monkeypatch.setattr(registry, "entry_points", fake)
    registry.refresh()


def test_entry_point_plugins_and_broken_ones(monkeypatch):
    module = types.ModuleType("fake_undulate_plugin")
    module.Thing = object()
    monkeypatch.setitem(sys.modules, "fake_undulate_plugin", module)
    _fake_entry_points(
        monkeypatch,
        [
            EntryPoint("good", "fake_undulate_plugin:Thing", "undulate.metrics"),
            EntryPoint("broken", "no_such_module_xyz:Thing", "undulate.metrics"),
        ],
    )
    try:
        assert registry.get("metrics", "good") is module.Thing
        broken = [e for e in registry.entries("metrics") if e.name == "broken"][0]
        obj, problem = registry.try_load(broken)
        assert obj is None and "no_such_module_xyz" in problem
        assert registry.get("metrics", "good") is module.Thing  # the rest still works
    finally:
        registry.refresh()


def test_entry_point_shadowing_a_builtin_is_ignored_with_a_warning(monkeypatch):
    _fake_entry_points(monkeypatch, [EntryPoint("rft", "x:y", "undulate.backends")])
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sources = [e.source for e in registry.entries("backends") if e.name == "rft"]
        assert sources == ["built-in"]
        assert any("taken by a built-in" in str(w.message) for w in caught)
    finally:
        registry.refresh()


def test_the_plugin_face_holds_the_base_of_every_kind():
    import undulate.plugin as face
    from undulate.backends.base import Backend
    from undulate.logs.base import LogReader
    from undulate.metrics.base import MetricUndefined
    from undulate.terrain.aubry_andre import parse_beta

    assert face.Backend is Backend and face.LogReader is LogReader
    assert face.parse_beta is parse_beta
    assert face.MetricUndefined is MetricUndefined  # imported when first asked for
    assert all(getattr(face, name) is not None for name in face.__all__)
    with pytest.raises(AttributeError, match="no attribute 'Nothing'"):
        face.Nothing  # noqa: B018
