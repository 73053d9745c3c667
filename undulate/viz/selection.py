"""Which trials and configurations a figure or a view shows, and the sweep axis it plots against.

These choices are shared by the figures, the report and `undulate view`, so the "typical trial"
of a configuration is the same trial everywhere.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from undulate.scenario.configuration import Configuration, TrialSpec, initial_conditions
from undulate.trajectory import Outcome

if TYPE_CHECKING:
    import pandas as pd

    from undulate.terrain.layout import TerrainLayout


def typical_trial(per_trial: pd.DataFrame, config_index: int) -> int | None:
    """The trial whose travel distance D is nearest the configuration's median D.

    Failed trials are never typical. Without any finite D (a log without positions) it is the
    first trial that did not fail; None if the configuration has no such trial.
    """
    rows = per_trial[per_trial["config_index"] == config_index]
    if "outcome" in rows:
        rows = rows[rows["outcome"] != Outcome.FAILED.value]
    if len(rows) == 0:
        return None
    if "D_lambda" in rows:
        d = rows["D_lambda"].to_numpy(dtype=float)
        finite = np.isfinite(d)
        if finite.any():
            median = float(np.median(d[finite]))
            distance = np.where(finite, np.abs(d - median), np.inf)
            return int(rows["trial_index"].to_numpy()[int(np.argmin(distance))])
    return int(rows["trial_index"].min())


def spread(items: Sequence[Any], n: int) -> list[Any]:
    """At most `n` items evenly spread over `items`, always including the first and the last."""
    if len(items) <= n:
        return list(items)
    picks = np.unique(np.round(np.linspace(0, len(items) - 1, n)).astype(int))
    return [items[i] for i in picks]


def trial_layout(config: Configuration, trial_index: int) -> TerrainLayout:
    """The layout trial `trial_index` ran in (a random terrain differs from trial to trial).

    Every backend feeds `config.layout` the trial's generator after the initial conditions'
    two draws; so does this.
    """
    trial = TrialSpec(config.index, trial_index, config.scenario.trials.seed)
    rng = trial.rng()
    initial_conditions(config, rng)
    return config.layout(rng)


def configuration_name(config: Configuration) -> str:
    """`configuration K (param=value, ...)`, or just `configuration K` when nothing is swept."""
    return f"configuration {config.index}" + (f" ({config.label()})" if config.values else "")


def resolved_value(config: Configuration, parameter: str) -> Any:
    """The value the validated scenario holds at a dotted path (beta "golden" -> 0.618...)."""
    node: Any = config.scenario
    for part in parameter.split("."):
        if isinstance(node, list | tuple) and part.isdigit():
            node = node[int(part)]
        elif isinstance(node, dict):
            node = node.get(part)
        else:
            node = getattr(node, part, None)
        if node is None:
            return config.values.get(parameter)
    return node


def _as_float(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


@dataclasses.dataclass(frozen=True)
class SweepAxis:
    """The parameter a "against the swept parameter" figure puts on its x axis.

    Attributes:
        parameter: the dotted parameter on the x axis.
        x: config index -> x position (the value, or its rank for a non-numeric parameter).
        tick_labels: config index -> the value as text (used only for non-numeric parameters).
        numeric: whether x holds the values themselves.
        groups: label of the other swept parameters' values -> config indices, one line each.
    """

    parameter: str
    x: dict[int, float]
    tick_labels: dict[int, str]
    numeric: bool
    groups: dict[str, list[int]]


def sweep_axis(configs: Sequence[Configuration]) -> SweepAxis | None:
    """The swept parameter with the most distinct values; the others split the lines.

    None when nothing is swept (one configuration): "against the parameter" has no meaning.
    """
    parameters = list(configs[0].values) if configs else []
    if not parameters:
        return None
    values = {p: [resolved_value(c, p) for c in configs] for p in parameters}
    distinct = {p: len({repr(v) for v in vs}) for p, vs in values.items()}
    parameter = max(parameters, key=lambda p: distinct[p])
    if distinct[parameter] < 2:
        return None
    numbers = [_as_float(v) for v in values[parameter]]
    numeric = all(n is not None for n in numbers)
    if numeric:
        x = {c.index: float(n) for c, n in zip(configs, numbers, strict=True) if n is not None}
    else:
        ranks = {
            repr(v): i for i, v in enumerate(dict.fromkeys(repr(v) for v in values[parameter]))
        }
        x = {
            c.index: float(ranks[repr(v)]) for c, v in zip(configs, values[parameter], strict=True)
        }
    labels = {c.index: str(c.values.get(parameter)) for c in configs}
    others = [p for p in parameters if p != parameter]
    groups: dict[str, list[int]] = {}
    for config in configs:
        key = ", ".join(f"{p.split('.')[-1]}={config.values.get(p)}" for p in others)
        groups.setdefault(key, []).append(config.index)
    for key in groups:
        groups[key].sort(key=lambda index: x[index])
    return SweepAxis(parameter, x, labels, numeric, groups)
