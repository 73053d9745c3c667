"""Cross-validation: the same scenario's results from different backends, side by side.

`compare_runs` reads the per-configuration tables of several run directories (`undulate.load`)
and lines every metric up against the swept parameter(s), one column per run:

    table = compare_runs(["runs/aa_golden-drake", "runs/aa_golden-mujoco", "runs/aa_golden-rft"])
    table["D_per_period_mean_lambda"]        # rows: h/d; columns: drake, mujoco, rft

`write_comparison` writes that table as CSV and one figure per metric: by default the paper's
headline metrics (`HEADLINE`), with the report's symbols and units, each run's n, and error
bars. Runs must sweep the same parameters; other differences between their scenarios (beyond
trial count, seeds' use, backend sections and execution) are allowed but listed in
``table.attrs["scenario_differences"]`` and warned about (once), since then the columns no
longer answer "same experiment, different engine".
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

if TYPE_CHECKING:
    import pandas as pd

    from undulate.combine import CombinedRuns
    from undulate.results import RunResults

    #: A run, or several that split one sweep (`undulate.combine`).
    Run: TypeAlias = RunResults | CombinedRuns

#: Scenario sections that may differ between compared runs without a warning.
IGNORED_SECTIONS = ("name", "description", "backends", "trials", "execution", "sweep")
#: Per-configuration columns that are bookkeeping, not metrics.
NOT_METRICS = ("config_index", "undefined")


@dataclasses.dataclass(frozen=True)
class Metric:
    """A headline metric: its column, the report's symbol and unit, how its error is shown.

    ``error`` is ``"std"`` (±1 s.d. from the ``_std`` column), ``"binomial"`` (the standard
    error of a probability, sqrt(p(1 - p)/n)), ``"ci"`` (the ``_ci_low``/``_ci_high``
    interval) or None; ``floor`` is the value it cannot go below.
    """

    column: str
    header: str
    axis_label: str
    error: str | None = None
    floor: float | None = None


#: The paper's headline metrics: what `undulate compare` shows and draws by default.
HEADLINE = (
    Metric(
        "D_per_period_mean_lambda",
        "D/period [λ]",
        r"$\langle D\rangle$ per period [$\lambda$/period] ($\pm$1 s.d.)",
        "std",
    ),
    Metric(
        "termination_probability",
        "P(terminated)",
        r"termination probability ($\pm$1 s.e.)",
        "binomial",
        0.0,
    ),
    Metric("msd_exponent", "MSD exponent b", "MSD exponent $b$"),
    Metric("alpha", "α", r"stretching exponent $\alpha$ (interval)", "ci", 0.0),
    Metric(
        "P_broad_over_P0_mean",
        "P_broad/P₀",
        r"$P_{broad}/P_0$ ($\pm$1 s.d.)",
        "std",
        0.0,
    ),
)


def _flatten(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict):
        out: dict[str, Any] = {}
        for key, value in data.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: data}


def scenario_differences(
    runs: Sequence[Run], ignored: Sequence[str] = IGNORED_SECTIONS
) -> list[str]:
    """Dotted scenario keys whose values differ between the runs (the `ignored` sections aside)."""
    flat = []
    for run in runs:
        data = run.scenario.resolved_dict()
        flat.append(_flatten({k: v for k, v in data.items() if k not in ignored}))
    keys = sorted(set().union(*flat))
    return [k for k in keys if len({repr(f.get(k, "(absent)")) for f in flat}) > 1]


def _labels(runs: Sequence[Run]) -> list[str]:
    """Each run's backend name, with its directory's name where two runs share a backend."""
    names = [run.backend for run in runs]
    return [
        name if names.count(name) == 1 else f"{name} ({run.run_dir.name})"
        for name, run in zip(names, runs, strict=True)
    ]


def _load(run: str | Path | Run) -> Run:
    if isinstance(run, str | Path):
        from undulate.api import load

        return load(run)
    return run


def compare_runs(
    run_dirs: Iterable[str | Path | Run],
    metrics: Sequence[str] | None = None,
    *,
    warn: bool = True,
) -> pd.DataFrame:
    """Each per-configuration metric of each run, against the swept parameters.

    Args:
        run_dirs: run directories (or loaded runs, or `CombinedRuns`), typically one per
            backend.
        metrics: the per-configuration columns to compare (default: every numeric one that
            some run has).
        warn: warn when the scenarios differ beyond the backend (they are listed in
            ``attrs["scenario_differences"]`` either way).

    Returns:
        A DataFrame indexed by the sweep values (one level per swept parameter, named by its
        dotted path; a single row ``(single configuration)`` without a sweep), with columns
        (metric, run label): the label is the backend's name, plus the directory's where two
        runs share a backend. A metric a run lacks is NaN in its column.
    """
    import pandas as pd

    runs = [_load(run) for run in run_dirs]
    if not runs:
        raise ValueError("compare_runs needs at least one run directory")
    swept = [tuple(axis.parameter for axis in run.scenario.sweep.axes) for run in runs]
    if len(set(swept)) > 1:
        listing = "; ".join(
            f"{run.run_dir}: {', '.join(s) or '(no sweep)'}"
            for run, s in zip(runs, swept, strict=True)
        )
        raise ValueError(
            f"the runs sweep different parameters, so they cannot be lined up: {listing}"
        )
    parameters = list(swept[0])
    labels = _labels(runs)
    frames = []
    for run, label in zip(runs, labels, strict=True):
        table = run.per_config.copy()
        if not parameters:
            table["configuration"] = "(single configuration)"
        index = parameters or ["configuration"]
        numeric = [
            c
            for c in table.columns
            if c not in index and c not in NOT_METRICS and pd.api.types.is_numeric_dtype(table[c])
        ]
        chosen = numeric if metrics is None else [m for m in metrics if m in table.columns]
        frame = table.set_index(index)[chosen]
        frame.columns = pd.MultiIndex.from_product(
            [frame.columns, [label]], names=["metric", "run"]
        )
        frames.append(frame)
    wide = pd.concat(frames, axis=1).sort_index()
    order = list(metrics) if metrics is not None else _metric_order(wide.columns.levels[0])
    present = [m for m in order if m in wide.columns.get_level_values(0)]
    wide = wide.reindex(
        columns=pd.MultiIndex.from_product([present, labels], names=["metric", "run"])
    )
    differences = scenario_differences(runs)
    wide.attrs["scenario_differences"] = differences
    wide.attrs["runs"] = {label: str(run.run_dir) for label, run in zip(labels, runs, strict=True)}
    if differences and warn:
        warnings.warn(
            f"the compared runs' scenarios also differ in: {', '.join(differences)}", stacklevel=2
        )
    return wide


def _metric_order(names: Iterable[str]) -> list[str]:
    """The summary columns first, in the order the CLI prints them, then the rest by name."""
    from undulate.metrics import SUMMARY_COLUMNS

    names = list(names)
    first = [c for c in SUMMARY_COLUMNS if c in names]
    return first + sorted(c for c in names if c not in first)


def _error_columns(metric: str, metrics: Sequence[str]) -> tuple[str, str] | str | None:
    """The companion column(s) that give `metric` its error bars: a std, or a CI's two ends."""
    if "_mean" in metric and metric.replace("_mean", "_std") in metrics:
        return metric.replace("_mean", "_std")
    if f"{metric}_ci_low" in metrics and f"{metric}_ci_high" in metrics:
        return f"{metric}_ci_low", f"{metric}_ci_high"
    return None


