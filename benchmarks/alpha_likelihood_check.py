"""How far the travel-distance fit's likelihood is from its maximum, configuration by configuration.

For each configuration of each run given: the fit of `undulate.metrics.travel_distance_fit` (α,
its 60 % interval, its log L), and, at the fitted α, the largest log L that a search over every
location finds: D0 at every data point and at 201 grid points of the sample's range, the scale
optimized for each by `scipy.optimize.minimize_scalar` within the fit's bounds. Where the second
is far above the first, the likelihood has no interior maximum (a spike of equal distances; the
scale shrinks onto it until its bound) and α is where the fit's search stopped (docs/metrics.md).

    .venv/bin/python benchmarks/alpha_likelihood_check.py RUN_DIR [RUN_DIR ...] [--configs 5 7]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
from scipy import optimize

import undulate
from undulate.metrics import MetricUndefined, travel_distance_fit
from undulate.metrics import _fit_kernel as kernel


def best_over_locations(d_lambda: np.ndarray, log_alpha: float) -> tuple[float, float, float]:
    """(max log L, D0 as a fraction of the range, log s) at fixed α, over every location."""
    lower, width = float(d_lambda.min()), float(np.ptp(d_lambda))
    y = (d_lambda - lower) / width
    scratch = np.empty(y.size)
    best = (-math.inf, math.nan, math.nan)
    for u in np.unique(np.concatenate([y, np.linspace(0.0, 1.0, 201)])):
        theta = math.asin(min(1.0, max(-1.0, 2.0 * float(u) - 1.0)))
        found = optimize.minimize_scalar(
            lambda log_s, t=theta: kernel.negative_log_likelihood(
                y, t, log_s, log_alpha, scratch, kernel.SPECIAL
            ),
            bounds=kernel.LOG_SIGMA_BOUNDS,
            method="bounded",
            options={"xatol": 1e-6},
        )
        if -found.fun > best[0]:
            best = (-float(found.fun), float(u), float(found.x))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--configs", nargs="*", type=int, help="configuration indices (all)")
    args = parser.parse_args()
    for run_dir in args.runs:
        trials = undulate.load(run_dir).per_trial
        for index, rows in trials.groupby("config_index"):
            if args.configs and index not in args.configs:
                continue
            d = rows["D_lambda"].to_numpy(dtype=float)
            d = d[np.isfinite(d)]
            try:
                fit = travel_distance_fit(d)
            except MetricUndefined as why:
                print(f"{run_dir} config {index}: {why}")
                continue
            repeated = int(np.unique(d, return_counts=True)[1].max())
            log_l, where, log_s = best_over_locations(d, math.log(fit.alpha))
            print(
                f"{run_dir} config {index}: n = {d.size}, the most repeated distance x{repeated}; "
                f"α = {fit.alpha:.3f} [{fit.alpha_low:.3f}, {fit.alpha_high:.3f}], "
                f"log L {fit.log_likelihood:.1f}; over every location at that α: log L "
                f"{log_l:.1f} (D0 at {where:.4f} of the range, log s {log_s:.2f})"
            )


if __name__ == "__main__":
    main()
