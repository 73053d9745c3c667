"""The Python API that the command line mirrors: validate, plan, run, resume, load.

The CLI (`undulate.cli`) only parses arguments and calls these functions.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import threading
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate import registry
from undulate.backends.base import Backend, BackendError, get_backend
from undulate.plan import (
    RUNS_DIR,
    Execution,
    RunPlan,
    check_size,
    choose_execution,
    default_run_dir,
    default_workers,
    plan_run,
    plan_scenario,
)
from undulate.scenario import Configuration, Scenario, ScenarioError, trial_specs

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr

    from undulate.execution.progress import RunProgress
    from undulate.results import RunResults, format_run_info
    from undulate.results import load_run as load
    from undulate.results import run_info as info
    from undulate.store.run_store import BackendFacts, RunStore
    from undulate.viz import RunViewer, TrajectoryView
    from undulate.viz.summary import TextTable

#: Called when a configuration's last trial is stored: (configuration, its per-configuration
#: row(s) as a one-row DataFrame from `undulate.metrics.build_tables`).
ConfigCallback = Callable[[Configuration, "pd.DataFrame"], None]

#: The names this module gives from `undulate.results`, imported when first asked for: the run
#: store (and numpy) are not needed to validate a scenario (benchmarks/bench_startup.py).
_FROM_RESULTS = {
    "RunResults": "RunResults",
    "format_run_info": "format_run_info",
    "load": "load_run",  # `undulate.load`: the results of a run directory
    "info": "run_info",  # what a run directory holds (`undulate info`), from its record alone
}


def __getattr__(name: str) -> Any:
    if name not in _FROM_RESULTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from undulate import results

    value = globals()[name] = getattr(results, _FROM_RESULTS[name])
    return value


def validate(path: str | Path | Scenario, overrides: Iterable[str] = ()) -> Scenario:
    """Load, override and validate a scenario, each backend section and every sweep point.

    It checks what `run` checks, including the plan's size (a plan that cannot fit this
    machine is refused) and the `check_scenario` of each backend the scenario has a section
    for (a replay reads its logs: a joint-count or clock mismatch is refused here); backend
    sections name installed backends, and an unknown name is an error listing the known ones.
    """
    plan = plan_scenario(path, overrides)
    check_size(plan.size, RUNS_DIR, 1)
    for name in plan.scenario.backends:
        get_backend(name).check_scenario(plan.scenario)
    return plan.scenario


#: The distributions that hold each built-in backend's engine (a backend class may name its own
#: in an `engine_distributions` attribute); run.json records their versions.
_ENGINE_DISTRIBUTIONS = {
    "drake": ("drake",),
    "rft": ("numba",),
    "replay": ("rosbags",),
    "mujoco": ("mujoco",),
}


def backend_facts(backend: type[Backend], scenario: Scenario) -> BackendFacts:
    """What the store records about `backend` for `scenario`: names, options, distributions."""
    from undulate.store.provenance import distributions_of
    from undulate.store.run_store import BackendFacts, plain_options

    declared = getattr(backend, "engine_distributions", None)
    engines = tuple(declared) if declared else _ENGINE_DISTRIBUTIONS.get(backend.name, ())
    options = backend.options_from(scenario.backends.get(backend.name), "")
    # The plugins that take part beyond the scenario's own sections: the backend itself, every
    # metric plugin (each computes columns of the tables), and a replay's log reader.
    suppliers: list[Any] = [backend]
    for entry in registry.entries("metrics"):
        plugin, problem = registry.try_load(entry)
        if problem is None:
            suppliers.append(plugin)
    reader = getattr(options, "reader", None)
    if isinstance(reader, str):
        with contextlib.suppress(registry.UnknownPluginError):
            suppliers.append(registry.get("log_readers", reader))
    return BackendFacts(
        name=backend.name,
        class_path=f"{backend.__module__}:{backend.__qualname__}",
        options=plain_options(options),
        distributions=tuple(dict.fromkeys([*engines, *distributions_of(suppliers)])),
    )


def resolve_backend(backend: str | type[Backend]) -> type[Backend]:
    """A backend class from its registry name, or the class itself."""
    if isinstance(backend, str):
        return get_backend(backend)
    if not (isinstance(backend, type) and issubclass(backend, Backend)):
        raise TypeError(f"backend must be a registry name or a Backend subclass, got {backend!r}")
    return backend


def with_trials_and_seed(
    scenario: Scenario, trials: int | None = None, seed: int | None = None
) -> Scenario:
    """The scenario after the `--trials` and `--seed` overrides."""
    return plan_scenario(scenario, trials=trials, seed=seed).scenario


def plan(
    scenario: Scenario | str | Path, trials: int | None = None, seed: int | None = None
) -> list[Configuration]:
    """The configurations of a scenario after the `--trials` and `--seed` overrides."""
    return plan_scenario(scenario, trials=trials, seed=seed).configurations


def _stored_backend(info: dict[str, Any]) -> type[Backend]:
    """The backend a run directory names, found by its registry name only.

    The stored ``backend_class`` is information: importing whatever module a (possibly
    tampered) run.json names would let a run directory run code.
    """
    try:
        return get_backend(str(info["backend"]))
    except (registry.UnknownPluginError, BackendError) as error:
        raise ScenarioError(
            f"the run's backend {str(info['backend'])[:80]!r} is not available: {error}"
        ) from None


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """Let SIGTERM (a cluster's job end, `kill`) stop a run as cleanly as Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run(
    scenario_or_path: Scenario | str | Path | RunPlan,
    backend: str | type[Backend] | None = None,
    *,
    overrides: Iterable[str] = (),
    trials: int | None = None,
    workers: int | None = None,
    out: str | Path | None = None,
    seed: int | None = None,
    executor: str | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    on_config_complete: ConfigCallback | None = None,
    shard_size: int | None = None,
    command: Sequence[str] | str | None = None,
    visualize: bool = False,
    retry_failed: bool = False,
    cluster: str | Path | None = None,
) -> RunResults:
    """Run every trial of a scenario that `out` does not hold yet, then write the tables.

    Args:
        scenario_or_path: a validated Scenario, a YAML file, or a `RunPlan` from
            `plan_run` (then the options that `plan_run` takes are not given here).
        backend: a registry name (``"rft"``, ``"drake"``) or a Backend subclass.
        overrides: ``key.path=value`` strings applied before validation.
        trials: overrides trials.count (trials per configuration).
        seed: overrides trials.seed (the run's seed).
        workers: local worker processes, or LocalCluster workers for Dask without a scheduler
            (default: the scenario's execution.workers, else the machine's cores; local
            workers are capped at the cores).
        out: the run directory (default ``runs/<name>-<backend>``, the name sanitized). An
            existing one is resumed: only its missing trials run; a different scenario raises
            RunDirectoryMismatch; a larger trials.count extends it.
        executor: ``"local"`` or ``"dask"`` (default: the scenario's, else local).
        scheduler: Dask scheduler address (default: $UNDULATE_DASK_SCHEDULER, then the
            scenario's execution.scheduler, then a LocalCluster).
        progress: show a progress bar on stderr, and a line per finished configuration when
            `on_config_complete` is not given.
        on_config_complete: called with (configuration, its one-row per-configuration table)
            when a configuration's last trial is stored during this call.
        shard_size: trials per shard for a new run (default: the backend's
            `preferred_shard_size`, else 4, cut to leave two shards per worker); an existing run
            keeps its own. Results do not depend on it.
        command: the command line to record (default: sys.argv).
        visualize: a backend with a `visualize` option draws each trial as it runs, in this
            process (the trials then run one at a time, inline).
        retry_failed: run again the trials an existing run directory holds as FAILED.
        cluster: a cluster file: the trials run in SLURM or PBS batch jobs through
            dask-jobqueue (default: $UNDULATE_DASK_CLUSTER; docs/scaling.md).

    Returns the loaded results; `RunResults.n_failed` counts failed trials (the CLI exits
    non-zero if any). Raises `RunInterrupted` (a KeyboardInterrupt) on Ctrl-C or SIGTERM,
    after every finished trial is stored; ScenarioError (RunDirectoryMismatch,
    RunDirectoryBusy) on bad input, before anything runs.
    """
    if isinstance(scenario_or_path, RunPlan):
        plan = scenario_or_path
    else:
        if backend is None:
            raise TypeError("run() needs a backend")
        plan = plan_run(
            scenario_or_path,
            resolve_backend(backend),
            overrides=overrides,
            trials=trials,
            seed=seed,
            workers=workers,
            executor=executor,
            scheduler=scheduler,
            out=out,
            shard_size=shard_size,
            visualize=visualize,
            cluster=cluster,
        )
    return run_plan(
        plan,
        progress=progress,
        on_config_complete=on_config_complete,
        command=command,
        retry_failed=retry_failed,
    )


