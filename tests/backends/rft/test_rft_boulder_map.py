"""The boulder-to-drag maps and the calibration that fits the default one.

These check the mechanism (the map reads the shipped file; the fitting script recovers known
crossings within its stated error; the old rule is kept exactly), never the fitted value.
"""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from undulate import api
from undulate.backends.base import BackendError
from undulate.backends.rft import RFTBackend, mapping
from undulate.backends.rft.mapping import (
    BoulderCalibration,
    boulder_amplitudes,
    boulder_calibration,
    landscape_for,
)
from undulate.scenario import ScenarioError, configurations, load_scenario
from undulate.terrain.aubry_andre import AubryAndreTerrain

ROOT = Path(__file__).resolve().parents[3]
SCRIPT = ROOT / "benchmarks" / "calibrate_boulder_map.py"
SHIPPED = ROOT / "undulate" / "backends" / "rft" / "boulder_map.json"


def _script():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("calibrate_boulder_map", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["calibrate_boulder_map"] = module
    spec.loader.exec_module(module)
    return module


def logistic(x: np.ndarray, centre: float, width: float) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-(x - centre) / width))


def synthetic_curve(script, x, centre, width, n, rng):  # type: ignore[no-untyped-def]
    """A per-configuration termination curve drawn from a logistic with a known crossing."""
    n_trials = np.full(x.size, n)
    return script.TerminationCurve(x, n_trials, rng.binomial(n_trials, logistic(x, centre, width)))


# -- the map --------------------------------------------------------------------------------


def test_height_ratio_map_is_the_old_rule_exactly():
    terrain = AubryAndreTerrain(base_top_height_d=0.3, perturbing_top_height_d=0.65)
    delta, gamma = boulder_amplitudes(terrain, 16.5, "height_ratio")
    assert (delta, gamma) == (16.5 * 0.3, 16.5 * 0.65)


def test_calibrated_map_takes_k_from_its_calibration_and_delta_from_s():
    terrain = AubryAndreTerrain(base_top_height_d=0.2, perturbing_top_height_d=0.4)
    given = BoulderCalibration(2.5, 0.1, {})
    delta, gamma = boulder_amplitudes(terrain, 16.5, "calibrated", given)
    assert delta == 16.5 * 0.2
    assert gamma / delta == pytest.approx(2.5 * 0.4, rel=1e-15)
    _, delta_l, gamma_l, _ = landscape_for(terrain, 0.31, 16.5, "calibrated", given)
    assert (delta_l, gamma_l) == (delta, gamma)


def test_the_default_map_reads_the_shipped_file():
    shipped = json.loads(SHIPPED.read_text(encoding="utf-8"))
    k = boulder_calibration().gamma_over_delta_per_h_over_d
    assert k == shipped["gamma_over_delta_per_h_over_d"]
    assert RFTBackend.Options().boulder_map == "calibrated"
    terrain = AubryAndreTerrain(perturbing_top_height_d=0.5)
    _, delta, gamma, _ = landscape_for(terrain, 0.31, 16.5)
    assert gamma / delta == pytest.approx(k * 0.5, rel=1e-15)


def test_the_shipped_file_states_its_fit_and_provenance():
    """The constant is the ratio of the two crossings it records, from named runs with n."""
    shipped = json.loads(SHIPPED.read_text(encoding="utf-8"))
    ratio = shipped["rft"]["crossing"] / shipped["drake"]["crossing"]
    assert shipped["gamma_over_delta_per_h_over_d"] == pytest.approx(ratio, rel=1e-12)
    assert shipped["gamma_over_delta_per_h_over_d_se"] > 0
    for name in ("drake", "rft"):
        for run in shipped["runs"][name]:
            assert run["backend"] == name and run["scenario_sha256"] and run["path"]
        assert all(point["n"] > 0 for point in shipped[name]["points"])


def test_the_package_data_includes_the_file():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert '"backends/rft/boulder_map.json"' in text


