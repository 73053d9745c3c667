"""Store details that keep data honest: the trial index, float range, provenance, refused --out."""

from __future__ import annotations

import errno
import json
import os
import stat
import sys

import h5py
import numpy as np
import pytest
from execution.toy_backends import ToyBackend
from typer.testing import CliRunner

from undulate import api, registry
from undulate.cli import app
from undulate.scenario import ScenarioError, validate_scenario
from undulate.store import DiskFull, RunStore, read_trajectories, write_trajectories
from undulate.store import run_store as run_store_module
from undulate.trajectory import Outcome, Trajectory


def _trajectory(trial_index: int, x0_m: float = 0.0) -> Trajectory:
    time_s = np.arange(5) * 0.1
    com = np.column_stack([x0_m + time_s, np.zeros(5), np.zeros(5)])
    return Trajectory(
        time_s=time_s,
        outcome=Outcome.TIME_LIMIT,
        reason="",
        wavelength_m=1.0,
        period_s=1.0,
        com_m=com,
        attrs={"trial_index": trial_index},
    )


def test_the_index_numbers_trajectories_by_trial_index(tmp_path):
    path = write_trajectories(tmp_path / "t.h5", [_trajectory(3), _trajectory(2)])
    with h5py.File(path) as h5:
        assert h5.attrs["index_by"] == "trial_index"
        assert list(h5["trajectories/trial_index"][()]) == [3, 2]
        # trial 2's rows in every channel: sample_start : sample_start + n_samples
        k = list(h5["trajectories/trial_index"][()]).index(2)
        start, n = h5["trajectories/sample_start"][k], h5["trajectories/n_samples"][k]
        assert (start, n) == (5, 5)
        assert h5["trajectories/com_m"].shape == (10, 3)
        np.testing.assert_array_equal(
            h5["trajectories/time_s"][start : start + n], np.arange(5) * 0.1
        )


def test_trajectories_without_distinct_trial_indices_are_numbered_by_position(tmp_path):
    path = write_trajectories(tmp_path / "t.h5", [_trajectory(5), _trajectory(5)])
    with h5py.File(path) as h5:
        assert list(h5["trajectories/trial_index"][()]) == [0, 1]
        assert h5.attrs["index_by"] == "position"


def test_a_value_beyond_float32_is_stored_as_float64_not_inf(tmp_path):
    path = write_trajectories(tmp_path / "t.h5", [_trajectory(0, x0_m=1e300), _trajectory(1)])
    big, small = read_trajectories(path)
    assert np.isfinite(big.com_m).all() and big.com_m[0, 0] == 1e300
    np.testing.assert_array_equal(small.com_m[:, 0], np.arange(5) * 0.1)
    with h5py.File(path) as h5:
        assert h5["trajectories/com_m"].dtype == np.float64
    (alone,) = read_trajectories(write_trajectories(tmp_path / "u.h5", [_trajectory(1)]))
    with h5py.File(tmp_path / "u.h5") as h5:
        assert h5["trajectories/com_m"].dtype == np.float32


SCENARIO = {"name": "store_integrity", "trials": {"count": 2}, "backends": {"toy": {}}}


def _open(run_dir):
    return RunStore.open(run_dir, validate_scenario(SCENARIO, "test"), backend=ToyBackend)


def test_run_json_records_the_commit_and_every_distribution_that_took_part(tmp_path):
    registry.register("backends", ToyBackend.name, ToyBackend)
    try:
        facts = api.backend_facts(api.resolve_backend("rft"), validate_scenario(SCENARIO))
    finally:
        registry.unregister("backends", ToyBackend.name)
    assert "numba" in facts.distributions
    pytest.importorskip("undulate_quantum_aa")  # a metric plugin takes part in every run
    assert "undulate-quantum-aa" in facts.distributions
    with RunStore.open(
        tmp_path / "run", validate_scenario(SCENARIO), backend=facts, shard_size=2
    ) as store:
        info = store.info
    stored = json.loads((tmp_path / "run" / "run.json").read_text())
    assert stored["distributions"] == info["distributions"]
    assert "numba" in stored["versions"] and "undulate" in stored["versions"]
    git = stored["git"]
    if git is not None:  # a source checkout: the commit and whether the tree was dirty
        assert len(git["commit"]) == 40 and isinstance(git["dirty"], bool)


