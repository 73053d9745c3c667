"""Shards, the worker function, and local worker processes that survive a worker dying."""

import multiprocessing

import pytest

from execution.helpers import assert_same_trajectory, decode
from execution.toy_backends import ShortBackend, ToyBackend, WrongIndexBackend
from undulate.execution import ExecutionError, execute, plan_shards, run_shard
from undulate.execution.local import death_reason
from undulate.scenario import configurations, validate_scenario
from undulate.trajectory import Outcome


def configs(**toy):
    data = {
        "trials": {"count": 4, "seed": 11},
        "sweep": {"axes": [{"parameter": "terrain.perturbing_top_height_d", "values": [0.0, 0.8]}]},
        "backends": {"toy": {"n_samples": 10, **toy}},
    }
    return configurations(validate_scenario(data, "test"))


def tasks_of(backend, configs_, shard_size=4):
    return [task for c in configs_ for task in plan_shards(backend, c, range(4), shard_size)]


def clean_records(tmp_path):
    """Every (config, trial) record of a run without failures, computed in this process."""
    found = {}
    for task in tasks_of(ToyBackend, configs()):
        for record in decode(run_shard(task), tmp_path):
            found[record.attrs["config_index"], record.attrs["trial_index"]] = record
    return found


def test_shards_are_blocks_aligned_on_the_shard_size():
    (config, _) = configs()
    shards = plan_shards(ToyBackend, config, range(10), 4)
    assert [[t.trial_index for t in s.trials] for s in shards] == [
        [0, 1, 2, 3],
        [4, 5, 6, 7],
        [8, 9],
    ]
    # What remains of an interrupted run is grouped as in an uninterrupted one.
    shards = plan_shards(ToyBackend, config, [9, 5, 6, 7], 4)
    assert [[t.trial_index for t in s.trials] for s in shards] == [[5, 6, 7], [9]]
    assert {t.run_seed for s in shards for t in s.trials} == {11}


def test_an_exception_fails_only_its_trial_with_a_one_line_reason(tmp_path):
    clean = clean_records(tmp_path)
    (config, _) = configs(raise_on=[(0, 1)])
    (task,) = plan_shards(ToyBackend, config, range(4), 4)
    records = decode(run_shard(task), tmp_path)
    assert [r.attrs["trial_index"] for r in records] == [0, 1, 2, 3]
    assert records[1].outcome is Outcome.FAILED
    assert records[1].reason == "RuntimeError: toy failure in trial 1"
    assert records[1].attrs == {
        "config_index": 0,
        "trial_index": 1,
        "seed": task.trials[1].seed,
        "backend": "toy",
    }
    for record in (records[0], records[2], records[3]):
        assert_same_trajectory(record, clean[0, record.attrs["trial_index"]])


def test_a_backend_that_cannot_set_up_fails_every_trial_with_its_reason(tmp_path):
    (config, _) = configs(cannot_run=True)
    (task,) = plan_shards(ToyBackend, config, range(4), 4)
    result = run_shard(task)
    assert result.outcomes == ("failed",) * 4
    assert set(result.reasons) == {"ValueError: this toy cannot run that configuration"}


def test_the_executor_sets_missing_attributes_and_catches_wrong_ones(tmp_path):
    (config, _) = configs()
    (task,) = plan_shards(ToyBackend, config, [2], 4)
    (record,) = decode(run_shard(task), tmp_path)
    assert record.attrs == {
        "initial_phase_rad": record.attrs["initial_phase_rad"],
        "config_index": 0,
        "trial_index": 2,
        "seed": task.trials[0].seed,
        "backend": "toy",
    }
    (task,) = plan_shards(WrongIndexBackend, config, [2], 4)
    assert run_shard(task).reasons == ("backend returned trial_index=102 for trial_index=2",)
    (task,) = plan_shards(ShortBackend, config, [0, 1], 4)
    result = run_shard(task)  # retried trial by trial: each single call returns nothing
    assert result.reasons == ("RuntimeError: run_trials returned 0 records for 1 trials",) * 2


def test_a_worker_that_kills_itself_costs_only_the_trial_it_was_running(tmp_path):
    clean = clean_records(tmp_path)
    dying = configs(die_on=[(0, 2)], exit_on=[(1, 1)])
    results = list(execute(tasks_of(ToyBackend, dying), executor="local", workers=2))
    found = {}
    for result in results:
        for record in decode(result, tmp_path):
            key = record.attrs["config_index"], record.attrs["trial_index"]
            assert key not in found  # every trial reported once
            found[key] = record
    assert sorted(found) == sorted(clean)
    assert found[0, 2].outcome is Outcome.FAILED
    assert found[0, 2].reason == "worker died (killed by signal SIGKILL)"
    assert found[1, 1].reason == "worker died (exit code 3)"
    for key, record in found.items():
        if key not in {(0, 2), (1, 1)}:
            assert_same_trajectory(record, clean[key])


