"""What every figure module shares: the run's data, the registry entry, the common axes.

One module per paper figure (`undulate.viz.fig2a_position`, ...) defines `INFO` (a
`FigureInfo`: file stem, paper figure, caption) and `draw(run) -> Figure`, raising `Skip` when
the run lacks the figure's data; `undulate.viz.figures.FIGURE_MODULES` lists them in the
order the report shows them.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from undulate.scenario.configuration import Configuration
from undulate.scenario.schema import Scenario
from undulate.trajectory import Trajectory
from undulate.viz import style
from undulate.viz.selection import SweepAxis, spread, sweep_axis, typical_trial

if TYPE_CHECKING:
    import pandas as pd

#: Curves per figure for the "chosen configurations" panels (the paper shows three or four).
MAX_CURVES = 4
#: Torque panels of Fig. 6A (the paper shows three values of Gamma/Delta).
MAX_TORQUE_PANELS = 3
#: Broad and narrow bands of the paper's P_broad/P_0 (Fig. 6 footnote), in units of f0,
#: drawn as shading only: the ratio itself comes from the metrics table.
BROAD_BAND_F0 = (0.0, 5.0)
NARROW_BAND_F0 = (0.9, 1.1)
#: Lower limit of the spectrum's log axis relative to its peak: below it lies round-off.
SPECTRUM_DECADES_SHOWN = 1e-8


class RunLike(Protocol):
    """What the figures read from a run: `undulate.load(run_dir)` gives one."""

    run_dir: Path
    scenario: Scenario
    configurations: list[Configuration]
    backend: str

    @property
    def per_trial(self) -> pd.DataFrame:
        """One row per stored trial (`undulate.metrics.TRIAL_COLUMNS`)."""

    @property
    def per_config(self) -> pd.DataFrame:
        """One row per configuration (`undulate.metrics.CONFIG_COLUMNS`)."""

    def trajectory(
        self, config_index: int, trial_index: int, *, derived: bool = False
    ) -> Trajectory:
        """One stored trajectory (`derived`: with the channels its backend rebuilds)."""

    def trajectories(self, config_index: int) -> Iterable[Trajectory]:
        """A configuration's stored trajectories."""


class FigureSkipped(UserWarning):
    """A figure was not drawn because the run lacks its data (the message says which)."""


class Skip(Exception):
    """Raised by a figure builder when the run lacks the figure's data."""


@dataclasses.dataclass(frozen=True)
class FigureInfo:
    """A figure's file stem, the paper figure it reproduces, and its caption."""

    name: str
    paper: str
    caption: str


@dataclasses.dataclass
class FigureSet:
    """What `render_figures` produced.

    Attributes:
        written: figure name -> its files (PNG first, then SVG).
        skipped: figure name -> why it was not drawn.
    """

    written: dict[str, list[Path]] = dataclasses.field(default_factory=dict)
    skipped: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def paths(self) -> list[Path]:
        """Every file written, figure by figure."""
        return [path for paths in self.written.values() for path in paths]


class FigureRun:
    """A run's data as the figures need it, each piece computed once."""

    def __init__(self, results: RunLike, configs: Sequence[int] | None) -> None:
        self.results = results
        self.per_trial = results.per_trial
        self.per_config = results.per_config
        present = (
            set(self.per_config["config_index"].astype(int)) if len(self.per_config) else set()
        )
        self.configs = [c for c in results.configurations if c.index in present]
        self.by_index = {c.index: c for c in self.configs}
        self.axis: SweepAxis | None = sweep_axis(self.configs)
        ordered = self.configs
        if self.axis is not None:
            axis = self.axis
            ordered = sorted(self.configs, key=lambda c: (axis.x[c.index], c.index))
        if configs is not None:
            unknown = sorted(set(configs) - set(self.by_index))
            if unknown:
                raise KeyError(f"{results.run_dir}: no stored configuration {unknown}")
            self.chosen = [self.by_index[i] for i in configs]
        else:
            self.chosen = spread(ordered, MAX_CURVES)

    def label(self, config: Configuration) -> str:
        """Legend text: the swept values with the paper's symbols."""
        if not config.values:
            return "single configuration"
        return ", ".join(f"{style.parameter_symbol(k)} = {v}" for k, v in config.values.items())

    @functools.cache  # noqa: B019 - one FigureRun per render, freed with it
    def typical(self, config_index: int) -> int | None:
        """The configuration's typical trial: its travel distance nearest the median."""
        return typical_trial(self.per_trial, config_index)

    @functools.cache  # noqa: B019
    def typical_trajectory(self, config_index: int) -> Trajectory | None:
        """The typical trial's trajectory, with its derived channels (None if all failed)."""
        trial = self.typical(config_index)
        if trial is None:
            return None
        return self.results.trajectory(config_index, trial, derived=True)

    def config_column(self, column: str) -> dict[int, float]:
        """Map config index -> the per-configuration column's value (NaN where absent)."""
        if column not in self.per_config:
            return {}
        values = self.per_config[column].to_numpy(dtype=float)
        return dict(zip(self.per_config["config_index"].astype(int), values, strict=True))

    def require_axis(self) -> SweepAxis:
        """The sweep axis; `Skip` for a run without a sweep."""
        if self.axis is None:
            raise Skip("the run sweeps no parameter, so there is nothing to plot it against")
        return self.axis