def run_plan(
    plan: RunPlan,
    *,
    progress: bool = True,
    on_config_complete: ConfigCallback | None = None,
    command: Sequence[str] | str | None = None,
    retry_failed: bool = False,
) -> RunResults:
    """Execute a plan from `plan_run` (what `run` does once it has the plan)."""
    from undulate.store.run_store import RunStore

    assert plan.backend is not None and plan.execution is not None and plan.run_dir is not None
    assert plan.shard_size is not None
    store = RunStore.open(
        plan.run_dir,
        plan.scenario,
        backend=backend_facts(plan.backend, plan.scenario),
        overrides=plan.overrides,
        command=command,
        shard_size=plan.shard_size,
    )
    if retry_failed:
        store = _set_aside_failed(store, command)
    return _complete(
        store, plan.backend, plan.execution, progress, on_config_complete, plan.watch_options
    )


def resume(
    run_dir: str | Path,
    *,
    workers: int | None = None,
    executor: str | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    on_config_complete: ConfigCallback | None = None,
    command: Sequence[str] | str | None = None,
    retry_failed: bool = False,
    cluster: str | Path | None = None,
) -> RunResults:
    """Run the trials a run directory is missing, with its stored scenario and backend.

    The options mean what they mean for `run`; raises FileNotFoundError if `run_dir` is not
    a run directory.
    """
    from undulate.store.run_store import RunStore

    store = RunStore.reopen(run_dir, command=command)
    try:
        backend_cls = _stored_backend(store.info)
        store.check_backend(backend_facts(backend_cls, store.scenario))
        execution = choose_execution(
            store.scenario,
            executor,
            workers,
            scheduler,
            cluster=cluster,
            in_process=backend_cls.runs_in_process,
        )
    except BaseException:
        store.close()
        raise
    if retry_failed:
        store = _set_aside_failed(store, command)
    return _complete(store, backend_cls, execution, progress, on_config_complete)


