"""Paper Fig. 5 as a family: <D> per period against the perturbation, one curve per beta.

The run sweeps ``terrain.beta`` against the perturbation (``terrain.gamma_over_delta`` for RFT,
``terrain.perturbing_top_height_d`` for boulders): `scenarios/rft_fig5_family.yaml`,
`scenarios/aa_fig5_family.yaml`. Every number comes from the per-configuration table
(`undulate.metrics`); error bars are standard errors of the mean, s/sqrt(n), and the legend
gives the trials per point.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from undulate.terrain.aubry_andre import parse_beta
from undulate.viz import style

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

BETA_COLUMN = "terrain.beta"
#: The perturbation axes a family may be swept against, in the order they are looked for.
PERTURBATION_COLUMNS = ("terrain.gamma_over_delta", "terrain.perturbing_top_height_d")
#: The paper's colours for Fig. 5: golden red, 1/2 green, 2/3 blue.
BETA_COLOURS = {0.5: "tab:green", 2.0 / 3.0: "tab:blue"}
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def beta_label(value: object) -> str:
    """The legend name of a beta sweep value: "golden", "1/2", "2/3" or the number."""
    beta = parse_beta(value)
    for name, exact in (("golden", GOLDEN), ("1/2", 0.5), ("2/3", 2.0 / 3.0)):
        if math.isclose(beta, exact, rel_tol=1e-9):
            return name
    return f"{beta:.4g}"


def perturbation_column(per_config: pd.DataFrame) -> str:
    """The swept perturbation of a family table; ValueError naming what is missing."""
    if BETA_COLUMN not in per_config:
        raise ValueError(f"the table has no {BETA_COLUMN} column: the run does not sweep beta")
    for column in PERTURBATION_COLUMNS:
        if column in per_config:
            return column
    raise ValueError(
        f"the table sweeps none of {', '.join(PERTURBATION_COLUMNS)} beside {BETA_COLUMN}"
    )


def draw_fig5_family(per_config: pd.DataFrame, ax: Axes, *, title: str | None = None) -> None:
    """<D> per period (± standard error) against the perturbation, one line per beta, on `ax`."""
    x_column = perturbation_column(per_config)
    betas = sorted(
        {str(value) for value in per_config[BETA_COLUMN]},
        key=lambda value: (parse_beta(value) != GOLDEN, parse_beta(value)),
    )
    for value in betas:
        rows = per_config[per_config[BETA_COLUMN].astype(str) == value].sort_values(x_column)
        x = rows[x_column].to_numpy(dtype=float)
        mean = rows["D_per_period_mean_lambda"].to_numpy(dtype=float)
        std = rows["D_per_period_std_lambda"].to_numpy(dtype=float)
        n = rows["n_D_per_period"].to_numpy(dtype=float)
        error = np.where(n > 1, std / np.sqrt(np.maximum(n, 1.0)), np.nan)
        beta = parse_beta(value)
        colour = next(
            (c for exact, c in BETA_COLOURS.items() if math.isclose(beta, exact, rel_tol=1e-9)),
            "tab:red" if math.isclose(beta, GOLDEN, rel_tol=1e-9) else None,
        )
        low, high = int(n.min()), int(n.max())
        n_label = f"n = {low}" if low == high else f"n = {low}-{high}"
        ax.errorbar(
            x,
            mean,
            yerr=error,
            marker="o",
            capsize=1.5,
            color=colour,
            label=rf"$\beta$ = {beta_label(value)} ({n_label})",
        )
    ax.set_xlabel(style.parameter_label(x_column))
    ax.set_ylabel(r"$\langle D\rangle$ per period [$\lambda$]")
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.legend(loc="best")
    if title:
        ax.set_title(title)


def fig5_family(per_config: pd.DataFrame, *, title: str | None = None) -> Figure:
    """Paper Fig. 5: a one-column figure of the three beta curves (`draw_fig5_family`).

    Its layout is constrained, so the axis labels stay inside the figure however it is saved.
    """
    with style.figure_context():
        figure, (ax,) = style.new_figure()
        draw_fig5_family(per_config, ax, title=title)
    return figure
