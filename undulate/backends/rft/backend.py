"""The RFT backend: generalized resistive force theory, all trials of a configuration at once."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from undulate.backends.base import Backend, BackendError, finish_trajectory
from undulate.backends.rft import integrate
from undulate.backends.rft.mapping import BoulderMap, boulder_calibration, landscape_for
from undulate.backends.rft.model import (
    Landscape,
    Undulator,
    VelocityCoefficients,
    acceleration_closed_form,
    acceleration_quadrature,
    bending_moments_closed_form,
    bending_moments_compiled,
    bending_moments_quadrature,
    lock_parameter,
    velocity_closed_form,
    velocity_coefficients,
    velocity_quadrature,
)
from undulate.scenario.configuration import Configuration, TrialSpec
from undulate.scenario.loading import ScenarioError
from undulate.scenario.schema import Scenario
from undulate.sim.start import trial_start
from undulate.spec import StrictModel
from undulate.termination.rules import TrappedRule
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.trajectory import Outcome, Trajectory


class RFTOptions(StrictModel):
    """The ``backends.rft`` section of a scenario."""

    amplitude_over_wavelength: float | None = Field(
        None,
        gt=0,
        le=0.5,
        description="lateral amplitude b / lambda [-]; default: the gait's heading amplitude "
        "Theta over 2 pi (small-slope theory: b k = Theta)",
    )
    body_length_wavelengths: float = Field(1.0, gt=0, description="body length L / lambda [-]")
    steps_per_period: int = Field(
        64,
        ge=4,
        le=1_000_000,
        description="least number of fixed integration steps per gait period [-]; rounded up "
        "so that each recording sample is a step end when the recording is coarser",
    )
    rhs: Literal["closed_form", "quadrature"] = Field(
        "closed_form", description="velocity and torque from the closed form or by quadrature"
    )
    engine: Literal["auto", "numba", "numpy"] = Field(
        "auto", description="compiled kernel (numba, if installed) or vectorized numpy"
    )
    drag_coefficient_N_s_per_m2: float = Field(
        1.0, gt=0, description="longitudinal drag coefficient C_L [N·s/m²]; torques scale with it"
    )
    boulder_drag_per_d: float = Field(
        16.5,
        ge=0,
        description="aubry_andre terrains only: drag contrast kappa per exposed boulder height in "
        "units of d, Delta = kappa s/d (and Gamma = kappa h/d under boulder_map height_ratio) "
        "[-]; 16.5 gives the paper's base row (s = 0.2 d) the rft scenarios' Delta = 3.3",
    )
    boulder_map: BoulderMap = Field(
        "calibrated",
        description="aubry_andre terrains only: how the perturbing height h becomes Gamma; "
        "calibrated: Gamma/Delta = k h/d with k fitted to Drake's P(termination) = 1/2 "
        "(undulate/backends/rft/boulder_map.json); height_ratio: Gamma/Delta = h/s",
    )
    start_transient_cycles: float = Field(
        1.0,
        ge=0,
        le=1000,
        description="the start of each record that the metrics and termination rules leave out "
        "[gait periods]: from its random start the body settles onto its locked or trapped "
        "motion within half a period (docs/physics/rft.md); the whole record is kept",
    )
    localization: TrappedRule = Field(
        default_factory=TrappedRule,
        description="the rule that classifies a trial as localized (attrs, not termination)",
    )


@dataclasses.dataclass(frozen=True)
class Model:
    """Everything the integration of one configuration needs."""

    landscape: Landscape
    body: Undulator
    coefficients: VelocityCoefficients
    delta: float
    gamma: float
    base_spacing_m: float

    @property
    def lock_parameter(self) -> float:
        """epsilon; the undulator phase-locks at Gamma = 0 iff epsilon >= 1."""
        return lock_parameter(self.landscape, self.body, self.base_spacing_m)


class RFTBackend(Backend[RFTOptions]):
    """A prescribed undulation in a drag-anisotropy landscape (paper, Theory and Methods)."""

    name: ClassVar[str] = "rft"
    description: ClassVar[str] = (
        "generalized resistive force theory: a prescribed undulation in a drag-anisotropy landscape"
    )
    #: `run_trials` integrates a shard's trials as one vector: large shards, few of them.
    preferred_shard_size: ClassVar[int | None] = 250
    #: numpy and Numba kernels only: a diverging trial becomes non-finite, never a crash.
    runs_in_process: ClassVar[bool] = True
    #: Samples of xi(x) per shortest landscape wavelength, for the viewers: drawn linearly
    #: between samples, xi is then within (2 pi / 200)^2 / 8 = 1.2e-4 of each amplitude.
    XI_SAMPLES_PER_WAVELENGTH: ClassVar[int] = 200

    @classmethod
    def check_scenario(cls, scenario: Scenario) -> None:
        """Refuse a boulder scenario on the calibrated map when its calibration is unreadable."""
        options = cls.options_from(scenario.backends.get(cls.name), scenario.name)
        if isinstance(scenario.terrain, AubryAndreTerrain) and options.boulder_map == "calibrated":
            try:
                boulder_calibration()
            except BackendError as error:
                raise ScenarioError(f"backends.rft.boulder_map: {error}") from None

    def configuration_data(self, config: Configuration) -> dict[str, Any]:
        """The landscape xi(x) the viewers draw (`undulate.viz.overlays`), sampled as plain data.

        It covers the channel and one body wavelength beyond each end, so the views need not
        build this backend.
        """
        landscape = self.model(config).landscape
        wavelength_m = config.wavelength_m
        length_m = config.layout().channel_length_m
        if not math.isfinite(length_m):
            length_m = 20.0 * wavelength_m
        q_max = float(np.max(landscape.wavenumbers_per_m, initial=2.0 * math.pi / wavelength_m))
        step_m = 2.0 * math.pi / q_max / self.XI_SAMPLES_PER_WAVELENGTH
        x_m = np.arange(-wavelength_m, length_m + wavelength_m + step_m, step_m)
        return {"drag_anisotropy": {"x_m": x_m.tolist(), "xi": landscape.xi(x_m).tolist()}}

    def model(self, config: Configuration) -> Model:
        """The landscape, the body and the closed-form coefficients of a configuration."""
        opts = self.options
        wavelength = config.wavelength_m
        landscape, delta, gamma, spacing = landscape_for(
            config.scenario.terrain, wavelength, opts.boulder_drag_per_d, opts.boulder_map
        )
        if opts.amplitude_over_wavelength is not None:
            amplitude = opts.amplitude_over_wavelength * wavelength
        else:
            gait = config.scenario.gait
            heading = getattr(gait, "heading_amplitude_rad", None)
            if heading is None:
                raise BackendError(
                    f"gait kind {gait.kind!r} has no heading amplitude: "
                    "set backends.rft.amplitude_over_wavelength"
                )
            amplitude = heading(config.scenario.robot.n_joints) * wavelength / (2.0 * math.pi)
        body = Undulator(
            amplitude_m=amplitude,
            wavelength_m=wavelength,
            period_s=config.period_s,
            length_m=opts.body_length_wavelengths * wavelength,
            n_joints=config.scenario.robot.n_joints,
        )
        return Model(landscape, body, velocity_coefficients(landscape, body), delta, gamma, spacing)

    def engine(self) -> str:
        """The engine that will run: ``numba`` or ``numpy``."""
        opts = self.options
        if opts.rhs == "quadrature":
            if opts.engine == "numba":
                raise BackendError("backends.rft: the numba engine integrates the closed form only")
            return "numpy"
        if opts.engine == "auto":
            return "numba" if integrate.numba_available() else "numpy"
        if opts.engine == "numba" and not integrate.numba_available():
            raise BackendError("backends.rft.engine is numba but numba is not installed")
        return opts.engine

    def integrate(
        self, config: Configuration, model: Model, x0_m: Any, wave_phase_rad: Any
    ) -> integrate.Grid:
        """Center positions of every trial on the integration grid, from t = 0 to the gait's end."""
        step, n_steps = integrate.steps_for(
            config.scenario.gait.duration_s,
            config.period_s,
            self.options.steps_per_period,
            config.scenario.recording.rate_Hz,
        )
        x0 = np.asarray(x0_m, dtype=float)
        phase = np.asarray(wave_phase_rad, dtype=float)
        engine = self.engine()
        if engine == "numba":
            return integrate.phase_kernel_grid(model.coefficients, x0, phase, step, n_steps)
        if self.options.rhs == "quadrature":
            landscape, body = model.landscape, model.body
            return integrate.dop853_grid(
                lambda x, t: velocity_quadrature(landscape, body, x, t, phase),
                lambda x, t: acceleration_quadrature(landscape, body, x, t, phase),
                x0,
                step,
                n_steps,
            )
        c = model.coefficients
        return integrate.dop853_grid(
            lambda x, t: velocity_closed_form(c, x, t, phase),
            lambda x, t: acceleration_closed_form(c, x, t, phase),
            x0,
            step,
            n_steps,
        )

    def run_trial(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        """One trial (see `run_trials`)."""
        return self.run_trials(config, [trial])[0]

    def run_trials(self, config: Configuration, trials: Sequence[TrialSpec]) -> list[Trajectory]:
        """Integrate every trial of the configuration in one vectorized call, then record each.

        The channels the scenario's ``recording.channels`` asks for, and only those, are
        computed for all trials at once (the same elementwise arithmetic as one trial at a time).
        """
        if not trials:
            return []
        model = self.model(config)
        trial_starts = [trial_start(config, trial) for trial in trials]
        starts = [begun.initial for begun in trial_starts]
        layouts = [begun.layout for begun in trial_starts]
        x0 = np.array([start.com_x_m for start in starts])
        # The trial's gait phase enters the prescribed wave as y = b sin(k s + omega t - phase).
        wave_phase = -np.array([start.phase_rad for start in starts])
        recording = config.scenario.recording
        duration = config.scenario.gait.duration_s
        n_samples = int(math.floor(duration * recording.rate_Hz + 1e-9)) + 1
        time_s = np.arange(n_samples) / recording.rate_Hz
        # A diverging trial becomes non-finite; it is recorded failed, the rest go on.
        with np.errstate(over="ignore", invalid="ignore"):
            grid = self.integrate(config, model, x0, wave_phase)
            x_rec = integrate.hermite_quintic(grid, time_s)
        finite = np.asarray(np.isfinite(x_rec).all(axis=0), dtype=bool)
        wanted: set[str] = set(config.scenario.recording.channels)
        channels = self._channels(
            config, model, time_s, x_rec[:, finite].T, wave_phase[finite], wanted
        )
        shared = self._attrs(model)
        localization = self._localization(time_s, x_rec.T, model.body)
        result = []
        for i, trial in enumerate(trials):
            if finite[i]:
                row = int(np.count_nonzero(finite[:i]))
                trajectory = Trajectory(
                    time_s=time_s,
                    outcome=Outcome.TIME_LIMIT,
                    reason="time_limit",
                    wavelength_m=model.body.wavelength_m,
                    period_s=model.body.period_s,
                    attrs={**shared, **localization[i]},
                    **{name: values[row] for name, values in channels.items()},
                )
            else:
                trajectory = self._diverged(model, time_s, x_rec[:, i], shared)
            trajectory.attrs.update(
                backend=self.name,
                config_index=config.index,
                trial_index=trial.trial_index,
                seed=trial.seed,
                initial_phase_rad=starts[i].phase_rad,
                initial_com_x_m=starts[i].com_x_m,
                engine=self.engine(),
            )
            if trajectory.outcome is not Outcome.FAILED:
                trajectory = finish_trajectory(
                    trajectory, config.scenario.termination, config.termination_context(layouts[i])
                )
            result.append(trajectory)
        return result

    def derived_channels(self, config: Configuration, trajectory: Trajectory) -> dict[str, Any]:
        """The prescribed shape's channels a stored record lacks: body points, joint angles.

        The body follows the wave exactly, so its points and joint angles are the functions of
        the center's path (com_m) and the trial's wave phase that `run_trials` evaluates; from
        a stored record they differ from the recorded ones only by the float32 rounding of the
        stored center (well under a micrometre). A failed record gets none.
        """
        missing = {"body_points_m", "joint_angles_rad"} - set(trajectory.channels)
        phase = trajectory.attrs.get("initial_phase_rad")
        if (
            not missing
            or trajectory.com_m is None
            or trajectory.outcome is Outcome.FAILED
            or not isinstance(phase, int | float)
        ):
            return {}
        model = self.model(config)
        x_m = np.asarray(trajectory.com_m[:, 0], dtype=float)[None, :]
        fields = self._channels(
            config, model, trajectory.time_s, x_m, -np.array([float(phase)]), missing
        )
        return {name: values[0] for name, values in fields.items()}

    def _attrs(self, model: Model) -> dict[str, Any]:
        """The facts every trial of a configuration records (computed once per shard)."""
        opts = self.options
        return {
            "lock_parameter": model.lock_parameter,
            "delta": model.delta,
            "gamma": model.gamma,
            "amplitude_m": model.body.amplitude_m,
            "body_length_m": model.body.length_m,
            "steps_per_period": opts.steps_per_period,
            "rhs": opts.rhs,
            "torque_units": f"N·m for C_L = {opts.drag_coefficient_N_s_per_m2} N·s/m² "
            "(torques are linear in C_L)",
            # the prescribed wave runs at full amplitude from t = 0, but the body's motion
            # settles from its random start over its first half period
            "start_transient_s": opts.start_transient_cycles * model.body.period_s,
        }

    def _diverged(
        self, model: Model, time_s: np.ndarray, x_m: np.ndarray, shared: dict[str, Any]
    ) -> Trajectory:
        """The record of a trial whose integration diverged: its samples up to the divergence."""
        keep = max(1, int(np.argmin(np.isfinite(x_m))))
        return Trajectory(
            time_s=time_s[:keep],
            outcome=Outcome.FAILED,
            reason="rft: the integration diverged (non-finite position)",
            wavelength_m=model.body.wavelength_m,
            period_s=model.body.period_s,
            com_m=np.column_stack([x_m[:keep], np.zeros((keep, 2))]),
            attrs=dict(shared),
        )

    def _torques(
        self, model: Model, time_s: np.ndarray, x_m: np.ndarray, wave_phase: float
    ) -> np.ndarray:
        """(T, N) joint torques of one trial from its center positions (T,) [N·m]."""
        opts, body = self.options, model.body
        if opts.rhs == "quadrature":
            moments = bending_moments_quadrature
            u_m_s = velocity_quadrature(model.landscape, body, x_m, time_s, wave_phase)
        else:
            moments = bending_moments_closed_form
            u_m_s = velocity_closed_form(model.coefficients, x_m, time_s, wave_phase)
        return moments(
            model.landscape,
            body,
            x_m[None, :],
            u_m_s[None, :],
            time_s,
            np.array([wave_phase]),
            opts.drag_coefficient_N_s_per_m2,
        )[0]

    def _channels(
        self,
        config: Configuration,
        model: Model,
        time_s: np.ndarray,
        x_m: np.ndarray,
        wave_phase: np.ndarray,
        wanted: set[str],
    ) -> dict[str, np.ndarray]:
        """The `wanted` channels of trials with center positions `x_m` (n, T), each (n, T, ...).

        Only those channels are computed.
        """
        body = model.body
        n, n_samples = x_m.shape
        fields: dict[str, np.ndarray] = {}
        if "com_m" in wanted:
            fields["com_m"] = np.stack([x_m, np.zeros_like(x_m), np.zeros_like(x_m)], axis=-1)
        phase: Any = wave_phase[:, None, None]  # (n, 1, 1): broadcasts over samples, modules
        if {"body_points_m", "joint_angles_rad"} & wanted:
            robot = config.scenario.robot
            s_modules = body.modules_on_wave_m(time_s, phase, robot.link_pitch_m, robot.n_modules)
        if "body_points_m" in wanted:
            y = body.lateral_displacement_m(s_modules, time_s[:, None], phase)
            x = x_m[:, :, None] + s_modules
            fields["body_points_m"] = np.stack([x, y, np.zeros_like(y)], axis=-1)
        if "joint_angles_rad" in wanted:
            heading = body.heading_rad(s_modules, time_s[:, None], phase)
            fields["joint_angles_rad"] = heading[:, :, 1:] - heading[:, :, :-1]
        if "joint_torques_Nm" in wanted and self.engine() == "numba":
            fields["joint_torques_Nm"] = bending_moments_compiled(
                model.landscape,
                body,
                model.coefficients,
                x_m,
                time_s,
                wave_phase,
                self.options.drag_coefficient_N_s_per_m2,
            )
        elif "joint_torques_Nm" in wanted:
            # One trial at a time: numpy's complex arithmetic is not bit-identical across
            # array lengths, and a trial's record must not depend on its shard.
            fields["joint_torques_Nm"] = (
                np.stack(
                    [
                        self._torques(model, time_s, x, phi)
                        for x, phi in zip(x_m, wave_phase, strict=True)
                    ]
                )
                if n
                else np.zeros((0, n_samples, body.n_joints))
            )
        assert all(values.shape[:2] == (n, n_samples) for values in fields.values())
        return fields

    def _localization(
        self, time_s: np.ndarray, x_m: np.ndarray, body: Undulator
    ) -> list[dict[str, Any]]:
        """Whether and when the localization rule fires on each whole record (x_m: (n, T)).

        ``rft_first_localization_s``: first time the net advance over the rule's window falls
        below its threshold (a backward event or a transient trap), or None.
        ``rft_localized``: the rule holds over the last window (trapped at the end), or None
        if the record is shorter than the window.
        """
        rule = self.options.localization
        window_s = rule.window_cycles * body.period_s
        threshold_m = rule.min_progress_wavelengths * body.wavelength_m
        if time_s[-1] - time_s[0] < window_s - 1e-9:
            return [{"rft_localized": None, "rft_first_localization_s": None}] * len(x_m)
        # The same test as TrappedRule.first_trigger, applied to every sample of every trial.
        past = np.searchsorted(time_s, time_s - window_s, side="right") - 1
        valid = (time_s - time_s[0] >= window_s - 1e-9) & (past >= 0)
        with np.errstate(invalid="ignore"):
            stuck = valid & (x_m - x_m[:, np.clip(past, 0, None)] < threshold_m)
        fired = stuck.any(axis=1)
        first = time_s[np.argmax(stuck, axis=1)]
        return [
            {
                "rft_localized": bool(row[-1]),
                "rft_first_localization_s": float(at) if any_ else None,
            }
            for row, any_, at in zip(stuck, fired, first, strict=True)
        ]
