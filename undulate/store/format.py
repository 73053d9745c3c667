"""The trajectory file format (`undulate.trajectory_format`) as the store writes it: atomically."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from undulate.store.atomic import write_bytes_atomic
from undulate.trajectory import Trajectory
from undulate.trajectory_format import (
    CHANNEL_INFO,
    FORMAT_NAME,
    FORMAT_VERSION,
    GROUP,
    StoredShard,
    TrajectoryFileError,
    as_read_back,
    compression_pays,
    encode_trajectories,
    failed_trajectory,
    iter_trajectories,
    read_index,
    read_trajectories,
    to_json,
)


def write_trajectories(
    path: str | Path, trajectories: Sequence[Trajectory], metadata: Mapping[str, Any] | None = None
) -> Path:
    """Write a trajectory file atomically (temporary name, fsync, rename)."""
    return write_bytes_atomic(path, encode_trajectories(trajectories, metadata))


__all__ = [
    "CHANNEL_INFO",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "GROUP",
    "StoredShard",
    "TrajectoryFileError",
    "as_read_back",
    "compression_pays",
    "encode_trajectories",
    "failed_trajectory",
    "iter_trajectories",
    "read_index",
    "read_trajectories",
    "to_json",
    "write_trajectories",
]
