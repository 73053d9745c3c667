"""The results store: run directories of HDF5 shards, crash-safe and resumable.

`RunStore` writes a run directory, `load_run` (``undulate.load``) reads one, and
`write_trajectories` / `read_trajectories` are the project's trajectory file format.
"""

from undulate.store.format import (
    TrajectoryFileError,
    encode_trajectories,
    iter_trajectories,
    read_index,
    read_trajectories,
    write_trajectories,
)
from undulate.store.results import RunResults, load_run
from undulate.store.run_store import (
    DEFAULT_SHARD_SIZE,
    RunDirectoryBusy,
    RunDirectoryMismatch,
    RunStore,
    scenario_identity,
)

__all__ = [
    "DEFAULT_SHARD_SIZE",
    "RunDirectoryBusy",
    "RunDirectoryMismatch",
    "RunResults",
    "RunStore",
    "TrajectoryFileError",
    "encode_trajectories",
    "iter_trajectories",
    "load_run",
    "read_index",
    "read_trajectories",
    "scenario_identity",
    "write_trajectories",
]
