"""The Python API that the command line mirrors: validate, run, resume, load.

The CLI (`undulate.cli`) only parses arguments and calls these functions.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from undulate import registry
from undulate.backends.base import Backend, get_backend
from undulate.scenario import (
    Configuration,
    Scenario,
    ScenarioError,
    apply_overrides,
    configurations,
    read_yaml,
    trial_specs,
    validate_scenario,
)


def validate(path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Load, override and validate a scenario, including each backend section it has.

    Backend sections name installed backends; an unknown name is an error listing the known ones.
    """
    overrides = list(overrides)
    data = apply_overrides(read_yaml(path), overrides)
    scenario = validate_scenario(data, str(path))
    for name, section in scenario.backends.items():
        try:
            backend = get_backend(name)
        except registry.UnknownPluginError as error:
            raise ScenarioError(f"{path}: backends.{name}: {error}") from None
        backend.options_from(section, str(path))
    return scenario


def resolve_backend(backend: str | type[Backend]) -> type[Backend]:
    """A backend class from its registry name, or the class itself."""
    return get_backend(backend) if isinstance(backend, str) else backend


def default_workers() -> int:
    """The machine's usable cores."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def plan(scenario: Scenario, trials: int | None = None, seed: int | None = None) -> list[Configuration]:
    """The configurations of a scenario after the `--trials` and `--seed` overrides."""
    updates: dict[str, Any] = {}
    if trials is not None:
        updates["count"] = trials
    if seed is not None:
        updates["seed"] = seed
    if updates:
        data = scenario.resolved_dict()
        data["trials"].update(updates)
        scenario = validate_scenario(data, scenario.name)
    return configurations(scenario)


__all__ = [
    "Callable",
    "Sequence",
    "default_workers",
    "plan",
    "resolve_backend",
    "trial_specs",
    "validate",
]
