"""undulate: undulating robots in heterogeneous terrain, and how they localize.

The public API is this short list; everything else may move. Names load when first used, so
that `import undulate` (and the command line's start-up) imports no numerical library.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from undulate.api import RunResults, load, run
    from undulate.backends.base import Backend
    from undulate.combine import combine_runs
    from undulate.scenario import Configuration, Scenario, ScenarioError, TrialSpec, load_scenario
    from undulate.trajectory import Outcome, Trajectory

    __version__: str

#: Where each public name lives.
_HOMES = {
    "Backend": "undulate.backends.base",
    "Configuration": "undulate.scenario",
    "Outcome": "undulate.trajectory",
    "RunResults": "undulate.api",
    "Scenario": "undulate.scenario",
    "ScenarioError": "undulate.scenario",
    "Trajectory": "undulate.trajectory",
    "TrialSpec": "undulate.scenario",
    "combine_runs": "undulate.combine",
    "load": "undulate.api",
    "load_scenario": "undulate.scenario",
    "run": "undulate.api",
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("undulate")
    except PackageNotFoundError:  # running from a source tree that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        globals()[name] = found = _version()
        return found
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module 'undulate' has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


__all__ = [
    "Backend",
    "Configuration",
    "Outcome",
    "RunResults",
    "Scenario",
    "ScenarioError",
    "Trajectory",
    "TrialSpec",
    "__version__",
    "combine_runs",
    "load",
    "load_scenario",
    "run",
]
