"""Real-time factor of the MuJoCo backend: wall seconds per 20 s trial, medians of several runs.

    python plugins/undulate-mujoco/benchmarks/realtime_factor.py [--repeats 5]

The golden scenario at h = 0 and h = 0.65 d, with only the time-limit rule (so every trial runs
its full 10 cycles = 20 s), at the default 2 ms step (500 Hz recording) and at a 5 ms step
(200 Hz recording). One core; run it with nothing else busy, or read the medians as noisy.
"""

from __future__ import annotations

import argparse
import statistics
import time

from undulate_mujoco import MuJoCoBackend

from undulate.scenario import configurations, load_scenario, trial_specs

CASES = {
    "2 ms step, 500 Hz": ["backends.mujoco.time_step_s=0.002", "recording.rate_Hz=500"],
    "5 ms step, 200 Hz": ["backends.mujoco.time_step_s=0.005", "recording.rate_Hz=200"],
}


def main() -> None:
    """Time each case and print the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="trials timed per case")
    args = parser.parse_args()
    print(f"{'case':<28} {'h/d':>5} {'wall s/trial':>13} {'real-time factor':>17}")
    for label, overrides in CASES.items():
        for h in (0.0, 0.65):
            scenario = load_scenario(
                "scenarios/aa_golden.yaml",
                [
                    "sweep.axes=[]",
                    f"terrain.perturbing_top_height_d={h}",
                    "termination=[{kind: time_limit}]",
                    *overrides,
                ],
            )
            config = configurations(scenario)[0]
            backend = MuJoCoBackend.for_configuration(config)
            walls, simulated = [], []
            for trial in trial_specs(config, args.repeats):
                start = time.perf_counter()
                record = backend.run_trial(config, trial)
                walls.append(time.perf_counter() - start)
                simulated.append(record.time_s[-1])
            wall = statistics.median(walls)
            factor = statistics.median(s / w for s, w in zip(simulated, walls, strict=True))
            print(f"{label:<28} {h:>5.2f} {wall:>13.3f} {factor:>16.1f}x")


if __name__ == "__main__":
    main()
