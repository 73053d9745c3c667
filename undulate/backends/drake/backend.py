"""The Drake backend: one trial of the robot in the boulder channel on Drake's MultibodyPlant.

A trial takes its start, scene, start pose, duration and command from the multibody core
(`undulate.sim.prepare_trial`), builds (or reuses) the diagram of that scene, places the robot
at the start pose, feeds the servos the ramped command, and advances the simulator in
chunks of `check_interval_s`. After each chunk the per-step log is turned into samples at the
scenario's rate and the termination rules are applied to the record so far; the first rule that
fires ends the trial. A non-finite state or an exception raised inside Drake ends the trial as
FAILED with the reason. docs/physics/drake.md states every modelling choice.
"""

from __future__ import annotations

import hashlib
import math
import multiprocessing
import threading
import time
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from undulate.backends.base import Backend, BackendError, finish_trajectory
from undulate.backends.drake.kinematics import module_centers_m
from undulate.backends.drake.options import DrakeOptions
from undulate.backends.drake.recording import interpolate_steps, sample_times_s, step_of_sample
from undulate.scenario.configuration import Configuration, TrialSpec
from undulate.sim.command import ramp_ends_s
from undulate.sim.scene import SceneDescription, describe_scene
from undulate.sim.trial import PreparedTrial, prepare_trial
from undulate.termination.base import first_termination
from undulate.termination.rules import ExitRule, FlipRule, OverloadRule, TimeLimitRule, TrappedRule
from undulate.terrain.layout import TerrainLayout
from undulate.trajectory import Outcome, Trajectory

if TYPE_CHECKING:
    from undulate.backends.drake.scene import Scene

#: Spacing of the knots of the servos' command spline [s].
COMMAND_KNOT_S = 0.04
#: A module farther than this from the origin means the solve diverged [m].
SCENE_BOUND_M = 20.0
#: How many built diagrams one backend instance keeps (one per configuration it last ran).
_SCENE_CACHE_SIZE = 2


def _is_main_thread_of_main_process() -> bool:
    return (
        multiprocessing.current_process().name == "MainProcess"
        and threading.current_thread() is threading.main_thread()
    )


