"""Planar chain kinematics: the body shape that joint angles imply."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def chain_points_m(
    joint_angles_rad: NDArray[np.floating], link_pitch_m: float
) -> NDArray[np.floating]:
    """Module centers of a planar chain, head first, centered and aligned with +x.

    Args:
        joint_angles_rad: (T, N) joint angles [rad]; joint m turns module m relative to m-1.
        link_pitch_m: distance between neighbouring module centers [m].

    Returns:
        (T, N+1, 2) module centers [m] in a frame whose origin is the chain's centroid and whose
        x axis is the mean direction from tail to head, so the shape can be drawn or placed
        without knowing where the body actually was (a joint log carries no position).
    """
    angles = np.atleast_2d(np.asarray(joint_angles_rad, dtype=float))
    n_samples, n_joints = angles.shape
    # Heading of each module measured from the head; walking tail-ward reverses the direction.
    headings = np.concatenate([np.zeros((n_samples, 1)), np.cumsum(angles, axis=1)], axis=1)
    steps = -link_pitch_m * np.stack([np.cos(headings[:, 1:]), np.sin(headings[:, 1:])], axis=-1)
    points = np.concatenate([np.zeros((n_samples, 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    points -= points.mean(axis=1, keepdims=True)
    axis = points[:, 0, :] - points[:, -1, :]
    norm = np.linalg.norm(axis, axis=1, keepdims=True)
    axis = np.where(norm > 0, axis / np.where(norm > 0, norm, 1.0), np.array([1.0, 0.0]))
    cos, sin = axis[:, 0:1], axis[:, 1:2]
    x = points[..., 0] * cos + points[..., 1] * sin
    y = -points[..., 0] * sin + points[..., 1] * cos
    return np.stack([x, y], axis=-1)
