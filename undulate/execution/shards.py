"""Shards: a few trials of one configuration, the unit of work every executor moves.

`run_shard` is what a worker runs, whatever the executor. It instantiates the backend with
`Backend.for_configuration`, calls `run_trials`, turns exceptions into FAILED records with a
one-line reason, sets the attributes the store relies on, and returns the shard already encoded
as a trajectory file, so that compression happens on the workers and the process that writes
the run directory only moves bytes. Nothing here knows any physics.
"""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from undulate.backends.base import Backend
from undulate.scenario import Configuration, TrialSpec
from undulate.store.format import StoredShard, compression_pays, failed_trajectory
from undulate.trajectory import Trajectory

_REASON_CHARS = 300

Summarize = Callable[[Configuration, Sequence[Trajectory]], Any]


@dataclasses.dataclass(frozen=True)
class ShardTask:
    """Trials of one configuration for one backend, and the metadata their shard file carries."""

    backend: type[Backend]
    config: Configuration
    trials: tuple[TrialSpec, ...]
    metadata: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: Backend options that change how a trial is watched, never its result (Drake's
    #: ``visualize``): set on the instance, kept out of the stored scenario.
    watch_options: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: summarize(config, records): what the worker sends back beside the shard (picklable,
    #: importable by its module path); None on the result where it raised.
    summarize: Summarize | None = None

    @property
    def key(self) -> str:
        """A name unique within a run: configuration and first trial."""
        return f"c{self.config.index:04d}-t{self.trials[0].trial_index:06d}"

    def split(self) -> list[ShardTask]:
        """One task per trial (to find the trial that kills its worker)."""
        return [dataclasses.replace(self, trials=(trial,)) for trial in self.trials]


@dataclasses.dataclass(frozen=True)
class ShardResult:
    """A finished shard: which trials, how each ended, and the encoded trajectory file."""

    config_index: int
    trial_indices: tuple[int, ...]
    outcomes: tuple[str, ...]
    reasons: tuple[str, ...]
    payload: bytes
    compute_s: float  # wall time the worker spent in the backend [s]
    summary: Any = None  # the task's summarize(config, records), if it has one and it worked

    @property
    def n_failed(self) -> int:
        """Trials of this shard whose outcome is FAILED."""
        return sum(outcome == "failed" for outcome in self.outcomes)


def plan_shards(
    backend: type[Backend],
    config: Configuration,
    trial_indices: Iterable[int],
    shard_size: int,
    metadata: dict[str, Any] | None = None,
    watch_options: dict[str, Any] | None = None,
    summarize: Summarize | None = None,
) -> list[ShardTask]:
    """Group trials into shards aligned on multiples of `shard_size`.

    Alignment makes the grouping a function of the trial indices alone (never of the worker
    count or of what an interrupted run had finished), so a backend that integrates a shard's
    trials together sees the same groups in an uninterrupted and in a resumed run.
    """
    blocks: dict[int, list[TrialSpec]] = {}
    seed = config.scenario.trials.seed
    for index in sorted(set(trial_indices)):
        blocks.setdefault(index // shard_size, []).append(TrialSpec(config.index, index, seed))
    return [
        ShardTask(
            backend,
            config,
            tuple(trials),
            dict(metadata or {}),
            dict(watch_options or {}),
            summarize,
        )
        for _, trials in sorted(blocks.items())
    ]


def one_line(error: BaseException) -> str:
    """`Type: message` on one line, shortened: the reason recorded for a failed trial."""
    text = " ".join(str(error).split())
    line = f"{type(error).__name__}: {text}" if text else type(error).__name__
    return line if len(line) <= _REASON_CHARS else line[: _REASON_CHARS - 3] + "..."


def failed_record(task: ShardTask, trial: TrialSpec, reason: str) -> Trajectory:
    """The FAILED record of one trial of `task`."""
    return failed_trajectory(
        reason,
        wavelength_m=task.config.wavelength_m,
        period_s=task.config.period_s,
        config_index=trial.config_index,
        trial_index=trial.trial_index,
        seed=trial.seed,
        backend=task.backend.name,
    )


def failed_result(task: ShardTask, reason: str) -> ShardResult:
    """A shard whose every trial failed for `reason` (its worker died, its task was lost)."""
    records = [failed_record(task, trial, reason) for trial in task.trials]
    return _result(task, records, 0.0)


# One backend instance per thread and configuration, so a backend that builds something costly
# per configuration (Drake's plant) builds it once per worker, not once per shard.
_INSTANCES = threading.local()


def _instance(task: ShardTask) -> Backend:
    watched = tuple(sorted(task.watch_options.items()))
    key = (task.backend, task.config.index, task.config.scenario.scenario_id(), watched)
    cached = getattr(_INSTANCES, "entry", None)
    if cached is not None and cached[0] == key:
        return cached[1]
    backend = task.backend.for_configuration(task.config)
    if task.watch_options:
        backend.options = backend.options.model_copy(update=task.watch_options)
    _INSTANCES.entry = (key, backend)
    return backend


def _checked(task: ShardTask, trial: TrialSpec, record: Any) -> Trajectory:
    """Set the attributes the store needs; a wrong record becomes a FAILED one."""
    if not isinstance(record, Trajectory):
        return failed_record(
            task, trial, f"backend returned a {type(record).__name__}, not a Trajectory"
        )
    expected = {
        "config_index": trial.config_index,
        "trial_index": trial.trial_index,
        "seed": trial.seed,
        "backend": task.backend.name,
    }
    for key, value in expected.items():
        record.attrs.setdefault(key, value)
        if key != "backend" and record.attrs[key] != value:
            return failed_record(
                task, trial, f"backend returned {key}={record.attrs[key]!r} for {key}={value!r}"
            )
    return record


def _run(task: ShardTask, backend: Backend, trials: Sequence[TrialSpec]) -> list[Trajectory]:
    records = backend.run_trials(task.config, list(trials))
    if len(records) != len(trials):
        raise RuntimeError(f"run_trials returned {len(records)} records for {len(trials)} trials")
    return [_checked(task, trial, record) for trial, record in zip(trials, records, strict=True)]


def run_shard(task: ShardTask) -> ShardResult:
    """Run a shard on this process (what every worker does).

    An exception from a several-trial shard is retried trial by trial, so one bad trial fails
    alone; a backend that cannot set up the configuration fails every trial with its reason.
    """
    start = time.perf_counter()
    try:
        backend = _instance(task)
    except Exception as error:
        return failed_result(task, one_line(error))
    try:
        records = _run(task, backend, task.trials)
    except Exception as error:
        if len(task.trials) == 1:
            records = [failed_record(task, task.trials[0], one_line(error))]
        else:
            records = []
            for trial in task.trials:
                try:
                    records.extend(_run(task, backend, [trial]))
                except Exception as single_error:
                    records.append(failed_record(task, trial, one_line(single_error)))
    return _result(task, records, time.perf_counter() - start, _attached(task, backend))


def _attached(task: ShardTask, backend: Backend) -> dict[str, Any]:
    """The shard's metadata plus what the backend attaches to the configuration for viewers.

    A backend class may define ``configuration_data(config)`` (plain JSON data, see
    `undulate.viz.overlays`); a failure there costs the viewers their overlay, not the trials.
    Only the shard of the configuration's first trial carries it, where the viewers look: it is
    the same for every shard, and an RFT landscape is 0.4 MB of JSON to write and read again.
    """
    provide = getattr(backend, "configuration_data", None)
    if provide is None or task.trials[0].trial_index != 0:
        return task.metadata
    try:
        data = provide(task.config)
    except Exception:  # drawing aids only: the trials stand without them
        return task.metadata
    return {**task.metadata, "configuration_data": data}


def _result(
    task: ShardTask,
    records: list[Trajectory],
    compute_s: float,
    metadata: dict[str, Any] | None = None,
) -> ShardResult:
    metadata = task.metadata if metadata is None else metadata
    try:
        shard = StoredShard(records)
        payload = shard.encode(metadata, compress=compression_pays(records, compute_s))
    except Exception as error:  # a record h5py cannot store: keep the trials, as failures
        reason = f"cannot store the trajectory: {one_line(error)}"
        records = [failed_record(task, trial, reason) for trial in task.trials]
        shard = StoredShard(records)
        payload = shard.encode(task.metadata)
    return ShardResult(
        config_index=task.config.index,
        trial_indices=tuple(int(r.attrs["trial_index"]) for r in records),
        outcomes=tuple(str(r.outcome.value) for r in records),
        reasons=tuple(r.reason for r in records),
        payload=payload,
        compute_s=compute_s,
        summary=_summary(task, shard),
    )


def _summary(task: ShardTask, shard: StoredShard) -> Any:
    """The task's summary of the records as the shard stores them; None on error.

    On error the caller summarizes the stored shard instead.
    """
    if task.summarize is None:
        return None
    try:
        return task.summarize(task.config, shard.read_back())
    except Exception:  # the shard is stored either way; its summary can be made from it
        return None
