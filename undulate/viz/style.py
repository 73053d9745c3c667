"""Matplotlib settings for figures that stay readable at a paper's column width."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: A single journal column [in].
COLUMN_WIDTH_IN = 3.4
#: Height of one panel at column width [in].
PANEL_HEIGHT_IN = 2.3
PNG_DPI = 300

RC: dict[str, Any] = {
    "font.size": 8.0,
    "axes.labelsize": 8.0,
    "axes.titlesize": 8.0,
    "legend.fontsize": 6.5,
    "legend.frameon": False,
    "xtick.labelsize": 7.0,
    "ytick.labelsize": 7.0,
    "lines.linewidth": 1.0,
    "lines.markersize": 3.5,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.fonttype": "none",
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
}

#: Sweep parameters with the paper's symbols, for axis labels.
PARAMETER_LABELS = {
    "terrain.perturbing_top_height_d": "perturbing height $h/d$",
    "terrain.base_top_height_d": "base height $s/d$",
    "terrain.gamma_over_delta": r"$\Gamma/\Delta$",
    "terrain.beta": r"commensurability $\beta$",
    "terrain.delta": r"$\Delta$",
    "gait.amplitude_deg": "amplitude $A$ [deg]",
    "gait.frequency_Hz": "frequency [Hz]",
}


def parameter_label(parameter: str) -> str:
    """An axis label for a swept dotted parameter (the paper's symbol where it has one)."""
    return PARAMETER_LABELS.get(parameter, parameter)


@contextmanager
def figure_context() -> Iterator[None]:
    """Matplotlib's rc settings for the duration of one figure (Agg, no global state kept)."""
    import matplotlib

    settings: Any = RC
    with matplotlib.rc_context(settings):
        yield


def new_figure(n_panels: int = 1, *, height_in: float | None = None) -> tuple[Figure, list[Any]]:
    """A column-wide figure with `n_panels` stacked axes (no pyplot: safe in any thread)."""
    from matplotlib.figure import Figure

    height = height_in if height_in is not None else PANEL_HEIGHT_IN * n_panels
    figure = Figure(figsize=(COLUMN_WIDTH_IN, height), layout="constrained")
    axes = figure.subplots(n_panels, 1, squeeze=False)[:, 0]
    return figure, list(axes)


def panel_letters(axes: Sequence[Any]) -> None:
    """(A), (B), ... in each panel's top-left corner, as the paper labels its panels."""
    for i, ax in enumerate(axes):
        ax.text(
            -0.02,
            1.02,
            f"({chr(ord('A') + i)})",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontweight="bold",
        )


def colors(n: int) -> list[Any]:
    """`n` colors along viridis (dark to light, so the sweep's order is visible)."""
    import matplotlib

    cmap = matplotlib.colormaps["viridis"]
    if n <= 1:
        return [cmap(0.15)]
    return [cmap(0.05 + 0.8 * i / (n - 1)) for i in range(n)]


#: Short symbols of swept parameters, for legends.
PARAMETER_SYMBOLS = {
    "terrain.perturbing_top_height_d": "$h/d$",
    "terrain.base_top_height_d": "$s/d$",
    "terrain.gamma_over_delta": r"$\Gamma/\Delta$",
    "terrain.beta": r"$\beta$",
    "terrain.delta": r"$\Delta$",
    "gait.amplitude_deg": "$A$",
}


def parameter_symbol(parameter: str) -> str:
    """A legend symbol for a swept dotted parameter (its last component if it has no symbol)."""
    return PARAMETER_SYMBOLS.get(parameter, parameter.split(".")[-1])
