"""The project's own HDF5 trajectory format: one file holds any number of `Trajectory` records.

It sits beside `undulate.trajectory`, below the store and the log readers, which both use it.
Layout, format version 2 (docs/data-format.md), readable from Python (h5py), MATLAB
(``h5read``) and Julia (HDF5.jl): each channel is ONE dataset holding every trajectory's samples
one after the other, and an index of one entry per trajectory says where each one's rows are::

    /                         attrs: format = "undulate-trajectories", format_version = 2,
                                     created_by, n_trajectories, index_by, metadata_json
                                     (+ its scalars)
    /trajectories/            the index, (n,) each, in stored order:
        trial_index           int64   the trial index (index_by = "trial_index") when every
                                      trajectory has a distinct attrs["trial_index"], else the
                                      position in the file (index_by = "position")
        sample_start          int64   first row of the trajectory in every channel dataset
        n_samples             int64   its number of rows
        outcome, reason, channels, attrs_json      UTF-8 strings
        wavelength_m, period_s                     float64
                              the channels, rows sample_start : sample_start + n_samples:
        time_s                (sum T,) float64, units "s"
        com_m                 (sum T, 3) float32, units "m"
        body_points_m         (sum T, P, 3) float32, units "m"
        joint_angles_rad      (sum T, N) float32, units "rad"
        commanded_angles_rad  (sum T, N) float32, units "rad"
        joint_torques_Nm      (sum T, N) float32, units "N*m"

A channel no trajectory has is absent; the rows of a trajectory that lacks a channel others have
are NaN, and its `channels` entry leaves it out (reading gives None). Writing every channel once
per file, not once per trajectory, is what keeps the store's cost below a fast engine's
(issue 13): HDF5's cost is per dataset, not per byte. Time stays float64 because sample times
are compared exactly (strictly increasing, termination at a sample); the other channels are
float32: their relative resolution of 6e-8 is 0.15 µm over the 2.44 m channel and 4e-7 rad at
pi, far below any simulator's accuracy. A channel holding a finite value beyond float32's range
(3.4e38) is stored as float64 instead, so that no value becomes inf. Arrays are chunked along
time, byte-shuffled, gzip-compressed and checksummed (fletcher32); reading gives float64 arrays.

Files of format version 1 (one group per trajectory, ``/trajectories/000017/com_m``) are still
read; nothing writes them any more.
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from undulate.trajectory import CHANNELS, Outcome, Trajectory

FORMAT_NAME = "undulate-trajectories"
#: The version this code writes; `READABLE_VERSIONS` are those it reads.
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
GROUP = "trajectories"

#: channel -> (units, axes description, stored dtype)
CHANNEL_INFO: dict[str, tuple[str, str, type[np.floating[Any]]]] = {
    "time_s": ("s", "(T,) sample times from the trial's start", np.float64),
    "com_m": ("m", "(T, 3) center of mass: x along the channel, y across, z up", np.float32),
    "body_points_m": ("m", "(T, P, 3) module centers, head first; x, y, z", np.float32),
    "joint_angles_rad": ("rad", "(T, N) achieved joint angles, joint 1 (head) first", np.float32),
    "commanded_angles_rad": ("rad", "(T, N) commanded joint angles, joint 1 first", np.float32),
    "joint_torques_Nm": ("N*m", "(T, N) torques the actuators applied, joint 1 first", np.float32),
}

#: The index datasets of a version-2 file: name -> what one entry says.
INDEX_INFO: dict[str, str] = {
    "trial_index": "the trial index, or the position in the file (root attribute index_by)",
    "sample_start": "first row of the trajectory in every channel dataset",
    "n_samples": "rows of the trajectory in every channel dataset",
    "outcome": "exited | terminated | time_limit | failed",
    "reason": "the termination rule's name or the failure message",
    "channels": "the channels the trajectory has, comma-separated",
    "attrs_json": "the trajectory's attrs as JSON",
    "wavelength_m": "the gait's body wavelength [m]",
    "period_s": "the gait period [s]",
}

# Group attributes the version-1 format owns; a trajectory's own attrs of these names stay in
# attrs_json.
_RESERVED = {"outcome", "reason", "wavelength_m", "period_s", "n_samples", "channels", "attrs_json"}
_CHUNK_SAMPLES = 2048
_FILTER_FROM = 64  # smaller arrays are stored contiguous: filters cost more than they save


class TrajectoryFileError(ValueError):
    """A file that is not an undulate trajectory file, or of an unknown format version."""


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def to_json(data: Any) -> str:
    """Compact JSON; numpy scalars and arrays become plain numbers and lists."""
    return json.dumps(data, default=_jsonable, separators=(",", ":"), sort_keys=True)


def _scalar_attribute(value: Any) -> Any | None:
    """An HDF5-native form of a scalar (for MATLAB/Julia readers), or None if not a scalar."""
    if isinstance(value, bool | np.bool_):
        return np.int8(bool(value))
    if isinstance(value, int | np.integer):
        value = int(value)
        if -(2**63) <= value < 2**63:
            return np.int64(value)
        if 0 <= value < 2**64:  # trial seeds are 64-bit unsigned
            return np.uint64(value)
        return None
    if isinstance(value, float | np.floating):
        return np.float64(value)
    if isinstance(value, str):
        return value
    return None


def _write_scalars(attrs: Any, data: Mapping[str, Any], skip: set[str]) -> None:
    for key, value in data.items():
        native = _scalar_attribute(value)
        if native is not None and key not in skip:
            attrs[key] = native


def _chunks(shape: tuple[int, ...]) -> tuple[int, ...]:
    return (min(shape[0], _CHUNK_SAMPLES), *shape[1:])


def _stored_as(array: np.ndarray[Any, Any], dtype: type[np.floating[Any]]) -> np.ndarray[Any, Any]:
    """`array` as `dtype`, or as float64 if a finite value of it would become inf in float32."""
    stored = np.ascontiguousarray(array, dtype=dtype)
    if dtype is np.float32 and np.isinf(stored).any():
        if np.count_nonzero(np.isinf(stored)) != np.count_nonzero(np.isinf(array)):
            return np.ascontiguousarray(array, dtype=np.float64)
    return stored


def index_numbering(trajectories: Sequence[Trajectory]) -> tuple[str, list[int]]:
    """The numbering rule and each trajectory's number: its trial index, else its position."""
    indices = [t.attrs.get("trial_index") for t in trajectories if isinstance(t, Trajectory)]
    if (
        len(indices) == len(trajectories)
        and all(isinstance(i, int | np.integer) and 0 <= i < 2**63 for i in indices)
        and len({int(i) for i in indices}) == len(indices)  # type: ignore[arg-type]
    ):
        return "trial_index", [int(i) for i in indices]  # type: ignore[arg-type]
    return "position", list(range(len(trajectories)))


