"""The contract every gait plugin honours."""

from __future__ import annotations

import abc
from typing import TYPE_CHECKING

from undulate.spec import PluginSpec

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray


class GaitSpec(PluginSpec, abc.ABC):
    """A periodic joint-angle pattern; subclasses add their parameters as fields."""

    cycles: float

    @property
    @abc.abstractmethod
    def period_s(self) -> float:
        """Duration of one gait cycle [s]."""

    @property
    def duration_s(self) -> float:
        """Time the gait runs for: `cycles` periods [s]."""
        return self.cycles * self.period_s

    @abc.abstractmethod
    def joint_angles_rad(
        self, time_s: NDArray[np.floating], n_joints: int, phase_rad: float
    ) -> NDArray[np.floating]:
        """(T, N) commanded joint angles [rad] at times `time_s` (T,) [s]."""

    @abc.abstractmethod
    def joint_velocities_rad_s(
        self, time_s: NDArray[np.floating], n_joints: int, phase_rad: float
    ) -> NDArray[np.floating]:
        """(T, N) time derivative of `joint_angles_rad` [rad/s]."""

    @abc.abstractmethod
    def body_wavelength_m(self, n_joints: int, link_pitch_m: float) -> float:
        """Wavelength of the body wave projected on the direction of travel [m]."""
