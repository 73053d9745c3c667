"""The backend contract: one required method, `run_trial`, and a few optional ones.

A backend is a small class, generic over its options model: ``class MyBackend(Backend[MyOptions])``
makes `MyOptions` its `Options` (which validates the scenario section ``backends.<name>``) and
types ``self.options`` as a `MyOptions`; `run_trial` turns a configuration and a trial into a
`Trajectory`.
A backend that can do many trials at once (the RFT solver integrates them as one vector)
overrides `run_trials`. A backend never imports another backend, metrics or viewers, and a
heavy dependency (pydrake) is imported inside the backend's methods, not at module import.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, Generic, Self, TypeVar, cast

from pydantic import BaseModel, ValidationError

from undulate import registry
from undulate.scenario.configuration import Configuration, TrialSpec
from undulate.scenario.loading import ScenarioError, format_validation_error
from undulate.scenario.schema import Scenario
from undulate.spec import StrictModel, bind_options_model
from undulate.termination.base import TerminationContext, TerminationRuleSpec, first_termination
from undulate.trajectory import Outcome, Trajectory


class BackendError(RuntimeError):
    """A backend cannot run this configuration (for example, a terrain it does not support)."""


class NoOptions(StrictModel):
    """A backend without options of its own."""


#: The options model of a backend: ``Backend[MyOptions]``.
OptionsT = TypeVar("OptionsT", bound=BaseModel)


class Backend(abc.ABC, Generic[OptionsT]):
    """The base class of every backend; ``Backend[MyOptions]`` names its options model."""

    #: Registry name, as given to ``undulate run --backend NAME``.
    name: ClassVar[str]
    #: One line for ``undulate plugins``.
    description: ClassVar[str] = ""
    #: The model of the backend's scenario section ``backends.<name>``: the class parameter
    #: of ``Backend[MyOptions]``, set by `__init_subclass__` (NoOptions for a bare `Backend`).
    Options: ClassVar[type[BaseModel]] = NoOptions
    #: The validated options this instance runs with.
    options: OptionsT
    #: Trials per shard this backend runs best with, or None for the store's default (a few).
    #: A backend whose `run_trials` integrates many trials as one vector sets a large value,
    #: so that a shard's fixed costs (a task sent, a file written) are shared by many trials.
    #: Only a new run directory takes it; results must not depend on it.
    preferred_shard_size: ClassVar[int | None] = None
    #: Whether a single-worker run may run this backend's trials in its own process. Worker
    #: processes exist so that an engine that aborts its process (Drake can) loses one trial,
    #: not the run; a backend of plain numpy and compiled kernels that cannot do that says
    #: True, and its single-worker runs skip starting a worker and sending it every shard.
    runs_in_process: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Take `Options` from the class parameter: ``Backend[MyOptions]`` means MyOptions."""
        super().__init_subclass__(**kwargs)
        bind_options_model(cls, Backend)

    def __init__(self, options: OptionsT | None = None) -> None:
        if options is not None and not isinstance(options, self.Options):
            raise TypeError(
                f"{type(self).__qualname__} takes {self.Options.__qualname__} options, "
                f"not {type(options).__qualname__}"
            )
        self.options = options if options is not None else cast(OptionsT, self.Options())

    @classmethod
    def options_from(cls, section: dict[str, Any] | None, source: str = "scenario") -> OptionsT:
        """Validate this backend's scenario section; errors name ``backends.<name>.field``."""
        try:
            return cast(OptionsT, cls.Options.model_validate(section or {}))
        except ValidationError as error:
            text = format_validation_error(error, source)
            located = text.replace(f"{source}: ", f"{source}: backends.{cls.name}.")
            raise ScenarioError(located) from None

    @classmethod
    def anchor_section(cls, section: dict[str, Any], scenario_dir: Path) -> dict[str, Any]:
        """The section with its paths made independent of the working directory (default: as is).

        Called on the raw ``backends.<name>`` mapping when a scenario is read from a file, before
        validation and before a run directory stores it; a backend whose options name files
        (the replay backend's logs) resolves them against `scenario_dir` here.
        """
        return section

    @classmethod
    def check_scenario(cls, scenario: Scenario) -> None:
        """Refuse, before any trial runs, a scenario this backend cannot run.

        Raises ScenarioError with one line naming the field. The default accepts every
        scenario the schema accepts; a backend overrides it for what only it knows (the replay
        backend: a recording for every trial).
        """
        return None

    @classmethod
    def for_configuration(cls, config: Configuration) -> Self:
        """An instance with the options the configuration's scenario gives."""
        return cls(cls.options_from(config.scenario.backends.get(cls.name), config.scenario.name))

    @abc.abstractmethod
    def run_trial(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        """Simulate (or replay) one trial. Randomness comes only from `trial.rng()`."""

    def run_trials(self, config: Configuration, trials: Sequence[TrialSpec]) -> list[Trajectory]:
        """Run several trials of one configuration; override to vectorize."""
        return [self.run_trial(config, trial) for trial in trials]

    def derived_channels(self, config: Configuration, trajectory: Trajectory) -> dict[str, Any]:
        """Channels this backend rebuilds from a stored record that lacks them (default: none).

        For a backend whose shape is prescribed (RFT: the body follows the wave exactly), the
        body points are a function of the center's path, so a scenario need not store them:
        the viewers ask for them here (`RunResults.trajectory(..., derived=True)`). Each value
        is a (T, ...) array on the record's time base.
        """
        return {}


def get_backend(name: str) -> type[Backend]:
    """The backend class registered as `name`."""
    cls = registry.get("backends", name)
    if not (isinstance(cls, type) and issubclass(cls, Backend)):
        raise BackendError(f"backend plugin {name!r} is not a subclass of undulate.Backend")
    return cls


def finish_trajectory(
    trajectory: Trajectory, rules: list[TerminationRuleSpec], context: TerminationContext
) -> Trajectory:
    """Apply the termination rules: cut the record at the first firing and set the outcome.

    The sample at which a rule fires is kept (it is the first evidence). A record that no rule
    ends gets the outcome TIME_LIMIT.
    """
    hit = first_termination(rules, trajectory, context)
    if hit is None:
        trajectory.outcome, trajectory.reason = Outcome.TIME_LIMIT, "time_limit"
        return trajectory
    index, rule = hit
    whole = index + 1 >= trajectory.n_samples  # as the time limit fires: nothing to cut
    finished = trajectory if whole else trajectory.truncated(index + 1)
    finished.outcome, finished.reason = rule.outcome, rule.reason
    return finished
