"""From a scenario to its configurations (sweep points) and their trials (with seeds)."""

from __future__ import annotations

import copy
import dataclasses
import functools
import itertools
import math
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, overload

from undulate.scenario.loading import ScenarioError, set_path, validate_scenario
from undulate.scenario.schema import Scenario
from undulate.termination.base import TerminationContext
from undulate.terrain.layout import TerrainLayout

if TYPE_CHECKING:
    import numpy as np

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


@dataclasses.dataclass(frozen=True, repr=False)
class Configuration:
    """One point of the sweep: a fully resolved scenario (its sweep emptied) and its values."""

    index: int
    values: dict[str, Any]
    scenario: Scenario

    def __repr__(self) -> str:
        """One line: the index, the swept values and the scenario's name."""
        return f"Configuration({self.index}, {self.label()}, scenario {self.scenario.name!r})"

    @property
    def wavelength_m(self) -> float:
        """The gait's body wavelength along the channel [m]."""
        robot = self.scenario.robot
        return self.scenario.gait.body_wavelength_m(robot.n_joints, robot.link_pitch_m)

    @property
    def period_s(self) -> float:
        """The gait period [s]."""
        return self.scenario.gait.period_s

    def layout(self, rng: np.random.Generator | None = None) -> TerrainLayout:
        """The terrain layout every backend and viewer of this configuration uses."""
        return self.scenario.terrain.layout(self.wavelength_m, rng)

    def termination_context(self, layout: TerrainLayout) -> TerminationContext:
        """What the termination rules need to know."""
        return TerminationContext(
            layout=layout,
            period_s=self.period_s,
            wavelength_m=self.wavelength_m,
            duration_s=self.scenario.gait.duration_s,
            torque_limit_Nm=self.scenario.controller.torque_limit_Nm,
        )

    def label(self) -> str:
        """`param=value, ...` for tables and progress lines."""
        return ", ".join(f"{k}={v}" for k, v in self.values.items()) or "(single configuration)"


@dataclasses.dataclass(frozen=True)
class InitialConditions:
    """A trial's random start: gait phase and center-of-mass position along the channel."""

    phase_rad: float
    com_x_m: float


@dataclasses.dataclass(frozen=True)
class TrialSpec:
    """One trial of one configuration, with the seed its randomness comes from.

    The seed is the run's seed plus the trial index (numpy SeedSequence spawn key), not the
    configuration: trial i starts the same way at every sweep point (common random numbers),
    and no result depends on which worker ran it or in what order.
    """

    config_index: int
    trial_index: int
    run_seed: int

    @functools.cached_property
    def seed_sequence(self) -> np.random.SeedSequence:
        """The trial's SeedSequence, made once: the seed and the generator both draw from it."""
        import numpy as np

        return np.random.SeedSequence(entropy=self.run_seed, spawn_key=(self.trial_index,))

    @functools.cached_property
    def seed(self) -> int:
        """A 64-bit integer that identifies the trial's random stream (for the record)."""
        import numpy as np

        return int(self.seed_sequence.generate_state(1, dtype=np.uint64)[0])

    def rng(self) -> np.random.Generator:
        """A fresh generator for this trial; initial conditions are its first two draws."""
        import numpy as np

        return np.random.default_rng(self.seed_sequence)


def initial_conditions(config: Configuration, rng: np.random.Generator) -> InitialConditions:
    """Draw the start every backend uses: phase uniform in [0, 2 pi), x uniform in [0, jitter).

    Both numbers are always drawn, so the rest of the trial's stream does not depend on the
    randomization switches.
    """
    trials = config.scenario.trials
    phase_draw, x_draw = rng.uniform(0.0, 1.0, size=2)
    jitter = trials.position_jitter_m
    if jitter is None:
        jitter = config.layout().base_spacing_m
        if not math.isfinite(jitter):
            jitter = config.wavelength_m / 2.0
    phase = 2.0 * math.pi * phase_draw if trials.randomize_phase else 0.0
    return InitialConditions(
        phase_rad=float(phase), com_x_m=float(trials.start_com_x_m + jitter * x_draw)
    )


def configurations(scenario: Scenario, source: str | None = None) -> list[Configuration]:
    """Every configuration of the scenario's sweep, each fully validated.

    `source` (default: the scenario's name) is what error messages name: the file it was read
    from, where there is one.
    """
    source = source or scenario.name
    axes = scenario.sweep.axes
    base = scenario.resolved_dict()
    base["sweep"] = {"axes": [], "mode": scenario.sweep.mode}
    if not axes:
        return [Configuration(0, {}, validate_scenario(base, source))]
    if scenario.sweep.mode == "zip":
        lengths = [len(axis.values) for axis in axes]
        if len(set(lengths)) != 1:
            shown = ", ".join(f"{a.parameter}: {n}" for a, n in zip(axes, lengths, strict=True))
            raise ScenarioError(
                f"{source}: sweep: zip mode needs every axis to have the same number of values "
                f"(got {shown})"
            )
        points = list(zip(*(axis.values for axis in axes), strict=True))
    else:
        points = list(itertools.product(*(axis.values for axis in axes)))
    result = []
    for index, point in enumerate(points):
        data = copy.deepcopy(base)
        values = {}
        for axis, value in zip(axes, point, strict=True):
            path: list[str | int] = [
                int(p) if p.isdigit() else p for p in axis.parameter.split(".")
            ]
            set_path(data, path, value, f"sweep parameter {axis.parameter!r}")
            values[axis.parameter] = value
        shown = ", ".join(f"{k}={v}" for k, v in values.items())
        where = f"{source} sweep point {index} ({shown})"
        result.append(Configuration(index, values, validate_scenario(data, where)))
    return result


class TrialSpecs(Sequence[TrialSpec]):
    """A configuration's trials, made one at a time (a billion-trial plan costs no memory)."""

    def __init__(self, config_index: int, count: int, run_seed: int) -> None:
        self.config_index, self._count, self.run_seed = config_index, count, run_seed

    def __len__(self) -> int:
        return self._count

    @overload
    def __getitem__(self, index: int) -> TrialSpec: ...
    @overload
    def __getitem__(self, index: slice) -> Sequence[TrialSpec]: ...
    def __getitem__(self, index: int | slice) -> TrialSpec | Sequence[TrialSpec]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(self._count))]
        if index < 0:
            index += self._count
        if not 0 <= index < self._count:
            raise IndexError(f"trial {index} of {self._count}")
        return TrialSpec(self.config_index, index, self.run_seed)

    def __iter__(self) -> Iterator[TrialSpec]:
        for index in range(self._count):
            yield TrialSpec(self.config_index, index, self.run_seed)

    def __repr__(self) -> str:
        return f"TrialSpecs(config {self.config_index}, {self._count} trials, seed {self.run_seed})"


def trial_specs(config: Configuration, count: int | None = None) -> TrialSpecs:
    """The trials of a configuration, `count` of them (default: the scenario's count), lazily."""
    trials = config.scenario.trials
    n = trials.count if count is None else count
    return TrialSpecs(config.index, n, trials.seed)