def test_closing_the_stream_stops_the_workers():
    slow = configs(sleep_s=0.5)
    stream = execute(tasks_of(ToyBackend, slow, shard_size=1), executor="local", workers=2)
    next(stream)
    stream.close()
    assert [p for p in multiprocessing.active_children() if p.name == "undulate-worker"] == []


def test_a_backend_workers_cannot_import_is_refused_clearly():
    class Local(ToyBackend):
        name = "local"

    with pytest.raises(ExecutionError, match="must be importable by its module path"):
        list(execute(tasks_of(Local, configs()), executor="local", workers=1))


def test_death_reasons_name_the_signal_or_the_exit_code():
    assert death_reason(-9) == "worker died (killed by signal SIGKILL)"
    assert death_reason(-6) == "worker died (killed by signal SIGABRT)"
    assert death_reason(3) == "worker died (exit code 3)"


def test_a_scheduler_needs_the_dask_executor():
    with pytest.raises(ExecutionError, match="needs the dask executor"):
        execute([], executor="local", scheduler="tcp://127.0.0.1:1")
    with pytest.raises(ExecutionError, match="unknown executor 'slurm'"):
        execute([], executor="slurm")


def test_a_shard_a_worker_cannot_unpickle_fails_with_the_reason(tmp_path, monkeypatch):
    import sys
    import types

    # A backend whose module exists only in this process, as in a notebook's scratch module.
    module = types.ModuleType("scratch_backends")
    namespace = {"ToyBackend": ToyBackend, "__name__": "scratch_backends"}
    exec("class Scratch(ToyBackend):\n    name = 'scratch'\n", namespace)
    module.Scratch = namespace["Scratch"]
    monkeypatch.setitem(sys.modules, "scratch_backends", module)
    (config, _) = configs()
    tasks = plan_shards(module.Scratch, config, range(2), 4)
    (result,) = execute(tasks, executor="local", workers=1)
    assert result.outcomes == ("failed", "failed")
    assert result.reasons[0].startswith("worker cannot load the shard: ModuleNotFoundError")


def test_the_dask_task_sandbox_survives_its_child_dying_and_blames_only_that_trial(tmp_path):
    pytest.importorskip("cloudpickle")
    from undulate.execution.sandbox import Sandbox

    clean = clean_records(tmp_path)
    sandbox = Sandbox()
    (task, _) = tasks_of(ToyBackend, configs(die_on=[(0, 1)]))
    found = {r.attrs["trial_index"]: r for res in sandbox.run(task) for r in decode(res, tmp_path)}
    assert sorted(found) == [0, 1, 2, 3]
    assert found[1].reason == "worker died (killed by signal SIGKILL)"
    for index in (0, 2, 3):
        assert_same_trajectory(found[index], clean[0, index])
    (_, second) = tasks_of(ToyBackend, configs())  # a new child takes the next shard
    assert [r.outcomes for r in sandbox.run(second)] == [clean_outcomes(clean, 1)]


def clean_outcomes(clean, config_index):
    return tuple(clean[config_index, t].outcome.value for t in range(4))


def rows_of(config, records):
    """A summary: each record's trial index and its first stored x (a module-level function)."""
    return [(r.attrs["trial_index"], float(r.com_m[0, 0])) for r in records]


def fails_to_summarize(config, records):
    raise ValueError("no summary")


def test_a_shard_is_summarized_as_stored_and_a_failing_summary_is_left_out(tmp_path):
    (config, _) = configs()
    (task,) = plan_shards(ToyBackend, config, range(4), 4, summarize=rows_of)
    result = run_shard(task)
    stored = decode(result, tmp_path)
    assert result.summary == [(r.attrs["trial_index"], float(r.com_m[0, 0])) for r in stored]
    (task,) = plan_shards(ToyBackend, config, range(4), 4, summarize=fails_to_summarize)
    result = run_shard(task)
    assert result.summary is None and len(decode(result, tmp_path)) == 4
    (task,) = plan_shards(ToyBackend, config, range(4), 4)
    assert run_shard(task).summary is None