#: The suffix a shard holding failed trials gets when they are run again (it is kept).
FAILED_SHARD_SUFFIX = ".failed"


def _set_aside_failed(store: RunStore, command: Sequence[str] | str | None) -> RunStore:
    """Move every shard holding a FAILED trial aside (``*.h5.failed``); reopen the run.

    The store then finds those trials missing and runs them again; a shard's other trials run
    again too and, being deterministic, come out the same. The files are kept, not deleted.
    """
    from undulate.store.run_store import RunStore

    aside = [record.file for record in store.records if "failed" in record.outcomes]
    if not aside:
        return store
    for relative in aside:
        path = store.run_dir / relative
        path.rename(path.with_name(path.name + FAILED_SHARD_SUFFIX))
    run_dir = store.run_dir
    store.close()
    with warnings.catch_warnings():  # the store notes each shard moved aside: expected here
        warnings.filterwarnings("ignore", message=".*is listed but missing.*")
        return RunStore.reopen(run_dir, command=command)


def _complete(
    store: RunStore,
    backend: type[Backend],
    execution: Execution,
    progress: bool,
    on_config_complete: ConfigCallback | None,
    watch_options: dict[str, Any] | None = None,
) -> RunResults:
    """Execute the missing trials into `store`, write the tables, return the results.

    `watch_options` are set on each backend instance (Drake's ``visualize``), not stored.
    """
    import itertools

    from undulate.execution import RunInterrupted, execute, plan_shards
    from undulate.execution.progress import RunProgress
    from undulate.results import metrics_module

    metrics = metrics_module()
    with store:
        store.note(**execution.as_dict())
        tables: dict[int, _ConfigTables] = {}  # built when a configuration completed
        missing: dict[int, set[int]] = {}
        for config in store.configurations:
            left = store.missing(config.index)
            if left:
                missing[config.index] = set(left)
        # The workers compute each shard's per-trial rows; a configuration run whole in this
        # call, every shard with its rows, gets its tables from them instead of from the store.
        rows = _ShardRows(store, missing, metrics)
        tasks = itertools.chain.from_iterable(
            plan_shards(
                backend,
                store.configurations[index],
                sorted(left),
                store.shard_size,
                store.shard_metadata(store.configurations[index]),
                watch_options,
                rows.summarize,
            )
            for index, left in missing.items()
        )
        n_planned = len(store.configurations) * store.scenario.trials.count
        n_missing = sum(len(left) for left in missing.values())
        failed_before = store.counts().get("failed", 0)
        bar = RunProgress(
            n_planned,
            n_planned - n_missing,
            failed_before,
            enabled=progress and bool(missing),
            label=store.scenario.name,
        )
        try:
            with _sigterm_interrupts(), bar:
                for note in execution.notes:
                    bar.print(f"note: {note}")
                stream = execute(tasks, **execution.as_dict(), on_start=bar.print)
                try:
                    for result in stream:
                        store.write_encoded(
                            result.config_index,
                            result.trial_indices,
                            result.outcomes,
                            result.reasons,
                            result.payload,
                        )
                        bar.advance(len(result.trial_indices), result.n_failed)
                        rows.add(result.config_index, result.summary)
                        remaining = missing[result.config_index]
                        remaining.difference_update(result.trial_indices)
                        if not remaining:
                            config = store.configurations[result.config_index]
                            built = _config_complete(
                                store, config, bar, progress, on_config_complete, rows
                            )
                            if built is not None:
                                tables[config.index] = built
                finally:
                    close = getattr(stream, "close", None)
                    if close is not None:
                        close()
        except KeyboardInterrupt:
            store.flush(force=True)
            raise RunInterrupted(store.run_dir, len(store.completed()), n_planned) from None
        _write_tables(store, tables)
    from undulate.results import load_run

    return load_run(store.run_dir)


