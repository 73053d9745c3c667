"""The Drake model against independent checks: kinematics, servo law, recording, determinism.

Short trials (one gait cycle or less), so these run in the fast test step. They check mechanics,
not physics, so the ones that simulate run at the paper's 10 ms step (`FAST`), four to five
times cheaper than the default 2 ms; the recording test runs at the default, one step per sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from undulate.backends.base import finish_trajectory
from undulate.backends.drake import DrakeBackend, DrakeOptions
from undulate.backends.drake import backend as drake_backend
from undulate.backends.drake.backend import _TrialRun, command_spline
from undulate.backends.drake.kinematics import module_centers_m
from undulate.scenario import configurations, trial_specs, validate_scenario
from undulate.sim import commanded_state
from undulate.testing import check_backend, conformance_scenario
from undulate.trajectory import CHANNELS, Outcome

pydrake = pytest.importorskip("pydrake")
pytestmark = pytest.mark.drake

#: Options for the tests of mechanics: the 10 ms step, a quarter to a fifth of the default's cost.
FAST = DrakeOptions(time_step_s=0.01, servo_torque_limit_Nm=None)


def config_of(cycles=1.0, **sections):
    data = {"gait": {"kind": "serpenoid", "cycles": cycles}, **sections}
    return configurations(validate_scenario(data, "test"))[0]


def started(config, options=None, trial_index=0):
    """A trial's scene, run object and a simulator initialized at its start state."""
    from pydrake.systems.analysis import Simulator

    backend = DrakeBackend(options or DrakeOptions())
    trial = trial_specs(config, trial_index + 1)[trial_index]
    prepared = backend.prepare(config, trial)
    start = prepared.start.initial
    scene = backend.scene(config, prepared.start.layout)
    run = _TrialRun(prepared, backend.options, scene)
    scene.desired_source.UpdateTrajectory(command_spline(prepared, scene.time_step_s))
    context = run._initial_context()
    simulator = Simulator(scene.diagram, context)
    simulator.Initialize()
    return scene, run, start, context, simulator


def test_numpy_kinematics_matches_drakes_forward_kinematics():
    # Second method: Drake's own body poses for random states of the free head and the joints.
    config = config_of()
    scene, _, _, context, _ = started(config)
    plant = scene.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(3)
    bodies = [plant.GetBodyByName(f"module_{m}") for m in range(config.scenario.robot.n_modules)]
    for _ in range(5):
        q = plant.GetPositions(plant_context).copy()
        quaternion = rng.normal(size=4)
        q[scene.q_quaternion] = quaternion / np.linalg.norm(quaternion)
        q[scene.q_position] = rng.uniform(-1.0, 1.0, size=3)
        q[scene.q_joints] = rng.uniform(-1.2, 1.2, size=len(scene.q_joints))
        plant.SetPositions(plant_context, q)
        drake_points = np.array(
            [plant.EvalBodyPoseInWorld(plant_context, body).translation() for body in bodies]
        )
        ours = module_centers_m(
            q[None, scene.q_quaternion],
            q[None, scene.q_position],
            q[None, scene.q_joints],
            config.scenario.robot.link_pitch_m,
        )[0]
        assert ours == pytest.approx(drake_points, abs=1e-12)


def test_servo_target_is_the_gait_one_step_ahead():
    # The implicit PD of the step (t_n, t_{n+1}] acts on the end-of-step state, so the desired-state
    # port must carry the command for t_{n+1} at t_n. A cubic Hermite spline with knots h = 0.04 s
    # apart errs by about (omega h)^4 A / 384 = 6e-7 rad in angle and, its derivative, by
    # O(omega^4 A h^3) ~ 1e-4 rad/s in rate (a torque error of kd times that, below 1e-5 N m).
    config = config_of()
    scene, run, start, context, _ = started(config)
    source_context = scene.desired_source.GetMyContextFromRoot(context)
    dt = scene.time_step_s
    for t in (0.0, 0.37, 0.8, 1.23, 1.99):
        context.SetTime(t)
        value = scene.desired_source.get_output_port().Eval(source_context)
        q, v = commanded_state(
            config, run.options.start_ramp_cycles, np.array([t + dt]), start.phase_rad
        )
        n = config.scenario.robot.n_joints
        assert value[:n] == pytest.approx(q[0], abs=1e-6)
        assert value[n:] == pytest.approx(v[0], abs=1e-4)


