"""Comparing trajectories and decoding shard results in executor tests."""

import numpy as np

from undulate.store import read_trajectories
from undulate.trajectory import CHANNELS


def decode(result, tmp_path):
    path = tmp_path / f"c{result.config_index}-t{result.trial_indices[0]}.h5"
    path.write_bytes(result.payload)
    return read_trajectories(path)


def assert_same_trajectory(a, b):
    """Bit-identical records: same outcome, reason, attributes and every sample."""
    assert (a.outcome, a.reason, a.attrs) == (b.outcome, b.reason, b.attrs)
    np.testing.assert_array_equal(a.time_s, b.time_s)
    for name in CHANNELS:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_array_equal(x, y, err_msg=name)
