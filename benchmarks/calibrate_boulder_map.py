"""Fit the RFT backend's calibrated boulder-to-drag map from finished golden sweeps.

    python benchmarks/calibrate_boulder_map.py --drake RUN... --rft RUN... [--mujoco RUN...]

The calibrated map (docs/physics/rft.md, "From boulders to drag") is Gamma/Delta = k h/d. k is
chosen so that RFT's P(termination) = 1/2 crossing in Gamma/Delta lands on Drake's crossing in
h/d: k = (Gamma/Delta)_1/2 / (h/d)_1/2. MuJoCo's crossing in h/d is the independent check.

Inputs are run directories, read through `undulate.load` (their per_config tables); each option
takes one or more, and points of equal swept value are pooled:

- ``--drake``, ``--mujoco``: golden boulder sweeps (terrain aubry_andre, one sweep axis
  terrain.perturbing_top_height_d) on those backends;
- ``--rft``: an RFT sweep whose Gamma/Delta does not depend on the calibration being fitted:
  the boulder scenario under ``backends.rft.boulder_map=height_ratio`` (Gamma/Delta = h/s, the
  protocol the calibrated map is used in), or a drag_landscape sweep. Gamma/Delta is taken from
  the backend's own model of each configuration.

Per point, P = n_terminated / (n_trials - n_failed), binomial standard error sqrt(P(1-P)/n).
The crossing: the points' P made non-decreasing by weighted isotonic regression (pool adjacent
violators, weights n), then linear interpolation at P = 1/2. Its standard error has three terms
in quadrature:

- bootstrap: each point's count redrawn from Binomial(n, P), the crossing recomputed;
- shape: the difference from the crossing of a binomial maximum-likelihood logistic fit (the
  interpolation assumes the curve straight between two points; the logistic, a shape);
- resolution: when the bracket has P = 0 at one end and 1 at the other (the transition falls
  between two points, as in RFT's boulder protocol, where only the gait phase is random), the
  bracket's width / sqrt(12) (the crossing uniform in it).

k's standard error: the bootstrap of the ratio of the two crossings' replicates, and the shape
and resolution terms in relative quadrature.

Writes undulate/backends/rft/boulder_map.json (or --out): k, its SE, each run's identity (path,
backend, scenario key and sha256, seed, git commit, command), the points with n, and each fit.
``--coverage`` prints how often the stated SE covers a known crossing on synthetic sweeps.
``--partial`` counts outcomes from the runs' manifests (`RunResults.outcomes`) instead of the
per_config tables, for sweeps still running. Bad input: one line naming it, exit 2, nothing
written.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import os
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "undulate" / "backends" / "rft" / "boulder_map.json"
HEIGHT_AXIS = "terrain.perturbing_top_height_d"
#: Bootstrap replicates per crossing; the SE's own relative error is about 1/sqrt(2 n) = 1.6 %.
DEFAULT_BOOTSTRAP = 2000
#: The run.json fields that identify a run.
IDENTITY_FIELDS = ("created", "scenario_name", "scenario_key", "scenario_sha256", "seed", "git")


class CalibrationError(Exception):
    """Bad input: the message is one line naming what is wrong and where."""


@dataclasses.dataclass(frozen=True)
class TerminationCurve:
    """P(termination) against one swept quantity.

    Attributes:
        x: (M,) the swept quantity, increasing (h/d, or Gamma/Delta for RFT).
        n: (M,) trials that did not fail.
        n_terminated: (M,) of them, trials whose outcome is terminated.
    """

    x: np.ndarray
    n: np.ndarray
    n_terminated: np.ndarray

    @property
    def probability(self) -> np.ndarray:
        """(M,) P(termination) per point."""
        return self.n_terminated / self.n

    @property
    def standard_error(self) -> np.ndarray:
        """(M,) binomial standard error of P per point."""
        p = self.probability
        return np.sqrt(p * (1.0 - p) / self.n)


@dataclasses.dataclass(frozen=True)
class Crossing:
    """Where P(termination) crosses 1/2, with its error.

    Attributes:
        x: the crossing (isotonic fit, linear interpolation).
        logistic_x: the binomial maximum-likelihood logistic fit's crossing, the shape check.
        bootstrap_se: standard deviation of the bootstrap replicates of `x`.
        shape_se: |x - logistic_x|: how much the crossing depends on the curve's assumed shape.
        resolution_se: bracket width / sqrt(12) if the bracket goes from P = 0 to P = 1, else 0.
        replicates: (B,) the bootstrap crossings (NaN where a replicate has none).
    """

    x: float
    logistic_x: float
    bootstrap_se: float
    shape_se: float
    resolution_se: float
    replicates: np.ndarray

    @property
    def systematic_se(self) -> float:
        """The shape and resolution terms in quadrature (what a bootstrap cannot see)."""
        return math.hypot(self.shape_se, self.resolution_se)

    @property
    def se(self) -> float:
        """The crossing's standard error: bootstrap, shape and resolution in quadrature."""
        return math.hypot(self.bootstrap_se, self.systematic_se)


