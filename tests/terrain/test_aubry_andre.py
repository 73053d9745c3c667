import math

import numpy as np
import pytest

from undulate.terrain import AubryAndreTerrain, BoulderRow, DragLandscapeTerrain

WAVELENGTH_M = 0.31


def test_base_row_spacing_is_half_the_body_wavelength_and_tops_at_s():
    layout = AubryAndreTerrain().layout(WAVELENGTH_M)
    base = layout.boulder_rows == BoulderRow.BASE
    assert np.all(base)  # h = 0: the perturbing row is buried and left out
    x = layout.boulder_centers_m[:, 0]
    assert np.allclose(np.diff(x), WAVELENGTH_M / 2)
    assert layout.base_spacing_m == pytest.approx(WAVELENGTH_M / 2)
    d = 0.0635
    assert np.allclose(layout.boulder_top_heights_m, 0.2 * d)
    # Truncated sphere: center below the floor by d/2 - s.
    assert np.allclose(layout.boulder_centers_m[:, 2], 0.2 * d - d / 2)
    assert x.min() >= 0 and x.max() <= layout.channel_length_m
    assert len(x) == math.floor(2.44 / (WAVELENGTH_M / 2)) + 1


@pytest.mark.parametrize("beta", [0.5, 2 / 3, (math.sqrt(5) - 1) / 2])
def test_perturbing_row_has_spacing_a_over_beta_and_height_h(beta):
    terrain = AubryAndreTerrain(beta=beta, perturbing_top_height_d=0.65)
    layout = terrain.layout(WAVELENGTH_M)
    pert = layout.boulder_rows == BoulderRow.PERTURBING
    x = layout.boulder_centers_m[pert, 0]
    assert np.allclose(np.diff(x), WAVELENGTH_M / 2 / beta)
    assert np.allclose(layout.boulder_top_heights_m[pert], 0.65 * 0.0635)
    assert np.all(layout.boulder_centers_m[:, 1] == 0.0)


def test_full_height_boulder_is_a_sphere_resting_on_the_floor():
    layout = AubryAndreTerrain(perturbing_top_height_d=1.0).layout(WAVELENGTH_M)
    pert = layout.boulder_rows == BoulderRow.PERTURBING
    assert np.allclose(layout.boulder_centers_m[pert, 2], 0.0635 / 2)
    assert np.allclose(layout.footprint_radii_m()[pert], 0.0635 / 2)


def test_footprint_and_surface_height_of_a_cap():
    layout = AubryAndreTerrain().layout(WAVELENGTH_M)
    r, s = 0.0635 / 2, 0.2 * 0.0635
    expected = math.sqrt(r**2 - (r - s) ** 2)  # chord of the cap at the floor
    assert np.allclose(layout.footprint_radii_m(), expected)
    x0 = layout.boulder_centers_m[1, 0]
    assert layout.height_at(np.array(x0), np.array(0.0)) == pytest.approx(s)
    assert layout.height_at(np.array(x0), np.array(expected * 1.01)) == 0.0
    assert layout.height_at(np.array(x0 + 0.5 * expected), np.array(0.0)) == pytest.approx(
        (r - s) * -1 + math.sqrt(r**2 - (0.5 * expected) ** 2)
    )


def test_explicit_spacing_wins_and_drag_landscape_has_no_boulders():
    layout = AubryAndreTerrain(base_spacing_m=0.2).layout(WAVELENGTH_M)
    assert np.allclose(np.diff(layout.boulder_centers_m[:, 0]), 0.2)
    drag = DragLandscapeTerrain(delta=2.0, gamma_over_delta=0.5)
    assert drag.gamma == pytest.approx(1.0)
    assert drag.layout(WAVELENGTH_M).n_boulders == 0
