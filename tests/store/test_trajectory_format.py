"""The HDF5 trajectory format: round trip, precision, layout seen by a plain HDF5 reader."""

import json

import h5py
import numpy as np
import pytest

from undulate.store import (
    TrajectoryFileError,
    encode_trajectories,
    iter_trajectories,
    read_index,
    read_trajectories,
    write_trajectories,
)
from undulate.store.format import failed_trajectory
from undulate.trajectory import CHANNELS, Outcome, Trajectory
from undulate.trajectory_format import GZIP_S_PER_MB, compression_pays, stored_megabytes


def full_trajectory(rng, n=300, n_joints=9, trial_index=0):
    time_s = np.arange(n) / 500.0
    return Trajectory(
        time_s=time_s,
        outcome=Outcome.EXITED,
        reason="exit",
        wavelength_m=0.309,
        period_s=2.0,
        com_m=rng.normal(1.0, 0.5, (n, 3)),
        body_points_m=rng.normal(1.0, 0.5, (n, n_joints + 1, 3)),
        joint_angles_rad=rng.uniform(-np.pi, np.pi, (n, n_joints)),
        commanded_angles_rad=rng.uniform(-np.pi, np.pi, (n, n_joints)),
        joint_torques_Nm=rng.normal(0.0, 5.0, (n, n_joints)),
        attrs={
            "trial_index": trial_index,
            "seed": 2**64 - 7,  # a 64-bit unsigned seed must survive
            "backend": "toy",
            "initial_phase_rad": 1.25,
            "tags": ["a", "b"],
        },
    )


def test_round_trip_keeps_time_exactly_and_channels_to_float32_precision(tmp_path):
    rng = np.random.default_rng(0)
    original = full_trajectory(rng)
    path = write_trajectories(tmp_path / "t.h5", [original], {"run_seed": 3})
    (again,) = read_trajectories(path)
    np.testing.assert_array_equal(again.time_s, original.time_s)  # float64, bit for bit
    for name in CHANNELS:
        stored, given = getattr(again, name), getattr(original, name)
        assert stored.dtype == np.float64 and stored.shape == given.shape
        # float32 rounding: at most half an ulp, 2**-24 relative (6e-8).
        np.testing.assert_allclose(stored, given, rtol=2.0**-24, atol=0)
        assert not np.array_equal(stored, given)  # it really is stored as float32
    assert again.outcome is Outcome.EXITED and again.reason == "exit"
    assert (again.wavelength_m, again.period_s) == (0.309, 2.0)
    assert again.attrs == original.attrs


def test_missing_channels_stay_missing_and_failed_records_have_no_samples(tmp_path):
    rng = np.random.default_rng(1)
    partial = full_trajectory(rng)
    partial.joint_torques_Nm = None
    partial.body_points_m = None
    failed = failed_trajectory("worker died (killed by signal SIGKILL)", trial_index=1)
    path = write_trajectories(tmp_path / "t.h5", [partial, failed])
    first, second = read_trajectories(path)
    assert first.channels == ("com_m", "joint_angles_rad", "commanded_angles_rad")
    assert second.n_samples == 0 and second.channels == ()
    assert second.outcome is Outcome.FAILED
    assert second.reason == "worker died (killed by signal SIGKILL)"


def test_plain_hdf5_reader_sees_units_dtypes_compression_and_metadata(tmp_path):
    rng = np.random.default_rng(2)
    path = write_trajectories(
        tmp_path / "t.h5", [full_trajectory(rng)], {"run_seed": 7, "values": {"h": 0.5}}
    )
    with h5py.File(path, "r") as h5:
        assert h5.attrs["format"] == "undulate-trajectories"
        assert h5.attrs["format_version"] == 2
        assert h5.attrs["run_seed"] == 7  # scalars as attributes, for MATLAB and Julia
        group = h5["trajectories"]
        assert list(group["outcome"].asstr()[()]) == ["exited"]
        assert json.loads(group["attrs_json"].asstr()[0])["seed"] == 2**64 - 7
        assert group["time_s"].dtype == np.float64 and group["time_s"].attrs["units"] == "s"
        assert group["com_m"].dtype == np.float32 and group["com_m"].attrs["units"] == "m"
        assert group["joint_torques_Nm"].attrs["units"] == "N*m"
        assert group["body_points_m"].shape == (300, 10, 3)
        assert group["com_m"].compression == "gzip" and group["com_m"].fletcher32
    metadata, index = read_index(path)
    assert metadata == {"run_seed": 7, "values": {"h": 0.5}}
    assert [item["outcome"] for item in index] == ["exited"]


def test_iter_selects_trials_by_index(tmp_path):
    rng = np.random.default_rng(3)
    records = [full_trajectory(rng, n=20, trial_index=i) for i in range(4)]
    path = write_trajectories(tmp_path / "t.h5", records)
    chosen = list(iter_trajectories(path, [3, 1]))
    assert [t.attrs["trial_index"] for t in chosen] == [1, 3]


def test_bytes_are_a_complete_file(tmp_path):
    rng = np.random.default_rng(4)
    payload = encode_trajectories([full_trajectory(rng, n=50)])
    path = tmp_path / "from_bytes.h5"
    path.write_bytes(payload)
    assert read_trajectories(path)[0].n_samples == 50


