"""The conformance checks pass a plugin that keeps its contract, and name the rule one breaks.

The well-behaved backend here is kinematic: the body takes the commanded serpenoid shape and slides
along +x at one wavelength per period. Each broken variant breaks exactly one rule.
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
import types
from pathlib import Path
from typing import ClassVar, Literal

import numpy as np
import pytest
from pydantic import BaseModel

from undulate import registry, testing
from undulate.backends.base import Backend, BackendError, finish_trajectory
from undulate.gait.kinematics import chain_points_m
from undulate.gait.serpenoid import SerpenoidGait
from undulate.logs.base import LogFormatError, Recording
from undulate.logs.export import write_joint_csv
from undulate.logs.joint_csv import JointCSVReader
from undulate.metrics.base import MetricUndefined
from undulate.scenario import (
    Configuration,
    TrialSpec,
    configurations,
    initial_conditions,
    trial_specs,
)
from undulate.scenario.schema import ControllerSpec, PDPositionController
from undulate.spec import StrictModel
from undulate.termination.base import TerminationContext, TerminationRuleSpec
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.terrain.layout import TerrainLayout
from undulate.testing import ContractViolation
from undulate.trajectory import MissingChannelError, Outcome, Trajectory


class KinematicOptions(StrictModel):
    speed_wavelengths_per_period: float = 1.0


class KinematicBackend(Backend[KinematicOptions]):
    """Prescribed shape, constant speed: the simplest backend that honours the contract."""

    name: ClassVar[str] = "kinematic_toy"
    description: ClassVar[str] = "test backend"

    def record(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        rng = trial.rng()
        start = initial_conditions(config, rng)
        scenario = config.scenario
        n = scenario.robot.n_joints
        t = np.arange(0.0, scenario.gait.duration_s + 1e-9, 1.0 / scenario.recording.rate_Hz)
        command = scenario.gait.joint_angles_rad(t, n, start.phase_rad)
        speed = self.options.speed_wavelengths_per_period * config.wavelength_m / config.period_s
        shape = chain_points_m(command, scenario.robot.link_pitch_m)
        x = start.com_x_m + speed * t
        z = np.full((t.size, n + 1, 1), scenario.robot.module_height_m / 2)
        points = np.concatenate([shape + np.stack([x, 0 * x], -1)[:, None, :], z], axis=-1)
        return Trajectory(
            time_s=t,
            outcome=Outcome.TIME_LIMIT,
            reason="time_limit",
            wavelength_m=config.wavelength_m,
            period_s=config.period_s,
            com_m=points.mean(axis=1),
            body_points_m=points,
            joint_angles_rad=command,
            commanded_angles_rad=command,
            joint_torques_Nm=np.sin(command),
            attrs={
                "config_index": config.index,
                "trial_index": trial.trial_index,
                "seed": trial.seed,
                "backend": self.name,
            },
        )

    def run_trial(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        if config.layout().n_boulders == 0:
            raise BackendError("the toy backend needs boulders")
        record = self.record(config, trial)
        context = config.termination_context(config.layout())
        return self.mutate(finish_trajectory(record, config.scenario.termination, context))

    def mutate(self, record: Trajectory) -> Trajectory:
        return record


def broken(class_name: str, mutate=None, **attributes) -> type[Backend]:
    """A subclass of the toy that changes its record with `mutate` or overrides `attributes`."""
    namespace = dict(attributes)
    if mutate is not None:
        namespace["mutate"] = lambda self, record: mutate(record)
    return type(class_name, (KinematicBackend,), namespace)


def replace(**changes):
    return lambda record: dataclasses.replace(record, **changes)


def scaled(channel: str, factor: float):
    return lambda record: dataclasses.replace(
        record, **{channel: getattr(record, channel) * factor}
    )


def with_attrs(**changes):
    def mutate(record):
        record.attrs.update(changes)
        return record

    return mutate


def without_attr(key: str):
    def mutate(record):
        record.attrs.pop(key)
        return record

    return mutate


def nan_at_end(record):
    com = record.com_m.copy()
    com[-1, 0] = np.nan
    return dataclasses.replace(record, com_m=com)


def resampled(record):
    keep = slice(None, None, 5)
    channels = {n: getattr(record, n)[keep] for n in record.channels}
    return dataclasses.replace(record, time_s=record.time_s[keep], **channels)


def too_few_points(record):
    return dataclasses.replace(record, body_points_m=record.body_points_m[:, :-1])


def tail_first(record):
    return dataclasses.replace(record, body_points_m=record.body_points_m[:, ::-1])


def noisy(record):
    com = record.com_m + np.random.default_rng().normal(0, 1e-4, size=record.com_m.shape)
    return dataclasses.replace(record, com_m=com)


def wrong_phase(record):
    return dataclasses.replace(
        record, commanded_angles_rad=np.roll(record.commanded_angles_rad, 7, 0)
    )


def lagged_one_sample(record):
    command = np.vstack([record.commanded_angles_rad[:1], record.commanded_angles_rad[:-1]])
    return dataclasses.replace(record, commanded_angles_rad=command)


class LooseOptions(BaseModel):
    speed_wavelengths_per_period: float = 1.0


class StaleBatch(KinematicBackend):
    def run_trials(self, config, trials):
        return [self.run_trial(config, trials[0])]


class ShiftedBatch(KinematicBackend):
    def run_trials(self, config, trials):
        out = [self.run_trial(config, trial) for trial in trials]
        out[0] = dataclasses.replace(out[0], com_m=out[0].com_m + 1e-3)
        return out


class WrongException(KinematicBackend):
    def run_trial(self, config, trial):
        if config.layout().n_boulders == 0:
            raise ValueError("no boulders")
        return super().run_trial(config, trial)


class NoTermination(KinematicBackend):
    """Ignores the rules: its record runs on after the exit rule fires."""

    def run_trial(self, config, trial):
        return self.record(config, trial)


def test_the_kinematic_backend_passes():
    testing.check_backend(KinematicBackend)


def test_a_backend_that_holds_its_command_one_sample_passes():
    testing.check_backend(broken("Lagged", lagged_one_sample))


BROKEN_BACKENDS = [
    (broken("Degrees", scaled("joint_angles_rad", 180 / math.pi)), "trajectory.units"),
    (broken("CommandDegrees", scaled("commanded_angles_rad", 180 / math.pi)), "trajectory.units"),
    (broken("WrongPhase", wrong_phase), "trajectory.units"),
    (broken("Millimeters", scaled("body_points_m", 1000.0)), "trajectory.units"),
    (broken("Overload", scaled("joint_torques_Nm", 100.0)), "trajectory.units"),
    (broken("WrongWavelength", replace(wavelength_m=1.0)), "trajectory.units"),
    (
        broken("LateClock", lambda r: dataclasses.replace(r, time_s=r.time_s + 0.01)),
        "trajectory.time",
    ),
    (broken("SlowClock", resampled), "trajectory.time"),
    (broken("ShortBody", too_few_points), "trajectory.shapes"),
    (broken("TailFirst", tail_first), "trajectory.shapes"),
    (broken("NaN", nan_at_end), "trajectory.finite"),
    (broken("NoSeed", without_attr("seed")), "trajectory.attrs"),
    (broken("WrongBackendName", with_attrs(backend="other")), "trajectory.attrs"),
    (broken("TwoLineReason", replace(reason="time\nlimit")), "trajectory.outcome"),
    (broken("ClaimsExit", replace(outcome=Outcome.EXITED, reason="exit")), "trajectory.outcome"),
    (broken("Dict", run_trial=lambda self, c, t: {"time_s": []}), "backends.returns"),
    (broken("Noisy", noisy), "backends.determinism"),
    (StaleBatch, "backends.run_trials"),
    (ShiftedBatch, "backends.run_trials"),
    (broken("LooseOptionsBackend", Options=LooseOptions), "backends.options"),
    (broken("Nameless", name=""), "backends.name"),
    (WrongException, "backends.unsupported"),
]


@pytest.mark.parametrize(
    ("backend", "rule"), BROKEN_BACKENDS, ids=lambda v: getattr(v, "__name__", v)
)
def test_each_broken_backend_names_its_rule(backend, rule):
    with pytest.raises(ContractViolation) as caught:
        testing.check_backend(backend)
    assert caught.value.rule == rule, str(caught.value)
    assert str(caught.value).startswith(f"[{rule}]")


def test_a_backend_that_ignores_the_termination_rules_is_caught():
    # In a 0.6 m channel at one wavelength per period the exit rule fires inside the first cycle.
    scenario = testing.conformance_scenario().resolved_dict()
    scenario["terrain"]["channel_length_m"] = 0.6
    testing.check_backend(KinematicBackend, scenario)
    with pytest.raises(ContractViolation, match=r"\[trajectory.outcome\].*finish_trajectory"):
        testing.check_backend(NoTermination, scenario)


def test_trials_that_all_start_alike_are_caught():
    class OnePhase(KinematicBackend):
        def record(self, config, trial):
            record = super().record(config, TrialSpec(trial.config_index, 0, trial.run_seed))
            record.attrs.update(trial_index=trial.trial_index, seed=trial.seed)
            return record

    # Trial 1 carries trial 0's command, which is not the gait at trial 1's phase: the unit
    # check is the first to see it; without a command channel the start comparison does.
    with pytest.raises(ContractViolation, match=r"\[trajectory.units\].*initial phase"):
        testing.check_backend(OnePhase)

    class OnePhaseNoCommand(OnePhase):
        def mutate(self, record):
            return dataclasses.replace(record, commanded_angles_rad=None)

    with pytest.raises(ContractViolation, match=r"\[backends.trial_randomness\]"):
        testing.check_backend(OnePhaseNoCommand)


def test_a_backend_given_by_name_must_carry_that_name():
    registry.register("backends", "toy_alias", KinematicBackend)
    try:
        with pytest.raises(ContractViolation, match=r"\[backends.name\].*toy_alias"):
            testing.check_backend("toy_alias")
    finally:
        registry.unregister("backends", "toy_alias")


def test_an_unknown_backend_name_lists_the_known_ones():
    with pytest.raises(ContractViolation, match=r"\[backends.registered\].*known: rft"):
        testing.check_backend("no_such_backend")


def test_a_failed_trial_without_samples_is_a_valid_record():
    config = configurations(testing.conformance_scenario())[0]
    trial = trial_specs(config, 1)[0]
    record = Trajectory(
        time_s=np.zeros(0),
        outcome=Outcome.FAILED,
        reason="diverged",
        wavelength_m=config.wavelength_m,
        period_s=config.period_s,
        attrs={"config_index": 0, "trial_index": 0, "seed": trial.seed, "backend": "x"},
    )
    testing.check_trajectory(record, config, trial, "x")


# -- terrains -------------------------------------------------------------------------------------


class JitteredTerrain(AubryAndreTerrain):
    """Base boulders shifted at random by the trial's generator: keeps the contract."""

    kind: Literal["jittered_toy"] = "jittered_toy"
    jitter_m: float = 0.01

    def layout(self, body_wavelength_m, rng=None):
        base = super().layout(body_wavelength_m)
        rng = rng if rng is not None else np.random.default_rng(0)
        centers = base.boulder_centers_m.copy()
        shift = self.jitter_m * rng.uniform(-1, 1, len(centers))
        centers[:, 0] = np.clip(centers[:, 0] + shift, 0, self.channel_length_m)
        return dataclasses.replace(base, boulder_centers_m=centers)


