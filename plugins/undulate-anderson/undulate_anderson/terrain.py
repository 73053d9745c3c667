"""The Anderson boulder channel: the base row of the Aubry-André channel plus *random* perturbers.

The paper's terrain superposes two periodic rows (base spacing a, perturbing spacing a/beta), the
classical analogue of the Aubry-André potential V cos(2 pi beta i + phi). Anderson's model puts
independent random energies on the sites of a lattice instead. Two classical analogues, chosen by
`disorder`:

- ``positions`` (default): the perturbing boulders, as many as an AA row of the same beta would
  hold (mean spacing a/beta), at independent uniform positions along the channel, tops at h.
  The one change from the AA channel is quasi-periodic order replaced by none.
- ``heights``: one perturbing boulder midway between each pair of base boulders (a regular
  lattice), each top drawn uniformly from [0, 2h] (mean h; capped at d): random on-site
  "energies" on a periodic lattice, Anderson's own setting.

The disorder is drawn from the generator `layout` is given: the trial's, so every trial sees its
own realization (and trial i the same one at every sweep point: only h scales it). Without a
generator (the start-position rule, viewers) the layout is the realization of `realization_seed`;
with ``realization: fixed`` every trial uses that one (quenched disorder shared by the ensemble).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, field_validator, model_validator

from undulate.terrain.aubry_andre import GOLDEN_BETA, parse_beta
from undulate.terrain.base import TerrainSpec
from undulate.terrain.layout import BoulderRow, TerrainLayout


class AndersonTerrain(TerrainSpec):
    """Base row of spacing a at height s, and randomly placed or sized perturbing boulders."""

    kind: Literal["anderson"] = "anderson"
    disorder: Literal["positions", "heights"] = Field(
        "positions",
        description="random perturber positions (at height h) or random heights (mean h) "
        "on the base lattice's midpoints",
    )
    realization: Literal["per_trial", "fixed"] = Field(
        "per_trial",
        description="draw the disorder from each trial's generator, or once from realization_seed",
    )
    realization_seed: int = Field(
        0, ge=0, description="seed of the realization used without a trial's generator"
    )
    boulder_diameter_m: float = Field(0.0635, gt=0, description="sphere diameter d [m]")
    base_top_height_d: float = Field(
        0.2, ge=0, le=1, description="base-row top height s above the floor, in units of d"
    )
    perturbing_top_height_d: float = Field(
        0.0, ge=0, le=1, description="perturber top height h (disorder heights: mean), in d"
    )
    beta: float = Field(
        GOLDEN_BETA,
        gt=0,
        description="disorder positions: perturber density is beta / a, as in an AA row",
    )
    base_spacing_m: float | None = Field(
        None, gt=0, description="base spacing a [m]; default: half the gait's body wavelength"
    )
    field_start_m: float = Field(0.0, ge=0, description="x of the first base boulder [m]")
    channel_width_m: float = Field(0.127, gt=0, description="inner width between walls [m]")
    channel_length_m: float = Field(2.44, gt=0, description="channel length [m]")
    wall_height_m: float = Field(0.1016, gt=0, description="wall height [m]")
    floor_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on floor")
    boulder_friction: float = Field(0.4, ge=0, description="Coulomb coefficient, robot on boulder")
    wall_friction: float = Field(0.0, ge=0, description="Coulomb coefficient, robot on wall")

    _parse_beta = field_validator("beta", mode="before")(lambda cls, v: parse_beta(v))

    @model_validator(mode="after")
    def _width_holds_a_boulder(self) -> AndersonTerrain:
        if self.channel_width_m <= self.boulder_diameter_m * 0.5:
            raise ValueError("channel_width_m must exceed the boulder radius")
        if self.field_start_m > self.channel_length_m:
            raise ValueError("field_start_m must lie inside the channel")
        return self

    def base_spacing(self, body_wavelength_m: float) -> float:
        """The base lattice constant a [m]: as given, else half the body wavelength (paper)."""
        return self.base_spacing_m if self.base_spacing_m is not None else body_wavelength_m / 2.0

    def layout(
        self, body_wavelength_m: float, rng: np.random.Generator | None = None
    ) -> TerrainLayout:
        """Boulder positions and heights; the disorder comes from `rng` (see the module doc)."""
        if rng is None or self.realization == "fixed":
            rng = np.random.default_rng(self.realization_seed)
        a = self.base_spacing(body_wavelength_m)
        d = self.boulder_diameter_m
        start, length = self.field_start_m, self.channel_length_m
        base_x = start + a * np.arange(int(math.floor((length - start) / a)) + 1)
        base_top = np.full(base_x.size, self.base_top_height_d * d)
        h = self.perturbing_top_height_d * d
        # The draws do not depend on h, so a sweep over h scales one realization per trial.
        if self.disorder == "positions":
            count = int(round((length - start) * self.beta / a))
            x: NDArray[np.floating] = np.sort(rng.uniform(start, length, size=count))
            top: NDArray[np.floating] = np.full(count, h)
        else:
            x = base_x[:-1] + a / 2
            top = np.minimum(2.0 * h * rng.uniform(0.0, 1.0, size=x.size), d)
        xs = np.concatenate([base_x, x])
        tops = np.concatenate([base_top, top])
        rows = np.concatenate(
            [
                np.full(base_x.size, int(BoulderRow.BASE)),
                np.full(x.size, int(BoulderRow.PERTURBING)),
            ]
        )
        keep = tops > 0  # a boulder whose top is at or below the floor does not exist
        xs, tops, rows = xs[keep], tops[keep], rows[keep]
        order = np.argsort(xs, kind="stable")
        xs, tops, rows = xs[order], tops[order], rows[order]
        radius = d / 2
        centers = np.column_stack([xs, np.zeros_like(xs), tops - radius])
        return TerrainLayout(
            channel_length_m=length,
            channel_width_m=self.channel_width_m,
            wall_height_m=self.wall_height_m,
            boulder_centers_m=centers,
            boulder_radii_m=np.full(xs.size, radius),
            boulder_top_heights_m=tops,
            boulder_rows=rows,
            floor_friction=self.floor_friction,
            boulder_friction=self.boulder_friction,
            wall_friction=self.wall_friction,
            base_spacing_m=a,
        )
