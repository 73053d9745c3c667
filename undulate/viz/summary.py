"""The per-configuration summary as text tables that fit an 80-column terminal.

Every backend gets the same columns (— where a quantity is undefined for it), each header
carries its unit, and numbers are never cut: the columns are split over two tables, one for
how far the robot travels and one for how it localizes and how its joints track. An α fitted
at the search bound is shown as a bound ("≥ 20"), not as a measurement.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

#: Short symbols of swept parameters, for table headers.
PARAMETER_HEADERS = {
    "terrain.perturbing_top_height_d": "h/d",
    "terrain.base_top_height_d": "s/d",
    "terrain.gamma_over_delta": "Γ/Δ",
    "terrain.beta": "β",
    "terrain.delta": "Δ",
    "gait.amplitude_deg": "A [deg]",
    "gait.frequency_Hz": "f [Hz]",
}


@dataclasses.dataclass(frozen=True)
class Column:
    """A summary column: the per-configuration column it shows, its header with unit."""

    key: str
    header: str


#: Where the robot gets to (first table).
TRAVEL_COLUMNS = (
    Column("n_trials", "n"),
    Column("n_failed", "failed"),
    Column("D_per_period_mean_lambda", "D/period [λ]"),
    Column("D_per_period_std_lambda", "± s.d. [λ]"),
    Column("termination_probability", "P(term.)"),
    Column("trapped_fraction_mean", "time trapped [–]"),
)
#: How it localizes and how its joints track (second table).
LOCALIZATION_COLUMNS = (
    Column("msd_exponent", "MSD exponent b"),
    Column("alpha", "α"),
    Column("P_broad_over_P0_mean", "P_broad / P₀"),
    Column("tracking_rms_error_mean_rad", "tracking RMS [rad]"),
    Column("tracking_lag_mean_s", "lag [s]"),
    Column("gait_frequency_mean_Hz", "gait f [Hz]"),
)


def parameter_header(parameter: str) -> str:
    """A swept parameter's table header: the paper's symbol, else its last component."""
    return PARAMETER_HEADERS.get(parameter, parameter.rsplit(".", 1)[-1])


def alpha_bounds() -> tuple[float, float]:
    """The search interval of the stretched-exponential fit's α (metrics.ensemble)."""
    from undulate.metrics.ensemble import ALPHA_BOUNDS

    return float(ALPHA_BOUNDS[0]), float(ALPHA_BOUNDS[1])


def alpha_at_bound(alpha: float) -> str | None:
    """The bound ("≥ 20" or "≤ 0.2") for an α the fit left at its search bound, else None."""
    if not math.isfinite(alpha):
        return None
    low, high = alpha_bounds()
    if math.isclose(alpha, high, rel_tol=1e-6):
        return f"≥ {high:g}"
    if math.isclose(alpha, low, rel_tol=1e-6):
        return f"≤ {low:g}"
    return None


#: Columns that count something: shown as whole numbers.
COUNT_COLUMNS = ("config_index", "n_trials", "n_failed")
#: Columns shown to a fixed number of decimals: an exponent of order 1 whose standard error is
#: about 0.01, so that a slope of 1e-31 (flat to round-off) reads 0.00, not as a measurement.
DECIMAL_COLUMNS = {"msd_exponent": 2}


def cell(value: Any, key: str = "") -> str:
    """A number with three significant digits; — for NaN or absent; α at its bound as a bound.

    Counts (`COUNT_COLUMNS`) are shown whole, however many digits they have, and the columns of
    `DECIMAL_COLUMNS` to their fixed decimals.
    """
    if value is None:
        return "—"
    if key in COUNT_COLUMNS and isinstance(value, int | float) and value == value:
        return str(int(value))
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int) or (hasattr(value, "dtype") and value.dtype.kind in "iu"):
        return str(int(value))
    if isinstance(value, float) or hasattr(value, "dtype"):
        number = float(value)
        if number != number:
            return "—"
        if key == "alpha":
            bound = alpha_at_bound(number)
            if bound is not None:
                return bound
        if key in DECIMAL_COLUMNS:
            text = f"{number:.{DECIMAL_COLUMNS[key]}f}"
            return text[1:] if text.startswith("-") and float(text) == 0 else text
        return f"{number:.3g}"
    return str(value)


def sweep_parameters(per_config: pd.DataFrame) -> list[str]:
    """The per-configuration table's sweep columns (between config_index and n_trials)."""
    columns = list(per_config.columns)
    last = columns.index("n_trials") if "n_trials" in columns else len(columns)
    return [c for c in columns[:last] if c != "config_index"]


@dataclasses.dataclass(frozen=True)
class TextTable:
    """A table as strings: headers and rows, ready for any renderer."""

    title: str
    headers: list[str]
    rows: list[list[str]]


def summary_tables(per_config: pd.DataFrame, title: str) -> list[TextTable]:
    """The run's summary as two tables, the same columns for every backend."""
    sweep = sweep_parameters(per_config)
    lead = ["config", *(parameter_header(p) for p in sweep)]
    tables = []
    for suffix, columns in (("travel", TRAVEL_COLUMNS), ("localization", LOCALIZATION_COLUMNS)):
        rows = []
        for _, row in per_config.iterrows():
            cells = [cell(row["config_index"], "config_index"), *(cell(row[p]) for p in sweep)]
            cells += [cell(row.get(c.key), c.key) for c in columns]
            rows.append(cells)
        headers = lead + [c.header for c in columns]
        tables.append(TextTable(f"{title}: {suffix}", headers, rows))
    return tables


def config_line(index: int, label: str, row: Any) -> str:
    """One line when a configuration completes: its label and its headline numbers."""
    parts = [f"configuration {index} ({label}) done:"]
    for column in (TRAVEL_COLUMNS[2], TRAVEL_COLUMNS[4], LOCALIZATION_COLUMNS[0]):
        value = row.get(column.key) if hasattr(row, "get") else None
        if value is not None and value == value:
            parts.append(f"{column.header} {cell(value, column.key)}")
    return "  ".join(parts)
