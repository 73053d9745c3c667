"""A trial's record at the default options stays what it was: speed work must not move the physics.

The reference (`data/reference_trial.npz`) is one golden trial at h/d = 0.65 (seed 1, trial 1),
1.5 gait cycles at the default options with the 2 ms step (the default step when it was written;
docs/physics/drake.md, section 12.3), so it covers the start ramp and the first hydroelastic
boulder contacts. It was written by this module's `write_reference` from the diagram as it was
before the per-step logging changed. Drake's discrete solve is deterministic on one thread, so
a change that only reorganizes how the diagram is driven or recorded reproduces the record to
rounding; 1e-9 in every channel allows for reordered floating-point sums, while any change of
the model (a floor, a contact property, the step) moves the record by far more than that.
Every 10th 500 Hz sample is stored, to keep the file small.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undulate.scenario import configurations, load_scenario, trial_specs
from undulate.trajectory import CHANNELS

pydrake = pytest.importorskip("pydrake")
pytestmark = pytest.mark.drake

ROOT = Path(__file__).resolve().parents[3]
REFERENCE = Path(__file__).with_name("data") / "reference_trial.npz"
#: Every SUBSAMPLE-th recorded sample is kept in the reference.
SUBSAMPLE = 10


def reference_trial() -> dict[str, np.ndarray]:
    """The reference trial's time and channels at the default options and 2 ms, subsampled."""
    from undulate.backends.drake import DrakeBackend
    from undulate.backends.drake.options import DrakeOptions

    scenario = load_scenario(
        ROOT / "scenarios" / "aa_golden.yaml",
        [
            "sweep.axes=[{parameter: terrain.perturbing_top_height_d, values: [0.65]}]",
            "termination=[{kind: time_limit, cycles: 1.5}]",
        ],
    )
    config = configurations(scenario)[0]
    backend = DrakeBackend(DrakeOptions(time_step_s=0.002))
    record = backend.run_trial(config, trial_specs(config, 2)[1])
    return {name: getattr(record, name)[::SUBSAMPLE] for name in ("time_s", *CHANNELS)}


def write_reference() -> None:
    np.savez_compressed(REFERENCE, **reference_trial())


def test_a_default_trial_reproduces_the_reference_record_in_every_channel():
    reference = np.load(REFERENCE)
    record = reference_trial()
    assert set(record) == set(reference.files)
    for name, values in record.items():
        assert values.shape == reference[name].shape, name
        np.testing.assert_allclose(values, reference[name], rtol=0, atol=1e-9, err_msg=name)


if __name__ == "__main__":
    write_reference()
