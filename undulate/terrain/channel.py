"""What every boulder-channel terrain shares: the channel, the boulders' size, the materials.

The paper's channel (walls, floor, one row of spheres on its centerline) is the stage for more
than one arrangement of boulders: the Aubry-André rows here, random rows in a plugin. A terrain
that lays boulders in this channel subclasses `BoulderChannelTerrain` and writes only where its
boulders go; the channel's fields, their defaults and checks, and the assembly of the
`TerrainLayout` are the same for all of them, so every backend reads them alike.
"""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

from pydantic import Field, model_validator

from undulate.terrain.base import TerrainSpec
from undulate.terrain.layout import TerrainLayout

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


class BoulderChannelTerrain(TerrainSpec, abc.ABC):
    """Spheres of diameter d on the centerline of a walled channel; subclasses place them."""

    boulder_diameter_m: float = Field(0.0635, gt=0, description="sphere diameter d [m]")
    base_top_height_d: float = Field(
        0.2, ge=0, le=1, description="base-row top height s above the floor, in units of d"
    )
    perturbing_top_height_d: float = Field(
        0.0, ge=0, le=1, description="perturbing-row top height h above the floor, in units of d"
    )
    base_spacing_m: float | None = Field(
        None, gt=0, description="base spacing a [m]; default: half the gait's body wavelength"
    )
    channel_width_m: float = Field(0.127, gt=0, description="inner width between walls [m]")
    channel_length_m: float = Field(2.44, gt=0, description="channel length [m]")
    wall_height_m: float = Field(0.1016, gt=0, description="wall height [m]")
    floor_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on floor")
    boulder_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on boulder")
    wall_friction: float = Field(0.0, ge=0, description="Coulomb coefficient, robot on wall")

    @model_validator(mode="after")
    def _width_holds_a_boulder(self) -> BoulderChannelTerrain:
        if self.channel_width_m <= self.boulder_diameter_m * 0.5:
            raise ValueError("channel_width_m must exceed the boulder radius")
        return self

    def base_spacing(self, body_wavelength_m: float) -> float:
        """The base lattice constant a [m]: as given, else half the body wavelength (paper)."""
        return self.base_spacing_m if self.base_spacing_m is not None else body_wavelength_m / 2.0

    def channel_layout(
        self,
        x_m: NDArray[np.floating],
        top_heights_m: NDArray[np.floating],
        rows: NDArray[np.integer],
        base_spacing_m: float,
    ) -> TerrainLayout:
        """The layout of boulders at `x_m` with tops at `top_heights_m`, sorted along x.

        A boulder whose top is at or below the floor does not exist and is left out.
        """
        import numpy as np

        keep = top_heights_m > 0
        x, tops, labels = x_m[keep], top_heights_m[keep], rows[keep]
        order = np.argsort(x, kind="stable")
        x, tops, labels = x[order], tops[order], labels[order]
        radius = self.boulder_diameter_m / 2.0
        return TerrainLayout(
            channel_length_m=self.channel_length_m,
            channel_width_m=self.channel_width_m,
            wall_height_m=self.wall_height_m,
            boulder_centers_m=np.column_stack([x, np.zeros_like(x), tops - radius]),
            boulder_radii_m=np.full(x.size, radius),
            boulder_top_heights_m=tops,
            boulder_rows=labels.astype(int),
            floor_friction=self.floor_friction,
            boulder_friction=self.boulder_friction,
            wall_friction=self.wall_friction,
            base_spacing_m=base_spacing_m,
        )