@pytest.mark.parametrize("limit_Nm", [20.0, 0.05])
def test_recorded_torque_is_the_clamped_implicit_pd_law(limit_Nm):
    # Independent of the plant's bookkeeping: u_n = clip(-kp (q_n - q*_n) - kd (v_n - v*_n), +-e)
    # with the end-of-step state; tolerance = spline error (1e-6 rad) times kp, plus solver noise.
    config = config_of(controller={"kind": "pd_position", "torque_limit_Nm": limit_Nm})
    scene, _, start, context, simulator = started(config, FAST)
    simulator.AdvanceTo(1.5)
    state = scene.state_logger.FindLog(context)
    times, x = state.sample_times(), state.data().T
    actuation = scene.actuation_logger.FindLog(context).data().T
    q = x[:, : scene.n_positions][:, scene.q_joints]
    v = x[:, scene.n_positions :][:, scene.v_joints]
    q_star, v_star = commanded_state(
        config, DrakeOptions().start_ramp_cycles, times, start.phase_rad
    )
    gains = config.scenario.controller
    law = -gains.kp_Nm_per_rad * (q - q_star) - gains.kd_Nm_s_per_rad * (v - v_star)
    law = np.clip(law, -limit_Nm, limit_Nm)
    assert actuation[1:] == pytest.approx(law[1:], abs=2e-5)
    assert np.abs(actuation).max() <= limit_Nm + 1e-9
    if limit_Nm < 1.0:
        assert np.mean(np.abs(actuation) >= limit_Nm - 1e-9) > 0.1  # the cap is reached


def test_module_inertia_is_the_scene_descriptions():
    from pydrake.multibody.tree import SpatialInertia

    from undulate.sim import describe_scene

    config = config_of()
    body = describe_scene(config, config.layout(), "drake").bodies[0]
    inertia = SpatialInertia.SolidBoxWithMass(body.mass_kg, *body.size_m)
    moments = np.diag(inertia.CalcRotationalInertia().CopyToFullMatrix3())
    assert moments == pytest.approx(body.inertia_kg_m2, rel=1e-12)


def test_record_has_every_channel_at_the_recording_rate():
    # At the default step (1.5 ms) the 500 Hz samples fall between steps, interpolated.
    config = config_of(cycles=0.5, termination=[{"kind": "time_limit"}])
    record = DrakeBackend().run_trial(config, trial_specs(config, 1)[0])
    assert record.attrs["time_step_s"] == 0.0015
    assert record.outcome == Outcome.TIME_LIMIT
    assert record.channels == CHANNELS
    assert record.n_samples == 501 and record.time_s[-1] == pytest.approx(1.0)
    assert np.diff(record.time_s) == pytest.approx(np.full(500, 0.002))
    # The center of mass is the mean of the equal-mass module centers.
    assert record.com_m == pytest.approx(record.body_points_m.mean(axis=1))
    assert (
        record.attrs["backend"] == "drake"
        and record.attrs["seed"] == trial_specs(config, 1)[0].seed
    )


def test_same_seed_same_record_bit_for_bit_whatever_the_chunking():
    config = config_of(cycles=0.75)
    trial = trial_specs(config, 2)[1]
    first = DrakeBackend(FAST).run_trial(config, trial)
    backend = DrakeBackend(FAST.model_copy(update={"check_interval_s": 0.13}))
    backend.run_trial(config, trial_specs(config, 1)[0])  # the cached scene is reused afterwards
    again = backend.run_trial(config, trial)
    assert (first.outcome, first.reason) == (again.outcome, again.reason)
    for name in ("time_s", *CHANNELS):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name


def test_rules_applied_during_the_run_equal_rules_applied_afterwards():
    # Rules are causal: stopping when one fires must give the record that cutting a longer run
    # gives. A trapped rule that cannot be met (a wavelength in half a cycle) fires half a cycle
    # (1 s) after the start transient (the one-cycle ramp, 2 s): at t = 3 s.
    trapped = {"kind": "trapped", "window_cycles": 0.5, "min_progress_wavelengths": 1.0}
    config = config_of(cycles=2.0, termination=[trapped, {"kind": "time_limit"}])
    during = DrakeBackend(FAST).run_trial(config, trial_specs(config, 1)[0])
    assert during.outcome == Outcome.TERMINATED and during.reason == "trapped"
    assert during.attrs["start_transient_s"] == pytest.approx(2.0)
    assert during.time_s[-1] == pytest.approx(3.0)
    long_config = config_of(cycles=2.0, termination=[{"kind": "time_limit"}])
    long_run = DrakeBackend(FAST).run_trial(long_config, trial_specs(long_config, 1)[0])
    after = finish_trajectory(
        long_run, config.scenario.termination, config.termination_context(config.layout())
    )
    assert during.n_samples == after.n_samples
    for name in ("time_s", *CHANNELS):
        assert np.array_equal(getattr(during, name), getattr(after, name)), name


def test_non_finite_command_fails_the_trial_and_the_next_trial_runs(monkeypatch):
    config = config_of(cycles=0.5)
    backend = DrakeBackend(FAST)
    original = command_spline

    def poisoned(prepared, time_step_s):
        from pydrake.trajectories import PiecewisePolynomial

        good = original(prepared, time_step_s)
        times = np.array(good.get_segment_times())
        values = np.hstack([good.value(t) for t in times])
        values[:, times > 0.3] = np.nan
        return PiecewisePolynomial.FirstOrderHold(times, values)

    monkeypatch.setattr(drake_backend, "command_spline", poisoned)
    failed = backend.run_trial(config, trial_specs(config, 1)[0])
    assert failed.outcome == Outcome.FAILED
    assert "diverged" in failed.reason or "Drake error" in failed.reason
    assert np.isfinite(failed.body_points_m).all()
    monkeypatch.setattr(drake_backend, "command_spline", original)
    assert backend.run_trial(config, trial_specs(config, 1)[0]).outcome == Outcome.TIME_LIMIT