#: One configuration's per-trial and per-configuration tables, as `metrics.build_tables` gives.
_ConfigTables = tuple["pd.DataFrame", "pd.DataFrame"]


class _ShardRows:
    """The per-trial rows the workers send back, by configuration, until it completes."""

    def __init__(self, store: RunStore, missing: dict[int, set[int]], metrics: Any) -> None:
        # a metrics module without per-shard rows (a test's stand-in): tables from the store
        self.summarize = getattr(metrics, "trial_rows", None)
        self._metrics = metrics
        self._parts: dict[int, list[Any]] = {}
        # only a configuration with nothing stored before this call is summarized whole here
        self._whole = {
            index for index, left in missing.items() if len(left) == store.scenario.trials.count
        }

    def add(self, config_index: int, summary: Any) -> None:
        if summary is None:  # a shard without rows: this configuration's tables read the store
            self._whole.discard(config_index)
        elif config_index in self._whole:
            self._parts.setdefault(config_index, []).append(summary)

    def tables(self, config: Configuration) -> _ConfigTables | None:
        """The configuration's tables from its shards' rows, or None where they are not all here."""
        parts = self._parts.pop(config.index, None)
        if config.index not in self._whole or parts is None:  # some shard came without rows
            return None
        built: _ConfigTables = self._metrics.tables_from_trial_rows([(config, parts)])
        return built


