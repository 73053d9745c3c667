"""The Aubry-André boulder channel of the paper (Results, Fig. 1; Methods, boulder arrays)."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Literal

from pydantic import Field, field_validator

from undulate.terrain.channel import BoulderChannelTerrain
from undulate.terrain.layout import BoulderRow, TerrainLayout

if TYPE_CHECKING:
    import numpy as np

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).

#: The golden-mean commensurability of the paper, (sqrt(5) - 1) / 2.
GOLDEN_BETA = (math.sqrt(5.0) - 1.0) / 2.0


def parse_beta(value: object) -> float:
    """Read beta from a number, "golden", or a fraction string such as "2/3"."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in {"golden", "golden_mean", "(sqrt(5)-1)/2"}:
            return GOLDEN_BETA
        try:
            return float(Fraction(text))
        except (ValueError, ZeroDivisionError):
            raise ValueError(
                f"beta must be a number, a fraction like '2/3', or 'golden'; got {value!r}"
            ) from None
    if isinstance(value, int | float):
        return float(value)
    raise ValueError(f"beta must be a number, got {type(value).__name__}")


class AubryAndreTerrain(BoulderChannelTerrain):
    """Two rows of truncated spheres along the channel centerline.

    Base row: spacing a, tops at s = `base_top_height_d` * d. Perturbing row: spacing a / beta,
    tops at h = `perturbing_top_height_d` * d. Both rows lie on the centerline y = 0 (the paper's
    "linear array"; see docs/physics/terrain.md); where two boulders overlap their union is the
    obstacle. A boulder whose top would be at or below the floor is left out.
    """

    kind: Literal["aubry_andre"] = "aubry_andre"
    beta: float = Field(
        GOLDEN_BETA, gt=0, description="commensurability: perturbing spacing is a / beta"
    )
    field_start_m: float = Field(
        0.0, description="x of the first base boulder [m] (the channel entrance is x = 0)"
    )
    perturbing_offset_m: float = Field(
        0.0, description="x offset of the perturbing row's first boulder from field_start_m [m]"
    )

    _parse_beta = field_validator("beta", mode="before")(lambda cls, v: parse_beta(v))

    def layout(
        self, body_wavelength_m: float, rng: np.random.Generator | None = None
    ) -> TerrainLayout:
        """Boulder positions and heights for the channel."""
        import numpy as np

        a = self.base_spacing(body_wavelength_m)
        xs, tops, labels = [], [], []
        for row, spacing, top_d, start in (
            (BoulderRow.BASE, a, self.base_top_height_d, self.field_start_m),
            (
                BoulderRow.PERTURBING,
                a / self.beta,
                self.perturbing_top_height_d,
                self.field_start_m + self.perturbing_offset_m,
            ),
        ):
            n = int(math.floor((self.channel_length_m - start) / spacing)) + 1
            x = start + spacing * np.arange(max(n, 0))
            x = x[(x >= 0) & (x <= self.channel_length_m)]
            xs.append(x)
            tops.append(np.full(x.size, top_d * self.boulder_diameter_m))
            labels.append(np.full(x.size, int(row)))
        return self.channel_layout(
            np.concatenate(xs), np.concatenate(tops), np.concatenate(labels), a
        )