class GlobalRandomTerrain(JitteredTerrain):
    kind: Literal["global_random_toy"] = "global_random_toy"

    def layout(self, body_wavelength_m, rng=None):
        return super().layout(body_wavelength_m, np.random.default_rng(np.random.randint(1 << 30)))


class NeedsGeneratorTerrain(JitteredTerrain):
    kind: Literal["needs_rng_toy"] = "needs_rng_toy"

    def layout(self, body_wavelength_m, rng=None):
        return super().layout(body_wavelength_m, np.random.default_rng(int(rng.integers(9))))


class WrongTopsTerrain(AubryAndreTerrain):
    kind: Literal["wrong_tops_toy"] = "wrong_tops_toy"

    def layout(self, body_wavelength_m, rng=None):
        base = super().layout(body_wavelength_m)
        return dataclasses.replace(base, boulder_top_heights_m=base.boulder_top_heights_m + 0.01)


class OutsideTerrain(AubryAndreTerrain):
    kind: Literal["outside_toy"] = "outside_toy"

    def layout(self, body_wavelength_m, rng=None):
        base = super().layout(body_wavelength_m)
        centers = base.boulder_centers_m + np.array([0.0, 0.2, 0.0])
        return dataclasses.replace(base, boulder_centers_m=centers)


class LooseTerrain(AubryAndreTerrain):
    model_config = {"extra": "allow"}
    kind: Literal["loose_toy"] = "loose_toy"


