"""undulate: undulating robots in heterogeneous terrain, and how they localize.

The public API is this short list; everything else may move.
"""

from importlib.metadata import PackageNotFoundError, version

from undulate.api import RunResults, load, run
from undulate.backends.base import Backend
from undulate.scenario import Configuration, Scenario, ScenarioError, TrialSpec, load_scenario
from undulate.trajectory import Outcome, Trajectory

try:
    __version__ = version("undulate")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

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
    "load",
    "load_scenario",
    "run",
]
