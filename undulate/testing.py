"""Conformance checks a plugin author runs: one call says whether a plugin honours its contract.

In the manner of scikit-learn's ``check_estimator``: each check exercises the rules of one
contract (`undulate.backends.base`, `undulate.terrain.base`, `undulate.gait.base`,
`undulate.termination.base`, `undulate.trajectory`) and raises `ContractViolation`, an
`AssertionError`, whose message starts with the rule's name (for example
``[trajectory.time]``) and says what was expected and what was found. docs/plugins.md lists the
rules. Each function takes the plugin's class, an instance, or its registry name.

    from undulate.testing import check_backend, check_terrain
    check_backend("mujoco")
    check_terrain("anderson")
"""

from __future__ import annotations

import math
import pickle
import random
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ValidationError

from undulate import registry
from undulate.backends.base import Backend, BackendError
from undulate.gait.base import GaitSpec
from undulate.scenario import (
    Configuration,
    Scenario,
    ScenarioError,
    TrialSpec,
    configurations,
    initial_conditions,
    load_scenario,
    trial_specs,
    validate_scenario,
)
from undulate.spec import PluginSpec
from undulate.termination.base import TerminationContext, TerminationRuleSpec, first_termination
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.terrain.base import TerrainSpec
from undulate.terrain.layout import BoulderRow, TerrainLayout
from undulate.trajectory import CHANNELS, Outcome, Trajectory

__all__ = [
    "ContractViolation",
    "check_backend",
    "check_gait",
    "check_terrain",
    "check_termination_rule",
    "check_trajectory",
    "conformance_scenario",
]


class ContractViolation(AssertionError):
    """A plugin broke a rule of its contract; `rule` names it (see docs/plugins.md)."""

    def __init__(self, rule: str, subject: str, message: str) -> None:
        self.rule, self.subject = rule, subject
        super().__init__(f"[{rule}] {subject}: {message}")


def _require(condition: object, rule: str, subject: str, message: str) -> None:
    if not condition:
        raise ContractViolation(rule, subject, message)


# -- resolving what the author handed us ---------------------------------------------------------


def _resolve_named(kind: str, obj: Any, base: type) -> tuple[Any, str | None]:
    """The plugin object, and the registry name it was given by (None when given directly)."""
    name = obj if isinstance(obj, str) else None
    if isinstance(obj, str):
        entry = next((e for e in registry.entries(kind) if e.name == obj), None)
        if entry is None:
            raise ContractViolation(
                f"{kind}.registered",
                repr(obj),
                f"no {kind[:-1].replace('_', ' ')} of that name; "
                f"known: {', '.join(registry.names(kind))}",
            )
        loaded, error = registry.try_load(entry)
        _require(
            error is None, f"{kind}.import", repr(obj), f"{entry.target} does not import ({error})"
        )
        obj = loaded
    cls = obj if isinstance(obj, type) else type(obj)
    _require(
        issubclass(cls, base),
        f"{kind}.class",
        repr(obj),
        f"must be a subclass of {base.__module__}.{base.__qualname__}",
    )
    return obj, name


@contextmanager
def _registered(kind: str, name: str, obj: Any) -> Iterator[None]:
    """Make `obj` known to the registry under `name` while a check needs it."""
    if name in registry.names(kind):
        yield
        return
    registry.register(kind, name, obj)
    try:
        yield
    finally:
        registry.unregister(kind, name)


def _spec_checks(kind: str, cls: type[PluginSpec], name: str | None, subject: str) -> PluginSpec:
    """The rules every scenario section plugin shares: a kind, defaults, strictness, round trips."""
    field = cls.model_fields.get("kind")
    default = None if field is None else field.default
    _require(
        isinstance(default, str) and default,
        f"{kind}.kind",
        subject,
        "the model needs a `kind: Literal[...]` field whose default is its registry name",
    )
    if name is not None:
        _require(
            default == name,
            f"{kind}.kind",
            subject,
            f"registered as {name!r} but its kind field defaults to {default!r}",
        )
    try:
        instance = cls.model_validate({"kind": default})
    except ValidationError as error:
        raise ContractViolation(
            f"{kind}.defaults",
            subject,
            f"every field needs a default so that `kind: {default}` alone is a valid section "
            f"({error})",
        ) from None
    try:
        cls.model_validate({"kind": default, "no_such_field_xyz": 1})
    except ValidationError:
        pass
    else:
        raise ContractViolation(
            f"{kind}.strict",
            subject,
            "an unknown key must be a validation error (derive from undulate.spec.PluginSpec, "
            "whose models are extra='forbid')",
        )
    dumped = instance.model_dump(mode="json")
    _require(
        cls.model_validate(dumped) == instance,
        f"{kind}.round_trip",
        subject,
        "model_validate(model_dump(mode='json')) must give back an equal section",
    )
    _require(
        pickle.loads(pickle.dumps(instance)) == instance,
        f"{kind}.pickle",
        subject,
        "the section must pickle (run directories and worker processes carry it)",
    )
    return instance