def test_the_distribution_of_a_module_is_the_one_a_scan_of_every_distribution_finds():
    from importlib import metadata

    from undulate.metrics.plugins import torque_load
    from undulate.store import provenance

    scanned = metadata.packages_distributions()
    suppliers = [api.resolve_backend("rft"), torque_load, np.ndarray, h5py.File, pytest.raises]
    quantum = pytest.importorskip("undulate_quantum_aa.plugin")
    suppliers.append(quantum.QuantumAAReference)
    for supplier in suppliers:
        top = supplier.__module__.split(".")[0]
        assert provenance.distribution_of(supplier) in scanned[top], top
    # a module that no distribution is named after (PyYAML's yaml) is found by the scan
    assert provenance._distribution_providing("yaml") in scanned["yaml"]


def test_a_plugin_terrain_s_distribution_is_recorded(tmp_path):
    pytest.importorskip("undulate_anderson")
    scenario = validate_scenario({**SCENARIO, "terrain": {"kind": "anderson"}})
    with RunStore.open(tmp_path / "run", scenario, backend=ToyBackend) as store:
        assert "undulate-anderson" in store.info["distributions"]
        assert "undulate-anderson" in store.info["versions"]


def test_resume_ignores_a_tampered_backend_class(tmp_path, monkeypatch):
    run_dir = tmp_path / "run"
    _open(run_dir).close()
    info_path = run_dir / "run.json"
    info = json.loads(info_path.read_text())
    info.pop("sha256_of_content")
    info["backend_class"] = "os:system"
    info_path.write_text(json.dumps(info))
    imported = []
    monkeypatch.setattr(
        "importlib.import_module", lambda name, *a: imported.append(name) or sys.modules[name]
    )
    with pytest.raises(ScenarioError, match="backend 'toy' is not available"):
        api.resume(run_dir, progress=False)
    assert "os" not in imported


@pytest.mark.parametrize("target", ["file", "proc", "read_only"])
def test_a_bad_out_target_is_one_line_and_leaves_nothing(tmp_path, target):
    scenario_path = tmp_path / "s.yaml"
    scenario_path.write_text("name: out_test\ntrials: {count: 1}\n")
    if target == "file":
        out = tmp_path / "a_file"
        out.write_text("mine")
    elif target == "proc":
        out = tmp_path.parent / "proc-missing" if not os.path.isdir("/proc") else "/proc/x/run"
    else:
        if os.geteuid() == 0:
            pytest.skip("root writes into a read-only folder")
        folder = tmp_path / "ro"
        folder.mkdir()
        folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
        out = folder / "run"
    before = sorted(p.name for p in tmp_path.iterdir())
    result = CliRunner().invoke(
        app, ["run", str(scenario_path), "--backend", "rft", "--out", str(out), "--no-progress"]
    )
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(out) in lines[0], result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    if target == "file":
        assert (tmp_path / "a_file").read_text() == "mine"


def test_a_full_disk_says_the_stored_data_is_safe(tmp_path, monkeypatch):
    store = _open(tmp_path / "run")

    def full(path, data):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(run_store_module, "write_bytes_atomic", full)
    with pytest.raises(DiskFull, match="disk is full.*are safe.*undulate resume"):
        store.write_encoded(0, [0], ["time_limit"], [""], b"bytes")
    monkeypatch.undo()
    store.close()


def test_report_out_given_a_file_and_view_html_given_a_folder_are_one_line(tmp_path):
    run_dir = tmp_path / "run"
    _open(run_dir).close()
    afile = tmp_path / "afile"
    afile.write_text("x")
    for args in (
        ["report", str(run_dir), "--out", str(afile)],
        ["view", str(run_dir), "--html", str(tmp_path)],
    ):
        result = CliRunner().invoke(app, args)
        assert result.exit_code == 2, result.output
        assert len(result.stderr.strip().splitlines()) == 1
    assert afile.read_text() == "x"
