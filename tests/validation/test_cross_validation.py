"""Cross-validation: where physics says the backends must agree, they do (small trial counts).

Every backend runs the same scenario files through the same metrics. A backend that is not
installed (a plugin) or not built yet is skipped with the reason. docs/validation.md has the
full side-by-side tables these tests sample, and the commands that made them.
"""

from __future__ import annotations

import numpy as np
import pytest

from undulate import registry
from undulate.backends.base import get_backend
from undulate.metrics import build_tables
from undulate.scenario import configurations, load_scenario, trial_specs

pytestmark = pytest.mark.slow

MULTIBODY = [pytest.param("mujoco"), pytest.param("drake", marks=pytest.mark.drake)]
ALL = [*MULTIBODY, pytest.param("rft")]


def backend_or_skip(name):
    try:
        return get_backend(name)
    except (registry.UnknownPluginError, ImportError, AttributeError) as error:
        pytest.skip(f"backend {name!r} is not available here: {error}")


def run(name, path, overrides=(), trials=4):
    """(trajectories per configuration, per-configuration table) of a scenario on a backend."""
    backend = backend_or_skip(name)
    scenario = load_scenario(path, list(overrides))
    groups = []
    for config in configurations(scenario):
        specs = trial_specs(config, trials)
        records = backend.for_configuration(config).run_trials(config, specs)
        for trial, record in zip(specs, records, strict=True):
            record.attrs.update(config_index=config.index, trial_index=trial.trial_index)
            record.attrs.update(seed=trial.seed, backend=name)
        groups.append((config, records))
    _, per_config = build_tables(groups)
    return groups, per_config.set_index("config_index")


@pytest.mark.parametrize("name", ALL)
def test_periodic_channel_is_ballistic_at_one_wavelength_per_period(name):
    # h = 0: base boulders a = lambda/2 apart hold the body wave still in the channel frame, so a
    # phase-locked undulator advances one body wavelength per period (paper Fig. 1C; the RFT's
    # "non-uniform oscillator"). After the start (two periods), the fitted speed must be within
    # 10% of lambda/T: the squeezed body's wave differs from the free one's by a few percent.
    groups, table = run(name, "scenarios/periodic.yaml", trials=3)
    assert table["termination_probability"].iloc[0] == 0
    for record in groups[0][1]:
        t, x = record.time_s, record.com_m[:, 0]
        late = t >= 2 * record.period_s
        speed = np.polyfit(t[late], x[late], 1)[0] * record.period_s / record.wavelength_m
        assert speed == pytest.approx(1.0, abs=0.1), f"{name}: {speed:.3f} wavelengths/period"


@pytest.mark.parametrize("name", ALL)
def test_golden_travel_falls_and_localization_rises_with_the_perturbation(name):
    # Golden beta: the perturbing row breaks the lattice the gait locks to (Fig. 2B, 5A).
    _, table = run(
        name,
        "scenarios/aa_golden.yaml",
        ["sweep.axes=[{parameter: terrain.perturbing_top_height_d, values: [0.0, 0.8]}]"],
    )
    low, high = table.iloc[0], table.iloc[1]
    assert high["D_per_period_mean_lambda"] < 0.5 * low["D_per_period_mean_lambda"]
    localized = "termination_probability" if name != "rft" else "trapped_fraction_mean"
    assert high[localized] > low[localized]


def test_beta_one_half_never_localizes_in_rft():
    # beta = 1/2: the perturbation's period 2a = lambda spans the body exactly, so its thrust
    # averages out over a body length and the undulator stays ballistic at any strength.
    _, table = run(
        "rft",
        "scenarios/aa_beta_half.yaml",
        ["sweep.axes=[{parameter: terrain.perturbing_top_height_d, values: [0.5, 1.0]}]"],
    )
    assert (table["termination_probability"] == 0).all()
    assert (table["D_per_period_mean_lambda"] > 0.9).all()


@pytest.mark.parametrize("name", MULTIBODY)
def test_beta_one_half_passes_where_golden_localizes(name):
    # At h = d the commensurate terrain (period lambda) still lets the robot through, while the
    # incommensurate one traps it within a cycle (Fig. 5B). docs/validation.md: MuJoCo does
    # terminate beta = 1/2 trials at 0.5 <= h/d <= 0.8, where caps as tall as a module push it up.
    # Drake at its default 2 ms step (docs/physics/drake.md 7.3, these four trials): beta = 1/2
    # 0.48 lambda per period with one termination in four, golden 0.013, all four terminated.
    full = ["sweep.axes=[{parameter: terrain.perturbing_top_height_d, values: [1.0]}]"]
    _, half = run(name, "scenarios/aa_beta_half.yaml", full)
    _, golden = run(name, "scenarios/aa_golden.yaml", full)
    assert half["termination_probability"].iloc[0] <= 0.25
    assert half["D_per_period_mean_lambda"].iloc[0] > 3 * golden["D_per_period_mean_lambda"].iloc[0]


@pytest.mark.drake
def test_beta_two_thirds_localizes_in_drake():
    # beta = 2/3 is rational, yet p = 2 != 1 and the robot localizes (paper Fig. 5B; the RFT's
    # Fig. 5A): at h/d = 0.8 travel collapses and trials terminate, while h = 0 stays ballistic.
    # The bounds leave room for three trials: docs/physics/drake.md (7.3, default 2 ms step) has
    # 0.895 -> 0.0013 lambda per period and P(termination) 0 -> 1 from four trials each (0.018
    # from six at 10 ms).
    _, table = run(
        "drake",
        "scenarios/aa_beta_two_thirds.yaml",
        ["sweep.axes=[{parameter: terrain.perturbing_top_height_d, values: [0.0, 0.8]}]"],
        trials=3,
    )
    low, high = table.iloc[0], table.iloc[1]
    assert low["termination_probability"] == 0
    assert high["D_per_period_mean_lambda"] < 0.25 * low["D_per_period_mean_lambda"]
    assert high["termination_probability"] >= 2 / 3
