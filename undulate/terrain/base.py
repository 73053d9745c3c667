"""The contract every terrain plugin honours."""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

from undulate.spec import PluginSpec
from undulate.terrain.layout import TerrainLayout

if TYPE_CHECKING:
    import numpy as np


class TerrainSpec(PluginSpec, abc.ABC):
    """A terrain section of the scenario; `layout` turns it into boulders and walls."""

    @abc.abstractmethod
    def layout(
        self, body_wavelength_m: float, rng: np.random.Generator | None = None
    ) -> TerrainLayout:
        """The course for a gait of body wavelength `body_wavelength_m` [m].

        `rng` is the trial's generator, for terrains that are random per trial; deterministic
        terrains ignore it.
        """
