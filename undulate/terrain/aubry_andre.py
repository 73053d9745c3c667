"""The Aubry-André boulder channel of the paper (Results, Fig. 1; Methods, boulder arrays)."""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from undulate.terrain.base import TerrainSpec
from undulate.terrain.layout import BoulderRow, TerrainLayout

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


class AubryAndreTerrain(TerrainSpec):
    """Two rows of truncated spheres along the channel centerline.

    Base row: spacing a, tops at s = `base_top_height_d` * d. Perturbing row: spacing a / beta,
    tops at h = `perturbing_top_height_d` * d. Both rows lie on the centerline y = 0 (the paper's
    "linear array"; see docs/physics/terrain.md); where two boulders overlap their union is the
    obstacle. A boulder whose top would be at or below the floor is left out.
    """

    kind: Literal["aubry_andre"] = "aubry_andre"
    boulder_diameter_m: float = Field(0.0635, gt=0, description="sphere diameter d [m]")
    base_top_height_d: float = Field(
        0.2, ge=0, le=1, description="base-row top height s above the floor, in units of d"
    )
    perturbing_top_height_d: float = Field(
        0.0, ge=0, le=1, description="perturbing-row top height h above the floor, in units of d"
    )
    beta: float = Field(
        GOLDEN_BETA, gt=0, description="commensurability: perturbing spacing is a / beta"
    )
    base_spacing_m: float | None = Field(
        None, gt=0, description="base spacing a [m]; default: half the gait's body wavelength"
    )
    field_start_m: float = Field(
        0.0, description="x of the first base boulder [m] (the channel entrance is x = 0)"
    )
    perturbing_offset_m: float = Field(
        0.0, description="x offset of the perturbing row's first boulder from field_start_m [m]"
    )
    channel_width_m: float = Field(0.127, gt=0, description="inner width between walls [m]")
    channel_length_m: float = Field(2.44, gt=0, description="channel length [m]")
    wall_height_m: float = Field(0.1016, gt=0, description="wall height [m]")
    floor_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on floor")
    boulder_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on boulder")
    wall_friction: float = Field(0.0, ge=0, description="Coulomb coefficient, robot on wall")

    _parse_beta = field_validator("beta", mode="before")(lambda cls, v: parse_beta(v))

    @model_validator(mode="after")
    def _width_holds_a_boulder(self) -> AubryAndreTerrain:
        if self.channel_width_m <= self.boulder_diameter_m * 0.5:
            raise ValueError("channel_width_m must exceed the boulder radius")
        return self

    def base_spacing(self, body_wavelength_m: float) -> float:
        """The base lattice constant a [m]: as given, else half the body wavelength (paper)."""
        return self.base_spacing_m if self.base_spacing_m is not None else body_wavelength_m / 2.0

    def layout(
        self, body_wavelength_m: float, rng: np.random.Generator | None = None
    ) -> TerrainLayout:
        """Boulder positions and heights for the channel."""
        a = self.base_spacing(body_wavelength_m)
        radius = self.boulder_diameter_m / 2.0
        rows = []
        for row, spacing, top_d, start in (
            (BoulderRow.BASE, a, self.base_top_height_d, self.field_start_m),
            (
                BoulderRow.PERTURBING,
                a / self.beta,
                self.perturbing_top_height_d,
                self.field_start_m + self.perturbing_offset_m,
            ),
        ):
            top = top_d * self.boulder_diameter_m
            if top <= 0:
                continue
            n = int(math.floor((self.channel_length_m - start) / spacing)) + 1
            x = start + spacing * np.arange(max(n, 0))
            x = x[(x >= 0) & (x <= self.channel_length_m)]
            centers = np.column_stack([x, np.zeros_like(x), np.full_like(x, top - radius)])
            rows.append((centers, np.full(len(x), int(row))))
        if rows:
            centers = np.concatenate([c for c, _ in rows])
            labels = np.concatenate([r for _, r in rows])
        else:
            centers, labels = np.zeros((0, 3)), np.zeros(0, dtype=int)
        order = np.argsort(centers[:, 0], kind="stable")
        centers, labels = centers[order], labels[order]
        return TerrainLayout(
            channel_length_m=self.channel_length_m,
            channel_width_m=self.channel_width_m,
            wall_height_m=self.wall_height_m,
            boulder_centers_m=centers,
            boulder_radii_m=np.full(len(centers), radius),
            boulder_top_heights_m=centers[:, 2] + radius,
            boulder_rows=labels.astype(int),
            floor_friction=self.floor_friction,
            boulder_friction=self.boulder_friction,
            wall_friction=self.wall_friction,
            base_spacing_m=a,
        )
