"""The Python API's run, resume and load: what is stored, reported, refused and resumed."""

import json
import types
from pathlib import Path

import pandas as pd
import pytest
import yaml
from execution.helpers import assert_same_trajectory
from execution.toy_backends import FlakyToyBackend, LargeShardToyBackend, ToyBackend

import undulate
from undulate import api, registry
from undulate import results as store_results
from undulate.execution import RunInterrupted
from undulate.plan import choose_execution, default_shard_size, default_workers
from undulate.scenario import ScenarioError, trial_specs, validate_scenario
from undulate.store import RunDirectoryMismatch, write_tables
from undulate.store.run_store import DEFAULT_SHARD_SIZE

TABLES = ("per_trial.csv", "per_config.csv")
SWEEP = {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": [0.0, 0.9]}]}


def scenario(count=3, **toy):
    return validate_scenario(
        {
            "name": "api_test",
            "trials": {"count": count, "seed": 21},
            "sweep": SWEEP,
            "backends": {"toy": {"n_samples": 10, **toy}},
        },
        "test",
    )


def all_records(results):
    return {
        (c.index, t.attrs["trial_index"]): t
        for c in results.configurations
        for t in results.trajectories(c.index)
    }


def assert_same_runs(a, b):
    ra, rb = all_records(a), all_records(b)
    assert sorted(ra) == sorted(rb)
    for key in ra:
        assert_same_trajectory(ra[key], rb[key])


class FakeMetrics:
    """Stands in for undulate.metrics: records what the run hands it, writes small tables."""

    TABLES_VERSION = 1

    def __init__(self):
        self.calls = []

    def build_tables(self, groups):
        rows, config_rows = [], []
        seen = []
        for config, trajectories in groups:
            indices = [t.attrs["trial_index"] for t in trajectories]
            seen.append((config.index, indices))
            rows += [{"config_index": config.index, "trial_index": i} for i in indices]
            config_rows.append({"config_index": config.index, "n": len(indices)})
        self.calls.append(seen)
        return pd.DataFrame(rows), pd.DataFrame(config_rows)


@pytest.fixture
def fake_metrics(monkeypatch):
    fake = FakeMetrics()
    monkeypatch.setattr(store_results, "metrics_module", lambda: fake)
    return fake


@pytest.fixture(autouse=True)
def toy_backends_registered():
    """`resume` finds a backend by its registry name only, so the toy ones are registered."""
    for backend in (ToyBackend, FlakyToyBackend):
        registry.register("backends", backend.name, backend)
    yield
    for backend in (ToyBackend, FlakyToyBackend):
        registry.unregister("backends", backend.name)


def run_toy(out, **options):
    """The toy scenario on one worker in shards of two, without a progress bar."""
    return api.run(
        scenario(), ToyBackend, out=out, workers=1, shard_size=2, progress=False, **options
    )


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run on one worker, the result every other way of running must give."""
    out = tmp_path_factory.mktemp("reference") / "run"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(store_results, "metrics_module", FakeMetrics)
        return run_toy(out)


def test_run_stores_every_trial_reports_each_configuration_and_writes_the_tables(
    tmp_path, fake_metrics
):
    reported = []
    results = api.run(
        scenario(),
        ToyBackend,
        out=tmp_path / "run",
        workers=2,
        shard_size=2,
        progress=False,
        on_config_complete=lambda config, rows: reported.append((config.index, rows)),
    )
    assert (results.n_planned, results.n_stored, results.n_failed) == (6, 6, 0)
    assert sorted(index for index, _ in reported) == [0, 1]
    for index, rows in reported:  # each configuration's own table, all its trials in order
        assert rows.to_dict("records") == [{"config_index": index, "n": 3}]
    # each configuration's metrics are computed once, when it completes; the tables reuse them
    assert sorted(fake_metrics.calls) == [[(0, [0, 1, 2])], [(1, [0, 1, 2])]]
    assert list(results.per_config["n"]) == [3, 3]  # read back from per_config.csv
    assert len(results.per_trial) == 6
    invocation = json.loads((tmp_path / "run" / "run.json").read_text())["invocations"][-1]
    assert (invocation["executor"], invocation["workers"]) == ("local", 2)
    assert undulate.load is api.load
    assert_same_runs(undulate.load(tmp_path / "run"), results)


def test_the_same_trials_with_one_and_two_workers(tmp_path, reference, fake_metrics):
    two = api.run(
        scenario(), ToyBackend, out=tmp_path / "two", workers=2, shard_size=2, progress=False
    )
    assert_same_runs(two, reference)


def test_results_do_not_depend_on_the_shard_size_a_backend_prefers_or_a_run_sets(
    tmp_path, reference, fake_metrics
):
    out = tmp_path / "large"
    large = api.run(scenario(), LargeShardToyBackend, out=out, workers=1, progress=False)
    assert large.info["shard_size"] == 3  # 5 preferred, cut to leave two shards for the worker
    shards = json.loads((out / "manifest.json").read_text())["shards"]
    assert [len(shard["trials"]) for shard in shards] == [3, 3]  # one shard per configuration
    assert_same_runs(large, reference)
    single = api.run(scenario(), ToyBackend, out=tmp_path / "one", shard_size=1, progress=False)
    assert_same_runs(single, reference)
    # an existing run keeps the shard size it was created with
    extended = api.run(scenario(count=8), LargeShardToyBackend, out=out, progress=False)
    assert extended.info["shard_size"] == 3 and extended.n_stored == 16
    assert_same_runs(
        api.load(out),
        api.run(scenario(count=8), ToyBackend, out=tmp_path / "eight", progress=False),
    )


def test_without_the_metrics_package_the_run_warns_and_load_gives_outcome_tables(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(store_results, "metrics_module", lambda: None)
    with pytest.warns(UserWarning, match="per_trial.csv and per_config.csv were not written"):
        api.run(scenario(count=2), ToyBackend, out=tmp_path / "run", workers=1, progress=False)
    assert not (tmp_path / "run" / "per_trial.csv").exists()
    with pytest.warns(UserWarning, match="tables hold outcomes only"):
        results = api.load(tmp_path / "run")
        per_trial, per_config = results.per_trial, results.per_config
    assert list(per_trial.columns[:3]) == ["config_index", "trial_index", "seed"]
    assert {"outcome", "reason"} <= set(per_trial.columns)
    assert list(per_config["n_trials"]) == [2, 2]


def test_the_default_shard_size_is_the_backend_s_preference_cut_to_two_shards_per_worker():
    assert default_shard_size(ToyBackend) == DEFAULT_SHARD_SIZE == 4
    assert default_shard_size(LargeShardToyBackend) == 5
    assert default_shard_size(LargeShardToyBackend, n_trials=1000, workers=2) == 5
    assert default_shard_size(LargeShardToyBackend, n_trials=12, workers=2) == 3
    assert default_shard_size(ToyBackend, n_trials=4, workers=2) == 1
    assert default_shard_size(api.resolve_backend("rft"), n_trials=5000, workers=2) == 250
    assert default_shard_size(api.resolve_backend("rft"), n_trials=16, workers=2) == 4


def test_tables_built_as_configurations_complete_equal_the_tables_built_at_once(tmp_path):
    from undulate import metrics

    def tables_at_once(run_dir):
        results = api.load(run_dir)
        per_trial, per_config = metrics.build_tables(results.groups())
        write_tables(per_trial, per_config, tmp_path / "at_once")
        return [(tmp_path / "at_once" / name).read_bytes() for name in TABLES]

    def tables_of(run_dir):
        return [(run_dir / name).read_bytes() for name in TABLES]

    reported = []
    out = tmp_path / "run"
    run_toy(out, on_config_complete=lambda config, rows: reported.append(config.index))
    assert reported == [0, 1]
    assert tables_of(out) == tables_at_once(out)

    def stop(config, rows):
        raise KeyboardInterrupt

    partial = tmp_path / "partial"  # the first configuration before, the second during resume
    with pytest.raises(RunInterrupted):
        run_toy(partial, on_config_complete=stop)
    api.resume(partial, workers=1, progress=False, on_config_complete=lambda c, r: None)
    assert tables_of(partial) == tables_at_once(partial) == tables_of(out)


def test_an_interrupted_run_keeps_its_finished_trials_and_resume_runs_only_the_rest(
    tmp_path, reference, fake_metrics
):
    def stop(config, rows):
        raise KeyboardInterrupt  # as Ctrl-C would, once the first configuration is stored

    out = tmp_path / "run"
    with pytest.raises(RunInterrupted) as caught:
        run_toy(out, on_config_complete=stop)
    assert isinstance(caught.value, KeyboardInterrupt)
    assert "undulate resume" in str(caught.value) and str(out) in str(caught.value)
    partial = api.load(out)
    assert partial.n_stored == caught.value.n_stored and 3 <= partial.n_stored < 6
    assert partial.n_failed == 0  # stopping workers is not a failure of their trials
    stored_before = {p.relative_to(out) for p in out.rglob("*.h5")}
    resumed = api.resume(out, workers=1, progress=False)
    assert resumed.n_stored == 6 and resumed.n_failed == 0
    assert stored_before < {p.relative_to(out) for p in out.rglob("*.h5")}
    assert_same_runs(resumed, reference)
    info = json.loads((out / "run.json").read_text())
    assert len(info["invocations"]) == 2


def test_a_larger_trial_count_extends_a_run_with_the_same_trials(tmp_path, fake_metrics):
    out = tmp_path / "run"
    api.run(scenario(), ToyBackend, out=out, trials=2, workers=1, shard_size=2, progress=False)
    extended = api.run(
        scenario(), ToyBackend, out=out, trials=5, workers=1, shard_size=2, progress=False
    )
    straight = api.run(
        scenario(),
        ToyBackend,
        out=tmp_path / "straight",
        trials=5,
        workers=1,
        shard_size=2,
        progress=False,
    )
    assert extended.n_stored == 10
    assert_same_runs(extended, straight)
    assert sorted(p.name for p in (out / "shards" / "c0000").iterdir()) == [
        "t000000.h5",
        "t000002.h5",
        "t000004.h5",
    ]


def test_a_changed_scenario_is_refused_and_the_run_directory_left_alone(tmp_path, fake_metrics):
    out = tmp_path / "run"
    api.run(scenario(count=2), ToyBackend, out=out, workers=1, progress=False)
    manifest = (out / "manifest.json").read_bytes()
    with pytest.raises(RunDirectoryMismatch, match=r"terrain\.beta: stored 0\.618"):
        api.run(
            scenario(count=2), ToyBackend, out=out, overrides=["terrain.beta=1/2"], progress=False
        )
    with pytest.raises(RunDirectoryMismatch, match="backends.toy.n_samples: stored 10, given 11"):
        api.run(scenario(count=2, n_samples=11), ToyBackend, out=out, progress=False)
    with pytest.raises(RunDirectoryMismatch) as caught:  # two differences, one line
        api.run(
            scenario(count=2, n_samples=11), ToyBackend, out=out, overrides=["terrain.beta=1/2"]
        )
    assert "\n" not in str(caught.value) and str(caught.value).count("stored") == 2
    assert (out / "manifest.json").read_bytes() == manifest


class _SlowerToyOptions(ToyBackend.Options):
    sleep_s: float = 0.001  # a default that changed since the run was made


class _ChangedDefaultToyBackend(ToyBackend):
    Options = _SlowerToyOptions


def test_a_backend_default_changed_since_the_run_is_refused_on_run_and_kept_on_resume(
    tmp_path, fake_metrics, monkeypatch
):
    out = tmp_path / "run"
    api.run(scenario(count=1), ToyBackend, out=out, workers=1, progress=False)
    stored = json.loads((out / "run.json").read_text())["backend_options"]
    assert stored["n_samples"] == 10 and stored["sleep_s"] == 0.0
    # The resolved options are part of the stored scenario, so scenario.resolved.yaml says
    # what the backend ran with, defaults included.
    resolved = yaml.safe_load((out / "scenario.resolved.yaml").read_text())
    assert resolved["backends"]["toy"] == stored
    with pytest.raises(RunDirectoryMismatch, match="backends.toy.sleep_s: stored 0.0, given 0.001"):
        api.run(scenario(count=2), _ChangedDefaultToyBackend, out=out, progress=False)
    # Resuming takes the options the run stored, whatever the backend's defaults are now.
    monkeypatch.setattr(ToyBackend, "Options", _SlowerToyOptions)
    (out / "manifest.json").unlink()
    for shard in (out / "shards").glob("c*/t*.h5"):
        shard.unlink()
    resumed = api.resume(out, workers=1, progress=False)
    assert resumed.n_stored == 2
    assert json.loads((out / "run.json").read_text())["backend_options"] == stored


def test_bad_input_is_a_scenario_error_and_writes_nothing(tmp_path):
    out = tmp_path / "run"
    cases = [
        (["backends.warp={}"], {}, "backends.warp: unknown backend 'warp'"),
        (["backends.toy.colour=1"], {}, "backends.toy.colour"),
        (["trials.count=zero"], {}, "trials.count"),
        ([], {"executor": "slurm"}, "executor 'slurm'"),
        ([], {"scheduler": "tcp://127.0.0.1:8786"}, "add --executor dask"),
    ]
    for overrides, options, fragment in cases:
        with pytest.raises(ScenarioError, match=fragment.replace(".", r"\.")):
            api.run(scenario(), ToyBackend, out=out, overrides=overrides, progress=False, **options)
    assert not out.exists()
    with pytest.raises(FileNotFoundError, match="not an undulate run directory"):
        api.resume(tmp_path)


def test_failed_trials_are_stored_counted_and_the_others_finish(tmp_path, reference, fake_metrics):
    results = api.run(
        scenario(die_on=[(1, 1)]),
        ToyBackend,
        out=tmp_path / "run",
        workers=2,
        shard_size=2,
        progress=False,
    )
    assert (results.n_stored, results.n_failed) == (6, 1)
    failed = results.outcomes[results.outcomes["outcome"] == "failed"]
    assert failed[["config_index", "trial_index", "reason"]].values.tolist() == [
        [1, 1, "worker died (killed by signal SIGKILL)"]
    ]
    expected = all_records(reference)
    for key, record in all_records(results).items():
        if key != (1, 1):
            assert record.attrs == expected[key].attrs


def test_the_scenario_execution_section_and_the_environment_choose_the_executor(
    tmp_path, monkeypatch
):
    base = scenario().resolved_dict()
    base["execution"] = {"workers": 3, "executor": "dask", "scheduler": "tcp://scenario:1"}
    chosen = validate_scenario(base, "test")
    assert choose_execution(chosen).as_dict() == {
        "executor": "dask",
        "workers": 3,
        "scheduler": "tcp://scenario:1",
    }
    monkeypatch.setenv("UNDULATE_DASK_SCHEDULER", "tcp://environment:2")
    assert choose_execution(chosen).scheduler == "tcp://environment:2"
    assert choose_execution(chosen, None, 1, "tcp://argument:3").as_dict() == {
        "executor": "dask",
        "workers": 1,
        "scheduler": "tcp://argument:3",
    }
    local = choose_execution(chosen, "local", None, None)
    assert local.scheduler is None
    # Local workers are capped at the usable cores, with a note saying so.
    assert local.workers == min(3, default_workers())
    many = choose_execution(chosen, "local", 1000, None)
    assert many.workers == default_workers()
    assert many.notes == (
        f"workers: 1000 asked for, {default_workers()} core(s) available; "
        f"using {default_workers()}",
    )


def test_the_progress_display_prints_a_line_per_configuration(tmp_path, fake_metrics, capsys):
    api.run(scenario(count=2), ToyBackend, out=tmp_path / "run", workers=1, progress=True)
    err = capsys.readouterr().err
    assert "configuration 0 (terrain.perturbing_top_height_d=0.0): " in err
    assert "configuration 1 (terrain.perturbing_top_height_d=0.9): " in err


def test_backend_is_given_by_registry_name_or_class():
    with pytest.raises(TypeError, match="registry name or a Backend subclass"):
        api.resolve_backend(types.SimpleNamespace)
    assert api.resolve_backend(ToyBackend) is ToyBackend


def test_failed_trials_run_again_when_asked(tmp_path, fake_metrics, monkeypatch, reference):
    out = tmp_path / "run"
    options = {"workers": 1, "shard_size": 2, "progress": False}
    flaky = validate_scenario(
        {**scenario().resolved_dict(), "backends": {"flaky_toy": {"n_samples": 10}}}, "test"
    )
    monkeypatch.setenv("UNDULATE_TEST_FLAKY", "1")
    first = api.run(flaky, FlakyToyBackend, out=out, **options)
    assert first.n_failed == 1
    monkeypatch.delenv("UNDULATE_TEST_FLAKY")
    assert api.resume(out, workers=1, progress=False).n_failed == 1  # not retried unasked
    again = api.resume(out, workers=1, progress=False, retry_failed=True)
    assert again.n_failed == 0 and again.n_stored == first.n_stored
    # The retried trial is the trial an unbroken run gives; the failed shard is kept aside.
    retried, unbroken = again.trajectory(0, 1), reference.trajectory(0, 1)
    assert retried.outcome == unbroken.outcome and retried.attrs["backend"] == "flaky_toy"
    assert (retried.com_m == unbroken.com_m).all()
    assert (out / "shards" / "c0000" / "t000000.h5.failed").exists()
    # run --retry-failed does the same through run().
    monkeypatch.setenv("UNDULATE_TEST_FLAKY", "1")
    other = tmp_path / "other"
    api.run(flaky, FlakyToyBackend, out=other, **options)
    monkeypatch.delenv("UNDULATE_TEST_FLAKY")
    assert api.run(flaky, FlakyToyBackend, out=other, retry_failed=True, **options).n_failed == 0


@pytest.mark.parametrize("name", ["../../x", "/abs/path", "a/b/../../c", ".hidden", "..", "é ü"])
def test_the_default_run_directory_always_lands_under_runs(name):
    chosen = validate_scenario({"name": name}, "test")
    path = api.default_run_dir(chosen, ToyBackend)
    assert path.parent == Path("runs") and ".." not in path.parts and not path.is_absolute()
    assert not path.name.startswith(".")


def test_notebook_reprs_are_short(reference):
    trajectory = reference.trajectory(0, 1)
    text = repr(trajectory)
    assert len(text) <= 200 and "\n" not in text
    assert text.startswith("Trajectory('") and "10 samples" in text and "trial_index=1" in text
    assert "<table>" in trajectory._repr_html_()


def test_the_plan_is_lazy_and_refuses_what_cannot_fit(tmp_path):
    from undulate.plan import plan_scenario

    huge = plan_scenario(scenario(count=1), backend=ToyBackend, trials=10**12)
    assert huge.size.n_trials == 2 * 10**12  # planned without making a trial
    trials = trial_specs(huge.configurations[0])
    assert len(trials) == 10**12 and trials[10**12 - 1].trial_index == 10**12 - 1
    with pytest.raises(ScenarioError, match=r"the plan cannot fit: 2,000,000,000,000 trials"):
        api.plan_run(scenario(count=1), ToyBackend, trials=10**12, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()
