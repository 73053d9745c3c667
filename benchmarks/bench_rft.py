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

The machine may be shared: medians of --repeats runs, and CPU time beside wall time.
"""

from __future__ import annotations

import argparse
import functools
import math
import statistics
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


def timed(function, repeats):
    """(median wall s, median CPU s, last result)."""
    walls, cpus, result = [], [], None
    for _ in range(repeats):
        wall, cpu = time.perf_counter(), time.process_time()
        result = function()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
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
    args = parser.parse_args()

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