def _config_complete(
    store: RunStore,
    config: Configuration,
    bar: RunProgress,
    progress: bool,
    callback: ConfigCallback | None,
    shard_rows: _ShardRows,
) -> _ConfigTables | None:
    """Report a configuration whose every trial is now stored; its table rows, if built.

    The rows are kept for `_write_tables`, which would otherwise read every trajectory of the
    configuration and compute its metrics a second time.
    """
    from collections import Counter

    from undulate.results import metrics_module, outcome_count_row

    built = shard_rows.tables(config)
    counts: Counter[str] = Counter()
    for record in store.records:
        if record.config_index == config.index:
            counts.update(record.outcomes)
    if callback is None:
        if progress:
            shown = ", ".join(f"{n} {outcome}" for outcome, n in sorted(counts.items()))
            bar.print(f"configuration {config.index} ({config.label()}): {shown}")
        return built
    import pandas as pd

    rows = pd.DataFrame([outcome_count_row(config, counts)])
    metrics = metrics_module()
    if built is None and metrics is not None:
        built = metrics.build_tables([(config, store.trajectories(config.index))])
    if built is not None:
        rows = built[1]
    callback(config, rows)
    return built


def _merged_tables(parts: Sequence[_ConfigTables]) -> _ConfigTables:
    """The tables `build_tables` gives for all configurations, from its tables of some of them.

    Frames are rebuilt from the rows as `build_tables` builds them (columns: the first
    configuration's, then any other in first-seen order; rows sorted by configuration and
    trial), so the merged tables equal the tables built in one call.
    """
    import pandas as pd

    merged = []
    for which, keys in ((0, ["config_index", "trial_index"]), (1, ["config_index"])):
        frames = sorted((part[which] for part in parts), key=_first_config)
        if all(frame.dtypes.to_dict() == frames[0].dtypes.to_dict() for frame in frames):
            # the same columns of the same types: stacking them is building them from the rows
            table = pd.concat(frames, ignore_index=True)
        else:
            columns = list(dict.fromkeys(c for frame in frames for c in frame.columns))
            records = [row for frame in frames for row in frame.to_dict("records")]
            table = pd.DataFrame(records, columns=columns)
        merged.append(table.sort_values(keys, kind="stable", ignore_index=True))
    return merged[0], merged[1]


def _first_config(frame: pd.DataFrame) -> int:
    return int(frame["config_index"].min()) if len(frame) else -1


def _write_tables(store: RunStore, built: dict[int, _ConfigTables] | None = None) -> None:
    """Build per_trial and per_config with `undulate.metrics`, if installed; the store writes them.

    `built` holds the rows of configurations whose tables were built during this call; the
    others are built from their stored trajectories.
    """
    from undulate.results import metrics_module
    from undulate.store.tables import write_tables

    if not store.completed():
        return
    metrics = metrics_module()
    if store.tables_current(None if metrics is None else metrics.TABLES_VERSION):
        return
    if metrics is None:
        warnings.warn(
            "undulate.metrics is not available: per_trial.csv and per_config.csv were not written "
            "(the trajectories are stored; `undulate.load` gives outcome tables)",
            stacklevel=3,
        )
        return
    built = built or {}
    stored = [
        config
        for config in store.configurations
        if store.missing(config.index) != list(range(store.scenario.trials.count))
    ]
    parts = [built[c.index] for c in stored if c.index in built]
    fresh = [c for c in stored if c.index not in built]
    if fresh:
        parts.append(metrics.build_tables((c, store.trajectories(c.index)) for c in fresh))
    per_trial, per_config = parts[0] if len(parts) == 1 else _merged_tables(parts)
    write_tables(per_trial, per_config, store.run_dir)
    store.mark_tables_written(metrics.TABLES_VERSION)


def summary_tables(per_config: pd.DataFrame, title: str) -> list[TextTable]:
    """The per-configuration summary the CLI prints: two tables that fit 80 columns."""
    from undulate.viz.summary import summary_tables as build

    return build(per_config, title)


def config_line(config: Configuration, rows: pd.DataFrame) -> str:
    """The line printed when a configuration's last trial is stored."""
    from undulate.viz.summary import config_line as line

    return line(config.index, config.label(), rows.iloc[0])


def report(
    run_dir: str | Path | Sequence[str | Path],
    out: str | Path | None = None,
    *,
    on_step: Callable[[str], None] | None = None,
) -> Path:
    """Write the run's figures and one HTML page (`undulate report`); returns the page.

    Several run directories that split one sweep (one per point) make one report
    (`undulate.combine_runs`), by default in their common folder's report/.
    """
    from undulate.viz import write_report

    if isinstance(run_dir, str | Path):
        return write_report(run_dir, out_dir=out, on_step=on_step)
    if len(run_dir) == 1:
        return write_report(run_dir[0], out_dir=out, on_step=on_step)
    from undulate.combine import combine_runs

    return write_report(combine_runs(run_dir), out_dir=out, on_step=on_step)