def test_an_unreadable_calibration_is_one_line(monkeypatch, tmp_path):
    with pytest.raises(BackendError, match="lacks a number") as error:
        BoulderCalibration.from_dict({"gamma_over_delta_per_h_over_d": 1.0}, "here.json")
    assert "\n" not in str(error.value)
    with pytest.raises(BackendError, match="finite and positive"):
        BoulderCalibration.from_dict(
            {"gamma_over_delta_per_h_over_d": -1, "gamma_over_delta_per_h_over_d_se": 0}, "x"
        )

    def broken():
        raise BackendError("undulate/backends/rft/boulder_map.json: cannot read it")

    monkeypatch.setattr("undulate.backends.rft.backend.boulder_calibration", broken)
    scenario = load_scenario(ROOT / "scenarios" / "aa_golden.yaml")
    with pytest.raises(ScenarioError, match=r"backends\.rft\.boulder_map: .*cannot read"):
        RFTBackend.check_scenario(scenario)
    kept = load_scenario(
        ROOT / "scenarios" / "aa_golden.yaml", ["backends.rft.boulder_map=height_ratio"]
    )
    RFTBackend.check_scenario(kept)  # the old rule needs no file
    assert mapping.boulder_calibration() is boulder_calibration()


# -- the fit ---------------------------------------------------------------------------------


def test_isotonic_fit_pools_violators():
    script = _script()
    fitted = script.isotonic(np.array([0.0, 0.4, 0.2, 0.9]), np.array([1.0, 1.0, 3.0, 1.0]))
    assert np.allclose(fitted, [0.0, 0.25, 0.25, 0.9])
    x = np.array([0.0, 1.0, 2.0])
    assert script.half_crossing(x, np.array([0.0, 0.25, 0.75]), np.ones(3))[0] == 1.5
    assert script.half_crossing(x, np.array([0.0, 0.5, 1.0]), np.ones(3))[0] == 1.0
    assert math.isnan(script.half_crossing(x, np.array([0.0, 0.1, 0.4]), np.ones(3))[0])


def test_a_known_crossing_is_recovered_within_its_standard_error():
    """Over 60 synthetic sweeps (logistic, crossing 0.537, n = 100 per point, 0.05 steps) the
    crossing lies within 1 SE in about 68 % of them and within 3 SE in all but a few."""
    script = _script()
    rng = np.random.default_rng(12)
    x = np.round(np.arange(0.3, 0.801, 0.05), 10)
    z = []
    for _ in range(60):
        found = script.crossing(synthetic_curve(script, x, 0.537, 0.06, 100, rng), 100, rng)
        z.append((found.x - 0.537) / found.se)
    z = np.abs(np.array(z))
    # Binomial(60, 0.683)/60: 0.683 +- 0.060; the bounds are about 3.5 of those SE wide.
    assert 0.47 <= np.mean(z < 1) <= 0.9
    assert np.mean(z < 3) >= 0.95


def test_a_step_is_located_within_its_resolution_error():
    """A deterministic transition (every trial the same, as in RFT's boulder protocol) is known
    only to lie between two points: the SE is then the bracket's width / sqrt(12)."""
    script = _script()
    x = np.array([0.85, 0.86, 0.87, 0.88])
    curve = script.TerminationCurve(x, np.full(4, 50), np.array([0, 0, 50, 50]))
    found = script.crossing(curve, 50, np.random.default_rng(0))
    assert found.x == pytest.approx(0.865)
    assert found.bootstrap_se == pytest.approx(0, abs=1e-12)
    assert found.resolution_se == pytest.approx(0.01 / math.sqrt(12))
    assert abs(found.x - 0.8637) < 3 * found.se


def test_k_and_the_mujoco_check_from_synthetic_sweeps():
    script = _script()
    rng = np.random.default_rng(5)
    x = np.round(np.arange(0.3, 0.801, 0.05), 10)
    drake = synthetic_curve(script, x, 0.55, 0.05, 400, rng)
    mujoco = synthetic_curve(script, x, 0.45, 0.05, 400, rng)
    rft = synthetic_curve(script, np.round(np.arange(0.7, 1.21, 0.05), 10), 0.99, 0.04, 400, rng)
    fitted = script.fit(drake, rft, mujoco, n_bootstrap=400, seed=1)
    k, se = fitted["gamma_over_delta_per_h_over_d"], fitted["gamma_over_delta_per_h_over_d_se"]
    assert abs(k - 0.99 / 0.55) < 3 * se and se < 0.05
    check = fitted["mujoco_check"]
    assert check["predicted_h_over_d"] == fitted["drake"]["crossing"]
    assert check["difference"] == pytest.approx(-0.10, abs=3 * check["difference_se"])
    assert check["mismatch_in_se"] < -3
    for point in fitted["drake"]["points"]:
        assert point["P_se"] == pytest.approx(math.sqrt(point["P"] * (1 - point["P"]) / 400))