def _stored_channels(trajectories: Sequence[Trajectory], n_rows: int) -> dict[str, Any]:
    """Every channel the trajectories hold, rows one after the other, in its stored dtype."""
    stored = {}
    for name in ("time_s", *CHANNELS):
        values = _concatenated(name, trajectories, n_rows)
        if values is not None:
            with np.errstate(over="ignore"):
                stored[name] = _stored_as(
                    np.asarray(values, dtype=np.float64), CHANNEL_INFO[name][2]
                )
    return stored


def _write_channel(group: Any, name: str, array: Any, compress: bool) -> None:
    units, axes, _ = CHANNEL_INFO[name]
    options: dict[str, Any] = {}
    if array.size >= _FILTER_FROM and array.shape[0] > 0:
        options = {"chunks": _chunks(array.shape), "fletcher32": True}
        if compress:
            # level 4 saves 2 % of the bytes for 15 % more time
            options.update(compression="gzip", compression_opts=1, shuffle=True)
    dataset = group.create_dataset(name, data=array, **options)
    dataset.attrs["units"] = units
    dataset.attrs["axes"] = axes


def _concatenated(name: str, trajectories: Sequence[Trajectory], n_rows: int) -> Any | None:
    """One channel of every trajectory, rows one after the other (NaN rows where it is absent)."""
    present = [getattr(t, name) for t in trajectories if getattr(t, name) is not None]
    if not present:
        return None
    trailing = present[0].shape[1:]
    for trajectory in trajectories:
        value = getattr(trajectory, name)
        if value is not None and value.shape[1:] != trailing:
            raise TrajectoryFileError(
                f"{name} has shape (T, {', '.join(map(str, value.shape[1:]))}) in one trajectory "
                f"and (T, {', '.join(map(str, trailing))}) in another: a file holds trajectories "
                "of one robot"
            )
    if len(present) == len(trajectories):
        return np.concatenate(present, axis=0) if len(present) > 1 else present[0]
    out = np.full((n_rows, *trailing), np.nan)
    row = 0
    for trajectory in trajectories:
        value = getattr(trajectory, name)
        if value is not None:
            out[row : row + trajectory.n_samples] = value
        row += trajectory.n_samples
    return out