# -- the trajectory record -----------------------------------------------------------------------


def _expected_shapes(n_joints: int) -> dict[str, tuple[int | None, ...]]:
    return {
        "com_m": (None, 3),
        "body_points_m": (None, n_joints + 1, 3),
        "joint_angles_rad": (None, n_joints),
        "commanded_angles_rad": (None, n_joints),
        "joint_torques_Nm": (None, n_joints),
    }


def check_trajectory(
    trajectory: object, config: Configuration, trial: TrialSpec, backend_name: str | None = None
) -> None:
    """Check one trial's record against `undulate.trajectory` and the trial it came from.

    Shapes, units (SI, radians), the sample clock, the outcome and its reason, and the attrs
    every record carries. Used by `check_backend`; a log reader's author can call it directly.
    """
    subject = f"trajectory of config {config.index}, trial {trial.trial_index}"
    _require(
        isinstance(trajectory, Trajectory),
        "backends.returns",
        subject,
        f"run_trial must return an undulate.Trajectory, got {type(trajectory).__name__}",
    )
    assert isinstance(trajectory, Trajectory)
    scenario = config.scenario
    n_joints = scenario.robot.n_joints
    t = trajectory.time_s
    _check_attrs(trajectory, config, trial, backend_name, subject)
    _require(
        isinstance(trajectory.outcome, Outcome), "trajectory.outcome", subject, "not an Outcome"
    )
    _require(
        isinstance(trajectory.reason, str)
        and trajectory.reason.strip()
        and "\n" not in trajectory.reason,
        "trajectory.outcome",
        subject,
        f"the reason must be one non-empty line, got {trajectory.reason!r}",
    )
    _require(
        math.isclose(trajectory.wavelength_m, config.wavelength_m, rel_tol=1e-9),
        "trajectory.units",
        subject,
        f"wavelength_m must be the configuration's body wavelength {config.wavelength_m:.6g} m, "
        f"got {trajectory.wavelength_m!r}",
    )
    _require(
        math.isclose(trajectory.period_s, config.period_s, rel_tol=1e-9),
        "trajectory.units",
        subject,
        f"period_s must be the gait period {config.period_s:.6g} s, got {trajectory.period_s!r}",
    )
    failed = trajectory.outcome is Outcome.FAILED
    if failed and trajectory.n_samples == 0:
        return
    _require(
        t.size > 0, "trajectory.time", subject, "a trial that did not fail has at least one sample"
    )
    _require(np.all(np.isfinite(t)), "trajectory.time", subject, "time_s has non-finite values")
    _require(
        abs(t[0]) <= 1e-9, "trajectory.time", subject, f"time_s must start at 0 s, got {t[0]!r}"
    )
    interval_s = 1.0 / scenario.recording.rate_Hz
    if t.size > 2:
        median_s = float(np.median(np.diff(t)))
        _require(
            abs(median_s - interval_s) <= 0.01 * interval_s,
            "trajectory.time",
            subject,
            f"samples must come at recording.rate_Hz = {scenario.recording.rate_Hz:g} Hz "
            f"(every {interval_s:.6g} s), got a median interval of {median_s:.6g} s",
        )
    for name, shape in _expected_shapes(n_joints).items():
        value = getattr(trajectory, name)
        if value is None:
            continue
        expected = (t.size, *shape[1:])
        _require(
            value.shape == expected,
            "trajectory.shapes",
            subject,
            f"{name} must have shape {expected} (T, ...) for N = {n_joints} joints, "
            f"got {value.shape}",
        )
        if not failed:
            _require(
                np.all(np.isfinite(value)), "trajectory.finite", subject, f"{name} has NaN or inf"
            )
    if not failed:
        _check_units(trajectory, config, trial, subject, interval_s)
        _check_outcome(trajectory, config, trial, subject)


def _check_attrs(
    trajectory: Trajectory,
    config: Configuration,
    trial: TrialSpec,
    backend: str | None,
    subject: str,
) -> None:
    expected: dict[str, object] = {
        "config_index": config.index,
        "trial_index": trial.trial_index,
        "seed": trial.seed,
    }
    if backend is not None:
        expected["backend"] = backend
    for key, value in expected.items():
        got = trajectory.attrs.get(key, "(missing)")
        _require(
            got == value,
            "trajectory.attrs",
            subject,
            f"attrs[{key!r}] must be {value!r}, got {got!r}",
        )


