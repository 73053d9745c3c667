"""Per-configuration data a backend attaches (its drag landscape), drawn without the backend."""

from __future__ import annotations

import numpy as np
import pytest
from execution.toy_backends import LandscapeToyBackend, ToyBackend

from undulate import api
from undulate.scenario import validate_scenario
from undulate.viz.figure_base import FigureRun
from undulate.viz.figures import FIGURES
from undulate.viz.meshcat_view import drag_anisotropy
from undulate.viz.overlays import configuration_data, sampled_drag_anisotropy

SCENARIO = {
    "name": "overlay_test",
    "trials": {"count": 2, "seed": 3},
    "sweep": {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": [0.0, 0.5]}]},
}


@pytest.mark.parametrize("backend", [LandscapeToyBackend, ToyBackend])
def test_an_attached_landscape_reaches_the_viewers(tmp_path, backend) -> None:
    data = {**SCENARIO, "backends": {backend.name: {"n_samples": 10}}}
    results = api.run(
        validate_scenario(data, "test"), backend, out=tmp_path / "run", workers=1, progress=False
    )
    config = results.configurations[1]
    xi = drag_anisotropy(results, config)
    if backend is ToyBackend:  # attaches nothing: nothing to draw, and no backend is built
        assert configuration_data(results.run_dir, 1) == {}
        assert xi is None
        return
    assert xi is not None
    np.testing.assert_allclose(xi(np.array([-1.0, 0.25, 2.0])), [0.0, 1.25, 3.0])
    _, draw = FIGURES["fig4b_drag_landscape"]
    figure = draw(FigureRun(results, None))
    plotted = figure.axes[0].lines[0]
    np.testing.assert_allclose(
        plotted.get_ydata(), 1.0 + plotted.get_xdata() * config.layout().base_spacing_m
    )


@pytest.mark.parametrize(
    "entry",
    [None, {"x_m": [0.0], "xi": [1.0]}, {"x_m": [1.0, 0.0], "xi": [1.0, 2.0]}, {"x_m": [0, 1]}],
)
def test_malformed_attached_data_draws_nothing(entry) -> None:
    assert sampled_drag_anisotropy({"drag_anisotropy": entry}) is None


def test_only_the_first_shard_of_a_configuration_carries_the_attached_data(tmp_path) -> None:
    from undulate.store.format import read_index

    data = {**SCENARIO, "trials": {"count": 5, "seed": 3}}
    results = api.run(
        validate_scenario(data, "test"),
        LandscapeToyBackend,
        out=tmp_path / "run",
        workers=1,
        shard_size=2,
        progress=False,
    )
    shards = sorted((results.run_dir / "shards" / "c0001").glob("t*.h5"))
    carried = ["configuration_data" in read_index(path)[0] for path in shards]
    assert carried == [True, False, False]
    assert configuration_data(results.run_dir, 1)["drag_anisotropy"]["x_m"][0] == -1.0
