"""From a scenario's terrain to the RFT drag-anisotropy landscape.

- ``drag_landscape``: Delta and Gamma are explicit (paper Eq. 4, corrected):
  xi(x) = 1 + Delta sin(2 pi x / a) + Gamma sin(2 pi beta x / a + phase).
- ``aubry_andre`` (boulders): the paper gives no map from boulders to (Delta, Gamma)
  (docs/physics/rft.md, "From boulders to drag"). The base row gives Delta = kappa s/d. The
  perturbing row's Gamma follows one of two rules (`BoulderMap`):

  - ``calibrated`` (default): Gamma/Delta = k h/d, with k fitted so that RFT's
    P(termination) = 1/2 falls at Drake's h/d on the golden boulder sweep; k and its
    provenance are read from ``boulder_map.json`` beside this module, which
    ``benchmarks/calibrate_boulder_map.py`` writes.
  - ``height_ratio``: Gamma = kappa h/d, so Gamma/Delta = h/s (the exposed heights' ratio).

  Each row contributes the fundamental harmonic of its drag contrast, with xi > 1 on the rear
  flank of each boulder (the side the body reaches first, where pushing on the boulder drives
  it forward) and xi < 1 on its front flank: row term = A sin(2 pi (x_row - x) / spacing),
  x_row the row's first boulder.
- any other terrain: `BackendError`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from importlib import resources
from typing import Any, Literal

from undulate.backends.base import BackendError
from undulate.backends.rft.model import Landscape
from undulate.terrain.aubry_andre import AubryAndreTerrain
from undulate.terrain.base import TerrainSpec
from undulate.terrain.drag_landscape import DragLandscapeTerrain

#: How the perturbing row's height becomes Gamma (module docstring).
BoulderMap = Literal["calibrated", "height_ratio"]

#: The calibration's data file, in this package; written by benchmarks/calibrate_boulder_map.py.
CALIBRATION_FILE = "boulder_map.json"


@dataclasses.dataclass(frozen=True)
class BoulderCalibration:
    """The fitted constant of the calibrated boulder map.

    Attributes:
        gamma_over_delta_per_h_over_d: k in Gamma/Delta = k h/d [-].
        standard_error: its standard error [-] (bootstrap over trials).
        provenance: everything else the file records (runs, points, fits), as read.
    """

    gamma_over_delta_per_h_over_d: float
    standard_error: float
    provenance: dict[str, Any]

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str) -> BoulderCalibration:
        """Read the file's contents; a missing or non-finite constant is a one-line error."""
        try:
            k = float(data["gamma_over_delta_per_h_over_d"])
            se = float(data["gamma_over_delta_per_h_over_d_se"])
        except (KeyError, TypeError, ValueError) as error:
            raise BackendError(
                f"{where}: the boulder calibration lacks a number for {error}; "
                "rerun benchmarks/calibrate_boulder_map.py"
            ) from None
        if not (math.isfinite(k) and k > 0 and math.isfinite(se) and se >= 0):
            raise BackendError(
                f"{where}: the boulder calibration's k must be finite and positive, got {k!r}"
            )
        return cls(k, se, data)


@functools.cache
def boulder_calibration() -> BoulderCalibration:
    """The calibration shipped with the package (read once per process)."""
    source = resources.files("undulate.backends.rft").joinpath(CALIBRATION_FILE)
    where = f"undulate/backends/rft/{CALIBRATION_FILE}"
    try:
        data = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise BackendError(f"{where}: cannot read the boulder calibration ({error})") from None
    if not isinstance(data, dict):
        raise BackendError(f"{where}: the boulder calibration must be a JSON object")
    return BoulderCalibration.from_dict(data, where)


def boulder_amplitudes(
    terrain: AubryAndreTerrain,
    boulder_drag_per_d: float,
    boulder_map: BoulderMap,
    calibration: BoulderCalibration | None = None,
) -> tuple[float, float]:
    """(Delta, Gamma) of a boulder terrain.

    Delta = kappa s/d for both maps. ``height_ratio``: Gamma = kappa h/d. ``calibrated``:
    Gamma = Delta k h/d, k from `calibration` (default: the shipped one).
    """
    delta = boulder_drag_per_d * terrain.base_top_height_d
    if boulder_map == "height_ratio":
        return delta, boulder_drag_per_d * terrain.perturbing_top_height_d
    if calibration is None:
        calibration = boulder_calibration()
    return (
        delta,
        delta * calibration.gamma_over_delta_per_h_over_d * terrain.perturbing_top_height_d,
    )


def boulder_row_term(
    amplitude: float, spacing_m: float, first_boulder_m: float
) -> tuple[float, float, float]:
    """(A, q, psi) with A sin(q x + psi) = A sin(2 pi (x_row - x) / spacing).

    sin(-u) = sin(u + pi), so q = 2 pi / spacing and psi = pi - q x_row.
    """
    q = 2.0 * math.pi / spacing_m
    return amplitude, q, math.pi - q * first_boulder_m


def landscape_for(
    terrain: TerrainSpec,
    wavelength_m: float,
    boulder_drag_per_d: float,
    boulder_map: BoulderMap = "calibrated",
    calibration: BoulderCalibration | None = None,
) -> tuple[Landscape, float, float, float]:
    """The landscape of a terrain, with (Delta, Gamma, base spacing a [m]).

    `boulder_drag_per_d` (kappa), `boulder_map` and `calibration` apply to boulder terrains
    only (`boulder_amplitudes`); an explicit drag landscape ignores them.
    """
    if isinstance(terrain, DragLandscapeTerrain):
        a = terrain.base_spacing(wavelength_m)
        delta, gamma = terrain.delta, terrain.gamma
        q_b = 2.0 * math.pi / a
        terms = [(delta, q_b, 0.0), (gamma, q_b * terrain.beta, terrain.perturbing_phase_rad)]
        return Landscape.from_terms(terms), delta, gamma, a
    if isinstance(terrain, AubryAndreTerrain):
        a = terrain.base_spacing(wavelength_m)
        delta, gamma = boulder_amplitudes(terrain, boulder_drag_per_d, boulder_map, calibration)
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