def _check_units(
    trajectory: Trajectory, config: Configuration, trial: TrialSpec, subject: str, interval_s: float
) -> None:
    scenario = config.scenario
    gait = scenario.gait
    n_joints = scenario.robot.n_joints
    layout = config.layout()
    if trajectory.joint_angles_rad is not None:
        worst = float(np.max(np.abs(trajectory.joint_angles_rad), initial=0.0))
        _require(
            worst < math.pi,
            "trajectory.units",
            subject,
            f"joint_angles_rad reach {worst:.4g}: more than pi, so not radians (degrees?)",
        )
    if trajectory.commanded_angles_rad is not None:
        ic = initial_conditions(config, trial.rng())
        command = gait.joint_angles_rad(trajectory.time_s, n_joints, ic.phase_rad)
        # A backend may hold the command for one sample (zero-order hold), so allow the most the
        # command can move in one sample interval: max |d alpha/dt| * interval.
        speed = gait.joint_velocities_rad_s(trajectory.time_s, n_joints, ic.phase_rad)
        tolerance = float(np.max(np.abs(speed), initial=0.0)) * interval_s * 1.01 + 1e-9
        # A backend may also scale the command by an envelope r(t) in [0, 1] (a start ramp):
        # fit r per sample by least squares and require it in range and the rest within the lag.
        recorded = trajectory.commanded_angles_rad
        norm = np.sum(command * command, axis=1)
        envelope = np.sum(recorded * command, axis=1) / np.where(norm > 1e-12, norm, 1.0)
        envelope = np.where(norm > 1e-12, envelope, 0.0)
        error = float(np.max(np.abs(recorded - envelope[:, None] * command), initial=0.0))
        in_range = bool(np.all((envelope > -1e-3) & (envelope < 1 + 1e-3)))
        _require(
            error <= tolerance and in_range,
            "trajectory.units",
            subject,
            f"commanded_angles_rad must be the gait's command at the trial's initial phase "
            f"(initial_conditions(config, trial.rng())), times an amplitude envelope in [0, 1]; "
            f"it differs by up to {error:.4g} rad (allowed {tolerance:.3g} rad: one sample of "
            f"lag) with an envelope in [{envelope.min():.3g}, {envelope.max():.3g}]",
        )
    if trajectory.joint_torques_Nm is not None:
        limit = scenario.controller.torque_limit_Nm
        worst = float(np.max(np.abs(trajectory.joint_torques_Nm), initial=0.0))
        _require(
            worst <= limit * (1 + 1e-6) + 1e-9,
            "trajectory.units",
            subject,
            f"joint_torques_Nm reach {worst:.4g} N·m, above controller.torque_limit_Nm = {limit:g}",
        )
    length = layout.channel_length_m
    for name in ("com_m", "body_points_m"):
        value = getattr(trajectory, name)
        if value is None:
            continue
        x, z = value[..., 0], value[..., 2]
        _require(
            np.all((x > -length) & (x < 2 * length)) and np.all((z > -0.5) & (z < 5.0)),
            "trajectory.units",
            subject,
            f"{name} leaves the channel's neighbourhood (x in [{x.min():.3g}, {x.max():.3g}], "
            f"z in [{z.min():.3g}, {z.max():.3g}]): positions must be in meters, channel along +x",
        )
    points = trajectory.body_points_m
    if points is not None and points.shape[1] > 1:
        spacing = float(np.median(np.linalg.norm(np.diff(points, axis=1), axis=-1)))
        pitch = scenario.robot.link_pitch_m
        _require(
            abs(spacing - pitch) <= 0.25 * pitch,
            "trajectory.units",
            subject,
            f"neighbouring body points are {spacing:.4g} m apart; module centers are "
            f"robot.link_pitch_m = {pitch:g} m apart",
        )
        ahead = float(np.mean(points[:, 0, 0] - points[:, -1, 0]))
        _require(
            ahead > 0,
            "trajectory.shapes",
            subject,
            "body point 0 must be the head, ahead of the tail along +x",
        )


