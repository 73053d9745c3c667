"""Which trial is typical, which configurations are shown, and what the x axis is."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from undulate.scenario import configurations, validate_scenario
from undulate.terrain import GOLDEN_BETA
from undulate.viz.selection import resolved_value, spread, sweep_axis, trial_layout, typical_trial

from .synthetic import scenario_data


def _trials(d: list[float], outcomes: list[str] | None = None, config: int = 0) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "config_index": config,
            "trial_index": np.arange(len(d)) + 10,
            "D_lambda": d,
            "outcome": outcomes or ["exited"] * len(d),
        }
    )


def test_the_typical_trial_has_the_median_travel_distance() -> None:
    rows = _trials([5.0, 1.0, 3.2, 9.0, 2.0])  # median 3.2: trial 12
    assert typical_trial(rows, 0) == 12
    assert typical_trial(rows, 1) is None  # no such configuration


def test_failed_trials_are_never_typical_and_nan_distances_fall_back_to_the_first() -> None:
    rows = _trials([3.0, 1.0, 2.0], ["failed", "terminated", "exited"])  # median of 1, 2: 1.5
    assert typical_trial(rows, 0) in {11, 12}
    assert typical_trial(_trials([math.nan] * 3, ["failed", "exited", "exited"]), 0) == 11
    assert typical_trial(_trials([1.0], ["failed"]), 0) is None


def test_spread_keeps_the_ends() -> None:
    assert spread(list(range(10)), 4) == [0, 3, 6, 9]
    assert spread([1, 2], 4) == [1, 2]


def test_no_sweep_has_no_parameter_axis() -> None:
    data = scenario_data([0.5], 2)
    data["sweep"] = {"axes": []}
    assert sweep_axis(configurations(validate_scenario(data, "t"))) is None


def test_the_axis_with_most_values_is_x_and_the_others_split_the_lines() -> None:
    data = scenario_data([0.0, 0.5, 1.0], 2)
    data["sweep"]["axes"].append({"parameter": "terrain.beta", "values": ["golden", "2/3"]})
    configs = configurations(validate_scenario(data, "t"))
    axis = sweep_axis(configs)
    assert axis is not None and axis.parameter == "terrain.perturbing_top_height_d"
    assert sorted(axis.groups) == ["beta=2/3", "beta=golden"]
    for indices in axis.groups.values():
        assert [axis.x[i] for i in indices] == [0.0, 0.5, 1.0]


def test_fraction_and_named_values_are_plotted_at_their_numbers() -> None:
    data = scenario_data([0.5], 2)
    data["sweep"] = {"axes": [{"parameter": "terrain.beta", "values": ["2/3", "golden", 0.5]}]}
    configs = configurations(validate_scenario(data, "t"))
    axis = sweep_axis(configs)
    assert axis is not None and axis.numeric
    assert [axis.x[c.index] for c in configs] == pytest.approx([2 / 3, GOLDEN_BETA, 0.5])
    assert resolved_value(configs[1], "terrain.beta") == pytest.approx(GOLDEN_BETA)


def test_trial_layout_is_the_configurations_layout_for_a_fixed_terrain() -> None:
    config = configurations(validate_scenario(scenario_data([0.65], 2), "t"))[0]
    layout = trial_layout(config, 1)
    np.testing.assert_array_equal(layout.boulder_centers_m, config.layout().boulder_centers_m)
