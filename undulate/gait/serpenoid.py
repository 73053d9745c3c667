"""The serpenoid gait of the paper's Eq. 1."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Literal

from pydantic import Field

from undulate.gait.base import GaitSpec
from undulate.gait.ramp import half_cosine_ramp

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


class SerpenoidGait(GaitSpec):
    """alpha_m(t) = A r(t) sin(2 pi m/N * c - omega t + phase), m = 1..N (paper Eq. 1).

    c = (N+1)/N when `finite_joint_correction` is on (the paper's footnote to Eq. 1), else 1.
    The wave travels from the head (m = 1) to the tail (m = N), so the robot moves head-first.
    r(t) ramps the amplitude from 0 to 1 over `ramp_in_cycles` with a smooth (half-cosine) profile;
    0 means the full amplitude from t = 0.
    """

    kind: Literal["serpenoid"] = "serpenoid"
    amplitude_deg: float = Field(50.0, gt=0, le=120, description="joint amplitude A [deg]")
    frequency_Hz: float = Field(
        0.5, gt=0, description="undulation frequency [Hz]; the paper's simulations used 0.5 Hz"
    )
    cycles: float = Field(10.0, gt=0, description="gait cycles to run (the paper: 10)")
    finite_joint_correction: bool = Field(
        True, description="multiply 2 pi m/N by (N+1)/N, as the paper's footnote to Eq. 1 says"
    )
    ramp_in_cycles: float = Field(
        0.0, ge=0, description="cycles over which the amplitude ramps in from zero"
    )

    @property
    def period_s(self) -> float:
        """One gait cycle [s]."""
        return 1.0 / self.frequency_Hz

    @property
    def omega_rad_s(self) -> float:
        """Angular frequency omega [rad/s]."""
        return 2.0 * math.pi * self.frequency_Hz

    def spatial_phase_step_rad(self, n_joints: int) -> float:
        """Phase difference between neighbouring joints, 2 pi c / N [rad]."""
        factor = (n_joints + 1) / n_joints if self.finite_joint_correction else 1.0
        return 2.0 * math.pi * factor / n_joints

    def _ramp(
        self, time_s: NDArray[np.floating]
    ) -> tuple[NDArray[np.floating], NDArray[np.floating]]:
        """Amplitude envelope r(t) and its derivative [1/s]: the half-cosine ramp-in."""
        return half_cosine_ramp(time_s, self.ramp_in_cycles * self.period_s)

    def _phase(
        self, time_s: NDArray[np.floating], n_joints: int, phase_rad: float
    ) -> NDArray[np.floating]:
        import numpy as np

        m = np.arange(1, n_joints + 1)
        step = self.spatial_phase_step_rad(n_joints)
        return step * m[None, :] - self.omega_rad_s * time_s[:, None] + phase_rad

    def joint_angles_rad(
        self, time_s: NDArray[np.floating], n_joints: int, phase_rad: float = 0.0
    ) -> NDArray[np.floating]:
        """(T, N) commanded joint angles [rad]."""
        import numpy as np

        time_s = np.atleast_1d(np.asarray(time_s, dtype=float))
        r, _ = self._ramp(time_s)
        amplitude = math.radians(self.amplitude_deg)
        return amplitude * r[:, None] * np.sin(self._phase(time_s, n_joints, phase_rad))

    def joint_velocities_rad_s(
        self, time_s: NDArray[np.floating], n_joints: int, phase_rad: float = 0.0
    ) -> NDArray[np.floating]:
        """(T, N) joint angular velocities of the command [rad/s]."""
        import numpy as np

        time_s = np.atleast_1d(np.asarray(time_s, dtype=float))
        r, dr = self._ramp(time_s)
        amplitude = math.radians(self.amplitude_deg)
        phase = self._phase(time_s, n_joints, phase_rad)
        return amplitude * (
            dr[:, None] * np.sin(phase) - r[:, None] * self.omega_rad_s * np.cos(phase)
        )

    def heading_amplitude_rad(self, n_joints: int) -> float:
        """Amplitude of the module headings, A / (2 sin(delta/2)) for phase step delta [rad].

        The heading of a module is the sum of the joint angles before it; a sum of sinusoids
        with constant phase step delta is a sinusoid of this amplitude.
        """
        step = self.spatial_phase_step_rad(n_joints)
        return math.radians(self.amplitude_deg) / (2.0 * math.sin(step / 2.0))

    def body_wavelength_m(self, n_joints: int, link_pitch_m: float) -> float:
        """Body wavelength along the direction of travel [m].

        Along the body one wavelength spans 2 pi / delta links; projected on the mean direction
        each link contributes link_pitch * <cos(theta)> where theta = Theta sin(phi) is its heading,
        and the phase average of cos(Theta sin phi) is the Bessel function J0(Theta).
        """
        from scipy.special import j0  # here, not at import: `undulate validate` starts faster

        links_per_wave = 2.0 * math.pi / self.spatial_phase_step_rad(n_joints)
        return float(link_pitch_m * links_per_wave * j0(self.heading_amplitude_rad(n_joints)))