def view(
    run_dir: str | Path,
    config: int = 0,
    trial: int | None = None,
    *,
    html: str | Path | None = None,
) -> TrajectoryView:
    """Show a stored trial in Meshcat, or write it as one HTML file (`undulate view`)."""
    from undulate.viz import view_run

    return view_run(run_dir, config, trial, html_path=html)


def live_viewer(run_dir: str | Path) -> RunViewer:
    """A Meshcat that shows each configuration's typical trial once it is stored."""
    from undulate.viz import RunViewer

    return RunViewer(run_dir)


@dataclasses.dataclass
class Comparison:
    """What `compare` found: the table, the terminal tables, the files, the differences."""

    table: pd.DataFrame
    tables: list[tuple[str, list[str], list[list[str]]]]
    written: list[Path]
    out_dir: Path
    differences: list[str]


def default_compare_dir(run_dirs: Sequence[str | Path]) -> Path:
    """``<parent of the runs>/compare-<run names>``: beside the runs, named after them."""
    paths = [Path(p) for p in run_dirs]
    parent = Path(os.path.commonpath([p.absolute().parent for p in paths]))
    names = "-vs-".join(p.name for p in paths)
    return parent / f"compare-{names}"[:120]


def compare(
    run_dirs: Sequence[str | Path],
    out: str | Path | None = None,
    *,
    metrics: Sequence[str] | None = None,
    every_metric: bool = False,
    on_step: Callable[[str], None] | None = None,
) -> Comparison:
    """Put several runs of one scenario (one per backend) side by side (`undulate compare`).

    Runs of one backend that split the sweep between them (one run per point) are read as one
    (`undulate.combine.join_split_sweeps`). By default the paper's headline metrics, tabled and
    drawn with their symbols, units, n and error bars; `metrics` names per-configuration
    columns instead, `every_metric` takes all.
    Files go to `out` (default `default_compare_dir`). Differences between the scenarios are
    returned, not warned about.
    """
    from undulate.combine import join_split_sweeps
    from undulate.compare import compare_runs, headline_metrics, headline_rows, write_comparison
    from undulate.results import load_run

    if len({Path(p).resolve() for p in run_dirs}) < len(run_dirs):
        raise ScenarioError("compare: a run directory is given more than once")
    step = on_step or (lambda text: None)
    runs = []
    for path in run_dirs:
        step(f"reading {path}")
        runs.append(load_run(path))
    table = compare_runs(join_split_sweeps(runs), metrics, warn=False)
    if metrics is None and not every_metric:
        table = table[headline_metrics(table)]
    folder = Path(out) if out is not None else default_compare_dir(run_dirs)
    written = write_comparison(table, folder, on_step=step)
    return Comparison(
        table, headline_rows(table), written, folder, list(table.attrs["scenario_differences"])
    )


def to_xarray(results: RunResults) -> xr.Dataset:
    """The run's trajectories as an xarray Dataset: configuration × trial × time."""
    from undulate.export import to_xarray as build

    return build(results)


def export(run_dir: str | Path, format: str, out: str | Path | None = None) -> Path:
    """Write a run's trajectories as netCDF or Zarr (`undulate export`); returns the path."""
    from undulate.export import export_run
    from undulate.results import load_run

    return export_run(load_run(run_dir), format, out)


__all__ = [
    "Comparison",
    "ConfigCallback",
    "Execution",
    "RunPlan",
    "RunResults",
    "compare",
    "default_run_dir",
    "default_workers",
    "export",
    "format_run_info",
    "info",
    "load",
    "plan",
    "plan_run",
    "report",
    "resolve_backend",
    "resume",
    "run",
    "run_plan",
    "summary_tables",
    "to_xarray",
    "trial_specs",
    "validate",
    "view",
    "with_trials_and_seed",
]