def test_no_crossing_is_refused_in_one_line():
    script = _script()
    curve = script.TerminationCurve(np.array([0.1, 0.2]), np.array([10, 10]), np.array([0, 2]))
    with pytest.raises(script.CalibrationError, match="does not cross 1/2") as error:
        script.crossing(curve, 10, np.random.default_rng(0))
    assert "\n" not in str(error.value)


# -- the script on run directories ------------------------------------------------------------


@pytest.fixture(scope="module")
def rft_boulder_run(tmp_path_factory):
    """A tiny RFT boulder sweep under the height_ratio map (Gamma/Delta = 0.75 and 1.25)."""
    out = tmp_path_factory.mktemp("runs") / "rft_boulder"
    overrides = [
        "backends.rft.boulder_map=height_ratio",
        "sweep.axes.0.values=[0.15, 0.25]",
        "recording.rate_Hz=20",
        "recording.channels=[com_m]",
    ]
    api.run(
        ROOT / "scenarios" / "aa_golden.yaml",
        "rft",
        trials=4,
        out=out,
        overrides=overrides,
        workers=1,
        progress=False,
    )
    return out


def test_the_rft_run_is_read_in_gamma_over_delta(rft_boulder_run):
    script = _script()
    results = script.load_results(rft_boulder_run, "rft")
    pair = (results, script.rft_gamma_over_delta(results))
    curve = script.termination_curve([pair], False)
    assert curve.x == pytest.approx([0.75, 1.25])
    assert list(curve.n) == [4, 4]
    table = results.per_config
    assert list(curve.n_terminated) == table.sort_values("config_index")["n_terminated"].tolist()
    with pytest.raises(script.CalibrationError, match="repeat another run's"):
        script.termination_curve([pair, pair], True)  # the same trials twice
    assert script.identity(results, False)["scenario_sha256"] == results.info["scenario_sha256"]


def test_bad_inputs_exit_2_in_one_line_and_write_nothing(rft_boulder_run, tmp_path, capsys):
    script = _script()
    out = tmp_path / "boulder_map.json"
    cases = [
        ["--drake", str(rft_boulder_run), "--rft", str(rft_boulder_run)],  # not a Drake run
        ["--drake", str(tmp_path / "absent"), "--rft", str(rft_boulder_run)],
        ["--drake", str(rft_boulder_run), "--rft", str(rft_boulder_run), "--out", "/absent/x.json"],
    ]
    for argv in cases:
        argv = [*argv, "--out", str(out)] if "--out" not in argv else argv
        assert script.main(argv) == 2
        message = capsys.readouterr().err.strip()
        assert message.startswith("calibrate_boulder_map: ") and "\n" not in message
        assert not out.exists()


def test_an_rft_run_on_the_calibrated_map_is_refused(tmp_path):
    script = _script()
    scenario = load_scenario(ROOT / "scenarios" / "aa_golden.yaml", ["sweep.axes.0.values=[0.2]"])

    class Results:
        run_dir = tmp_path
        configurations = configurations(scenario)

    with pytest.raises(script.CalibrationError, match="height_ratio"):
        script.rft_gamma_over_delta(Results())


class _Run:
    """What the script reads of a finished run: its seed and per_config counts."""

    def __init__(self, seed, rows):
        import pandas as pd

        self.run_dir = Path(f"run-seed-{seed}")
        self.info = {"seed": seed}
        self.n_missing = 0
        columns = ["config_index", "n_trials", "n_failed", "n_terminated"]
        self.per_config = pd.DataFrame(rows, columns=columns)


def test_runs_with_different_seeds_pool_their_points():
    script = _script()
    first = _Run(1, [(0, 10, 0, 2), (1, 10, 1, 6)])
    second = _Run(2, [(0, 20, 0, 9)])
    curve = script.termination_curve([(first, {0: 0.4, 1: 0.5}), (second, {0: 0.5})], False)
    assert list(curve.x) == [0.4, 0.5]
    assert list(curve.n) == [10, 29] and list(curve.n_terminated) == [2, 15]
