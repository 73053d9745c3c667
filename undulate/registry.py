"""One small registry per kind of plugin: built-ins named here, third-party ones from entry points.

Built-ins are listed as ``"module:attribute"`` strings so that nothing heavy (pydrake, dask) is
imported until a name is actually asked for. Third-party plugins declare entry points in the
groups ``undulate.<kind>`` (``undulate.backends``, ``undulate.terrains``, ...); they are read
lazily, once. A plugin that fails to import becomes a warning naming it, never a crash, and an
unknown name is an error that lists the valid ones.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import warnings
from importlib.metadata import entry_points
from typing import Any

#: The kinds of plugin, each with its entry-point group ``undulate.<kind>``.
KINDS = (
    "backends",
    "terrains",
    "gaits",
    "controllers",
    "termination_rules",
    "metrics",
    "log_readers",
)

_BUILTINS: dict[str, dict[str, str]] = {
    "backends": {
        "rft": "undulate.backends.rft:RFTBackend",
        "drake": "undulate.backends.drake:DrakeBackend",
        "replay": "undulate.backends.replay:ReplayBackend",
    },
    "terrains": {
        "aubry_andre": "undulate.terrain.aubry_andre:AubryAndreTerrain",
        "drag_landscape": "undulate.terrain.drag_landscape:DragLandscapeTerrain",
    },
    "gaits": {
        "serpenoid": "undulate.gait.serpenoid:SerpenoidGait",
    },
    "controllers": {
        "pd_position": "undulate.scenario.schema:PDPositionController",
    },
    "termination_rules": {
        "exit": "undulate.termination.rules:ExitRule",
        "flip": "undulate.termination.rules:FlipRule",
        "trapped": "undulate.termination.rules:TrappedRule",
        "overload": "undulate.termination.rules:OverloadRule",
        "time_limit": "undulate.termination.rules:TimeLimitRule",
    },
    "metrics": {
        "body_excursion": "undulate.metrics.plugins:body_excursion",
        "torque_load": "undulate.metrics.plugins:torque_load",
    },
    "log_readers": {
        "joint_csv": "undulate.logs.joint_csv:JointCSVReader",
        "motive_csv": "undulate.logs.motive:MotiveCSVReader",
        "rosbag2": "undulate.logs.rosbag:RosbagReader",
        "trajectory_h5": "undulate.logs.trajectory_file:TrajectoryFileReader",
    },
}

# Plugins registered from code at run time (tests, notebooks): kind -> name -> object.
_RUNTIME: dict[str, dict[str, Any]] = {kind: {} for kind in KINDS}


class UnknownPluginError(LookupError):
    """A plugin name that no registry knows; the message lists the known names."""

    def __init__(self, kind: str, name: object, known: list[str]) -> None:
        self.kind, self.name, self.known = kind, name, known
        singular = kind[:-1].replace("_", " ")
        super().__init__(
            f"unknown {singular} {name!r}; known: {', '.join(known) if known else '(none)'}"
        )


@dataclasses.dataclass(frozen=True)
class Entry:
    """One registered plugin: its name, where it comes from, and how to load it."""

    kind: str
    name: str
    source: str  # "built-in", "code", or "entry point (distribution x.y)"
    target: str  # "module:attribute"
    loaded: Any = None

    def load(self) -> Any:
        """Import and return the registered object."""
        if self.loaded is not None:
            return self.loaded
        module_name, _, attribute = self.target.partition(":")
        obj: Any = importlib.import_module(module_name)
        for part in attribute.split("."):
            obj = getattr(obj, part)
        return obj


def _check_kind(kind: str) -> None:
    if kind not in KINDS:
        raise ValueError(f"unknown plugin kind {kind!r}; known: {', '.join(KINDS)}")


@functools.cache
def _installed_entry_points() -> Any:
    """Every installed entry point, read once for all kinds (`select` picks a group).

    Reading the installed distributions' metadata is the slow part of a lookup (each group
    asked for separately reads all of it again), so it is done once, and only when a name that
    is not built in is asked for.
    """
    return entry_points()


@functools.cache
def _entry_point_entries(kind: str) -> tuple[Entry, ...]:
    found = []
    seen: dict[str, str] = {}
    for ep in _installed_entry_points().select(group=f"undulate.{kind}"):
        dist = ep.dist.name if ep.dist is not None else "unknown distribution"
        version = ep.dist.version if ep.dist is not None else "?"
        if ep.name in _BUILTINS[kind] or ep.name in seen:
            where = "a built-in" if ep.name in _BUILTINS[kind] else seen[ep.name]
            warnings.warn(
                f"{kind[:-1]} plugin {ep.name!r} from {dist} is ignored: "
                f"the name is taken by {where}",
                stacklevel=3,
            )
            continue
        seen[ep.name] = dist
        found.append(Entry(kind, ep.name, f"entry point ({dist} {version})", ep.value))
    return tuple(found)


def entries(kind: str) -> list[Entry]:
    """Every plugin of a kind: built-ins first, then entry points, then code registrations."""
    _check_kind(kind)
    result = [Entry(kind, name, "built-in", target) for name, target in _BUILTINS[kind].items()]
    result.extend(_entry_point_entries(kind))
    for name, obj in _RUNTIME[kind].items():
        target = f"{getattr(obj, '__module__', '?')}:{getattr(obj, '__qualname__', name)}"
        result.append(Entry(kind, name, "code", target, loaded=obj))
    return result


def names(kind: str) -> list[str]:
    """The registered names of a kind."""
    return [entry.name for entry in entries(kind)]


def get(kind: str, name: str) -> Any:
    """The object registered under `name`; `UnknownPluginError` lists the known names.

    A built-in name is found without reading the installed entry points: built-ins come first
    and no plugin may take their names, so the answer is the same, and a scenario of built-in
    kinds validates faster.
    """
    _check_kind(kind)
    target = _BUILTINS[kind].get(name)
    if target is not None:
        return Entry(kind, name, "built-in", target).load()
    for entry in entries(kind):
        if entry.name == name:
            return entry.load()
    raise UnknownPluginError(kind, name, names(kind))


def try_load(entry: Entry) -> tuple[Any, str | None]:
    """Load an entry, turning an import failure into a message instead of an exception."""
    try:
        return entry.load(), None
    except Exception as error:  # a broken plugin must not break the rest
        return None, f"{type(error).__name__}: {error}"


def register(kind: str, name: str, obj: Any) -> None:
    """Register a plugin from code (for tests and notebooks); entry points are the usual way."""
    _check_kind(kind)
    if name in _BUILTINS[kind]:
        raise ValueError(f"{kind[:-1]} name {name!r} is taken by a built-in")
    _RUNTIME[kind][name] = obj


def unregister(kind: str, name: str) -> None:
    """Remove a plugin registered from code."""
    _check_kind(kind)
    _RUNTIME[kind].pop(name, None)


def refresh() -> None:
    """Forget cached entry points (after installing a plugin into a running interpreter)."""
    _installed_entry_points.cache_clear()
    _entry_point_entries.cache_clear()