def parameter_axis(ax: Any, axis: SweepAxis) -> None:
    """Label the x axis with the swept parameter (ticks named where it is not a number)."""
    ax.set_xlabel(style.parameter_label(axis.parameter))
    if not axis.numeric:
        ticks = sorted(set(axis.x.values()))
        names = {axis.x[i]: axis.tick_labels[i] for i in axis.x}
        ax.set_xticks(ticks, [names[t] for t in ticks])


def against_parameter(
    run: FigureRun,
    ax: Any,
    column: str,
    *,
    std_column: str | None = None,
    errors: Any = None,
    color: Any = "black",
    label: str | None = None,
    linestyle: str = "-",
    marker: str = "o",
    floor: float | None = None,
) -> bool:
    """Plot a per-configuration column against the swept parameter, one line per group.

    `floor` clips the ±1 s.d. band of a quantity that cannot go below it (a ratio of powers
    cannot be negative). Returns whether anything finite was drawn.
    """
    axis = run.require_axis()
    values = run.config_column(column)
    spreads = run.config_column(std_column) if std_column else {}
    drawn = False
    shades = style.colors(len(axis.groups)) if len(axis.groups) > 1 else [color]
    for (group, indices), shade in zip(axis.groups.items(), shades, strict=True):
        x = np.array([axis.x[i] for i in indices])
        y = np.array([values.get(i, math.nan) for i in indices])
        finite = np.isfinite(y)
        if not finite.any():
            continue
        drawn = True
        text = label if len(axis.groups) == 1 else (f"{label}, {group}" if label else group)
        ax.plot(x[finite], y[finite], linestyle=linestyle, marker=marker, color=shade, label=text)
        if spreads:
            s = np.array([spreads.get(i, math.nan) for i in indices])
            ok = finite & np.isfinite(s)
            lower = (y - s)[ok] if floor is None else np.maximum((y - s)[ok], floor)
            ax.fill_between(x[ok], lower, (y + s)[ok], color=shade, alpha=0.2, linewidth=0)
        if errors is not None:
            low, high = errors(indices)
            ok = finite & np.isfinite(low) & np.isfinite(high)
            ax.errorbar(
                x[ok],
                y[ok],
                yerr=np.vstack([(y - low)[ok], (high - y)[ok]]),
                fmt="none",
                ecolor=shade,
                elinewidth=0.8,
                capsize=2,
            )
    parameter_axis(ax, axis)
    return drawn


# -- the figures --------------------------------------------------------------------------------


def termination_axis(run: FigureRun, ax: Any, linestyle: str, marker: str) -> list[Any]:
    """The termination probability on a right-hand axis, if any trial ended by termination.

    Returns the legend handles to add: the curve, or a note that no trial was terminated
    (an RFT run's rules never terminate; a flat zero line would say nothing).
    """
    from matplotlib.lines import Line2D

    values = [v for v in run.config_column("termination_probability").values() if math.isfinite(v)]
    if not values:
        return []
    if max(values) == 0.0:
        return [Line2D([], [], linestyle="none", label="no trial ended by termination")]
    right = ax.twinx()
    right.spines["right"].set_visible(True)
    against_parameter(
        run,
        right,
        "termination_probability",
        color="tab:blue",
        linestyle=linestyle,
        marker=marker,
        label="termination probability",
    )
    right.set_ylabel("termination probability", color="tab:blue")
    right.set_ylim(-0.03, 1.03)
    return right.get_legend_handles_labels()[0]


def torque_trials(run: FigureRun) -> list[tuple[Configuration, Trajectory]]:
    """Typical trials with a torque record, from up to `MAX_TORQUE_PANELS` configurations."""
    pairs = []
    for config in spread(run.chosen, MAX_TORQUE_PANELS):
        trajectory = run.typical_trajectory(config.index)
        if trajectory is not None and trajectory.joint_torques_Nm is not None:
            pairs.append((config, trajectory))
    if not pairs:
        raise Skip("no chosen trial has a joint_torques_Nm channel")
    return pairs