def _check_outcome(
    trajectory: Trajectory, config: Configuration, trial: TrialSpec, subject: str
) -> None:
    rng = trial.rng()
    initial_conditions(config, rng)
    context: TerminationContext = config.termination_context(config.layout(rng))
    hit = first_termination(config.scenario.termination, trajectory, context)
    if hit is None:
        _require(
            trajectory.outcome is Outcome.TIME_LIMIT,
            "trajectory.outcome",
            subject,
            f"no termination rule fires on this record, so the outcome must be time_limit, "
            f"got {trajectory.outcome.value} ({trajectory.reason})",
        )
        return
    index, rule = hit
    _require(
        index == trajectory.n_samples - 1
        and trajectory.outcome is rule.outcome
        and trajectory.reason == rule.reason,
        "trajectory.outcome",
        subject,
        f"the rules say the trial ends at sample {index} with {rule.outcome.value} "
        f"({rule.reason}); "
        f"the record has {trajectory.n_samples} samples and {trajectory.outcome.value} "
        f"({trajectory.reason}). Apply undulate.backends.base.finish_trajectory",
    )


# -- backends ------------------------------------------------------------------------------------


def conformance_scenario() -> Scenario:
    """The short scenario `check_backend` runs by default: one gait cycle over the periodic channel.

    Some perturbing boulders (h = 0.5 d) make contact happen; one cycle is shorter than the
    trapped rule's window, so a working backend ends at the time limit.
    """
    return validate_scenario(
        {
            "name": "conformance",
            "terrain": {"kind": "aubry_andre", "perturbing_top_height_d": 0.5},
            "gait": {"kind": "serpenoid", "cycles": 1.0},
            "trials": {"count": 2, "seed": 7},
        },
        "conformance scenario",
    )


def _as_scenario(scenario: Scenario | str | Path | dict[str, Any] | None) -> Scenario:
    if scenario is None:
        return conformance_scenario()
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, dict):
        return validate_scenario(scenario, "check_backend scenario")
    return load_scenario(scenario)


def _same_record(a: Trajectory, b: Trajectory) -> str | None:
    """None when the two records are identical, else what differs."""
    if a.n_samples != b.n_samples:
        return f"{a.n_samples} against {b.n_samples} samples"
    if (a.outcome, a.reason) != (b.outcome, b.reason):
        return f"outcome {a.outcome.value} ({a.reason}) against {b.outcome.value} ({b.reason})"
    for name in ("time_s", *CHANNELS):
        x, y = getattr(a, name), getattr(b, name)
        if (x is None) != (y is None):
            return f"{name} present in one record only"
        if x is not None and not np.array_equal(x, y, equal_nan=True):
            return f"{name} differs by up to {float(np.nanmax(np.abs(x - y))):.3g}"
    return None


def _run(backend: Backend, config: Configuration, trial: TrialSpec, global_seed: int) -> Trajectory:
    """Run a trial after reseeding the global generators: a backend must not depend on them."""
    random.seed(global_seed)
    np.random.seed(global_seed)  # noqa: NPY002 - on purpose: results must not depend on it
    return backend.run_trial(config, trial)


def check_backend(
    backend: type[Backend] | str,
    scenario: Scenario | str | Path | dict[str, Any] | None = None,
    *,
    check_unsupported: bool = True,
) -> None:
    """Run the backend contract's checks; raise `ContractViolation` at the first broken rule.

    Args:
        backend: the backend class or its registry name.
        scenario: what to run (a Scenario, a YAML path or a mapping); its first configuration and
            first two trials are used. Default: `conformance_scenario()`, one gait cycle.
        check_unsupported: also check that a configuration the backend cannot run (a boulder-free
            drag landscape, for a multibody engine) raises `BackendError` rather than anything else.

    Runs four trials (two of them the same trial, for determinism), plus one with
    `check_unsupported`.
    """
    cls, name = _resolve_named("backends", backend, Backend)
    if not isinstance(cls, type):
        cls = type(cls)
    subject = f"backend {getattr(cls, 'name', cls.__qualname__)!r}"
    backend_name = getattr(cls, "name", None)
    _require(
        isinstance(backend_name, str) and backend_name,
        "backends.name",
        subject,
        "the class needs a non-empty `name` class attribute (its registry name)",
    )
    if name is not None:
        _require(
            backend_name == name,
            "backends.name",
            subject,
            f"registered as {name!r} but its name attribute is {backend_name!r}",
        )
    _require(
        isinstance(cls.description, str), "backends.name", subject, "description must be a str"
    )
    _check_options(cls, subject)

    resolved = _as_scenario(scenario)
    config = configurations(resolved)[0]
    trials = trial_specs(config, 2)
    try:
        instance = cls.for_configuration(config)
    except ScenarioError as error:
        raise ContractViolation(
            "backends.options",
            subject,
            f"the scenario's backends.{backend_name} section fails: {error}",
        ) from None
    first = _run(instance, config, trials[0], global_seed=1)
    check_trajectory(first, config, trials[0], backend_name)
    again = _run(cls.for_configuration(config), config, trials[0], global_seed=2)
    difference = _same_record(first, again)
    _require(
        difference is None,
        "backends.determinism",
        subject,
        f"the same trial run twice gave different records ({difference}); randomness must come "
        "only from trial.rng(), never from global state or the clock",
    )
    batch = instance.run_trials(config, trials)
    _require(
        isinstance(batch, list) and len(batch) == len(trials),
        "backends.run_trials",
        subject,
        f"run_trials must return a list with one Trajectory per trial, in order; got {batch!r:.80}",
    )
    for trial, record in zip(trials, batch, strict=True):
        check_trajectory(record, config, trial, backend_name)
    _check_batch_matches(first, batch[0], config, subject)
    _check_trials_differ(batch, resolved, subject)
    if check_unsupported:
        _check_unsupported(cls, resolved, subject)