class RequiredFieldTerrain(AubryAndreTerrain):
    kind: Literal["required_toy"] = "required_toy"
    roughness_m: float


class NotALayoutTerrain(AubryAndreTerrain):
    kind: Literal["not_layout_toy"] = "not_layout_toy"

    def layout(self, body_wavelength_m, rng=None):
        return {"boulders": []}


def test_well_behaved_terrains_pass():
    testing.check_terrain(JitteredTerrain)
    testing.check_terrain(JitteredTerrain(jitter_m=0.02, perturbing_top_height_d=0.7))
    testing.check_terrain("aubry_andre")
    testing.check_terrain("drag_landscape")


@pytest.mark.parametrize(
    ("terrain", "rule"),
    [
        (GlobalRandomTerrain, "terrains.determinism"),
        (NeedsGeneratorTerrain, "terrains.layout"),
        (WrongTopsTerrain, "terrains.layout"),
        (OutsideTerrain, "terrains.layout"),
        (LooseTerrain, "terrains.strict"),
        (RequiredFieldTerrain, "terrains.defaults"),
        (NotALayoutTerrain, "terrains.layout"),
        (TerrainLayout, "terrains.class"),
    ],
    ids=lambda v: getattr(v, "__name__", v),
)
def test_each_broken_terrain_names_its_rule(terrain, rule):
    with pytest.raises(ContractViolation) as caught:
        testing.check_terrain(terrain)
    assert caught.value.rule == rule, str(caught.value)