def headline_metrics(table: pd.DataFrame) -> list[str]:
    """The headline columns and their error companions that `table` holds, for `compare_runs`."""
    wanted = []
    for metric in HEADLINE:
        wanted.append(metric.column)
        if metric.error == "std":
            wanted.append(metric.column.replace("_mean", "_std"))
        elif metric.error == "ci":
            wanted += [f"{metric.column}_ci_low", f"{metric.column}_ci_high"]
    wanted.append("n_trials")
    return [m for m in wanted if m in table.columns.get_level_values(0)]


def _by_column() -> dict[str, Metric]:
    return {metric.column: metric for metric in HEADLINE}


def _errors(table: pd.DataFrame, metric: str, run: str, names: Sequence[str]) -> Any:
    """The error bars of one run's `metric` (None where it has none), clipped at its floor."""
    import numpy as np

    y = table[(metric, run)].to_numpy(dtype=float)
    about = _by_column().get(metric)
    if about is not None and about.error == "binomial" and "n_trials" in names:
        n = table[("n_trials", run)].to_numpy(dtype=float)
        spread = np.sqrt(np.clip(y * (1.0 - y), 0.0, None) / np.where(n > 0, n, np.nan))
        low, high = y - spread, y + spread
    else:
        companion = _error_columns(metric, names)
        if companion is None:
            return None
        if isinstance(companion, str):
            spread = table[(companion, run)].to_numpy(dtype=float)
            low, high = y - spread, y + spread
        else:
            low, high = (table[(c, run)].to_numpy(dtype=float) for c in companion)
    if about is not None and about.floor is not None:
        low = np.maximum(low, about.floor)
    return [np.clip(y - low, 0.0, None), np.clip(high - y, 0.0, None)]


