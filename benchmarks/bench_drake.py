"""Speed of the Drake backend: seconds per 20 s trial, real-time factor, project against bare Drake.

    python benchmarks/bench_drake.py [--repeats 5] [--variants]   # project cases, then bare
    python benchmarks/bench_drake.py --only-bare --repeats 3      # project/bare table + profile
    python benchmarks/bench_drake.py --costs --repeats 1          # contact-cost study (bare)

For the golden scenario at h = 0 and h = 0.65 d, hydroelastic (the default) and point contact at
the default step (1.5 ms), each trial runs its full 20 s (termination by time limit only, so every
trial simulates the same time). Prints medians over `--repeats` trials (different initial
phases), wall and CPU time per trial, the real-time factor (20 s / median wall time), the time
spent inside Drake's `Simulator.AdvanceTo` and the scene build (once per configuration), and the
machine's load average before and after, because the machine may be shared. `--variants` adds
the settings docs/physics/drake.md compares: the paper's 10 ms step (four to five times faster,
not converged), 5 ms and 20 ms steps, mesh resolution, hydroelastic floor and walls, contact
approximation.

The project/bare table climbs from a bare pydrake diagram of the same scene
(benchmarks/drake_bare.py: same robot, servos, step, contact, boulders and start; a C++ `Sine`
command, no loggers, one `AdvanceTo` per cycle) to the project's trial one change at a time
(LADDER), in interleaved rounds, with CPU seconds per 20 s trial (the machine is shared, so CPU
time is the fairer clock), ratios to the bare diagram within each round and real-time factors,
and prints the project/bare ratio; then a cProfile of one project trial. `--costs` times each
contact choice on the bare diagram.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from undulate.backends.drake import DrakeBackend, DrakeOptions
from undulate.scenario import configurations, load_scenario, trial_specs

sys.path.insert(0, str(Path(__file__).resolve().parent))  # drake_bare, beside this file

SCENARIO = "scenarios/aa_golden.yaml"
#: Simulated time of every timed trial [s].
TRIAL_S = 20.0

#: The default step, in the case names [ms].
_STEP_MS = f"{DrakeOptions().time_step_s * 1e3:g} ms"
CASES: list[tuple[str, dict[str, Any]]] = [
    (f"hydroelastic (default, {_STEP_MS})", {}),
    (f"point contact ({_STEP_MS})", {"contact_model": "point"}),
]

VARIANTS: list[tuple[str, dict[str, Any]]] = [
    ("hydro, 2 ms step (the default until 1.5 ms)", {"time_step_s": 0.002}),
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

    config = golden_config(height_d)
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


def golden_config(height_d: float) -> Any:
    overrides = [
        f"sweep.axes=[{{parameter: terrain.perturbing_top_height_d, values: [{height_d}]}}]",
        "termination=[{kind: time_limit}]",
    ]
    return configurations(load_scenario(SCENARIO, overrides))[0]


def time_bare(
    height_d: float, options: dict[str, Any], repeats: int, **variant: Any
) -> dict[str, float]:
    """Medians over `repeats` 20 s trials of the bare pydrake diagram (benchmarks/drake_bare.py)."""
    from drake_bare import build_bare, run_bare, start_pose_m

    config = golden_config(height_d)
    layout = config.layout()
    drake_options = DrakeOptions(**options)
    scene = build_bare(config, layout, drake_options, **variant)
    pose = start_pose_m(config, layout, drake_options)
    wall, cpu = [], []
    for _ in range(repeats):
        cpu_start = time.process_time()
        wall.append(run_bare(scene, pose, TRIAL_S))
        cpu.append(time.process_time() - cpu_start)
    return {"wall_s": statistics.median(wall), "cpu_s": statistics.median(cpu)}


#: The steps from the bare diagram to the project's trial, one change at a time (h = 0):
#: (label, build_bare keywords, or None for the project's own trial).
LADDER: list[tuple[str, dict[str, Any] | None]] = [
    ("bare: C++ Sine, one AdvanceTo per cycle", {}),
    ("+ the same gait through the spline source", {"command": "sine_spline"}),
    ("+ the project's start ramp (its physics)", {"command": "spline"}),
    ("+ the two per-step loggers", {"command": "spline", "loggers": True}),
    ("the project's trial", None),
]


def project_trial_cpu_s(backend: DrakeBackend, config: Any, trial: Any) -> float:
    """CPU seconds of one project trial (its scene already built)."""
    cpu_start = time.process_time()
    backend.run_trial(config, trial)
    return time.process_time() - cpu_start


def compare_with_bare(repeats: int, contacts: tuple[str, ...]) -> None:
    """The project's trial against the bare diagram of the same scene, in interleaved rounds.

    Each round times every rung of LADDER once, so a slow spell of the shared machine hits a
    whole round; the ratios are taken within each round and their median is printed. Every
    rung runs the project's trial 0 (the same gait phase and start), so the project's trial and
    the last two rungs simulate the same physics, and the rungs before them differ from it only
    by the start ramp.
    """
    from drake_bare import build_bare, run_bare, start_pose_m

    config = golden_config(0.0)
    layout = config.layout()
    for contact in contacts:
        options = DrakeOptions(contact_model=contact)
        backend = DrakeBackend(options)
        backend.scene(config, layout)
        trial = trial_specs(config, 1)[0]
        pose = start_pose_m(config, layout, options)
        bare = {
            label: build_bare(config, layout, options, **variant)
            for label, variant in LADDER
            if variant is not None
        }
        cpu: dict[str, list[float]] = {label: [] for label, _ in LADDER}
        for _ in range(repeats):
            for label, variant in LADDER:
                if variant is None:
                    cpu[label].append(project_trial_cpu_s(backend, config, trial))
                else:
                    cpu_start = time.process_time()
                    run_bare(bare[label], pose, TRIAL_S)
                    cpu[label].append(time.process_time() - cpu_start)
        bare_s, project_s = cpu[LADDER[0][0]], cpu[LADDER[-1][0]]
        print(
            f"\n{contact} contact, h = 0, {TRIAL_S:.0f} s trials, {repeats} interleaved rounds "
            f"(load average now {os.getloadavg()[0]:.1f})"
        )
        print(f"{'diagram':44s} {'cpu s':>7s} {'x bare':>7s} {'RTF':>6s}   per round")
        for label, _ in LADDER:
            ratios = [c / b for c, b in zip(cpu[label], bare_s, strict=True)]
            median_s = statistics.median(cpu[label])
            print(
                f"{label:44s} {median_s:7.2f} {statistics.median(ratios):7.3f} "
                f"{TRIAL_S / median_s:5.1f}x   " + " ".join(f"{c:.2f}" for c in cpu[label]),
                flush=True,
            )
        ratios = sorted(p / b for p, b in zip(project_s, bare_s, strict=True))
        print(
            f"project / bare ({contact}): {statistics.median(ratios):.3f} "
            f"(median of {repeats} rounds; range {ratios[0]:.3f} to {ratios[-1]:.3f}; "
            "target <= 1.2)",
            flush=True,
        )


#: Bare-diagram variants of the contact-cost study: (label, option overrides, build_bare keywords).
COST_VARIANTS: list[tuple[str, dict[str, Any], dict[str, Any]]] = [
    ("no collision geometry", {}, {"collision": False}),
    ("point contact, slab floor", {"contact_model": "point"}, {}),
    ("point contact, HalfSpace floor", {"contact_model": "point"}, {"floor": "halfspace"}),
    ("point, corner spheres", {"contact_model": "point"}, {"module_shape": "corner_spheres"}),
    ("hydro boulders (default)", {}, {}),
    ("hydro boulders, HalfSpace floor", {}, {"floor": "halfspace"}),
    ("hydro, compliant boulders", {"compliant_side": "boulders"}, {}),
    ("hydro, boulder mesh 5 mm", {"boulder_resolution_hint_m": 0.005}, {}),
    ("hydro, boulder mesh 20 mm", {"boulder_resolution_hint_m": 0.02}, {}),
    ("hydro everywhere (rigid floor/walls)", {}, {"pressure_pairs": "all"}),
]


def contact_costs(repeats: int) -> None:
    """CPU seconds per 20 s trial of the bare diagram for each contact choice, h = 0 and 0.65."""
    print(
        f"\ncontact cost, bare diagram, default step ({TRIAL_S:.0f} s trials, medians of {repeats})"
    )
    print(f"{'variant':38s} {'h/d':>5s} {'cpu s':>7s} {'ms/step':>8s} {'RTF':>7s}")
    step_s = DrakeOptions().time_step_s
    for label, options, variant in COST_VARIANTS:
        for height_d in (0.0, 0.65):
            try:
                r = time_bare(height_d, options, repeats, **variant)
            except RuntimeError as error:
                print(f"{label:38s} {height_d:5.2f} failed: {str(error)[:80]}", flush=True)
                continue
            per_step_ms = 1e3 * r["cpu_s"] * step_s / TRIAL_S
            print(
                f"{label:38s} {height_d:5.2f} {r['cpu_s']:7.2f} {per_step_ms:8.3f} "
                f"{TRIAL_S / r['cpu_s']:6.1f}x",
                flush=True,
            )


def profile_trial() -> None:
    """cProfile of one project trial at the default (h = 0): Drake against the Python around it."""
    import cProfile
    import pstats

    config = golden_config(0.0)
    backend = DrakeBackend(DrakeOptions())
    backend.scene(config, config.layout())
    trial = trial_specs(config, 1)[0]
    profiler = cProfile.Profile()
    profiler.enable()
    backend.run_trial(config, trial)
    profiler.disable()
    print("\ncProfile of one project trial (h = 0, default options), by own time:")
    pstats.Stats(profiler).sort_stats("tottime").print_stats(12)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="trials per case (median)")
    parser.add_argument("--variants", action="store_true", help="also time the contact variants")
    parser.add_argument(
        "--only-bare", action="store_true", help="only the project/bare comparison and profile"
    )
    parser.add_argument("--costs", action="store_true", help="the bare diagram's contact costs")
    parser.add_argument(
        "--contact",
        choices=("hydroelastic", "point"),
        action="append",
        help="contact model(s) of the project/bare comparison (default: both)",
    )
    args = parser.parse_args()
    if args.only_bare or args.costs:
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        if args.only_bare:
            compare_with_bare(args.repeats, tuple(args.contact or ("hydroelastic", "point")))
            profile_trial()
        if args.costs:
            contact_costs(args.repeats)
        print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return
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
    compare_with_bare(args.repeats, tuple(args.contact or ("hydroelastic", "point")))
    print(f"load average after:  {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