def _check_options(cls: type[Backend], subject: str) -> None:
    options = cls.Options
    _require(
        isinstance(options, type) and issubclass(options, BaseModel),
        "backends.options",
        subject,
        "Options must be a pydantic model (undulate.spec.StrictModel)",
    )
    try:
        cls.options_from(None)
    except ScenarioError as error:
        raise ContractViolation(
            "backends.options",
            subject,
            f"every option needs a default; an empty section fails: {error}",
        ) from None
    try:
        cls.options_from({"no_such_option_xyz": 1}, "scenario.yaml")
    except ScenarioError as error:
        _require(
            f"backends.{cls.name}.no_such_option_xyz" in str(error),
            "backends.options",
            subject,
            f"the error for an unknown option must name backends.{cls.name}.no_such_option_xyz; "
            f"got {error}",
        )
    else:
        raise ContractViolation(
            "backends.options",
            subject,
            "an unknown option must be an error (derive Options from undulate.spec.StrictModel)",
        )


def _check_batch_matches(
    single: Trajectory, batch: Trajectory, config: Configuration, subject: str
) -> None:
    # A vectorized run_trials may sum in another order than run_trial: allow 1e-6 wavelengths.
    tolerance_m = 1e-6 * config.wavelength_m
    same_length = single.n_samples == batch.n_samples and single.outcome == batch.outcome
    worst = 0.0
    if same_length:
        for name in ("com_m", "body_points_m"):
            x, y = getattr(single, name), getattr(batch, name)
            if x is not None and y is not None and x.size:
                worst = max(worst, float(np.max(np.abs(x - y))))
    _require(
        same_length and worst <= tolerance_m,
        "backends.run_trials",
        subject,
        f"run_trials([trial 0, ...])[0] must match run_trial(trial 0) "
        f"(outcome {single.outcome.value} "
        f"against {batch.outcome.value}, {single.n_samples} against {batch.n_samples} samples, "
        f"positions up to {worst:.3g} m apart; allowed {tolerance_m:.3g} m)",
    )


def _check_trials_differ(batch: list[Trajectory], scenario: Scenario, subject: str) -> None:
    if not scenario.trials.randomize_phase:
        return
    a, b = batch[0], batch[1]
    n = min(a.n_samples, b.n_samples)
    shared = [name for name in CHANNELS if name in a.channels and name in b.channels]
    if n == 0 or not shared:
        return
    _require(
        any(not np.allclose(getattr(a, name)[:n], getattr(b, name)[:n]) for name in shared),
        "backends.trial_randomness",
        subject,
        "trials 0 and 1 gave the same record although the scenario randomizes the initial "
        "phase; take the start from initial_conditions(config, trial.rng())",
    )


def _check_unsupported(cls: type[Backend], scenario: Scenario, subject: str) -> None:
    data = scenario.resolved_dict()
    data["terrain"] = {"kind": "drag_landscape", "delta": 1.0, "gamma_over_delta": 0.5}
    config = configurations(validate_scenario(data, "drag landscape variant"))[0]
    trial = trial_specs(config, 1)[0]
    try:
        result = cls.for_configuration(config).run_trial(config, trial)
    except BackendError as error:
        text = str(error)
        _require(
            text.strip() and "\n" not in text.strip(),
            "backends.unsupported",
            subject,
            f"a BackendError's reason must be one line, got {text!r}",
        )
        return
    except Exception as error:
        raise ContractViolation(
            "backends.unsupported",
            subject,
            f"a configuration the backend cannot run (terrain drag_landscape, no boulders) must "
            f"raise undulate.backends.BackendError, not {type(error).__name__}: {error}",
        ) from error
    _require(
        isinstance(result, Trajectory),
        "backends.returns",
        subject,
        f"run_trial must return an undulate.Trajectory, got {type(result).__name__}",
    )