def _run_label(table: pd.DataFrame, run: str, names: Sequence[str]) -> str:
    """`backend (n = 8)`: the label with the trials per configuration behind each point."""
    if "n_trials" not in names:
        return run
    counts = sorted({int(n) for n in table[("n_trials", run)].dropna()})
    if not counts:
        return run
    shown = str(counts[0]) if len(counts) == 1 else f"{counts[0]}–{counts[-1]}"
    return f"{run} (n = {shown})"


def write_comparison(
    run_dirs: Iterable[str | Path | Run] | pd.DataFrame,
    out_dir: str | Path,
    metrics: Sequence[str] | None = None,
    *,
    on_step: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write ``comparison.csv`` and ``compare_<metric>.png`` per metric into `out_dir`.

    `run_dirs` may be the table `compare_runs` returned (then `metrics` is not used). The CSV
    has one row per sweep point and one column ``<metric>[<run>]`` per metric and run. Each
    figure plots the metric against the (first) swept parameter, one line per run labelled
    with its n, with error bars from the metric's ``_std`` column, its confidence interval or
    (for a probability) its binomial standard error, clipped where the metric cannot go (those
    companion columns, and n, get no figure of their own). Headline metrics carry the
    report's symbols and units. Returns the written paths.
    """
    import pandas as pd
    from matplotlib.figure import Figure

    from undulate.viz import style
    from undulate.viz.summary import alpha_at_bound

    if isinstance(run_dirs, pd.DataFrame):
        table = run_dirs
    else:
        table = compare_runs(run_dirs, metrics)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    flat = table.copy()
    flat.columns = [f"{metric}[{run}]" for metric, run in table.columns]
    csv_path = out / "comparison.csv"
    flat.to_csv(csv_path)
    written = [csv_path]

    names = list(dict.fromkeys(table.columns.get_level_values(0)))
    companions: set[str] = {"n_trials"}
    for metric in names:
        errors = _error_columns(metric, names)
        companions.update([errors] if isinstance(errors, str) else errors or [])
    parameter = table.index.names[0]
    about = _by_column()
    for metric in names:
        if metric in companions or not table[metric].notna().to_numpy().any():
            continue
        if on_step is not None:
            on_step(f"figure {metric}")
        with style.figure_context():
            fig = Figure(figsize=(style.COLUMN_WIDTH_IN, 2.6), layout="constrained")
            ax = fig.subplots()
            for suffix, rows in _line_groups(table):
                for run in table[metric].columns:
                    x, y = _against(rows, parameter), rows[(metric, run)].to_numpy(dtype=float)
                    yerr = _errors(rows, metric, run, names)
                    ax.errorbar(
                        x,
                        y,
                        yerr=yerr,
                        marker="o",
                        ms=3,
                        capsize=2,
                        label=_run_label(rows, run, names) + suffix,
                    )
                    if metric == "alpha":
                        bound = [alpha_at_bound(v) is not None for v in y]
                        if any(bound):
                            ax.scatter(
                                [v for v, b in zip(x, bound, strict=True) if b],
                                [v for v, b in zip(y, bound, strict=True) if b],
                                s=40,
                                facecolors="none",
                                edgecolors="tab:red",
                                zorder=5,
                            )
            ax.set_xlabel(style.parameter_label(str(parameter)))
            ax.set_ylabel(about[metric].axis_label if metric in about else metric)
            ax.legend(fontsize=6.5)
            path = out / f"compare_{metric}.png"
            fig.savefig(path, dpi=150)
        written.append(path)
    return written


def headline_rows(table: pd.DataFrame) -> list[tuple[str, list[str], list[list[str]]]]:
    """Text tables for the terminal: one per headline metric, sweep values by runs.

    Each cell is ``mean ± s.d.`` (or ``p ± s.e.``) where the metric has one; α at its fit's
    bound shows as a bound ("≥ 20").
    """
    from undulate.viz.summary import cell

    names = list(dict.fromkeys(table.columns.get_level_values(0)))
    runs = list(dict.fromkeys(table.columns.get_level_values(1)))
    parameters = [str(n) for n in table.index.names]
    from undulate.viz.summary import parameter_header

    tables = []
    for metric in HEADLINE:
        if metric.column not in names:
            continue
        headers = [parameter_header(p) for p in parameters]
        headers += [_run_label(table, run, names) for run in runs]
        rows = []
        for position, key in enumerate(table.index):
            values = key if isinstance(key, tuple) else (key,)
            row = [cell(v) for v in values]
            for run in runs:
                value = float(table[(metric.column, run)].iloc[position])
                text = cell(value, metric.column)
                spread = _spread(table, metric, run, position, names)
                if spread is not None and math.isfinite(spread) and text != "—":
                    text += f" ± {spread:.2g}"
                row.append(text)
            rows.append(row)
        tables.append((metric.header, headers, rows))
    return tables


def _spread(
    table: pd.DataFrame, metric: Metric, run: str, position: int, names: Sequence[str]
) -> float | None:
    if metric.error == "std":
        companion = metric.column.replace("_mean", "_std")
        if companion in names:
            return float(table[(companion, run)].iloc[position])
    if metric.error == "binomial" and "n_trials" in names:
        p = float(table[(metric.column, run)].iloc[position])
        n = float(table[("n_trials", run)].iloc[position])
        return math.sqrt(max(p * (1.0 - p), 0.0) / n) if n > 0 else None
    return None


def _line_groups(table: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """Rows per line: all of them for one swept parameter, else one group per value of the rest."""
    if table.index.nlevels == 1:
        return [("", table)]
    rest = list(table.index.names[1:])
    groups = []
    for key, rows in table.groupby(level=rest, sort=True):
        values = key if isinstance(key, tuple) else (key,)
        text = ", ".join(f"{str(n).split('.')[-1]}={v}" for n, v in zip(rest, values, strict=True))
        groups.append((f" ({text})", rows))
    return groups


def _against(table: pd.DataFrame, parameter: Any) -> Any:
    """The x values of the table's rows: the swept parameter's values (numbers where they are)."""
    import pandas as pd

    values = table.index.get_level_values(parameter)
    numeric = pd.to_numeric(pd.Series(values), errors="coerce")
    return numeric.to_numpy() if numeric.notna().all() else [str(v) for v in values]
