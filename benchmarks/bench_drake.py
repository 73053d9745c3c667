"""Speed of the Drake backend: wall seconds per 20 s trial and the real-time factor.

    nice -n 0 .venv/bin/python benchmarks/bench_drake.py [--repeats 5] [--variants]

For the golden scenario at h = 0 and h = 0.65 d, hydroelastic (the default) and point contact at
the default 2 ms step, each trial runs its full 20 s (termination by time limit only, so every
trial simulates the same time). Prints medians over `--repeats` trials (different initial
phases), wall and CPU time per trial, the real-time factor (20 s / median wall time), the time
spent inside Drake's `Simulator.AdvanceTo` and the scene build (once per configuration), and the
machine's load average before and after, because the machine may be shared. `--variants` adds
the settings docs/physics/drake.md compares: the paper's 10 ms step (four to five times faster,
not converged), 5 ms and 20 ms steps, mesh resolution, hydroelastic floor and walls, contact
approximation.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

from undulate.backends.drake import DrakeBackend, DrakeOptions
from undulate.scenario import configurations, load_scenario, trial_specs

SCENARIO = "scenarios/aa_golden.yaml"

CASES: list[tuple[str, dict[str, Any]]] = [
    ("hydroelastic (default, 2 ms)", {}),
    ("point contact (2 ms)", {"contact_model": "point"}),
]

VARIANTS: list[tuple[str, dict[str, Any]]] = [
    ("hydro, 10 ms step (the paper's)", {"time_step_s": 0.01}),
    ("point, 10 ms step", {"contact_model": "point", "time_step_s": 0.01}),
    ("hydro, 5 ms step", {"time_step_s": 0.005}),
    ("hydro, boulder mesh 2 cm", {"boulder_resolution_hint_m": 0.02}),
    ("hydro, boulder mesh 5 mm", {"boulder_resolution_hint_m": 0.005}),
    ("hydro, floor and walls too", {"hydroelastic_floor_and_walls": True}),
    ("hydro, compliant boulders", {"compliant_side": "boulders"}),
    ("hydro, similar approximation", {"discrete_contact_approximation": "similar"}),
    ("point, 20 ms step", {"contact_model": "point", "time_step_s": 0.02}),
]


def time_case(height_d: float, options: dict[str, Any], repeats: int) -> dict[str, float]:
    """Medians over `repeats` full-length trials of one configuration."""
    from pydrake.systems.analysis import Simulator

    overrides = [
        f"sweep.axes=[{{parameter: terrain.perturbing_top_height_d, values: [{height_d}]}}]",
        "termination=[{kind: time_limit}]",
    ]
    config = configurations(load_scenario(SCENARIO, overrides))[0]
    backend = DrakeBackend(DrakeOptions(**options))
    trials = trial_specs(config, repeats)
    # Time spent inside AdvanceTo, measured by wrapping the simulator the backend makes.
    inside: list[float] = []

    class Timed(Simulator):
        def AdvanceTo(self, t: float) -> Any:  # type: ignore[override]  # noqa: N802
            start = time.perf_counter()
            try:
                return super().AdvanceTo(t)
            finally:
                inside[-1] += time.perf_counter() - start

    import pydrake.systems.analysis as analysis

    original = analysis.Simulator
    analysis.Simulator = Timed  # type: ignore[misc]
    try:
        build_start = time.perf_counter()
        backend.scene(config, config.layout())
        build_s = time.perf_counter() - build_start
        wall, cpu, simulated = [], [], []
        for trial in trials:
            inside.append(0.0)
            wall_start, cpu_start = time.perf_counter(), time.process_time()
            record = backend.run_trial(config, trial)
            wall.append(time.perf_counter() - wall_start)
            cpu.append(time.process_time() - cpu_start)
            simulated.append(float(record.time_s[-1]))
    finally:
        analysis.Simulator = original  # type: ignore[misc]
    median_wall = statistics.median(wall)
    return {
        "wall_s": median_wall,
        "cpu_s": statistics.median(cpu),
        "advance_s": statistics.median(inside),
        "simulated_s": statistics.median(simulated),
        "rtf": statistics.median(simulated) / median_wall,
        "build_s": build_s,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="trials per case (median)")
    parser.add_argument("--variants", action="store_true", help="also time the contact variants")
    args = parser.parse_args()
    cases = CASES + (VARIANTS if args.variants else [])
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    header = (
        f"{'case':32s} {'h/d':>5s} {'wall s/trial':>13s} {'cpu s/trial':>12s} "
        f"{'in AdvanceTo':>13s} {'RTF':>7s} {'build s':>8s}"
    )
    print(header)
    for label, options in cases:
        for height_d in (0.0, 0.65):
            r = time_case(height_d, options, args.repeats)
            print(
                f"{label:32s} {height_d:5.2f} {r['wall_s']:13.3f} {r['cpu_s']:12.3f} "
                f"{r['advance_s']:13.3f} {r['rtf']:6.1f}x {r['build_s']:8.2f}",
                flush=True,
            )
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