# -- terrains ------------------------------------------------------------------------------------


def check_terrain(
    terrain: type[TerrainSpec] | TerrainSpec | str, body_wavelength_m: float = 0.31
) -> None:
    """Run the terrain contract's checks; raise `ContractViolation` at the first broken rule.

    Args:
        terrain: the TerrainSpec subclass, an instance (to check non-default parameters) or its
            registry name.
        body_wavelength_m: the gait wavelength to lay the course out for [m] (default: the paper's
            robot, about 0.31 m).
    """
    obj, name = _resolve_named("terrains", terrain, TerrainSpec)
    cls = obj if isinstance(obj, type) else type(obj)
    subject = f"terrain {name or cls.__qualname__!r}"
    default = _spec_checks("terrains", cls, name, subject)
    spec = obj if isinstance(obj, TerrainSpec) else default
    assert isinstance(spec, TerrainSpec)
    with _registered("terrains", spec.kind, cls):
        try:
            scenario = validate_scenario({"terrain": spec.model_dump(mode="json")}, "terrain check")
        except ScenarioError as error:
            raise ContractViolation(
                "terrains.scenario",
                subject,
                f"the section does not validate inside a scenario: {error}",
            ) from None
        _require(
            type(scenario.terrain) is cls and scenario.terrain == spec,
            "terrains.scenario",
            subject,
            "a scenario's terrain section must validate to the same terrain",
        )
    for wavelength in (body_wavelength_m, 0.5 * body_wavelength_m):
        try:
            layout = spec.layout(wavelength)
        except Exception as error:
            raise ContractViolation(
                "terrains.layout",
                subject,
                f"layout(body_wavelength_m) without a generator must work (the start position and "
                f"viewers call it so): {type(error).__name__}: {error}",
            ) from error
        _check_layout(layout, subject)
    first = _layout_with_seed(spec, body_wavelength_m, seed=3, global_seed=1)
    again = _layout_with_seed(spec, body_wavelength_m, seed=3, global_seed=2)
    _check_layout(first, subject)
    _require(
        _same_layout(first, again),
        "terrains.determinism",
        subject,
        "the same generator seed gave different layouts; randomness must come only from `rng`",
    )


def _layout_with_seed(
    spec: TerrainSpec, wavelength: float, seed: int, global_seed: int
) -> TerrainLayout:
    random.seed(global_seed)
    np.random.seed(global_seed)  # noqa: NPY002 - on purpose: results must not depend on it
    return spec.layout(wavelength, np.random.default_rng(seed))


def _same_layout(a: TerrainLayout, b: TerrainLayout) -> bool:
    arrays = ("boulder_centers_m", "boulder_radii_m", "boulder_top_heights_m", "boulder_rows")
    scalars = (
        "channel_length_m",
        "channel_width_m",
        "wall_height_m",
        "floor_friction",
        "boulder_friction",
        "wall_friction",
    )
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in arrays) and all(
        getattr(a, k) == getattr(b, k) for k in scalars
    )


def _check_layout(layout: object, subject: str) -> None:
    rule = "terrains.layout"
    _require(
        isinstance(layout, TerrainLayout),
        rule,
        subject,
        f"layout() must return an undulate.terrain.TerrainLayout, got {type(layout).__name__}",
    )
    assert isinstance(layout, TerrainLayout)
    for field in ("channel_length_m", "channel_width_m", "wall_height_m"):
        value = getattr(layout, field)
        _require(
            math.isfinite(value) and value > 0, rule, subject, f"{field} must be > 0, got {value!r}"
        )
    for field in ("floor_friction", "boulder_friction", "wall_friction"):
        value = getattr(layout, field)
        _require(
            math.isfinite(value) and value >= 0,
            rule,
            subject,
            f"{field} must be >= 0, got {value!r}",
        )
    spacing = layout.base_spacing_m
    _require(
        math.isnan(spacing) or spacing > 0,
        rule,
        subject,
        f"base_spacing_m must be > 0 or NaN, got {spacing}",
    )
    n = layout.n_boulders
    shapes = {
        "boulder_centers_m": (n, 3),
        "boulder_radii_m": (n,),
        "boulder_top_heights_m": (n,),
        "boulder_rows": (n,),
    }
    for field, shape in shapes.items():
        value = np.asarray(getattr(layout, field))
        _require(
            value.shape == shape,
            rule,
            subject,
            f"{field} must have shape {shape}, got {value.shape}",
        )
        _require(np.all(np.isfinite(value)), rule, subject, f"{field} has NaN or inf")
    if n == 0:
        return
    centers, radii, tops = (
        layout.boulder_centers_m,
        layout.boulder_radii_m,
        layout.boulder_top_heights_m,
    )
    _require(np.all(radii > 0), rule, subject, "every boulder radius must be > 0 [m]")
    _require(
        np.allclose(tops, centers[:, 2] + radii, rtol=0, atol=1e-12),
        rule,
        subject,
        "boulder_top_heights_m must equal center z + radius (the top of the sphere)",
    )
    _require(
        np.all(tops > 0),
        rule,
        subject,
        "a boulder whose top is not above the floor must be left out",
    )
    _require(
        np.all((centers[:, 0] >= 0) & (centers[:, 0] <= layout.channel_length_m)),
        rule,
        subject,
        f"boulder centers must lie in the channel, 0 <= x <= {layout.channel_length_m:g} m",
    )
    _require(
        np.all(np.abs(centers[:, 1]) <= layout.channel_width_m / 2),
        rule,
        subject,
        f"boulder centers must lie between the walls, |y| <= {layout.channel_width_m / 2:g} m",
    )
    valid_rows = {int(row) for row in BoulderRow}
    _require(
        set(np.asarray(layout.boulder_rows).tolist()) <= valid_rows,
        rule,
        subject,
        f"boulder_rows must hold BoulderRow values {sorted(valid_rows)}",
    )