def test_a_failed_write_leaves_neither_the_final_name_nor_a_temporary(tmp_path):
    rng = np.random.default_rng(5)
    with pytest.raises(TypeError, match="not a Trajectory"):
        write_trajectories(tmp_path / "t.h5", [full_trajectory(rng), "not a record"])
    assert list(tmp_path.iterdir()) == []


def test_foreign_files_are_refused(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as h5:
        h5.attrs["format"] = "something else"
    with pytest.raises(TrajectoryFileError, match="not an undulate trajectory file"):
        read_trajectories(path)
    with h5py.File(path, "w") as h5:
        h5.attrs["format"] = "undulate-trajectories"
        h5.attrs["format_version"] = 99
    with pytest.raises(TrajectoryFileError, match="version 99"):
        read_trajectories(path)


def test_uncompressed_files_are_checksummed_and_read_the_same(tmp_path):
    rng = np.random.default_rng(6)
    records = [full_trajectory(rng, n=400, trial_index=i) for i in range(3)]
    (tmp_path / "plain.h5").write_bytes(encode_trajectories(records, compress=False))
    (tmp_path / "gzip.h5").write_bytes(encode_trajectories(records, compress=True))
    with h5py.File(tmp_path / "plain.h5") as plain, h5py.File(tmp_path / "gzip.h5") as packed:
        assert plain["trajectories/com_m"].compression is None
        assert plain["trajectories/com_m"].fletcher32  # still checksummed
        assert packed["trajectories/com_m"].compression == "gzip"
    plain = read_trajectories(tmp_path / "plain.h5")
    for a, b in zip(plain, read_trajectories(tmp_path / "gzip.h5"), strict=True):
        for name in CHANNELS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_compression_is_chosen_when_it_costs_a_tenth_of_the_compute_time_or_less():
    rng = np.random.default_rng(7)
    records = [full_trajectory(rng, n=1000, trial_index=i) for i in range(2)]
    megabytes = stored_megabytes(records)
    # 1000 samples x (1 + 3 + 30 + 9 + 9 + 9) values x 4 bytes, two trials
    assert megabytes == pytest.approx(2 * 1000 * 61 * 4e-6)
    gzip_s = GZIP_S_PER_MB * megabytes
    assert compression_pays(records, compute_s=10.0 * gzip_s)
    assert not compression_pays(records, compute_s=9.0 * gzip_s)


def test_as_read_back_gives_what_reading_the_encoded_file_gives(tmp_path):
    """The worker's metrics see the shard as a reader of the run will (float32, JSON attrs)."""
    from undulate.trajectory_format import StoredShard, as_read_back

    rng = np.random.default_rng(5)
    ordinary = full_trajectory(rng, trial_index=0)
    huge = full_trajectory(rng, n=50, trial_index=1)
    huge.joint_torques_Nm[3, 2] = 1e300  # one finite value beyond float32: the file keeps float64
    huge.body_points_m = None  # an absent channel stays absent
    huge.com_m[-5:] = np.nan  # a multibody record that stopped mid-step ends in NaN
    dead = failed_trajectory("worker died", trial_index=2)  # no samples at all
    for shard in ([ordinary], [ordinary, huge], [ordinary, dead, huge]):
        path = tmp_path / "shard.h5"
        stored = StoredShard(shard)
        payload, read_back = stored.encode(compress=False), stored.read_back()
        assert payload == encode_trajectories(shard, compress=False)
        path.write_bytes(payload)
        both = zip(as_read_back(shard), read_back, read_trajectories(path), strict=True)
        for seen, shared, read in both:
            assert shared.attrs == seen.attrs and shared.channels == seen.channels
            for name in ("time_s", *seen.channels):
                np.testing.assert_array_equal(getattr(shared, name), getattr(seen, name))
            assert seen.channels == read.channels and seen.attrs == read.attrs
            assert list(seen.attrs) == list(read.attrs)  # the same key order, too
            for name in ("time_s", *seen.channels):
                np.testing.assert_array_equal(getattr(seen, name), getattr(read, name))
                assert getattr(seen, name).dtype == getattr(read, name).dtype
            assert (seen.outcome, seen.reason) == (read.outcome, read.reason)
            # NaN for the failed record: assert_equal counts NaN equal to NaN
            np.testing.assert_equal(
                (seen.period_s, seen.wavelength_m), (read.period_s, read.wavelength_m)
            )
    given = ordinary.joint_torques_Nm[3, 2]
    assert as_read_back([ordinary])[0].joint_torques_Nm[3, 2] != given  # float32
    assert as_read_back([ordinary, huge])[0].joint_torques_Nm[3, 2] == given  # float64


def test_a_sliced_record_holds_the_slice_of_every_channel_and_leaves_the_record_alone():
    rng = np.random.default_rng(8)
    record = full_trajectory(rng, n=50, trial_index=4)
    before = {name: getattr(record, name).copy() for name in ("time_s", *record.channels)}
    part = record.sliced(slice(7, None))
    assert part.n_samples == 43 and part.channels == record.channels
    assert (part.outcome, part.reason, part.attrs) == (record.outcome, record.reason, record.attrs)
    for name, values in before.items():
        np.testing.assert_array_equal(getattr(part, name), values[7:])
        np.testing.assert_array_equal(getattr(record, name), values)  # the record unchanged
    assert record.truncated(5).n_samples == 5 and record.n_samples == 50
