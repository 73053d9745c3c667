"""Module centers of the Drake chain from its state vectors, in numpy (no per-sample Drake calls).

The chain is the head module (a free body) and N modules hinged to it by yaw joints at the
midpoints between module centers, so every module lies in the head's x-y plane and its center
follows from the head pose and the joint angles in closed form. Tests check this against
Drake's own forward kinematics.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def quaternion_to_matrix(quaternion_wxyz: NDArray[np.floating]) -> NDArray[np.floating]:
    """(T, 3, 3) rotation matrices of (T, 4) quaternions [w, x, y, z] (normalized here)."""
    q = np.asarray(quaternion_wxyz, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def chain_offsets_m(
    joint_angles_rad: NDArray[np.floating], link_pitch_m: float
) -> NDArray[np.floating]:
    """(T, N+1, 3) module centers in the head module's frame [m], head first.

    With module headings theta_m = alpha_1 + ... + alpha_m (theta_0 = 0) and joint m halfway
    between modules m-1 and m, c_m = c_{m-1} - (p/2) (e(theta_{m-1}) + e(theta_m)), where
    e(theta) = (cos theta, sin theta) and p is the link pitch.
    """
    angles = np.atleast_2d(np.asarray(joint_angles_rad, dtype=float))
    n_samples = angles.shape[0]
    headings = np.concatenate([np.zeros((n_samples, 1)), np.cumsum(angles, axis=1)], axis=1)
    half = 0.5 * link_pitch_m * np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    steps = half[:, :-1] + half[:, 1:]
    planar = np.concatenate([np.zeros((n_samples, 1, 2)), -np.cumsum(steps, axis=1)], axis=1)
    return np.concatenate([planar, np.zeros((n_samples, planar.shape[1], 1))], axis=-1)


def module_centers_m(
    head_quaternion_wxyz: NDArray[np.floating],
    head_position_m: NDArray[np.floating],
    joint_angles_rad: NDArray[np.floating],
    link_pitch_m: float,
) -> NDArray[np.floating]:
    """(T, N+1, 3) module centers in the world [m].

    From (T, 4) head quaternions, (T, 3) head positions [m] and (T, N) joint angles [rad].
    """
    rotation = quaternion_to_matrix(head_quaternion_wxyz)
    offsets = chain_offsets_m(joint_angles_rad, link_pitch_m)
    return np.asarray(head_position_m)[:, None, :] + np.einsum("tij,tmj->tmi", rotation, offsets)