# -- gaits ---------------------------------------------------------------------------------------


def check_gait(
    gait: type[GaitSpec] | GaitSpec | str, n_joints: int = 9, link_pitch_m: float = 0.055
) -> None:
    """Run the gait contract's checks; raise `ContractViolation` at the first broken rule."""
    obj, name = _resolve_named("gaits", gait, GaitSpec)
    cls = obj if isinstance(obj, type) else type(obj)
    subject = f"gait {name or cls.__qualname__!r}"
    default = _spec_checks("gaits", cls, name, subject)
    spec = obj if isinstance(obj, GaitSpec) else default
    assert isinstance(spec, GaitSpec)
    period = spec.period_s
    _require(
        math.isfinite(period) and period > 0,
        "gaits.period",
        subject,
        f"period_s must be > 0, got {period}",
    )
    _require(
        math.isclose(spec.duration_s, spec.cycles * period),
        "gaits.period",
        subject,
        "duration_s must be cycles * period_s",
    )
    wavelength = spec.body_wavelength_m(n_joints, link_pitch_m)
    _require(
        math.isfinite(wavelength) and 0 < wavelength <= n_joints * link_pitch_m * 10,
        "gaits.wavelength",
        subject,
        f"body_wavelength_m must be a positive length in meters, got {wavelength!r}",
    )
    t = np.linspace(0.0, spec.duration_s, 401)
    angles = spec.joint_angles_rad(t, n_joints, 0.3)
    _require(
        np.shape(angles) == (t.size, n_joints),
        "gaits.shapes",
        subject,
        f"joint_angles_rad must have shape (T, N) = {(t.size, n_joints)}, got {np.shape(angles)}",
    )
    _require(
        np.all(np.isfinite(angles)) and np.max(np.abs(angles)) < math.pi,
        "gaits.units",
        subject,
        "joint angles must be finite radians below pi in magnitude",
    )
    velocities = spec.joint_velocities_rad_s(t, n_joints, 0.3)
    _require(
        np.shape(velocities) == (t.size, n_joints),
        "gaits.shapes",
        subject,
        f"joint_velocities_rad_s must have shape {(t.size, n_joints)}, got {np.shape(velocities)}",
    )
    # Central differences err by O(h^2 |alpha'''|): with h = 1e-6 periods that is ~1e-10 of the
    # velocity scale, so 1e-5 of the largest velocity leaves room only for a real mismatch.
    h = 1e-6 * period
    inner = t[(t > h) & (t < spec.duration_s - h)]
    numeric = (
        spec.joint_angles_rad(inner + h, n_joints, 0.3)
        - spec.joint_angles_rad(inner - h, n_joints, 0.3)
    ) / (2 * h)
    analytic = spec.joint_velocities_rad_s(inner, n_joints, 0.3)
    scale = max(float(np.max(np.abs(analytic), initial=0.0)), 1e-12)
    error = float(np.max(np.abs(numeric - analytic), initial=0.0))
    _require(
        error <= 1e-5 * scale + 1e-9,
        "gaits.velocity",
        subject,
        f"joint_velocities_rad_s must be the time derivative of joint_angles_rad; they differ by "
        f"{error:.3g} rad/s (velocity scale {scale:.3g} rad/s)",
    )


