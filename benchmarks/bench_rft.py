"""Speed and accuracy of the RFT backend's integration: 1000 trials x 10 periods of rft_golden.

For each Gamma/Delta of the golden scenario (or those given), prints the median wall and CPU
time of integrating every trial (positions on the grid, then interpolated to the recording
times), trial-steps per second, and the error against a fine-step reference (the same engine
with 8x the steps): the maximum over trials and grid times, and the 99th percentile of the
per-trial maxima, in wavelengths. The target: under 0.15 s, within 1e-6 lambda.

    .venv/bin/python benchmarks/bench_rft.py                      # every sweep point
    .venv/bin/python benchmarks/bench_rft.py --ratios 0.875 1.0   # some of them
    .venv/bin/python benchmarks/bench_rft.py --engine numpy       # without the compiled kernel
    .venv/bin/python benchmarks/bench_rft.py --baseline           # plus a plain numpy RK4
    .venv/bin/python benchmarks/bench_rft.py --end-to-end         # the whole pipeline, one core
    .venv/bin/python benchmarks/bench_rft.py --end-to-end --profile   # and where its time goes

--end-to-end times `undulate run scenarios/rft_golden.yaml --backend rft --workers 1` (through
`undulate.api.run`, into a temporary directory, and as typed, in a fresh process) against the
integration alone, wall time and
CPU time (this process and its worker), and then each stage of the pipeline in this process, on
the same trials: integration, recording (the backend's `run_trials`: integration, the channels
the scenario asks for, termination), and what the worker does next, encoding the HDF5 shards
(compressed only when `compression_pays`) and the per-trial metric rows (`trial_rows` on the
records as stored), then what the command's own process does, the per-configuration rows
(`tables_from_trial_rows`), each as CPU ms per trial and as a multiple of the integration.
The target: end to end within 10 s on one core. --profile adds cProfile's top functions of the
stages after integration.

The machine may be shared: medians of --repeats runs, and CPU time beside wall time.
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import math
import pstats
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from undulate.backends.rft import RFTBackend, integrate
from undulate.backends.rft.model import velocity_closed_form
from undulate.scenario import configurations, initial_conditions, load_scenario, trial_specs

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "rft_golden.yaml"


def starts(config, n_trials):
    """(x0 [m], wave phase [rad]) of the scenario's first n trials."""
    ics = [initial_conditions(config, trial.rng()) for trial in trial_specs(config, n_trials)]
    return np.array([ic.com_x_m for ic in ics]), -np.array([ic.phase_rad for ic in ics])


