"""Tables computed by another version of the metric definitions are rebuilt, not read as current."""

from __future__ import annotations

import json
import warnings

import pandas as pd
import pytest
from execution.toy_backends import ToyBackend

import undulate.metrics
from undulate import api, execution, registry
from undulate.execution import run_shard
from undulate.scenario import validate_scenario

SCENARIO = {
    "name": "tables_version",
    "trials": {"count": 3, "seed": 4},
    "sweep": {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": [0.0, 0.5]}]},
    "backends": {"toy": {"n_samples": 12}},
}


@pytest.fixture(autouse=True)
def toy_in_process(monkeypatch):
    registry.register("backends", ToyBackend.name, ToyBackend)
    monkeypatch.setattr(execution, "execute", lambda tasks, **_: (run_shard(t) for t in tasks))
    yield
    registry.unregister("backends", ToyBackend.name)


def _marked_version(run_dir):
    return json.loads((run_dir / "manifest.json").read_text())["tables"]["metrics_version"]


def test_tables_of_an_older_metrics_version_are_rebuilt_and_resume_rewrites_them(
    tmp_path, monkeypatch
):
    run_dir = tmp_path / "run"
    api.run(validate_scenario(SCENARIO, "test"), ToyBackend, out=run_dir, progress=False)
    written = undulate.metrics.TABLES_VERSION
    assert _marked_version(run_dir) == written
    on_disk = pd.read_csv(run_dir / "per_config.csv")
    built = []
    build = undulate.metrics.build_tables
    monkeypatch.setattr(
        undulate.metrics, "build_tables", lambda groups: built.append(1) or build(groups)
    )
    monkeypatch.setattr(undulate.metrics, "TABLES_VERSION", written + 1)  # the definitions moved
    with pytest.warns(UserWarning, match=f"version {written} of the metric definitions"):
        rebuilt = api.load(run_dir).per_config
    assert built == [1]  # computed from the shards, not read from the out-of-date file
    pd.testing.assert_frame_equal(rebuilt, on_disk, check_dtype=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an out-of-date table is rewritten, not called damaged
        api.resume(run_dir, workers=1, progress=False)
        assert _marked_version(run_dir) == written + 1 and built == [1, 1]
        assert len(api.load(run_dir).per_config) == 2
        assert built == [1, 1]  # current again: read from disk