class StoredShard:
    """Trajectories converted once to the form a file stores them in.

    The channels in their stored dtype and the attrs as JSON: a worker needs both the shard's
    bytes (`encode`) and the records as they read back (`read_back`), from one conversion.
    """

    def __init__(self, trajectories: Sequence[Trajectory]) -> None:
        for position, trajectory in enumerate(trajectories):
            if not isinstance(trajectory, Trajectory):
                raise TypeError(
                    f"item {position} is a {type(trajectory).__name__}, not a Trajectory"
                )
        self.trajectories = list(trajectories)
        self.n_samples = np.array([t.n_samples for t in trajectories], dtype=np.int64)
        self.channels = _stored_channels(trajectories, int(self.n_samples.sum()))
        self.attrs_json = [to_json(t.attrs) for t in trajectories]

    def encode(self, metadata: Mapping[str, Any] | None = None, *, compress: bool = True) -> bytes:
        """The file's bytes (`encode_trajectories`)."""
        buffer = io.BytesIO()
        _write_file(buffer, self, metadata or {}, compress)
        return buffer.getvalue()

    def read_back(self) -> list[Trajectory]:
        """The records as a reader of the file gets them (`as_read_back`)."""
        ends = np.cumsum(self.n_samples, dtype=np.int64)
        rows = [slice(int(end - n), int(end)) for n, end in zip(self.n_samples, ends, strict=True)]
        stored = {
            name: np.asarray(values, dtype=np.float64) for name, values in self.channels.items()
        }
        return [
            Trajectory(
                time_s=stored["time_s"][rows[k]],
                outcome=trajectory.outcome,
                reason=str(trajectory.reason),
                wavelength_m=float(trajectory.wavelength_m),
                period_s=float(trajectory.period_s),
                attrs=json.loads(self.attrs_json[k]),
                **{name: stored[name][rows[k]] for name in trajectory.channels},
            )
            for k, trajectory in enumerate(self.trajectories)
        ]


def _write_file(
    handle: Any, shard: StoredShard, metadata: Mapping[str, Any], compress: bool
) -> None:
    import h5py

    trajectories = shard.trajectories
    numbering, numbers = index_numbering(trajectories)
    n_samples, channels = shard.n_samples, shard.channels
    starts = np.concatenate(([0], np.cumsum(n_samples)[:-1])).astype(np.int64)
    text = h5py.string_dtype()
    index: dict[str, Any] = {
        "trial_index": np.array(numbers, dtype=np.int64),
        "sample_start": starts[: len(trajectories)],
        "n_samples": n_samples,
        "outcome": np.array([str(t.outcome.value) for t in trajectories], dtype=object),
        "reason": np.array([str(t.reason) for t in trajectories], dtype=object),
        "channels": np.array([",".join(t.channels) for t in trajectories], dtype=object),
        "attrs_json": np.array(shard.attrs_json, dtype=object),
        "wavelength_m": np.array([float(t.wavelength_m) for t in trajectories]),
        "period_s": np.array([float(t.period_s) for t in trajectories]),
    }
    with h5py.File(handle, "w") as h5:
        h5.attrs["format"] = FORMAT_NAME
        h5.attrs["format_version"] = FORMAT_VERSION
        h5.attrs["created_by"] = f"undulate {_version()}"
        h5.attrs["n_trajectories"] = len(trajectories)
        h5.attrs["index_by"] = numbering
        h5.attrs["metadata_json"] = to_json(dict(metadata))
        _write_scalars(
            h5.attrs, metadata, skip={"format", "format_version", "created_by", "index_by"}
        )
        root = h5.create_group(GROUP)
        for name, values in index.items():
            dataset = root.create_dataset(
                name, data=values, dtype=text if values.dtype == object else values.dtype
            )
            dataset.attrs["description"] = INDEX_INFO[name]
        _write_channel(root, "time_s", channels.get("time_s", np.zeros(0)), compress)
        for name in CHANNELS:
            if name in channels:
                _write_channel(root, name, channels[name], compress)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("undulate")
    except PackageNotFoundError:  # a source tree that was never installed
        return "0+unknown"


