"""The terrain layout: boulder centers, radii and heights, walls and friction, as plain arrays."""

from __future__ import annotations

import dataclasses
from enum import IntEnum
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


class BoulderRow(IntEnum):
    """Which lattice a boulder belongs to."""

    BASE = 0
    PERTURBING = 1


@dataclasses.dataclass(frozen=True)
class TerrainLayout:
    """The channel and its boulders, in the shared frame (channel along +x, floor at z = 0).

    A boulder is a sphere of radius `boulder_radii_m[i]` centered at `boulder_centers_m[i]`;
    only its part above the floor exists, so a center below z = 0 gives a spherical cap whose
    top lies at `boulder_top_heights_m[i]` = center z + radius.

    Attributes:
        channel_length_m: the channel runs from x = 0 (entrance) to x = channel_length_m (exit).
        channel_width_m: inner distance between the two walls, centered on y = 0 [m].
        wall_height_m: height of the walls above the floor [m].
        boulder_centers_m: (B, 3) sphere centers [m].
        boulder_radii_m: (B,) sphere radii [m].
        boulder_top_heights_m: (B,) height of each boulder's top above the floor [m].
        boulder_rows: (B,) `BoulderRow` of each boulder.
        floor_friction, boulder_friction, wall_friction: Coulomb coefficients [-].
        base_spacing_m: the base lattice constant a [m] (NaN where the terrain has none).
    """

    channel_length_m: float
    channel_width_m: float
    wall_height_m: float
    boulder_centers_m: NDArray[np.floating]
    boulder_radii_m: NDArray[np.floating]
    boulder_top_heights_m: NDArray[np.floating]
    boulder_rows: NDArray[np.integer]
    floor_friction: float
    boulder_friction: float
    wall_friction: float
    base_spacing_m: float = float("nan")

    @property
    def n_boulders(self) -> int:
        """Number of boulders B."""
        return int(self.boulder_radii_m.shape[0])

    def footprint_radii_m(self) -> NDArray[np.floating]:
        """(B,) radius of each boulder's circle of contact with the floor [m]."""
        import numpy as np

        z = self.boulder_centers_m[:, 2]
        r = self.boulder_radii_m
        return np.sqrt(np.clip(r**2 - np.minimum(z, 0.0) ** 2, 0.0, None))

    def height_at(
        self, x_m: NDArray[np.floating], y_m: NDArray[np.floating]
    ) -> NDArray[np.floating]:
        """Terrain surface height above the floor at points (x, y) [m] (0 where no boulder)."""
        import numpy as np

        x = np.asarray(x_m, dtype=float)[..., None]
        y = np.asarray(y_m, dtype=float)[..., None]
        c = self.boulder_centers_m
        d2 = (x - c[:, 0]) ** 2 + (y - c[:, 1]) ** 2
        inside = d2 < self.boulder_radii_m**2
        z = np.where(inside, c[:, 2] + np.sqrt(np.clip(self.boulder_radii_m**2 - d2, 0, None)), 0.0)
        if self.n_boulders == 0:
            return np.zeros(np.broadcast(x[..., 0], y[..., 0]).shape)
        return np.clip(z.max(axis=-1), 0.0, None)