def test_a_terrain_registered_under_another_name_is_caught():
    registry.register("terrains", "jitter_alias", JitteredTerrain)
    try:
        with pytest.raises(ContractViolation, match=r"\[terrains.kind\].*jitter_alias"):
            testing.check_terrain("jitter_alias")
    finally:
        registry.unregister("terrains", "jitter_alias")


# -- gaits and termination rules ----------------------------------------------------------------


class DoubleSpeedGait(SerpenoidGait):
    kind: Literal["double_speed_toy"] = "double_speed_toy"

    def joint_velocities_rad_s(self, time_s, n_joints, phase_rad=0.0):
        return 2 * super().joint_velocities_rad_s(time_s, n_joints, phase_rad)


class DegreeGait(SerpenoidGait):
    kind: Literal["degree_toy"] = "degree_toy"

    def joint_angles_rad(self, time_s, n_joints, phase_rad=0.0):
        return np.degrees(super().joint_angles_rad(time_s, n_joints, phase_rad))


def test_gaits():
    testing.check_gait("serpenoid")
    testing.check_gait(SerpenoidGait(ramp_in_cycles=1.5, cycles=4))
    with pytest.raises(ContractViolation, match=r"^\[gaits.velocity\]"):
        testing.check_gait(DoubleSpeedGait)
    with pytest.raises(ContractViolation, match=r"^\[gaits.units\]"):
        testing.check_gait(DegreeGait)


class PeekingRule(TerminationRuleSpec):
    """Fires where the center of mass is furthest along: that needs the future, not causal."""

    kind: Literal["peeking_toy"] = "peeking_toy"

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        if trajectory.com_m is None or trajectory.n_samples == 0:
            return None
        return int(np.argmax(trajectory.com_m[:, 0]))


class ChannelHungryRule(TerminationRuleSpec):
    kind: Literal["hungry_toy"] = "hungry_toy"

    def first_trigger(self, trajectory: Trajectory, context: TerminationContext) -> int | None:
        hits = np.flatnonzero(np.abs(trajectory.joint_torques_Nm).max(axis=1) > 100)
        return int(hits[0]) if hits.size else None


def test_termination_rules():
    for name in registry.names("termination_rules"):
        testing.check_termination_rule(name)
    with pytest.raises(ContractViolation, match=r"^\[termination_rules.causal\]"):
        testing.check_termination_rule(PeekingRule)
    with pytest.raises(ContractViolation, match=r"^\[termination_rules.channels\]"):
        testing.check_termination_rule(ChannelHungryRule)


# -- every failure at once, and one pytest item per check ------------------------------------------


def test_a_backend_broken_twice_is_reported_twice():
    both = broken("DegreesAndNameless", scaled("joint_angles_rad", 180 / math.pi), name="")
    with pytest.raises(testing.ContractViolations) as caught:
        testing.check_backend(both)
    rules = [violation.rule for violation in caught.value.violations]
    assert rules[0] == "backends.name" and "trajectory.units" in rules
    assert str(caught.value).startswith("[backends.name]")
    assert "more broken rule(s)" in str(caught.value)


