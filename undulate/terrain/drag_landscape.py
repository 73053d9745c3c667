"""The RFT drag-anisotropy landscape with explicit Delta and Gamma (paper Eq. 4, corrected)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Literal

from pydantic import Field, field_validator

from undulate.terrain.aubry_andre import GOLDEN_BETA, parse_beta
from undulate.terrain.base import TerrainSpec
from undulate.terrain.layout import TerrainLayout

if TYPE_CHECKING:
    import numpy as np

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


class DragLandscapeTerrain(TerrainSpec):
    """xi(x) = 1 + Delta sin(2 pi x / a) + Gamma sin(2 pi beta x / a + phase).

    The base term has the boulder spacing a as its period and the perturbing term the
    perturbing row's period a / beta; docs/physics/rft.md explains why the paper's Eq. 4
    (period 2a) cannot be what was meant. It has no boulders: multibody backends refuse it.
    """

    kind: Literal["drag_landscape"] = "drag_landscape"
    delta: float = Field(1.0, ge=0, description="base drag modulation Delta [-]")
    gamma_over_delta: float = Field(0.0, ge=0, description="perturbation ratio Gamma/Delta [-]")
    beta: float = Field(GOLDEN_BETA, gt=0, description="commensurability of the perturbing term")
    base_spacing_m: float | None = Field(
        None, gt=0, description="lattice constant a [m]; default: half the body wavelength"
    )
    perturbing_phase_rad: float = Field(0.0, description="phase of the perturbing term [rad]")
    channel_length_m: float = Field(2.44, gt=0, description="channel length [m]")
    channel_width_m: float = Field(0.127, gt=0, description="channel width, for viewers [m]")

    _parse_beta = field_validator("beta", mode="before")(lambda cls, v: parse_beta(v))

    @property
    def gamma(self) -> float:
        """Gamma = (Gamma/Delta) * Delta."""
        return self.gamma_over_delta * self.delta

    def base_spacing(self, body_wavelength_m: float) -> float:
        """The lattice constant a [m]."""
        return self.base_spacing_m if self.base_spacing_m is not None else body_wavelength_m / 2.0

    def layout(
        self, body_wavelength_m: float, rng: np.random.Generator | None = None
    ) -> TerrainLayout:
        """An empty channel: this terrain acts through drag, not through boulders."""
        import numpy as np

        return TerrainLayout(
            channel_length_m=self.channel_length_m,
            channel_width_m=self.channel_width_m,
            wall_height_m=0.1,
            boulder_centers_m=np.zeros((0, 3)),
            boulder_radii_m=np.zeros(0),
            boulder_top_heights_m=np.zeros(0),
            boulder_rows=np.zeros(0, dtype=int),
            floor_friction=0.0,
            boulder_friction=0.0,
            wall_friction=0.0,
            base_spacing_m=self.base_spacing(body_wavelength_m),
        )