def _cpu_s():
    """CPU time of this process and of its finished child processes (the run's worker) [s]."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def timed(function, repeats):
    """(median wall s, median CPU s of this process and its workers, last result)."""
    walls, cpus, result = [], [], None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), _cpu_s()
        result = function()
        walls.append(time.perf_counter() - wall)
        cpus.append(_cpu_s() - cpu)
    return statistics.median(walls), statistics.median(cpus), result


def rk4_baseline(model, x0, phase, step, n_steps):
    """A plain vectorized RK4 on the closed form, for comparison: positions on its grid."""
    c = model.coefficients
    x = x0.copy()
    out = [x]
    for k in range(n_steps):
        t = k * step
        k1 = velocity_closed_form(c, x, t, phase)
        k2 = velocity_closed_form(c, x + 0.5 * step * k1, t + 0.5 * step, phase)
        k3 = velocity_closed_form(c, x + 0.5 * step * k2, t + 0.5 * step, phase)
        k4 = velocity_closed_form(c, x + step * k3, t + step, phase)
        x = x + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


def end_to_end(n_trials: int, repeats: int, profile: bool) -> None:
    """Print the pipeline's wall and CPU time against the integration's, then each stage's."""
    import tempfile

    from undulate import api
    from undulate.metrics import tables_from_trial_rows, trial_rows
    from undulate.store.format import as_read_back, compression_pays, encode_trajectories

    scenario = load_scenario(SCENARIO, [f"trials.count={n_trials}"])
    configs = configurations(scenario)
    shard = RFTBackend.preferred_shard_size or n_trials

    def pipeline() -> None:
        with tempfile.TemporaryDirectory() as out:
            api.run(scenario, "rft", workers=1, out=Path(out) / "run", progress=False)

    def typed() -> None:  # a fresh process: its imports and the CLI's start-up included
        with tempfile.TemporaryDirectory() as out:
            command = [
                str(Path(sys.executable).with_name("undulate")),
                *("run", str(SCENARIO), "--backend", "rft", "--trials", str(n_trials)),
                *("--workers", "1", "--no-progress", "--out", str(Path(out) / "run")),
            ]
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)

    def integration() -> None:
        for config in configs:
            backend = RFTBackend.for_configuration(config)
            x0, phase = starts(config, n_trials)
            backend.integrate(config, backend.model(config), x0, phase)

    def shards(config):
        specs = trial_specs(config)
        return [specs[i : i + shard] for i in range(0, len(specs), shard)]

    records = {}
    recording_s = {}

    def recording() -> None:
        for config in configs:
            backend = RFTBackend.for_configuration(config)
            records[config.index] = []
            for part in shards(config):
                start = time.process_time()
                records[config.index].extend(backend.run_trials(config, part))
                recording_s[(config.index, part[0].trial_index)] = time.process_time() - start

    encoded = {}

    def encoding() -> None:
        for index, trials in records.items():
            encoded[index] = []
            for i in range(0, len(trials), shard):
                part = trials[i : i + shard]
                compute_s = recording_s[(index, part[0].attrs["trial_index"])]
                compress = compression_pays(part, compute_s)
                encoded[index].append(encode_trajectories(part, compress=compress))

    rows = {}

    def summarizing() -> None:
        for index, trials in records.items():
            rows[index] = [
                trial_rows(configs[index], as_read_back(trials[i : i + shard]))
                for i in range(0, len(trials), shard)
            ]

    def tables() -> None:
        tables_from_trial_rows((c, rows[c.index]) for c in configs)

    integration()  # load numba's cached machine code before timing
    total = n_trials * len(configs)
    print(f"end to end: rft_golden, {len(configs)} points x {n_trials} trials = {total} trials")
    wall_e2e, cpu_e2e, _ = timed(pipeline, repeats)
    wall_typed, cpu_typed, _ = timed(typed, repeats)
    wall_int, cpu_int, _ = timed(integration, repeats)
    print(f"  channels recorded: {', '.join(scenario.recording.channels)}")
    print(
        f"  undulate run --workers 1: {wall_e2e:7.2f} s wall, {cpu_e2e:.2f} s CPU (this process "
        f"and its worker), median of {repeats}"
    )
    print(
        f"  the command as typed:     {wall_typed:7.2f} s wall, {cpu_typed:.2f} s CPU (a fresh "
        "process: imports and start-up included)"
    )
    print(f"  integration alone:        {wall_int:7.2f} s wall, {cpu_int:.2f} s CPU")
    print(
        f"  end to end / integration: {wall_e2e / wall_int:7.1f} wall, {cpu_e2e / cpu_int:.1f} CPU"
    )
    print("  stages, in this process (wall s; CPU s, which a busy machine inflates less):")
    stages = (
        ("integration", integration),
        ("recording (run_trials)", recording),
        ("encoding the shards", encoding),
        ("per-trial metric rows", summarizing),
        ("configuration rows", tables),
    )
    for name, stage in stages:
        wall, cpu, _ = timed(stage, 1)
        print(
            f"    {name:<24} {wall:7.2f} s wall {cpu:7.2f} s CPU "
            f"{1e3 * cpu / total:7.3f} ms/trial CPU {cpu / cpu_int:6.1f} x integration",
            flush=True,
        )
    if profile:
        profiler = cProfile.Profile()
        profiler.enable()
        for _, stage in stages[1:]:
            stage()
        profiler.disable()
        print("  cProfile of the stages after integration (top 25 by own time):")
        pstats.Stats(profiler).sort_stats("tottime").print_stats(25)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=1000, help="trials per configuration")
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per measurement")
    parser.add_argument(
        "--ratios", type=float, nargs="*", help="Gamma/Delta values (default: sweep)"
    )
    parser.add_argument("--engine", choices=["numba", "numpy"], default="numba")
    parser.add_argument("--fine", type=int, default=8, help="reference step refinement factor")
    parser.add_argument("--baseline", action="store_true", help="also time plain RK4, 100 steps/T")
    parser.add_argument(
        "--end-to-end", action="store_true", help="time the whole pipeline against the integration"
    )
    parser.add_argument(
        "--profile", action="store_true", help="with --end-to-end: cProfile the stages"
    )
    args = parser.parse_args()
    if args.end_to_end:
        end_to_end(args.trials, args.repeats, args.profile)
        return

    scenario = load_scenario(
        SCENARIO, [f"trials.count={args.trials}", f"backends.rft.engine={args.engine}"]
    )
    configs = configurations(scenario)
    if args.ratios:
        configs = [c for c in configs if c.values["terrain.gamma_over_delta"] in args.ratios]
    steps_per_period = scenario.backends["rft"]["steps_per_period"]
    print(
        f"rft_golden: {args.trials} trials x {scenario.gait.cycles:g} periods, "
        f"engine {args.engine}, at least {steps_per_period} steps/period, reference x{args.fine}, "
        f"median of {args.repeats} runs"
    )
    if args.engine == "numba":
        config = configs[0]
        backend = RFTBackend.for_configuration(config)
        wall = time.perf_counter()
        x0, phase = starts(config, 2)
        backend.integrate(config, backend.model(config), x0, phase)
        print(f"first call (numba import, cached compile): {time.perf_counter() - wall:.2f} s")
    header = (
        f"{'Gamma/Delta':>11} {'steps/T':>7} {'wall s':>8} {'cpu s':>8} {'+interp s':>9} "
        f"{'trial-steps/s':>14} {'max err/lam':>12} {'p99 err/lam':>12}"
    )
    if args.baseline:
        header += f" {'rk4 wall s':>10} {'rk4 max err':>11}"
    print(header)
    for config in configs:
        backend = RFTBackend.for_configuration(config)
        model = backend.model(config)
        x0, phase = starts(config, args.trials)
        duration = config.scenario.gait.duration_s
        rate = config.scenario.recording.rate_Hz
        step, n_steps = integrate.steps_for(duration, config.period_s, steps_per_period, rate)
        t_rec = np.arange(int(math.floor(duration * rate + 1e-9)) + 1) / rate

        run = functools.partial(backend.integrate, config, model, x0, phase)
        wall, cpu, grid = timed(run, args.repeats)
        wall_all, _, _ = timed(
            lambda run=run, t=t_rec: integrate.hermite_quintic(run(), t), args.repeats
        )
        fine_config = config.scenario.model_copy(deep=True)
        fine_config.backends["rft"]["steps_per_period"] = steps_per_period * args.fine
        fine_backend = RFTBackend(RFTBackend.options_from(fine_config.backends["rft"]))
        fine_grid = fine_backend.integrate(config, model, x0, phase)
        reference = integrate.hermite_quintic(fine_grid, grid.t_s)  # interpolation error ~1e-12
        per_trial = np.max(np.abs(grid.x_m - reference), axis=0) / config.wavelength_m
        line = (
            f"{config.values['terrain.gamma_over_delta']:>11g} "
            f"{n_steps / config.scenario.gait.cycles:>7g} {wall:>8.3f} {cpu:>8.3f} "
            f"{wall_all:>9.3f} {args.trials * n_steps / wall:>14.3g} "
            f"{per_trial.max():>12.2e} {np.percentile(per_trial, 99):>12.2e}"
        )
        if args.baseline:
            rk4_steps = int(round(scenario.gait.cycles * 100))
            baseline = functools.partial(
                rk4_baseline, model, x0, phase, duration / rk4_steps, rk4_steps
            )
            rk4_wall, _, rk4 = timed(baseline, 1)
            fine_t = np.linspace(0.0, duration, rk4_steps + 1)
            fine_at = integrate.hermite_quintic(fine_grid, fine_t)
            rk4_error = np.max(np.abs(rk4 - fine_at)) / config.wavelength_m
            line += f" {rk4_wall:>10.3f} {rk4_error:>11.2e}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