def test_an_exception_inside_drake_fails_the_trial_with_its_reason(monkeypatch):
    import pydrake.systems.analysis as analysis

    class Exploding(analysis.Simulator):
        def AdvanceTo(self, t):  # noqa: N802 - Drake's name
            if t > 0.5:
                raise RuntimeError("solver gave up\nsecond line")
            return super().AdvanceTo(t)

    monkeypatch.setattr(analysis, "Simulator", Exploding)
    config = config_of(cycles=0.5)
    record = DrakeBackend(FAST).run_trial(config, trial_specs(config, 1)[0])
    assert record.outcome == Outcome.FAILED
    assert "RuntimeError: solver gave up second line" in record.reason
    assert "\n" not in record.reason
    assert record.time_s[-1] == pytest.approx(0.5)


def test_visualize_is_refused_outside_the_main_thread():
    import threading

    config = config_of(cycles=0.1)
    backend = DrakeBackend(DrakeOptions(visualize=True))
    errors = []

    def run():
        try:
            backend.run_trial(config, trial_specs(config, 1)[0])
        except Exception as error:  # noqa: BLE001
            errors.append(error)

    thread = threading.Thread(target=run)
    thread.start()
    thread.join()
    assert errors and "main" in str(errors[0])


def test_conformance_checks_pass():
    scenario = conformance_scenario().resolved_dict()
    scenario["backends"] = {"drake": {"time_step_s": FAST.time_step_s}}
    check_backend(DrakeBackend, scenario)


def test_a_rule_that_fired_before_a_failure_decides_the_outcome(monkeypatch):
    # With checks every 4 s, the trapped rule (firing at 2.5 s: a quarter cycle after the
    # one-cycle start transient) is not seen before the solver fails in the same chunk; the
    # outcome must still be the rule's, as with checks every step.
    import pydrake.systems.analysis as analysis

    original = analysis.Simulator

    class Exploding(original):
        def AdvanceTo(self, t):  # noqa: N802 - Drake's name
            raise RuntimeError("solver gave up")

    class LateExploding(original):
        def AdvanceTo(self, t):  # noqa: N802 - Drake's name
            super().AdvanceTo(min(t, 2.8))
            if t > 2.8:
                raise RuntimeError("solver gave up")

    trapped = {"kind": "trapped", "window_cycles": 0.25, "min_progress_wavelengths": 1.0}
    config = config_of(cycles=2.0, termination=[trapped, {"kind": "time_limit"}])
    backend = DrakeBackend(FAST.model_copy(update={"check_interval_s": 4.0}))
    monkeypatch.setattr(analysis, "Simulator", Exploding)
    record = backend.run_trial(config, trial_specs(config, 1)[0])
    assert record.outcome == Outcome.FAILED  # the failure comes first: nothing fired at t = 0
    monkeypatch.setattr(analysis, "Simulator", LateExploding)
    record = backend.run_trial(config, trial_specs(config, 1)[0])
    assert record.outcome == Outcome.TERMINATED and record.reason == "trapped"
    assert record.time_s[-1] == pytest.approx(2.5)
    assert "solver gave up" in record.attrs["failure_after_end"]


def test_a_halfspace_floor_holds_the_modules_where_the_slab_does():
    # The half-space's boundary is the slab's top face, z = 0, with the same point-contact
    # material, so a robot resting at the start of the ramp sinks into either by the same amount
    # (SAP's near-rigid regime at 10 ms: about half a millimetre); only the contact point each
    # geometry pair reports differs, which moves a module by a small fraction of that.
    config = config_of(cycles=0.15, termination=[{"kind": "time_limit"}])
    trial = trial_specs(config, 1)[0]
    heights = {}
    for shape in ("slab", "halfspace"):
        backend = DrakeBackend(FAST.model_copy(update={"floor_shape": shape}))
        heights[shape] = backend.run_trial(config, trial).body_points_m[-1, :, 2]
        inspector = backend.scene(config, config.layout()).scene_graph.model_inspector()
        floor = next(g for g in inspector.GetAllGeometryIds() if inspector.GetName(g) == "floor")
        assert (
            type(inspector.GetShape(floor)).__name__
            == {"slab": "Box", "halfspace": "HalfSpace"}[shape]
        )
    resting_m = 0.5 * config.scenario.robot.module_height_m
    sink_m = resting_m - heights["slab"]
    assert (sink_m > 0).all() and (sink_m < 1e-3).all()
    assert heights["halfspace"] == pytest.approx(heights["slab"], abs=0.1 * sink_m.max())