def test_checks_for_enumerates_every_rule_group_of_the_kind():
    names = [check.name for check in testing.checks_for(KinematicBackend)]
    assert names == [
        "backends.name",
        "backends.options",
        "backends.trajectory",
        "backends.determinism",
        "backends.run_trials",
        "backends.trial_randomness",
        "backends.unsupported",
    ]
    terrain = [check.name for check in testing.checks_for("aubry_andre")]
    assert terrain[:5] == [f"terrains.{rule}" for rule in _SECTION_RULES]
    with pytest.raises(TypeError, match="terrains checks take no such option"):
        testing.checks_for("aubry_andre", scenario=None)


_SECTION_RULES = ("kind", "defaults", "strict", "round_trip", "pickle")


def test_parametrize_with_checks_names_each_item_by_plugin_and_rule():
    mark = testing.parametrize_with_checks(
        [JitteredTerrain, JitteredTerrain(jitter_m=0.02), "serpenoid"]
    )
    assert mark.args[0] == ("plugin", "check")
    ids = mark.kwargs["ids"]
    assert "JitteredTerrain-terrains.layout" in ids
    assert "JitteredTerrain(jitter_m=0.02)-terrains.determinism" in ids
    assert "serpenoid-gaits.velocity" in ids
    assert len(ids) == len(set(ids)) == 2 * 8 + 9


def test_each_check_of_a_broken_plugin_fails_on_its_own():
    # WrongTopsTerrain breaks only the layout rule: its layout and determinism groups read
    # layouts (determinism first checks the type only), so exactly one item fails.
    mark = testing.parametrize_with_checks([WrongTopsTerrain])
    failed = []
    for plugin, check in mark.args[1]:
        try:
            check(plugin)
        except ContractViolation as violation:
            failed.append((check.name, violation.rule))
    assert failed == [("terrains.layout", "terrains.layout")]


@testing.parametrize_with_checks([KinematicBackend])
def test_the_kinematic_backend_passes_check_by_check(plugin, check):
    check(plugin)


# -- metrics --------------------------------------------------------------------------------------


def forward_progress(trajectory: Trajectory) -> dict[str, float]:
    """Keeps the contract: needs the center of mass, says so when it is missing."""
    trajectory.require("com_m")
    x = trajectory.com_m[:, 0]
    if not np.isfinite(x).any():
        raise MetricUndefined("no finite center-of-mass sample")
    return {"progress_m": float(np.nanmax(x) - np.nanmin(x))}


class ProgressWithSummary:
    description = "progress, summarized by its median"

    def __call__(self, trajectory):
        return forward_progress(trajectory)

    def per_configuration(self, rows):
        return {"progress_median_m": float(rows["progress_with_summary__progress_m"].median())}


class BadSummary(ProgressWithSummary):
    def per_configuration(self, rows):
        return {"median": rows["no_such_column"].median()}


def crashes_without_positions(trajectory):
    return {"progress_m": float(trajectory.com_m[:, 0].max())}


def spaced_key(trajectory):
    return {"max progress": forward_progress(trajectory)["progress_m"]}


def list_result(trajectory):
    return [forward_progress(trajectory)["progress_m"]]


def array_value(trajectory):
    trajectory.require("com_m")
    return {"x_m": trajectory.com_m[:, 0]}


def keys_depend_on_the_record(trajectory):
    value = forward_progress(trajectory)["progress_m"]
    return {"moved_m": value} if value > 0 else {"idle": 1}


def mutates(trajectory):
    trajectory.require("com_m")
    trajectory.com_m[:, 0] -= trajectory.com_m[0, 0]
    return {"end_m": float(trajectory.com_m[-1, 0])}


def noisy_metric(trajectory):
    return {"noise": float(np.random.default_rng().normal())}


def never_defined(trajectory):
    raise MetricUndefined("never")


class ProgressInBatches:
    """A batch that gives the call's values: the progress of each record."""

    def __call__(self, trajectory):
        return forward_progress(trajectory)

    def batch(self, trajectories):
        return [self._one(trajectory) for trajectory in trajectories]

    @staticmethod
    def _one(trajectory):
        try:
            return forward_progress(trajectory)
        except (MetricUndefined, MissingChannelError) as error:
            return error


class BatchOffByARoundOff(ProgressInBatches):
    def batch(self, trajectories):
        found = super().batch(trajectories)
        return [
            v if isinstance(v, Exception) else {"progress_m": v["progress_m"] * (1 + 2e-16)}
            for v in found
        ]


