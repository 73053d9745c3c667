"""The scenario: what the user wrote, validated, with every default filled in."""

from undulate.scenario.configuration import (
    Configuration,
    InitialConditions,
    TrialSpec,
    configurations,
    initial_conditions,
    trial_specs,
)
from undulate.scenario.loading import (
    ScenarioError,
    apply_overrides,
    load_scenario,
    read_yaml,
    validate_scenario,
)
from undulate.scenario.schema import (
    ControllerSpec,
    PDPositionController,
    RobotSpec,
    Scenario,
    TrialsSpec,
)

__all__ = [
    "Configuration",
    "ControllerSpec",
    "InitialConditions",
    "PDPositionController",
    "RobotSpec",
    "Scenario",
    "ScenarioError",
    "TrialSpec",
    "TrialsSpec",
    "apply_overrides",
    "configurations",
    "initial_conditions",
    "load_scenario",
    "read_yaml",
    "trial_specs",
    "validate_scenario",
]