def isotonic(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The weighted least-squares non-decreasing fit to `values` (pool adjacent violators)."""
    blocks: list[list[float]] = []  # [mean, weight, count]
    for value, weight in zip(values.tolist(), weights.tolist(), strict=True):
        blocks.append([value, weight, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            mean2, w2, c2 = blocks.pop()
            mean1, w1, c1 = blocks.pop()
            blocks.append([(mean1 * w1 + mean2 * w2) / (w1 + w2), w1 + w2, c1 + c2])
    return np.concatenate([np.full(int(count), mean) for mean, _, count in blocks])


def half_crossing(x: np.ndarray, probability: np.ndarray, n: np.ndarray) -> tuple[float, float]:
    """(crossing, bracket width) of the isotonic curve at P = 1/2; NaN if it does not cross.

    The bracket is the last point below 1/2 and the first above; points exactly at 1/2 between
    them give their mean x (the width is then 0).
    """
    fitted = isotonic(probability, n.astype(float))
    below = np.flatnonzero(fitted < 0.5)
    above = np.flatnonzero(fitted > 0.5)
    if below.size == 0 or above.size == 0:
        return math.nan, math.nan
    lo, hi = int(below[-1]), int(above[0])
    if hi == lo + 1:
        p_lo, p_hi = fitted[lo], fitted[hi]
        return float(x[lo] + (0.5 - p_lo) * (x[hi] - x[lo]) / (p_hi - p_lo)), float(x[hi] - x[lo])
    return float(np.mean(x[lo + 1 : hi])), 0.0


def logistic_crossing(curve: TerminationCurve, start: float) -> float:
    """x0 of the binomial maximum-likelihood fit P = 1 / (1 + exp(-(x - x0) / w)).

    w is bounded below by 1e-4 of the sweep's span, so a step (no point with 0 < P < 1) gives
    x0 between the two points that bracket it.
    """
    from scipy.optimize import minimize
    from scipy.special import log_expit

    x, n, k = curve.x, curve.n.astype(float), curve.n_terminated.astype(float)
    span = float(x[-1] - x[0])

    def negative_log_likelihood(params: np.ndarray) -> float:
        z = (x - params[0]) / math.exp(params[1])
        return float(-np.sum(k * log_expit(z) + (n - k) * log_expit(-z)))

    bounds = [(float(x[0]), float(x[-1])), (math.log(span * 1e-4), math.log(span * 10.0))]
    found = minimize(
        negative_log_likelihood, [start, math.log(span / 10.0)], method="L-BFGS-B", bounds=bounds
    )
    return float(found.x[0])


def crossing(curve: TerminationCurve, n_bootstrap: int, rng: np.random.Generator) -> Crossing:
    """The P = 1/2 crossing of a curve with its bootstrap and resolution errors."""
    x_half, width = half_crossing(curve.x, curve.probability, curve.n)
    if not math.isfinite(x_half):
        p = curve.probability
        raise CalibrationError(
            f"P(termination) does not cross 1/2 between x = {curve.x[0]:g} (P = {p[0]:.2f}) and "
            f"x = {curve.x[-1]:g} (P = {p[-1]:.2f}); extend the sweep"
        )
    fitted = isotonic(curve.probability, curve.n.astype(float))
    lo = int(np.flatnonzero(fitted < 0.5)[-1])
    unresolved = width > 0 and fitted[lo] == 0.0 and fitted[lo + 1] == 1.0
    resolution = width / math.sqrt(12.0) if unresolved else 0.0
    draws = rng.binomial(curve.n[None, :], curve.probability[None, :], (n_bootstrap, curve.x.size))
    replicates = np.array(
        [half_crossing(curve.x, draw / curve.n, curve.n)[0] for draw in draws], dtype=float
    )
    finite = replicates[np.isfinite(replicates)]
    spread = float(np.std(finite, ddof=1)) if finite.size > 1 else math.nan
    logistic_x = logistic_crossing(curve, x_half)
    return Crossing(x_half, logistic_x, spread, abs(x_half - logistic_x), resolution, replicates)


# -- reading run directories ---------------------------------------------------------------


def load_results(path: Path, backend: str):  # type: ignore[no-untyped-def]
    """The run directory's RunResults, refused in one line unless it is a `backend` run."""
    import undulate
    from undulate.scenario import ScenarioError

    if not (path / "run.json").is_file():
        raise CalibrationError(f"{path}: not a run directory (no run.json)")
    try:
        results = undulate.load(path)
    except (ScenarioError, OSError, ValueError) as error:
        raise CalibrationError(f"{path}: cannot be read ({error})") from None
    if results.backend != backend:
        raise CalibrationError(f"{path}: a {results.backend} run, expected a {backend} run")
    return results


def outcome_counts(results: Any, partial: bool) -> dict[int, tuple[int, int]]:
    """{config_index: (trials that did not fail, terminated)} from per_config or the manifest."""
    if partial:
        counts: dict[int, tuple[int, int]] = {}
        for index, group in results.outcomes.groupby("config_index"):
            valid = group[group["outcome"] != "failed"]
            counts[int(index)] = (len(valid), int((valid["outcome"] == "terminated").sum()))
        return counts
    if results.n_missing:
        raise CalibrationError(
            f"{results.run_dir}: {results.n_missing} of {results.n_planned} trials are not "
            "stored yet; wait for the run, or pass --partial"
        )
    table = results.per_config
    return {
        int(row.config_index): (int(row.n_trials - row.n_failed), int(row.n_terminated))
        for row in table.itertuples()
    }


def boulder_heights(results: Any) -> dict[int, float]:
    """{config_index: h/d} of a golden boulder sweep; refused unless that is what it sweeps."""
    scenario = results.scenario
    if scenario.terrain.kind != "aubry_andre":
        raise CalibrationError(
            f"{results.run_dir}: terrain kind {scenario.terrain.kind!r}, expected aubry_andre"
        )
    axes = [axis.parameter for axis in scenario.sweep.axes] if scenario.sweep else []
    if axes != [HEIGHT_AXIS]:
        raise CalibrationError(
            f"{results.run_dir}: sweeps {axes}, expected the one axis {HEIGHT_AXIS}"
        )
    return {
        c.index: float(c.scenario.terrain.perturbing_top_height_d) for c in results.configurations
    }


def rft_gamma_over_delta(results: Any) -> dict[int, float]:
    """{config_index: Gamma/Delta} of an RFT run, from the backend's model of each point."""
    from undulate.backends.rft import RFTBackend

    values = {}
    for config in results.configurations:
        backend = RFTBackend.for_configuration(config)
        if config.scenario.terrain.kind == "aubry_andre" and (
            backend.options.boulder_map == "calibrated"
        ):
            raise CalibrationError(
                f"{results.run_dir}: an RFT boulder run on the calibrated map depends on the "
                "calibration itself; run it with backends.rft.boulder_map=height_ratio"
            )
        model = backend.model(config)
        if model.delta == 0:
            raise CalibrationError(f"{results.run_dir}: configuration {config.index} has Delta = 0")
        values[config.index] = model.gamma / model.delta
    return values


def termination_curve(
    runs: Sequence[tuple[Any, dict[int, float]]], partial: bool
) -> TerminationCurve:
    """P(termination) over the points of one or more runs, in increasing x.

    `runs`: (RunResults, {config_index: x}) pairs; points of equal x (to 1e-12) are pooled.
    Trial seeds depend on the run seed and the trial index only, so two runs with one seed
    repeat the same trials at a shared point: that is refused.
    """
    pooled: dict[float, list[int]] = {}
    seeds: dict[float, set[int]] = {}
    for results, x_of in runs:
        seed = int(results.info["seed"])
        for index, (n, terminated) in outcome_counts(results, partial).items():
            if n == 0:
                continue
            x = round(x_of[index], 12)
            if seed in seeds.setdefault(x, set()):
                raise CalibrationError(
                    f"{results.run_dir}: its trials at x = {x:g} repeat another run's (both "
                    f"seed {seed}); rerun one of them with another --seed"
                )
            seeds[x].add(seed)
            totals = pooled.setdefault(x, [0, 0])
            totals[0] += n
            totals[1] += terminated
    if len(pooled) < 2:
        names = ", ".join(str(results.run_dir) for results, _ in runs)
        raise CalibrationError(f"{names}: fewer than two points with trials")
    x = np.array(sorted(pooled))
    n = np.array([pooled[value][0] for value in x])
    terminated = np.array([pooled[value][1] for value in x])
    return TerminationCurve(x, n, terminated)


def identity(results: Any, partial: bool) -> dict[str, Any]:
    """What identifies a run: its path, backend, the run.json identity fields, its command."""
    info = results.info
    found = {key: info[key] for key in IDENTITY_FIELDS if key in info}
    return {
        "path": str(Path(results.run_dir).resolve()),
        "backend": results.backend,
        **found,
        "command": info.get("command"),
        "n_stored": results.n_stored,
        "n_planned": results.n_planned,
        "counted_from": "manifest outcomes (--partial)" if partial else "per_config",
    }


# -- the fit -------------------------------------------------------------------------------


def curve_record(curve: TerminationCurve, found: Crossing) -> dict[str, Any]:
    """A curve and its crossing as plain data."""
    return {
        "points": [
            {"x": float(x), "n": int(n), "n_terminated": int(k), "P": float(p), "P_se": float(se)}
            for x, n, k, p, se in zip(
                curve.x,
                curve.n,
                curve.n_terminated,
                curve.probability,
                curve.standard_error,
                strict=True,
            )
        ],
        "crossing": found.x,
        "crossing_se": found.se,
        "crossing_bootstrap_se": found.bootstrap_se,
        "crossing_shape_se": found.shape_se,
        "crossing_resolution_se": found.resolution_se,
        "logistic_crossing": found.logistic_x,
        "bootstrap_replicates_without_crossing": int(np.sum(~np.isfinite(found.replicates))),
        "bootstrap_replicates": int(found.replicates.size),
    }


def fit(
    drake: TerminationCurve,
    rft: TerminationCurve,
    mujoco: TerminationCurve | None,
    n_bootstrap: int = DEFAULT_BOOTSTRAP,
    seed: int = 0,
) -> dict[str, Any]:
    """k = RFT's Gamma/Delta crossing over Drake's h/d crossing, its SE, and MuJoCo's check."""
    rng = np.random.default_rng(seed)
    on_drake = crossing(drake, n_bootstrap, rng)
    on_rft = crossing(rft, n_bootstrap, rng)
    k = on_rft.x / on_drake.x
    ratios = on_rft.replicates / on_drake.replicates
    ratios = ratios[np.isfinite(ratios)]
    k_bootstrap_se = float(np.std(ratios, ddof=1))
    k_systematic_se = k * math.hypot(
        on_rft.systematic_se / on_rft.x, on_drake.systematic_se / on_drake.x
    )
    result: dict[str, Any] = {
        "gamma_over_delta_per_h_over_d": k,
        "gamma_over_delta_per_h_over_d_se": math.hypot(k_bootstrap_se, k_systematic_se),
        "gamma_over_delta_per_h_over_d_bootstrap_se": k_bootstrap_se,
        "gamma_over_delta_per_h_over_d_systematic_se": k_systematic_se,
        "drake": curve_record(drake, on_drake),
        "rft": curve_record(rft, on_rft),
        "bootstrap_replicates": n_bootstrap,
        "bootstrap_seed": seed,
    }
    if mujoco is not None:
        on_mujoco = crossing(mujoco, n_bootstrap, rng)
        difference = on_mujoco.x - on_drake.x
        difference_se = math.hypot(on_mujoco.se, on_drake.se)
        result["mujoco"] = curve_record(mujoco, on_mujoco)
        result["mujoco_check"] = {
            "predicted_h_over_d": on_drake.x,
            "measured_h_over_d": on_mujoco.x,
            "difference": difference,
            "difference_se": difference_se,
            "mismatch_in_se": difference / difference_se if difference_se > 0 else math.inf,
        }
    return result


def coverage(sweeps: int = 150, seed: int = 1) -> str:
    """How often the stated SE covers a known crossing, on synthetic logistic sweeps.

    Points 0.3 to 0.8 in 0.05 steps, the crossing uniform in [0.45, 0.65], 200 bootstrap
    replicates per sweep; one line per (width, n).
    """
    rng = np.random.default_rng(seed)
    x = np.round(np.arange(0.3, 0.801, 0.05), 10)
    lines = ["synthetic logistic sweeps: fraction whose crossing lies within 1 and 2 SE"]
    for width, n in ((0.06, 100), (0.03, 100), (0.02, 100), (0.02, 16), (0.01, 100), (0.005, 100)):
        z = []
        for _ in range(sweeps):
            centre = rng.uniform(0.45, 0.65)
            n_trials = np.full(x.size, n)
            counts = rng.binomial(n_trials, 1.0 / (1.0 + np.exp(-(x - centre) / width)))
            try:
                found = crossing(TerminationCurve(x, n_trials, counts), 200, rng)
            except CalibrationError:
                continue
            z.append(abs(found.x - centre) / found.se if found.se > 0 else math.inf)
        within = np.array(z)
        lines.append(
            f"  width {width:5.3f}, n = {n:3d}: {within.size} sweeps, within 1 SE "
            f"{np.mean(within < 1):.2f}, within 2 SE {np.mean(within < 2):.2f}"
        )
    return "\n".join(lines)


def write_atomically(path: Path, data: dict[str, Any]) -> None:
    """Write JSON next to `path`, then rename it over `path`."""
    text = json.dumps(data, indent=1, sort_keys=False) + "\n"
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.chmod(temporary, 0o644)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def base_height(runs: Sequence[Any]) -> float:
    """The boulder runs' common base-row height s/d; refused in one line if they differ."""
    heights = {
        float(run.scenario.terrain.base_top_height_d)
        for run in runs
        if run.scenario.terrain.kind == "aubry_andre"
    }
    if len(heights) != 1:
        raise CalibrationError(f"the boulder runs' base heights s/d differ: {sorted(heights)}")
    return heights.pop()


def calibration(args: argparse.Namespace) -> dict[str, Any]:
    """The fitted constants with their provenance."""
    drake_runs = [load_results(path, "drake") for path in args.drake]
    rft_runs = [load_results(path, "rft") for path in args.rft]
    mujoco_runs = [load_results(path, "mujoco") for path in args.mujoco or []]
    s_over_d = base_height([*drake_runs, *rft_runs, *mujoco_runs])
    drake = termination_curve([(r, boulder_heights(r)) for r in drake_runs], args.partial)
    rft = termination_curve([(r, rft_gamma_over_delta(r)) for r in rft_runs], args.partial)
    mujoco = (
        termination_curve([(r, boulder_heights(r)) for r in mujoco_runs], args.partial)
        if mujoco_runs
        else None
    )
    fitted = fit(drake, rft, mujoco, args.bootstrap, args.seed)
    return {
        "description": "RFT boulder map Gamma/Delta = k h/d (docs/physics/rft.md, section 5); "
        "written by benchmarks/calibrate_boulder_map.py",
        "note": args.note,
        "written": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "method": "P = n_terminated / (n_trials - n_failed) per point; crossing of P = 1/2 by "
        "linear interpolation of the weighted isotonic fit; SE in quadrature of a parametric "
        "bootstrap over trials, the difference from a binomial maximum-likelihood logistic "
        "fit's crossing (shape), and bracket width / sqrt(12) where the bracket goes from "
        "P = 0 to 1 (resolution); k = crossing_rft(Gamma/Delta) / crossing_drake(h/d), its "
        "SE the bootstrap of the replicates' ratio and the systematic terms in relative "
        "quadrature",
        "fitted_at_base_top_height_d": s_over_d,
        **fitted,
        "runs": {
            name: [identity(run, args.partial) for run in runs]
            for name, runs in (("drake", drake_runs), ("rft", rft_runs), ("mujoco", mujoco_runs))
            if runs
        },
    }


def summary(data: dict[str, Any]) -> str:
    """The figures, as printed."""
    lines = []
    for name, axis in (("drake", "h/d"), ("mujoco", "h/d"), ("rft", "Gamma/Delta")):
        if name not in data:
            continue
        record = data[name]
        lines.append(f"{name}: P(termination) against {axis}")
        for point in record["points"]:
            lines.append(
                f"  {point['x']:9.5f}  n = {point['n']:4d}  "
                f"P = {point['P']:.3f} ± {point['P_se']:.3f}"
            )
        lines.append(
            f"  crossing {record['crossing']:.4f} ± {record['crossing_se']:.4f} "
            f"(bootstrap {record['crossing_bootstrap_se']:.4f}, "
            f"shape {record['crossing_shape_se']:.4f}, "
            f"resolution {record['crossing_resolution_se']:.4f}); "
            f"logistic fit {record['logistic_crossing']:.4f}"
        )
        missed = record["bootstrap_replicates_without_crossing"]
        if missed > 0.01 * record["bootstrap_replicates"]:
            lines.append(
                f"  warning: {missed} of {record['bootstrap_replicates']} bootstrap replicates "
                "cross 1/2 outside the sweep, so its SE is too small: extend the sweep"
            )
    lines.append(
        f"k = Gamma/Delta per h/d = {data['gamma_over_delta_per_h_over_d']:.4f} ± "
        f"{data['gamma_over_delta_per_h_over_d_se']:.4f}"
    )
    if "mujoco_check" in data:
        check = data["mujoco_check"]
        lines.append(
            f"MuJoCo check: crossing {check['measured_h_over_d']:.4f} against the calibrated "
            f"{check['predicted_h_over_d']:.4f}: difference {check['difference']:+.4f} ± "
            f"{check['difference_se']:.4f} ({check['mismatch_in_se']:+.2f} SE)"
        )
    return "\n".join(lines)


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    doc = __doc__ or ""
    parser = argparse.ArgumentParser(description=doc.strip().splitlines()[0])
    runs = "run directories (points of equal value are pooled)"
    parser.add_argument("--drake", type=Path, nargs="+", help=f"Drake {runs}")
    parser.add_argument("--rft", type=Path, nargs="+", help=f"RFT {runs}")
    parser.add_argument("--mujoco", type=Path, nargs="+", help=f"MuJoCo {runs} (the check)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"default {DEFAULT_OUT}")
    parser.add_argument("--bootstrap", type=int, default=DEFAULT_BOOTSTRAP, help="replicates")
    parser.add_argument("--seed", type=int, default=0, help="the bootstrap's seed")
    parser.add_argument("--partial", action="store_true", help="count from the manifests")
    parser.add_argument("--note", default="", help="a note stored with the fit")
    parser.add_argument("--dry-run", action="store_true", help="print the fit, write nothing")
    parser.add_argument(
        "--coverage", action="store_true", help="check the SE on synthetic sweeps, read no runs"
    )
    args = parser.parse_args(argv)
    if not args.coverage and (not args.drake or not args.rft):
        parser.error("--drake and --rft are required (or --coverage)")
    if args.bootstrap < 2:
        parser.error(f"--bootstrap must be at least 2, got {args.bootstrap}")
    return args


def main(argv: Sequence[str] | None = None) -> int:
    args = parse_args(argv)
    if args.coverage:
        print(coverage())
        return 0
    try:
        if not args.out.parent.is_dir():
            raise CalibrationError(f"--out {args.out}: its folder does not exist")
        data = calibration(args)
    except CalibrationError as error:
        print(f"calibrate_boulder_map: {error}", file=sys.stderr)
        return 2
    print(summary(data))
    if not args.dry_run:
        write_atomically(args.out, data)
        print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
