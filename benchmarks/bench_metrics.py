"""Benchmark: the metrics tables of 1000 trials of 10 gait cycles recorded at 500 Hz.

Times `undulate.metrics.build_tables` (every per-trial metric, every registered metric plugin,
the configuration's MSD fit and stretched-exponential fit) on synthetic trajectories with every
channel: center of mass, 10 body points, 9 joint angles, commands and torques. The trajectories
are built before the clock starts, from a pool of 20 distinct ones (memory: 1000 full trials
would take about 5 GB), each yielded as a fresh record with its own trial index.

    .venv/bin/python benchmarks/bench_metrics.py [--trials 1000] [--repeats 5]

Prints the median wall and CPU time of the repeats (on a shared machine the CPU time is the
steadier figure), the per-trial cost and the spread.
"""

from __future__ import annotations

import os

# One core: a multithreaded BLAS would add threads (and contention) the figure must not count.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Iterator  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from undulate import Outcome, Trajectory, load_scenario  # noqa: E402
from undulate.metrics import build_tables, metric_plugins  # noqa: E402
from undulate.scenario import configurations  # noqa: E402

RATE_HZ = 500.0
PERIOD_S = 2.0
CYCLES = 10
N_JOINTS = 9
POOL = 20
SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "aa_golden.yaml"


def synthetic_trial(rng: np.random.Generator, wavelength_m: float) -> Trajectory:
    """One trial: forward motion with a backward event and a trap, torque with noise."""
    t = np.arange(int(CYCLES * PERIOD_S * RATE_HZ) + 1) / RATE_HZ
    phase = 2 * np.pi * t / PERIOD_S
    speed = rng.uniform(0.3, 1.0) * wavelength_m / PERIOD_S
    x = 0.3 + speed * t + 0.01 * np.sin(2 * phase)
    stall = (t > 6.0) & (t < 12.0)
    x[stall] = x[np.searchsorted(t, 6.0)] + 0.02 * np.sin(phase[stall])
    x[t >= 12.0] -= x[np.searchsorted(t, 12.0)] - x[np.searchsorted(t, 6.0)]
    m = np.arange(1, N_JOINTS + 1)
    spatial = 2 * np.pi * m / N_JOINTS * (N_JOINTS + 1) / N_JOINTS
    commanded = np.radians(50) * np.sin(spatial - phase[:, None] + rng.uniform(0, 2 * np.pi))
    achieved = np.roll(commanded, 20, axis=0)
    torque = 0.3 * np.sin(phase[:, None] + m) + 0.05 * rng.normal(size=commanded.shape)
    points = np.stack(
        [
            x[:, None] - 0.055 * np.arange(N_JOINTS + 1),
            0.03 * np.sin(phase[:, None] + m[0]) + 0 * np.arange(N_JOINTS + 1),
            np.full((t.size, N_JOINTS + 1), 0.017),
        ],
        axis=-1,
    )
    trajectory = Trajectory(
        time_s=t,
        outcome=Outcome.TIME_LIMIT,
        reason="time_limit",
        wavelength_m=wavelength_m,
        period_s=PERIOD_S,
        com_m=np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.017)]),
        body_points_m=points,
        joint_angles_rad=achieved,
        commanded_angles_rad=commanded,
        joint_torques_Nm=torque,
    )
    if rng.uniform() < 0.3:  # a terminated trial, cut short
        trajectory = trajectory.truncated(int(rng.uniform(0.2, 0.9) * t.size))
        trajectory.outcome, trajectory.reason = Outcome.TERMINATED, "trapped"
    return trajectory


def trials(pool: list[Trajectory], count: int) -> Iterator[Trajectory]:
    """`count` records cycling through the pool, each with its own attributes."""
    for index in range(count):
        source = pool[index % len(pool)]
        yield dataclasses.replace(source, attrs={"config_index": 0, "trial_index": index})


def main() -> None:
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000, help="trials per configuration")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (median reported)")
    args = parser.parse_args()
    config = configurations(load_scenario(SCENARIO))[0]
    rng = np.random.default_rng(7)
    pool = [synthetic_trial(rng, config.wavelength_m) for _ in range(POOL)]
    plugins = [name for name, _ in metric_plugins()]
    build_tables([(config, trials(pool, 20))])  # warm-up: imports, caches
    wall, cpu = [], []
    for _ in range(args.repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        per_trial, per_config = build_tables([(config, trials(pool, args.trials))])
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    median, median_cpu = statistics.median(wall), statistics.median(cpu)
    print(f"metrics for {args.trials} trials x {CYCLES} cycles at {RATE_HZ:g} Hz (one core)")
    print(f"  plugins run: {', '.join(plugins) or '(none)'}")
    print(f"  median wall time: {median:.2f} s over {args.repeats} runs")
    print(f"  median CPU time:  {median_cpu:.2f} s ({median_cpu / args.trials * 1e3:.2f} ms/trial)")
    print(f"  wall fastest {min(wall):.2f} s, slowest {max(wall):.2f} s")
    shape = per_trial.shape
    print(
        f"  tables: {shape[0]} rows x {shape[1]} columns, {per_config.shape[1]} per-config columns"
    )


if __name__ == "__main__":
    main()