class DrakeBackend(Backend[DrakeOptions]):
    """The robot in the boulder channel on Drake's MultibodyPlant (hydroelastic or point)."""

    name: ClassVar[str] = "drake"
    description: ClassVar[str] = (
        "multibody simulation on Drake: PD-limited servos, hydroelastic or point contact"
    )

    def __init__(self, options: DrakeOptions | None = None) -> None:
        super().__init__(options)
        self._scenes: dict[str, Scene] = {}
        self._meshcat: Any = None

    def _meshcat_instance(self) -> Any:
        if not _is_main_thread_of_main_process():
            raise BackendError(
                "visualize needs the main thread of the main process (use one worker)"
            )
        if self._meshcat is None:
            from pydrake.geometry import Meshcat

            self._meshcat = Meshcat()
            print(f"Meshcat: {self._meshcat.web_url()}", flush=True)
        return self._meshcat

    def scene(self, config: Configuration, layout: TerrainLayout) -> Scene:
        """The diagram for this configuration and layout, built once and reused by its trials."""
        return self._built(describe_scene(config, layout, self.name))

    def _built(self, description: SceneDescription) -> Scene:
        """The diagram of a scene description, from the cache or built now."""
        from undulate.backends.drake.scene import build_scene

        digest = hashlib.sha256()
        digest.update(repr(description).encode())
        digest.update(self.options.model_dump_json().encode())
        key = digest.hexdigest()
        if key not in self._scenes:
            meshcat = self._meshcat_instance() if self.options.visualize else None
            if len(self._scenes) >= _SCENE_CACHE_SIZE:
                self._scenes.pop(next(iter(self._scenes)))
            self._scenes[key] = build_scene(description, self.options, meshcat)
        return self._scenes[key]

    def prepare(self, config: Configuration, trial: TrialSpec) -> PreparedTrial:
        """The core's preparation of the trial (a `SceneError` if it cannot be built)."""
        return prepare_trial(config, trial, self.name, self.options)

    def run_trial(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        """Simulate one trial; randomness only from `trial.rng()`, in `trial_start`'s order."""
        prepared = self.prepare(config, trial)
        start = prepared.start.initial
        wall_start = time.perf_counter()
        scene = self._built(prepared.scene)
        build_s = time.perf_counter() - wall_start
        trajectory = _TrialRun(prepared, self.options, scene).run()
        trajectory.attrs.update(
            config_index=config.index,
            trial_index=trial.trial_index,
            seed=trial.seed,
            backend=self.name,
            initial_phase_rad=start.phase_rad,
            start_com_x_m=start.com_x_m,
            start_transient_s=prepared.start_transient_s,
            time_step_s=self.options.time_step_s,
            contact_model=self.options.contact_model,
            build_wall_s=build_s,
            wall_s=time.perf_counter() - wall_start,
        )
        return trajectory


def screening_horizon_s(config: Configuration) -> float | None:
    """History the built-in rules look back over [s]; None if a rule of unknown kind is present.

    The in-run check looks only at this much of the recent record; the final check always sees
    the whole record, so a shorter look only delays a stop, it never changes the result.
    """
    horizon = 0.0
    for rule in config.scenario.termination:
        if isinstance(rule, TrappedRule):
            horizon = max(horizon, rule.window_cycles * config.period_s)
        elif isinstance(rule, OverloadRule):
            horizon = max(horizon, rule.duration_s)
        elif not isinstance(rule, ExitRule | FlipRule | TimeLimitRule):
            return None
    return horizon


def command_spline(prepared: PreparedTrial, time_step_s: float) -> Any:
    """The servos' target q*(t + dt) as a cubic Hermite spline (its derivative gives v*).

    The implicit PD of the step from t_n to t_{n+1} acts on the end-of-step state, so it is
    given the command for t_{n+1}. Knots every COMMAND_KNOT_S, and at the ends of the
    amplitude ramps (where the command's second derivative jumps), carry the exact command
    and its rate; in between the spline's error is about (omega h)^4 A / 384, below 1e-6 rad
    for the 0.5 Hz serpenoid, and it is far cheaper to build than a knot per step.
    """
    from pydrake.trajectories import PiecewisePolynomial

    dt_s, end_s = time_step_s, prepared.duration_s
    knot_s = dt_s * max(1, round(COMMAND_KNOT_S / dt_s))
    knots_s = knot_s * np.arange(int(math.ceil((end_s + 2 * dt_s) / knot_s)) + 1)
    ends_s = ramp_ends_s(prepared.config, prepared.start_ramp_cycles)
    kinks_s = np.array([r - dt_s for r in ends_s if 0 < r - dt_s < knots_s[-1]])
    if kinks_s.size:
        near = np.abs(knots_s[:, None] - kinks_s[None, :]).min(axis=1) < 1e-6
        knots_s = np.union1d(knots_s[~near], kinks_s)
    q, v = prepared.command(knots_s + dt_s)
    return PiecewisePolynomial.CubicHermite(knots_s, q.T, v.T)


class _TrialRun:
    """One running trial: the simulator, the per-step buffers, the record.

    The plant's log is copied into per-step buffers after every chunk of `check_interval_s`;
    the termination rules screen the recent per-step record (cheap, 1/dt samples per second),
    and when they fire, or the time is up, the record at the scenario's rate is made once from
    the buffers and cut by `finish_trajectory`, which sees the whole record.
    """

    def __init__(self, prepared: PreparedTrial, options: DrakeOptions, scene: Scene) -> None:
        self.prepared, self.options, self.scene = prepared, options, scene
        self.config = config = prepared.config
        self.layout = prepared.start.layout
        robot = config.scenario.robot
        self.dt_s = scene.time_step_s
        self.end_s = prepared.duration_s
        self.n_steps = int(math.ceil(self.end_s / self.dt_s - 1e-9))
        self.rules = config.scenario.termination
        self.rule_context = prepared.termination_context()
        self.horizon_s = screening_horizon_s(config)
        n = self.n_steps + 1
        self.step_s = self.dt_s * np.arange(n)
        self.step_points = np.zeros((n, robot.n_modules, 3))
        self.step_com = np.zeros((n, 3))
        self.step_angles = np.zeros((n, robot.n_joints))
        self.step_actuation = np.zeros((n, robot.n_joints))
        self.step_commanded, _ = prepared.command(self.step_s)
        self.n_logged = 0  # steps copied from the logs
        self.n_screened = 0  # logged steps already found finite and inside the scene

    def _initial_context(self) -> Any:
        from undulate.backends.drake.scene import translation

        scene = self.scene
        context = scene.diagram.CreateDefaultContext()
        plant_context = scene.plant.GetMyMutableContextFromRoot(context)
        scene.plant.SetFreeBodyPose(
            plant_context, scene.head_body, translation(self.prepared.head_position_m)
        )
        return context

    def _absorb_logs(self, context: Any) -> None:
        """Copy the log entries since the last call into the step buffers."""
        scene = self.scene
        state_log = scene.state_logger.FindLog(context)
        actuation_log = scene.actuation_logger.FindLog(context)
        n_total = min(state_log.num_samples(), actuation_log.num_samples(), self.n_steps + 1)
        if n_total <= self.n_logged:
            return
        new = slice(self.n_logged, n_total)
        q = state_log.data()[: scene.n_positions, new].T
        angles = q[:, scene.q_joints]
        points = module_centers_m(
            q[:, scene.q_quaternion],
            q[:, scene.q_position],
            angles,
            self.config.scenario.robot.link_pitch_m,
        )
        self.step_angles[new] = angles
        self.step_points[new] = points
        # Equal module masses with centers of mass at the module centers (scene.py).
        self.step_com[new] = points.mean(axis=1)
        self.step_actuation[new] = actuation_log.data()[:, new].T
        self.n_logged = n_total

    def _first_bad_step(self) -> int | None:
        """The first logged step whose state is not finite or has left the scene, if any.

        A diverging solve can produce huge but finite numbers for a few steps before it throws;
        a module more than SCENE_BOUND_M from the origin is such a state, not physics. Only
        the steps logged since the last call are looked at: the earlier ones were good.
        """
        points = self.step_points[self.n_screened : self.n_logged]
        bad = ~(
            np.isfinite(points).all(axis=(1, 2)) & (np.abs(points) < SCENE_BOUND_M).all(axis=(1, 2))
        )
        if bad.any():
            return self.n_screened + int(np.flatnonzero(bad)[0])
        self.n_screened = self.n_logged
        return None

    def _screen(self) -> bool:
        """Whether a rule fires on the recent per-step record."""
        n = self.n_logged
        first = 0
        if self.horizon_s is not None:
            look_back_s = self.horizon_s + self.options.check_interval_s + self.dt_s
            first = max(0, n - 1 - int(math.ceil(look_back_s / self.dt_s)))
        window = slice(first, n)
        record = Trajectory(
            time_s=self.step_s[window],
            outcome=Outcome.TIME_LIMIT,
            reason="",
            wavelength_m=self.config.wavelength_m,
            period_s=self.config.period_s,
            com_m=self.step_com[window],
            body_points_m=self.step_points[window],
            joint_angles_rad=self.step_angles[window],
            commanded_angles_rad=self.step_commanded[window],
            joint_torques_Nm=self.step_actuation[window],
        )
        return first_termination(self.rules, record, self.rule_context) is not None

    def _record(self, n_steps: int, outcome: Outcome, reason: str) -> Trajectory:
        """The record at the scenario's rate over the first `n_steps` logged steps (at least 1)."""
        n_steps = max(n_steps, 1)
        end_s = min((n_steps - 1) * self.dt_s, self.end_s)
        sample_s = sample_times_s(self.config.scenario.recording.rate_Hz, end_s)
        steps = slice(0, n_steps)
        points = interpolate_steps(sample_s, self.dt_s, self.step_points[steps])
        commanded, _ = self.prepared.command(sample_s)
        held = np.minimum(step_of_sample(sample_s, self.dt_s), n_steps - 1)
        return Trajectory(
            time_s=sample_s,
            outcome=outcome,
            reason=reason,
            wavelength_m=self.config.wavelength_m,
            period_s=self.config.period_s,
            com_m=points.mean(axis=1),
            body_points_m=points,
            joint_angles_rad=interpolate_steps(sample_s, self.dt_s, self.step_angles[steps]),
            commanded_angles_rad=commanded,
            joint_torques_Nm=self.step_actuation[held],
        )

    def _finish(self) -> Trajectory:
        finished = finish_trajectory(
            self._record(self.n_logged, Outcome.TIME_LIMIT, ""), self.rules, self.rule_context
        )
        return self._keep_recorded_channels(finished)

    def _failed(self, n_good_steps: int, reason: str) -> Trajectory:
        """FAILED with `reason`, unless a rule had already ended the trial before the failure.

        The outcome must not depend on how often the rules are checked: a rule that fires on the
        good part of the record ends the trial there, as it would have with a check every step;
        the later failure is kept in the attributes.
        """
        record = self._record(n_good_steps, Outcome.FAILED, reason)
        hit = first_termination(self.rules, record, self.rule_context)
        if hit is not None:
            finished = finish_trajectory(record, self.rules, self.rule_context)
            finished.attrs["failure_after_end"] = reason
            return self._keep_recorded_channels(finished)
        return self._keep_recorded_channels(record)

    def _keep_recorded_channels(self, trajectory: Trajectory) -> Trajectory:
        keep = set(self.config.scenario.recording.channels)
        for name in trajectory.channels:
            if name not in keep:
                setattr(trajectory, name, None)
        return trajectory

    def run(self) -> Trajectory:
        """Advance chunk by chunk until a rule fires, the time is up, or the simulation fails."""
        from pydrake.systems.analysis import Simulator

        self.scene.desired_source.UpdateTrajectory(command_spline(self.prepared, self.dt_s))
        context = self._initial_context()
        simulator = Simulator(self.scene.diagram, context)
        if self.options.visualize:
            simulator.set_target_realtime_rate(self.options.visualize_realtime_rate)
        steps_per_chunk = max(1, int(round(self.options.check_interval_s / self.dt_s)))
        step = 0
        while True:
            try:
                if step == 0:
                    simulator.Initialize()
                else:
                    simulator.AdvanceTo(step * self.dt_s)
            except Exception as error:  # noqa: BLE001 - a failure inside Drake ends this trial only
                self._absorb_logs(context)
                bad = self._first_bad_step()
                message = " ".join(str(error).split())[:300]
                last_s = max(self.n_logged - 1, 0) * self.dt_s
                return self._failed(
                    self.n_logged if bad is None else bad,
                    f"Drake error after t = {last_s:.2f} s: {type(error).__name__}: {message}",
                )
            self._absorb_logs(context)
            bad, dt = self._first_bad_step(), self.dt_s
            if bad is not None:
                return self._failed(
                    bad,
                    f"simulation diverged: non-finite or runaway state at t = {bad * dt:.2f} s",
                )
            if step >= self.n_steps or self._screen():
                finished = self._finish()
                if finished.outcome != Outcome.TIME_LIMIT or step >= self.n_steps:
                    return finished
            step = min(step + steps_per_chunk, self.n_steps)