def encode_trajectories(
    trajectories: Sequence[Trajectory],
    metadata: Mapping[str, Any] | None = None,
    *,
    compress: bool = True,
) -> bytes:
    """The bytes of a trajectory file holding `trajectories` (workers encode, the store writes).

    `metadata` goes to the root: JSON in ``metadata_json``, and each scalar as its own attribute.
    Every trajectory's channel must have the same shape beyond time (one robot per file).
    `compress` gzips the channels (about half the bytes, for about 45 ms of CPU per MB stored:
    `compression_pays` says when that is worth it); every dataset is checksummed either way.
    """
    return StoredShard(trajectories).encode(metadata, compress=compress)


def as_read_back(trajectories: Sequence[Trajectory]) -> list[Trajectory]:
    """The trajectories as a file of them reads back, without writing or reading one.

    Each channel is rounded to the dtype `encode_trajectories` stores it in (chosen over the
    whole file, as it chooses), and the attrs go through the same JSON. So whatever is computed
    from these records (the metrics' per-trial rows, on a worker) equals what a reader of the
    stored shard computes.
    """
    return StoredShard(trajectories).read_back()


#: CPU time gzip level 1 with byte shuffling takes per MB of float32 channel data [s]
#: (measured on the project's 2-core machine: 378 ms for 8.2 MB of RFT channels).
GZIP_S_PER_MB = 0.046
#: Compress a shard when gzip costs at most this fraction of the time its trials took to compute.
COMPRESSION_BUDGET = 0.1


def stored_megabytes(trajectories: Sequence[Trajectory]) -> float:
    """The channel data a file of `trajectories` holds before compression [MB]."""
    n_values = sum(getattr(t, name).size for t in trajectories for name in t.channels) + sum(
        t.n_samples for t in trajectories
    )
    return 4e-6 * n_values


def compression_pays(trajectories: Sequence[Trajectory], compute_s: float) -> bool:
    """Whether gzip costs at most `COMPRESSION_BUDGET` of the trials' compute time `compute_s`.

    Drake's and MuJoCo's trials take far longer than compressing what they record, so their
    shards are compressed; RFT integrates a trial in 0.1 ms and would spend 40x that in gzip, so
    its shards are stored uncompressed (still checksummed): the pipeline keeps up with the engine
    (issue 13).
    """
    return GZIP_S_PER_MB * stored_megabytes(trajectories) <= COMPRESSION_BUDGET * compute_s


def _check_format(h5: Any, path: Path) -> int:
    """The file's format version, or `TrajectoryFileError` for a foreign or unknown file."""
    if h5.attrs.get("format") != FORMAT_NAME:
        raise TrajectoryFileError(
            f"{path}: not an undulate trajectory file (no format={FORMAT_NAME!r})"
        )
    version = int(h5.attrs.get("format_version", -1))
    if version not in READABLE_VERSIONS:
        raise TrajectoryFileError(
            f"{path}: trajectory format version {version}; this undulate reads versions "
            f"{', '.join(map(str, READABLE_VERSIONS))}"
        )
    return version


def _strings(dataset: Any) -> list[str]:
    return [str(s) for s in dataset.asstr()[()]]


class _Index:
    """The index of a version-2 file, read once: one entry per trajectory, in stored order."""

    def __init__(self, root: Any) -> None:
        self.sample_start = np.asarray(root["sample_start"][()], dtype=np.int64)
        self.n_samples = np.asarray(root["n_samples"][()], dtype=np.int64)
        self.outcome = _strings(root["outcome"])
        self.reason = _strings(root["reason"])
        self.channels = _strings(root["channels"])
        self.attrs_json = _strings(root["attrs_json"])
        self.wavelength_m = np.asarray(root["wavelength_m"][()], dtype=float)
        self.period_s = np.asarray(root["period_s"][()], dtype=float)

    def __len__(self) -> int:
        return len(self.outcome)

    def info(self, k: int) -> dict[str, Any]:
        return {
            "outcome": self.outcome[k],
            "reason": self.reason[k],
            "n_samples": int(self.n_samples[k]),
            "attrs": json.loads(self.attrs_json[k]),
        }


