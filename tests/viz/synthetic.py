"""Synthetic runs for the viewer tests, written through the real store and metrics.

The trajectories are kinematic, not simulated: the serpenoid body shape (undulate.gait) carried
along x at a speed that falls with the perturbing height h/d, stopping (terminated) with a
probability that grows with h/d, and a head torque whose broadband noise grows with h/d. That
gives every figure something to show in well under a second per trial, with the real
`RunStore`, `undulate.load` and `undulate.metrics` in between.
"""

from __future__ import annotations

import base64
import math
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from undulate.backends.base import Backend, finish_trajectory
from undulate.gait.kinematics import chain_points_m
from undulate.scenario import (
    Configuration,
    TrialSpec,
    initial_conditions,
    trial_specs,
    validate_scenario,
)
from undulate.trajectory import Outcome, Trajectory

RATE_HZ = 50.0


class SyntheticBackend(Backend):
    """A kinematic stand-in for a simulator (see the module docstring)."""

    name = "synthetic"
    description = "kinematic trajectories for viewer tests"

    def run_trial(self, config: Configuration, trial: TrialSpec) -> Trajectory:
        return synthetic_trajectory(config, trial)


def synthetic_trajectory(
    config: Configuration, trial: TrialSpec, *, positions: bool = True, torques: bool = True
) -> Trajectory:
    rng = trial.rng()
    start = initial_conditions(config, rng)
    layout = config.layout(rng)
    scenario = config.scenario
    robot, gait = scenario.robot, scenario.gait
    terrain = scenario.terrain
    h = float(
        getattr(terrain, "perturbing_top_height_d", getattr(terrain, "gamma_over_delta", 0.0))
    )
    period, wavelength = config.period_s, config.wavelength_m
    t = np.arange(0.0, gait.duration_s + 0.5 / RATE_HZ, 1.0 / RATE_HZ)
    q = gait.joint_angles_rad(t, robot.n_joints, start.phase_rad)
    speed = wavelength / period * max(1.0 - 0.7 * h, 0.05) * (1.0 + 0.1 * rng.normal())
    stop_s = rng.uniform(1.5 * period, gait.duration_s) if rng.uniform() < h else math.inf
    moving = np.minimum(t, stop_s)
    x = start.com_x_m + speed * moving + 0.01 * wavelength * np.sin(2.0 * gait.omega_rad_s * t)
    shape = chain_points_m(q, robot.link_pitch_m)
    points = np.empty(shape.shape[:2] + (3,))
    points[..., 0] = shape[..., 0] + x[:, None]
    points[..., 1] = shape[..., 1]
    points[..., 2] = robot.module_height_m / 2.0
    torque = 0.3 * np.sin(gait.omega_rad_s * t[:, None] - np.arange(robot.n_joints))
    torque += 0.25 * h * rng.normal(size=torque.shape)
    trajectory = Trajectory(
        time_s=t,
        outcome=Outcome.TIME_LIMIT,
        reason="",
        wavelength_m=wavelength,
        period_s=period,
        com_m=points.mean(axis=1) if positions else None,
        body_points_m=points if positions else None,
        joint_angles_rad=q,
        commanded_angles_rad=q,
        joint_torques_Nm=torque if torques else None,
        attrs={
            "config_index": config.index,
            "trial_index": trial.trial_index,
            "seed": trial.seed,
            "backend": "synthetic",
        },
    )
    if math.isfinite(stop_s):
        cut = int(np.searchsorted(t, stop_s)) + 1
        trajectory = trajectory.truncated(cut)
        trajectory.outcome, trajectory.reason = Outcome.TERMINATED, "trapped"
        return trajectory
    return finish_trajectory(trajectory, scenario.termination, config.termination_context(layout))


def scenario_data(heights: list[float], trials: int, cycles: float = 10.0) -> dict:
    return {
        "name": "viz_synthetic",
        "description": "Synthetic kinematic trials for the viewer tests.",
        "terrain": {"kind": "aubry_andre", "beta": "golden", "perturbing_top_height_d": 0.0},
        "gait": {"kind": "serpenoid", "cycles": cycles},
        "trials": {"count": trials, "seed": 3},
        "recording": {"rate_Hz": RATE_HZ},
        "termination": [{"kind": "exit"}, {"kind": "time_limit"}],
        "sweep": {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": heights}]},
    }


def write_run(
    run_dir: Path,
    data: dict,
    make: Callable[[Configuration, TrialSpec], Trajectory] | None = synthetic_trajectory,
    backend: type[Backend] = SyntheticBackend,
) -> Path:
    """A run directory of `make`'s trajectories and the metrics tables, as `undulate run` writes.

    `make` None runs `backend` itself (one process, no executor).
    """
    from undulate.metrics import TABLES_VERSION, build_tables
    from undulate.results import load_run
    from undulate.store import RunStore, write_tables

    scenario = validate_scenario(data, "test scenario")
    with RunStore.open(run_dir, scenario, backend=backend, command="pytest") as store:
        for config in store.configurations:
            trials = trial_specs(config)
            attached = None
            if make is None:
                instance = backend.for_configuration(config)
                trajectories = instance.run_trials(config, trials)
                provide = getattr(instance, "configuration_data", None)
                attached = provide(config) if provide is not None else None
            else:
                trajectories = [make(config, trial) for trial in trials]
            store.write_shard(config.index, trajectories, attached)
        results = load_run(run_dir)
        write_tables(*build_tables(results.groups()), run_dir)
        store.mark_tables_written(TABLES_VERSION)
    return run_dir


def static_page_messages(page: str) -> list[dict]:
    """The Meshcat commands a static page replays (msgpack in base64 data: URLs), decoded."""
    msgpack = pytest.importorskip("msgpack")
    payloads = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', page)
    return [msgpack.unpackb(base64.b64decode(p), strict_map_key=False) for p in payloads]


def animation_tracks(page: str) -> dict[str, dict[str, np.ndarray]]:
    """path -> {".position": (F, 3), ".quaternion": (F, 4) [x, y, z, w]} from a static page."""
    tracks: dict[str, dict[str, np.ndarray]] = {}
    for message in static_page_messages(page):
        if message["type"] != "set_animation":
            continue
        for animation in message["animations"]:
            keys = {t["name"]: t["keys"] for t in animation["clip"]["tracks"]}
            tracks[animation["path"]] = {
                name: np.array([k["value"] for k in sorted(ks, key=lambda k: k["time"])])
                for name, ks in keys.items()
            }
    return tracks