class BatchWithAnotherReason(ProgressInBatches):
    def batch(self, trajectories):
        return [MetricUndefined("not in a batch") for _ in trajectories]


class BatchOneShort(ProgressInBatches):
    def batch(self, trajectories):
        return super().batch(trajectories)[1:]


class BatchNotCallable(ProgressInBatches):
    batch = 3


def test_well_behaved_metrics_pass():
    testing.check_metric(forward_progress)
    testing.check_metric(ProgressWithSummary(), name="progress_with_summary")
    testing.check_metric(ProgressInBatches())
    for name in registry.names("metrics"):
        testing.check_metric(name)


@pytest.mark.parametrize(
    ("metric", "rule"),
    [
        (crashes_without_positions, "metrics.undefined"),
        (spaced_key, "metrics.columns"),
        (list_result, "metrics.columns"),
        (array_value, "metrics.columns"),
        (never_defined, "metrics.columns"),
        (keys_depend_on_the_record, "metrics.same_columns"),
        (mutates, "metrics.determinism"),
        (noisy_metric, "metrics.determinism"),
        (ProgressWithSummary, "metrics.callable"),
        (BadSummary(), "metrics.per_configuration"),
        (BatchOffByARoundOff(), "metrics.batch"),
        (BatchWithAnotherReason(), "metrics.batch"),
        (BatchOneShort(), "metrics.batch"),
        (BatchNotCallable(), "metrics.batch"),
    ],
    ids=lambda v: getattr(v, "__name__", type(v).__name__),
)
def test_each_broken_metric_names_its_rule(metric, rule):
    with pytest.raises(ContractViolation) as caught:
        testing.check_metric(metric)
    rules = [v.rule for v in getattr(caught.value, "violations", [caught.value])]
    assert rule in rules, str(caught.value)


# -- log readers ----------------------------------------------------------------------------------


@pytest.fixture
def joint_log(tmp_path):
    t = 1.7e9 + np.arange(30) * 0.01
    return write_joint_csv(tmp_path / "states.csv", t, np.sin(np.outer(t - t[0], [1, 2, 3])))


def test_the_built_in_log_readers_pass(joint_log):
    testing.check_log_reader("joint_csv", {"states": joint_log})
    testing.check_log_reader(JointCSVReader, [joint_log, {"commands": joint_log}])
    for name in registry.names("log_readers"):
        testing.check_log_reader(name)


class AcceptsAnything(JointCSVReader):
    """Invents an empty recording where it cannot read the file."""

    def read(self, files):
        try:
            return super().read(files)
        except LogFormatError:
            return [Recording(source="nothing", streams=[])]


class RaisesValueError(JointCSVReader):
    def read(self, files):
        for path in files.values():
            if not path.is_file() or not path.read_bytes():
                raise ValueError("cannot parse")
        return super().read(files)


class DegreesReader(JointCSVReader):
    def read(self, files):
        recordings = super().read(files)
        for stream in recordings[0].streams:
            stream.unit = "degrees"
        return recordings


class NoRoles(JointCSVReader):
    roles = ()


class LooseReaderOptions(JointCSVReader):
    Options = LooseOptions


@pytest.mark.parametrize(
    ("reader", "rule"),
    [
        (AcceptsAnything, "log_readers.bad_input"),
        (RaisesValueError, "log_readers.bad_input"),
        (DegreesReader, "log_readers.recordings"),
        (NoRoles, "log_readers.roles"),
        (LooseReaderOptions, "log_readers.options"),
        (KinematicBackend, "log_readers.class"),
    ],
    ids=lambda v: getattr(v, "__name__", v),
)
def test_each_broken_log_reader_names_its_rule(reader, rule, joint_log):
    with pytest.raises(ContractViolation) as caught:
        testing.check_log_reader(reader, {"states": joint_log})
    assert caught.value.rule == rule, str(caught.value)


# -- controllers ----------------------------------------------------------------------------------


class UncappedController(ControllerSpec):
    """No usable cap: a zero limit (an infinite one is refused by every float field already)."""

    kind: Literal["uncapped_toy"] = "uncapped_toy"
    torque_limit_Nm: float = 0.0


class ZeroAllowedController(ControllerSpec):
    kind: Literal["zero_allowed_toy"] = "zero_allowed_toy"
    torque_limit_Nm: float = 20.0


