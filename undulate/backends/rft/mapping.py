"""From a scenario's terrain to the RFT drag-anisotropy landscape.

- ``drag_landscape``: Delta and Gamma are explicit (paper Eq. 4, corrected):
  xi(x) = 1 + Delta sin(2 pi x / a) + Gamma sin(2 pi beta x / a + phase).
- ``aubry_andre`` (boulders): the paper gives no map from boulders to (Delta, Gamma). The
  rule here (docs/physics/rft.md, "From boulders to drag"): each row contributes the
  fundamental harmonic of its drag contrast, with an amplitude proportional to the exposed
  height of its boulders, Delta = kappa s/d and Gamma = kappa h/d (so Gamma/Delta = h/s), and
  with xi > 1 on the rear flank of each boulder (the side the body reaches first, where
  pushing on the boulder drives it forward) and xi < 1 on its front flank:
  row term = A sin(2 pi (x_row - x) / spacing), x_row the row's first boulder.
- any other terrain: `BackendError`.
"""

from __future__ import annotations

import math

from undulate.backends.base import BackendError
from undulate.backends.rft.model import Landscape
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.terrain.base import TerrainSpec
from undulate.terrain.drag_landscape import DragLandscapeTerrain


def boulder_row_term(
    amplitude: float, spacing_m: float, first_boulder_m: float
) -> tuple[float, float, float]:
    """(A, q, psi) with A sin(q x + psi) = A sin(2 pi (x_row - x) / spacing).

    sin(-u) = sin(u + pi), so q = 2 pi / spacing and psi = pi - q x_row.
    """
    q = 2.0 * math.pi / spacing_m
    return amplitude, q, math.pi - q * first_boulder_m


def landscape_for(
    terrain: TerrainSpec, wavelength_m: float, boulder_drag_per_d: float
) -> tuple[Landscape, float, float, float]:
    """The landscape of a terrain, with (Delta, Gamma, base spacing a [m]).

    `boulder_drag_per_d` is kappa of the boulder rule (drag contrast per exposed height in
    units of the boulder diameter d); it is unused for an explicit drag landscape.
    """
    if isinstance(terrain, DragLandscapeTerrain):
        a = terrain.base_spacing(wavelength_m)
        delta, gamma = terrain.delta, terrain.gamma
        q_b = 2.0 * math.pi / a
        terms = [(delta, q_b, 0.0), (gamma, q_b * terrain.beta, terrain.perturbing_phase_rad)]
        return Landscape.from_terms(terms), delta, gamma, a
    if isinstance(terrain, AubryAndreTerrain):
        a = terrain.base_spacing(wavelength_m)
        delta = boulder_drag_per_d * terrain.base_top_height_d
        gamma = boulder_drag_per_d * terrain.perturbing_top_height_d
        terms = [
            boulder_row_term(delta, a, terrain.field_start_m),
            boulder_row_term(
                gamma, a / terrain.beta, terrain.field_start_m + terrain.perturbing_offset_m
            ),
        ]
        return Landscape.from_terms(terms), delta, gamma, a
    raise BackendError(
        f"the rft backend has no drag model for terrain kind {terrain.kind!r}; "
        "use drag_landscape (explicit Delta, Gamma) or aubry_andre (boulders)"
    )
