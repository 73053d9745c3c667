"""Planar chain kinematics: the body shape that joint angles imply, for the robot as built.

The robot is N+1 modules whose centers are one link pitch p apart when straight, joined by yaw
joints halfway between neighbouring centers (the Drake and MuJoCo models both build it so). With
module headings theta_m = alpha_1 + ... + alpha_m (theta_0 = 0, the head) and e(theta) =
(cos theta, sin theta), module m's center is

    c_m = c_{m-1} - (p/2) (e(theta_{m-1}) + e(theta_m)),

so two neighbours bent by alpha are p cos(alpha/2) apart, not p. Every consumer of a body shape
(the simulators' records, replay's implied shape, the viewers) uses this one model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

# numpy is imported where it computes, so validating a scenario (`undulate validate`) does not
# load it (benchmarks/bench_startup.py).


def chain_offsets_m(
    joint_angles_rad: NDArray[np.floating], link_pitch_m: float
) -> NDArray[np.floating]:
    """(T, N+1, 3) module centers in the head module's frame [m], head first (z = 0).

    Args:
        joint_angles_rad: (T, N) joint angles [rad]; joint m turns module m relative to m-1.
        link_pitch_m: distance between neighbouring module centers of the straight chain [m].
    """
    import numpy as np

    angles = np.atleast_2d(np.asarray(joint_angles_rad, dtype=float))
    n_samples = angles.shape[0]
    headings = np.concatenate([np.zeros((n_samples, 1)), np.cumsum(angles, axis=1)], axis=1)
    half = 0.5 * link_pitch_m * np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    steps = half[:, :-1] + half[:, 1:]
    planar = np.concatenate([np.zeros((n_samples, 1, 2)), -np.cumsum(steps, axis=1)], axis=1)
    return np.concatenate([planar, np.zeros((n_samples, planar.shape[1], 1))], axis=-1)


def chain_points_m(
    joint_angles_rad: NDArray[np.floating], link_pitch_m: float
) -> NDArray[np.floating]:
    """Module centers of the planar chain, head first, centered and aligned with +x.

    Args:
        joint_angles_rad: (T, N) joint angles [rad]; joint m turns module m relative to m-1.
        link_pitch_m: distance between neighbouring module centers of the straight chain [m].

    Returns:
        (T, N+1, 2) module centers [m] in a frame whose origin is the chain's centroid and whose
        x axis is the mean direction from tail to head, so the shape can be drawn or placed
        without knowing where the body actually was (a joint log carries no position).
    """
    import numpy as np

    points = chain_offsets_m(joint_angles_rad, link_pitch_m)[..., :2]
    points -= points.mean(axis=1, keepdims=True)
    axis = points[:, 0, :] - points[:, -1, :]
    norm = np.linalg.norm(axis, axis=1, keepdims=True)
    axis = np.where(norm > 0, axis / np.where(norm > 0, norm, 1.0), np.array([1.0, 0.0]))
    cos, sin = axis[:, 0:1], axis[:, 1:2]
    x = points[..., 0] * cos + points[..., 1] * sin
    y = -points[..., 0] * sin + points[..., 1] * cos
    return np.stack([x, y], axis=-1)