# -- termination rules ---------------------------------------------------------------------------


def _probe_records(n_joints: int = 9, rate_Hz: float = 100.0) -> list[Trajectory]:
    """Constructed records on which most rules fire: idle, ballistic, flipping, saturated."""
    period_s, wavelength_m, duration_s = 2.0, 0.3, 20.0
    t = np.arange(0.0, duration_s, 1.0 / rate_Hz)
    records = []
    for speed, rise, torque in (
        (0.0, 0.0, 20.0),
        (wavelength_m / period_s, 0.0, 1.0),
        (0.02, 0.02, 5.0),
    ):
        x = 0.3 + speed * t
        com = np.column_stack([x, np.zeros_like(t), 0.017 + rise * t])
        offsets = -0.055 * np.arange(n_joints + 1)
        points = np.stack(
            [com + np.array([dx, 0.0, 0.0]) for dx in offsets - offsets.mean()], axis=1
        )
        angles = np.zeros((t.size, n_joints))
        records.append(
            Trajectory(
                time_s=t,
                outcome=Outcome.TIME_LIMIT,
                reason="time_limit",
                wavelength_m=wavelength_m,
                period_s=period_s,
                com_m=com,
                body_points_m=points,
                joint_angles_rad=angles,
                commanded_angles_rad=angles,
                joint_torques_Nm=np.full((t.size, n_joints), torque),
            )
        )
    records.append(
        Trajectory(
            time_s=t,
            outcome=Outcome.TIME_LIMIT,
            reason="time_limit",
            wavelength_m=wavelength_m,
            period_s=period_s,
        )
    )
    return records


def check_termination_rule(rule: type[TerminationRuleSpec] | TerminationRuleSpec | str) -> None:
    """Run the termination-rule contract's checks; raise `ContractViolation` at the first break.

    The rule must be causal: where it fires at sample i on a record, it fires at i on the record
    cut after sample i and not at all on the record cut before it (so a backend may apply rules
    while it runs or at the end, with the same result).
    """
    obj, name = _resolve_named("termination_rules", rule, TerminationRuleSpec)
    cls = obj if isinstance(obj, type) else type(obj)
    subject = f"termination rule {name or cls.__qualname__!r}"
    default = _spec_checks("termination_rules", cls, name, subject)
    spec = obj if isinstance(obj, TerminationRuleSpec) else default
    assert isinstance(spec, TerminationRuleSpec)
    _require(
        isinstance(spec.outcome, Outcome),
        "termination_rules.outcome",
        subject,
        "outcome must be an Outcome",
    )
    _require(
        isinstance(spec.reason, str) and spec.reason,
        "termination_rules.outcome",
        subject,
        "reason must be a non-empty str",
    )
    layout = AubryAndreTerrain(channel_length_m=1.0).layout(0.3)
    context = TerminationContext(
        layout=layout, period_s=2.0, wavelength_m=0.3, duration_s=10.0, torque_limit_Nm=20.0
    )
    for record in _probe_records():
        _check_causal(spec, record, context, subject)


def _check_causal(
    rule: TerminationRuleSpec, record: Trajectory, context: TerminationContext, subject: str
) -> None:
    def fire(trajectory: Trajectory) -> int | None:
        try:
            index = rule.first_trigger(trajectory, context)
        except Exception as error:
            raise ContractViolation(
                "termination_rules.channels",
                subject,
                f"first_trigger raised {type(error).__name__}: {error} on a record with channels "
                f"{trajectory.channels or '(none)'}; a rule without its channels does not fire",
            ) from error
        _require(
            index is None
            or (isinstance(index, int | np.integer) and 0 <= index < trajectory.n_samples),
            "termination_rules.index",
            subject,
            f"first_trigger must return None or a sample index in [0, {trajectory.n_samples}), "
            f"got {index!r}",
        )
        return None if index is None else int(index)

    index = fire(record)
    if index is None:
        return
    cut_after = fire(record.truncated(index + 1))
    cut_before = fire(record.truncated(index)) if index > 0 else None
    _require(
        cut_after == index and cut_before is None,
        "termination_rules.causal",
        subject,
        f"fires at sample {index} on the whole record but at {cut_after} on the record cut "
        f"after it "
        f"and at {cut_before} on the record cut before it; a rule may look only at samples up to i",
    )


#: Every check, by the registry kind it applies to (for running them over `registry.entries`).
CHECKS: dict[str, Callable[[Any], None]] = {
    "backends": check_backend,
    "terrains": check_terrain,
    "gaits": check_gait,
    "termination_rules": check_termination_rule,
}
