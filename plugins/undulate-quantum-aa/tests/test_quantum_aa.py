"""The quantum Aubry-André plugin against the model's closed forms, and its robot metric.

Run with the project's tests (pyproject's testpaths) or alone:
``pytest plugins/undulate-quantum-aa/tests``.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd
import pytest

from undulate import registry
from undulate.plugin import MissingChannelError, Outcome, Trajectory
from undulate.testing import parametrize_with_checks

try:
    from undulate_quantum_aa import (
        eigenstates,
        inverse_participation_ratio,
        lyapunov_exponent,
        mean_ipr,
        quantum_aa,
        thouless_exponent,
    )
    from undulate_quantum_aa.model import GOLDEN_BETA
except ImportError as error:  # pragma: no cover - the plugin is installed in CI
    if os.environ.get("CI"):
        raise
    pytest.skip(f"pip install -e plugins/undulate-quantum-aa ({error})", allow_module_level=True)


def test_free_open_chain_has_sine_states_of_ipr_three_over_two_l_plus_one():
    # V = 0, open ends: psi_n(i) = sqrt(2/(L+1)) sin(pi n i/(L+1)), E_n = -2J cos(pi n/(L+1)),
    # and sum_i sin^4 = 3(L+1)/8 for even L, so every state has IPR = 3/(2(L+1)).
    n_sites = 100
    energies, vectors = eigenstates(n_sites, 0.0)
    expected = np.sort(-2 * np.cos(np.pi * np.arange(1, n_sites + 1) / (n_sites + 1)))
    assert np.allclose(energies, expected, atol=1e-12)
    assert np.allclose(inverse_participation_ratio(vectors), 1.5 / (n_sites + 1), atol=1e-12)


def test_free_ring_has_the_cosine_band():
    n_sites = 64
    energies, _ = eigenstates(n_sites, 0.0, periodic=True)
    expected = np.sort(-2 * np.cos(2 * np.pi * np.arange(n_sites) / n_sites))
    assert np.allclose(energies, expected, atol=1e-12)


def test_strong_potential_localizes_each_state_on_one_site_as_perturbation_theory_says():
    # V >> J: psi ~ e_i + sum_{j = i +- 1} J/(e_i - e_j) e_j, so IPR_i = 1 - 2 sum_j (J/(e_i-e_j))^2
    # + O((J/dE)^4). Compare where the two neighbours and the two next ones (whose second-order
    # amplitude J^2/(dE1 dE2) a near-degeneracy would blow up) are at least V/2 = 25 J away: the
    # remainder is then below 1e-5, under 10% of the correction.
    v, n_sites = 50.0, 300
    energies, vectors = eigenstates(n_sites, v, phase_rad=0.3)
    onsite = v * np.cos(2 * np.pi * GOLDEN_BETA * np.arange(n_sites) + 0.3)
    ipr = inverse_participation_ratio(vectors)
    checked = 0
    for state in range(n_sites):
        site = int(np.argmax(np.abs(vectors[:, state])))
        if site < 2 or site > n_sites - 3:
            continue
        gaps = onsite[site] - onsite[[site - 1, site + 1]]
        next_gaps = onsite[site] - onsite[[site - 2, site + 2]]
        if min(np.min(np.abs(gaps)), np.min(np.abs(next_gaps))) < v / 2:
            continue
        predicted = 1 - 2 * np.sum(1 / gaps**2)
        assert 1 - ipr[state] == pytest.approx(1 - predicted, rel=0.1)
        checked += 1
    assert checked > n_sites / 5


def test_the_transition_is_at_v_over_j_two_for_golden_beta():
    # Extended states: IPR ~ 1/L, so going from 144 to 610 sites (Fibonacci numbers) divides it by
    # 610/144 = 4.24; localized ones keep it. 20% and 5%: finite-size corrections measured at
    # V/J = 1 and 3 are below 2%.
    small, large = 144, 610
    extended = mean_ipr(large, 1.0, n_phases=2) / mean_ipr(small, 1.0, n_phases=2)
    localized = mean_ipr(large, 3.0, n_phases=2) / mean_ipr(small, 3.0, n_phases=2)
    assert extended == pytest.approx(small / large, rel=0.2)
    assert localized == pytest.approx(1.0, rel=0.05)
    assert mean_ipr(small, 1.9) < 0.1 < mean_ipr(small, 2.5)


@pytest.mark.parametrize("v_over_j", [1.0, 3.0, 5.0])
def test_lyapunov_exponent_is_thouless_ln_v_over_2j(v_over_j):
    # Transfer matrices at energies of the spectrum grow at gamma = max(0, ln(V/2J)) per site
    # (Aubry-Andre, Thouless), the same for every state. 50 000 sites: statistical error ~ 1e-3.
    energies, _ = eigenstates(200, v_over_j)
    for energy in energies[::50]:
        gamma = lyapunov_exponent(energy, v_over_j, n_steps=50_000)
        assert gamma == pytest.approx(thouless_exponent(v_over_j), abs=3e-3)


def test_beta_one_half_has_two_bloch_bands_and_no_localization():
    # beta = 1/2: V_i = V cos(phi) (-1)^i, a two-site cell; Bloch's theorem gives
    # E = +-sqrt((V cos phi)^2 + 4 cos^2(k/2)), k = 4 pi m / L, and extended states at any V.
    n_sites, v, phase = 64, 10.0, 0.7
    energies, _ = eigenstates(n_sites, v, beta=0.5, phase_rad=phase, periodic=True)
    k = 4 * np.pi * np.arange(n_sites // 2) / n_sites
    band = np.sqrt((v * math.cos(phase)) ** 2 + 4 * np.cos(k / 2) ** 2)
    assert np.allclose(energies, np.sort(np.concatenate([-band, band])), atol=1e-10)
    ratio = mean_ipr(600, v, 0.5, n_phases=2) / mean_ipr(150, v, 0.5, n_phases=2)
    assert ratio == pytest.approx(0.25, rel=0.1)


def test_beta_two_thirds_is_periodic_so_extended_at_any_v():
    # Period 3: Bloch states again, IPR ~ 1/L even at V/J = 4 where golden beta localizes.
    ratio = mean_ipr(600, 4.0, 2 / 3, n_phases=2) / mean_ipr(150, 4.0, 2 / 3, n_phases=2)
    assert ratio == pytest.approx(150 / 600, rel=0.2)


@parametrize_with_checks(["quantum_aa"])
def test_conformance(plugin, check):
    check(plugin)


def record(x_m, wavelength_m=0.3, rate_Hz=100.0):
    t = np.arange(len(x_m)) / rate_Hz
    com = np.column_stack([x_m, np.zeros_like(t), np.zeros_like(t)])
    return Trajectory(
        time_s=t,
        outcome=Outcome.TIME_LIMIT,
        reason="time_limit",
        wavelength_m=wavelength_m,
        period_s=2.0,
        com_m=com,
    )


def test_occupation_ipr_of_a_ballistic_robot_is_one_over_the_cells_it_crosses():
    # Uniform motion across exactly 6 cells of lambda/2 = 0.15 m spends 1/6 of the time in each.
    x = np.linspace(0.0, 0.9, 600, endpoint=False)
    row = quantum_aa(record(x))
    assert row["cells_visited"] == 6
    assert row["occupation_ipr"] == pytest.approx(1 / 6, rel=1e-9)


def test_occupation_ipr_of_a_trapped_robot_is_one_and_of_a_boundary_oscillation_one_half():
    assert quantum_aa(record(np.full(500, 0.4)))["occupation_ipr"] == pytest.approx(1.0)
    t = np.arange(1000) / 100.0
    across = 0.3 + 0.02 * np.sin(2 * np.pi * 0.5 * t + 0.1)  # symmetric about a cell edge
    assert quantum_aa(record(across))["occupation_ipr"] == pytest.approx(0.5, abs=0.01)


def test_a_record_without_positions_is_undefined_not_invented():
    bare = Trajectory(np.arange(10.0), Outcome.TIME_LIMIT, "time_limit", 0.3, 2.0)
    with pytest.raises(MissingChannelError):
        quantum_aa(bare)


def test_registered_as_a_metric_and_used_by_the_tables():
    from undulate.metrics import trial_metrics

    registry.refresh()
    entry = next(e for e in registry.entries("metrics") if e.name == "quantum_aa")
    assert entry.source.startswith("entry point (undulate-quantum-aa")
    row = trial_metrics(record(np.linspace(0.0, 0.9, 600, endpoint=False)), duration_s=6.0)
    assert row["quantum_aa__occupation_ipr"] == pytest.approx(1 / 6, rel=1e-9)


def test_the_figure_is_written(tmp_path):
    table = pd.DataFrame(
        {
            "terrain.perturbing_top_height_d": [0.0, 0.5, 1.0],
            "quantum_aa__occupation_ipr_mean": [0.05, 0.3, 0.9],
            "quantum_aa__occupation_ipr_std": [0.01, 0.1, 0.05],
        }
    )
    paths = quantum_aa.figure(
        table, "terrain.perturbing_top_height_d", tmp_path, n_sites=89, v_over_j=[0, 1, 2, 3, 4]
    )
    assert [p.suffix for p in paths] == [".png", ".svg"]
    assert all(p.stat().st_size > 5000 for p in paths)


def test_the_batch_gives_the_calls_values_on_rft_records_as_stored():
    """Real records, not probes: RFT's golden sweep where robots lock, reverse and trap, read back
    through the store's float32 form, measured as a shard at once and one at a time."""
    from pathlib import Path

    from undulate.backends.rft import RFTBackend
    from undulate.scenario import configurations, load_scenario, trial_specs
    from undulate.trajectory_format import as_read_back

    scenario = load_scenario(Path(__file__).resolve().parents[3] / "scenarios" / "rft_golden.yaml")
    for config in configurations(scenario)[::3]:
        records = as_read_back(
            RFTBackend.for_configuration(config).run_trials(config, trial_specs(config)[:40])
        )
        batched = quantum_aa.batch(records)
        assert all(result is not None for result in batched)
        assert batched == [quantum_aa(record) for record in records]
    # a shard whose records differ in length (one terminated early) is left to the calls
    assert quantum_aa.batch([records[0], records[1].truncated(100)]) == [None, None]
