"""Trajectories built directly from closed-form signals, for the metrics tests (no backend)."""

from __future__ import annotations

from typing import Any

import numpy as np

from undulate.trajectory import Outcome, Trajectory

PERIOD_S = 2.0
WAVELENGTH_M = 0.3
RATE_HZ = 100.0
N_JOINTS = 9
AMPLITUDE_RAD = np.radians(50.0)


def times(periods: float, rate_Hz: float = RATE_HZ, period_s: float = PERIOD_S) -> np.ndarray:
    """(T,) uniform sample times [s] covering `periods` gait periods, both ends included."""
    return np.arange(int(round(periods * period_s * rate_Hz)) + 1) / rate_Hz


def serpenoid(time_s: np.ndarray, frequency_Hz: float, delay_s: float = 0.0) -> np.ndarray:
    """(T, N) paper Eq. 1 joint angles [rad], delayed by `delay_s`."""
    m = np.arange(1, N_JOINTS + 1)
    spatial = 2 * np.pi * m / N_JOINTS * (N_JOINTS + 1) / N_JOINTS
    return AMPLITUDE_RAD * np.sin(spatial - 2 * np.pi * frequency_Hz * (time_s[:, None] - delay_s))


def trajectory(
    time_s: np.ndarray,
    x_lambda: np.ndarray | None = None,
    *,
    outcome: Outcome = Outcome.TIME_LIMIT,
    period_s: float = PERIOD_S,
    wavelength_m: float = WAVELENGTH_M,
    x0_m: float = 0.25,
    torque_head_Nm: np.ndarray | None = None,
    angles: bool = False,
    **channels: Any,
) -> Trajectory:
    """A record whose center of mass moves X(t) = x_lambda wavelengths from x0_m along +x.

    `torque_head_Nm` fills joint 1 (the head) of a torque channel whose other joints are zero;
    `angles` adds commanded and achieved serpenoid angles at the gait frequency.
    """
    if x_lambda is not None:
        scale_m = wavelength_m if np.isfinite(wavelength_m) else WAVELENGTH_M  # a log without one
        x = x0_m + scale_m * np.asarray(x_lambda, dtype=float)
        channels["com_m"] = np.column_stack([x, np.zeros_like(x), np.full_like(x, 0.017)])
    if torque_head_Nm is not None:
        torque = np.zeros((time_s.size, N_JOINTS))
        torque[:, 0] = torque_head_Nm
        channels["joint_torques_Nm"] = torque
    if angles:
        channels["commanded_angles_rad"] = serpenoid(time_s, 1.0 / PERIOD_S)
        channels["joint_angles_rad"] = serpenoid(time_s, 1.0 / PERIOD_S, delay_s=0.04)
    return Trajectory(
        time_s=time_s,
        outcome=outcome,
        reason=outcome.value,
        wavelength_m=wavelength_m,
        period_s=period_s,
        **channels,
    )
