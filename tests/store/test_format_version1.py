"""Files and run directories of trajectory format version 1 (a group per trajectory) still load.

`write_version1` writes the old layout by hand with h5py, as docs/data-format.md described it
before format version 2: one group per trajectory named by its trial index, one dataset per
channel in it. A run directory whose shards are rewritten in that layout (manifest checksums
updated, as the old code would have recorded them) loads, reports the same tables, and exports.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
from execution.toy_backends import ToyBackend

from undulate import api
from undulate.results import load_run, run_info
from undulate.scenario import validate_scenario
from undulate.store import read_index, read_trajectories, write_trajectories
from undulate.store.manifest import MANIFEST_FILE, sealed, sha256_file, unsealed
from undulate.trajectory import CHANNELS, Outcome, Trajectory
from undulate.trajectory_format import to_json


def write_version1(path: Path, trajectories: list[Trajectory], metadata: dict) -> None:
    """The version-1 layout: /trajectories/<trial index, 6 digits>/<channel>, attrs per group."""
    with h5py.File(path, "w") as h5:
        h5.attrs["format"] = "undulate-trajectories"
        h5.attrs["format_version"] = 1
        h5.attrs["created_by"] = "undulate 0.1"
        h5.attrs["n_trajectories"] = len(trajectories)
        h5.attrs["group_names"] = "trial_index"
        h5.attrs["metadata_json"] = to_json(metadata)
        root = h5.create_group("trajectories")
        for trajectory in trajectories:
            group = root.create_group(f"{int(trajectory.attrs['trial_index']):06d}")
            group.attrs["outcome"] = trajectory.outcome.value
            group.attrs["reason"] = trajectory.reason
            group.attrs["wavelength_m"] = trajectory.wavelength_m
            group.attrs["period_s"] = trajectory.period_s
            group.attrs["n_samples"] = trajectory.n_samples
            group.attrs["channels"] = ",".join(trajectory.channels)
            group.attrs["attrs_json"] = to_json(trajectory.attrs)
            group.create_dataset("time_s", data=trajectory.time_s)
            for name in trajectory.channels:
                group.create_dataset(
                    name, data=getattr(trajectory, name).astype(np.float32), compression="gzip"
                )


def _trajectory(trial_index: int, n: int = 30) -> Trajectory:
    rng = np.random.default_rng(trial_index)
    return Trajectory(
        time_s=np.arange(n) * 0.05,
        outcome=Outcome.TIME_LIMIT,
        reason="time_limit",
        wavelength_m=0.3,
        period_s=2.0,
        com_m=rng.normal(size=(n, 3)),
        joint_angles_rad=rng.normal(size=(n, 4)),
        attrs={"trial_index": trial_index, "seed": 11},
    )


def test_a_version1_file_reads_as_the_same_trajectories_as_version2(tmp_path):
    records = [_trajectory(4), _trajectory(5, n=12)]
    write_version1(tmp_path / "old.h5", records, {"run_seed": 3})
    new = write_trajectories(tmp_path / "new.h5", records, {"run_seed": 3})
    old_read, new_read = read_trajectories(tmp_path / "old.h5"), read_trajectories(new)
    for old, fresh in zip(old_read, new_read, strict=True):
        assert old.channels == fresh.channels == ("com_m", "joint_angles_rad")
        np.testing.assert_array_equal(old.time_s, fresh.time_s)
        for name in CHANNELS:
            if getattr(old, name) is not None:
                np.testing.assert_array_equal(getattr(old, name), getattr(fresh, name))
        assert old.attrs == fresh.attrs
    assert read_index(tmp_path / "old.h5") == read_index(new)


def test_a_run_directory_with_version1_shards_loads_and_gives_the_same_tables(tmp_path):
    scenario = validate_scenario(
        {"name": "old_run", "trials": {"count": 5}, "backends": {"toy": {"n_samples": 40}}}, "t"
    )
    run_dir = tmp_path / "run"
    api.run(scenario, ToyBackend, out=run_dir, workers=1, progress=False)
    fresh = load_run(run_dir)
    fresh_distances = fresh.per_trial["D_m"].to_numpy()
    fresh_com_shape = fresh.to_xarray()["com_m"].shape
    manifest_path = run_dir / MANIFEST_FILE
    manifest = unsealed(json.loads(manifest_path.read_text()))
    assert manifest is not None
    for shard in manifest["shards"]:
        path = run_dir / shard["file"]
        metadata, _ = read_index(path)
        write_version1(path, read_trajectories(path), metadata)
        with h5py.File(path) as h5:
            assert h5.attrs["format_version"] == 1
        shard["size_bytes"], shard["sha256"] = path.stat().st_size, sha256_file(path)
    manifest_path.write_text(json.dumps(sealed(manifest), indent=1) + "\n")
    for name in ("per_trial.csv", "per_config.csv", "per_trial.parquet", "per_config.parquet"):
        (run_dir / name).unlink(missing_ok=True)

    old = load_run(run_dir)
    np.testing.assert_array_equal(old.per_trial["D_m"].to_numpy(), fresh_distances)
    assert [t.attrs["trial_index"] for t in old.trajectories(0)] == list(range(5))
    assert run_info(run_dir)["stored"] == 5
    assert old.to_xarray()["com_m"].shape == fresh_com_shape