class GainlessController(PDPositionController):
    kind: Literal["gainless_toy"] = "gainless_toy"  # type: ignore[assignment]
    kp_Nm_per_rad: float


class LooseController(PDPositionController):
    model_config = {"extra": "allow"}
    kind: Literal["loose_controller_toy"] = "loose_controller_toy"  # type: ignore[assignment]


def test_the_pd_controller_passes():
    testing.check_controller("pd_position")
    testing.check_controller(PDPositionController(kp_Nm_per_rad=50.0, torque_limit_Nm=2.0))


@pytest.mark.parametrize(
    ("controller", "rule"),
    [
        (UncappedController, "controllers.torque_limit"),
        (ZeroAllowedController, "controllers.torque_limit"),
        (GainlessController, "controllers.defaults"),
        (LooseController, "controllers.strict"),
        (SerpenoidGait, "controllers.class"),
    ],
    ids=lambda v: getattr(v, "__name__", v),
)
def test_each_broken_controller_names_its_rule(controller, rule):
    with pytest.raises(ContractViolation) as caught:
        testing.check_controller(controller)
    assert caught.value.rule == rule, str(caught.value)


def test_a_controller_registered_under_another_name_is_caught():
    registry.register("controllers", "pd_alias", PDPositionController)
    try:
        with pytest.raises(ContractViolation, match=r"\[controllers.kind\].*pd_alias"):
            testing.check_controller("pd_alias")
    finally:
        registry.unregister("controllers", "pd_alias")


# -- typed options --------------------------------------------------------------------------------


def test_the_class_parameter_is_the_options_model():
    assert KinematicBackend.Options is KinematicOptions
    assert isinstance(KinematicBackend().options, KinematicOptions)
    assert KinematicBackend.options_from({"speed_wavelengths_per_period": 2.0}).model_dump() == {
        "speed_wavelengths_per_period": 2.0
    }
    assert JointCSVReader.Options.__name__ == "JointCSVOptions"


def test_options_of_another_model_are_refused():
    with pytest.raises(TypeError, match="KinematicBackend takes KinematicOptions options"):
        KinematicBackend(LooseOptions())
    with pytest.raises(TypeError, match=r"Backend\[KinematicOptions\] but sets Options"):

        class Contradicts(Backend[KinematicOptions]):
            Options = LooseOptions


# -- the examples of docs/plugins.md --------------------------------------------------------------

DOCS = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"


@pytest.fixture
def doc_examples(monkeypatch) -> dict[str, object]:
    """Run every code block of docs/plugins.md marked ``<!-- checked -->``; what they define.

    They run as the body of a module registered for the test, so that their classes pickle.
    """
    blocks = re.findall(r"<!-- checked -->\n```python\n(.*?)```", DOCS.read_text(), flags=re.S)
    assert len(blocks) == 6, "docs/plugins.md: one checked example per kind but the backend"
    module = types.ModuleType("plugins_doc_examples")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    for block in blocks:
        exec(compile(block, str(DOCS), "exec", dont_inherit=True), module.__dict__)
    return module.__dict__


def test_the_examples_in_docs_plugins_keep_their_contracts(doc_examples, tmp_path):
    examples = doc_examples
    for name in ("SparseTerrain", "TravelingSine", "SoftPDController", "StallRule"):
        testing.check_plugin(examples[name])
    testing.check_metric(examples["net_advance"])
    log = tmp_path / "servo.tsv"
    log.write_text("".join(f"{0.01 * i}\t{0.1 * i}\t{-0.1 * i}\n" for i in range(20)))
    testing.check_log_reader(examples["ServoTSVReader"], {"log": log})


def test_the_docs_stall_rule_fires_on_an_idle_record(doc_examples):
    # The idle probe record sits still for 20 s: with a 3-period window (6 s) the rule fires at
    # the first sample whose window is full, t = 6 s, and not on the ballistic record.
    from undulate.testing._records import probe_records

    rule = doc_examples["StallRule"]()
    idle, ballistic = probe_records()[:2]
    context = TerminationContext(
        layout=AubryAndreTerrain().layout(0.3),
        period_s=2.0,
        wavelength_m=0.3,
        duration_s=20.0,
        torque_limit_Nm=20.0,
    )
    index = rule.first_trigger(idle, context)
    assert idle.time_s[index] == pytest.approx(6.0)
    assert rule.first_trigger(ballistic, context) is None