def _iter_version2(root: Any, wanted: set[int] | None) -> Iterator[Trajectory]:
    index = _Index(root)
    chosen = list(range(len(index)))
    if wanted is not None:
        chosen = [k for k in chosen if json.loads(index.attrs_json[k]).get("trial_index") in wanted]
    if not chosen:
        return
    stored = [name for name in ("time_s", *CHANNELS) if name in root]
    in_file = set(stored)
    whole = wanted is None or len(chosen) > len(index) // 4
    # Reading a whole dataset at once is what makes reading cheap; a few trials read their rows.
    arrays = {name: np.asarray(root[name][()], dtype=np.float64) for name in stored if whole}
    for k in chosen:
        rows = slice(int(index.sample_start[k]), int(index.sample_start[k] + index.n_samples[k]))
        has = set(filter(None, index.channels[k].split(",")))

        def channel(name: str, rows: slice = rows) -> np.ndarray[Any, Any]:
            if whole:
                return arrays[name][rows]
            return np.asarray(root[name][rows], dtype=np.float64)

        info = index.info(k)
        yield Trajectory(
            time_s=channel("time_s"),
            outcome=Outcome(info["outcome"]),
            reason=info["reason"],
            wavelength_m=float(index.wavelength_m[k]),
            period_s=float(index.period_s[k]),
            attrs=info["attrs"],
            **{name: channel(name) for name in CHANNELS if name in has and name in in_file},
        )


def _group_info(group: Any) -> dict[str, Any]:
    """A version-1 group's outcome, reason, n_samples and attrs."""
    attrs = json.loads(group.attrs["attrs_json"])
    return {
        "outcome": str(group.attrs["outcome"]),
        "reason": str(group.attrs["reason"]),
        "n_samples": int(group.attrs["n_samples"]),
        "attrs": attrs,
    }


def _read_group(group: Any) -> Trajectory:
    """A version-1 group (one trajectory, a dataset per channel)."""
    info = _group_info(group)
    channels = {
        name: np.asarray(group[name][()], dtype=np.float64) for name in CHANNELS if name in group
    }
    return Trajectory(
        time_s=np.asarray(group["time_s"][()], dtype=np.float64),
        outcome=Outcome(info["outcome"]),
        reason=info["reason"],
        wavelength_m=float(group.attrs["wavelength_m"]),
        period_s=float(group.attrs["period_s"]),
        attrs=info["attrs"],
        **channels,
    )


def _iter_version1(root: Any, wanted: set[int] | None) -> Iterator[Trajectory]:
    for name in sorted(root):
        group = root[name]
        if wanted is not None:
            index = json.loads(group.attrs["attrs_json"]).get("trial_index")
            if index not in wanted:
                continue
        yield _read_group(group)


def iter_trajectories(
    path: str | Path, trial_indices: Iterable[int] | None = None
) -> Iterator[Trajectory]:
    """The file's trajectories in stored order, or only those whose attrs' trial_index is listed."""
    import h5py

    path = Path(path)
    wanted = None if trial_indices is None else {int(i) for i in trial_indices}
    with h5py.File(path, "r") as h5:
        version = _check_format(h5, path)
        read = _iter_version2 if version == 2 else _iter_version1
        yield from read(h5[GROUP], wanted)


def read_trajectories(path: str | Path) -> list[Trajectory]:
    """Every trajectory of a file written by `write_trajectories`, as float64 arrays."""
    return list(iter_trajectories(path))


def read_index(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The file's metadata and, per trajectory, outcome, reason, n_samples and attrs (no arrays)."""
    import h5py

    path = Path(path)
    with h5py.File(path, "r") as h5:
        version = _check_format(h5, path)
        metadata = json.loads(h5.attrs["metadata_json"])
        root = h5[GROUP]
        if version == 2:
            index = _Index(root)
            return metadata, [index.info(k) for k in range(len(index))]
        return metadata, [_group_info(root[name]) for name in sorted(root)]


def failed_trajectory(
    reason: str, wavelength_m: float = math.nan, period_s: float = math.nan, **attrs: Any
) -> Trajectory:
    """A record of a trial that produced nothing: no samples, outcome FAILED, the reason."""
    return Trajectory(
        time_s=np.zeros(0),
        outcome=Outcome.FAILED,
        reason=reason,
        wavelength_m=wavelength_m,
        period_s=period_s,
        attrs=dict(attrs),
    )
