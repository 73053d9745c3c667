"""The run plan: a scenario read, anchored and validated once, with everything a run needs.

`plan_run` is the one place that turns what the user gave (a file or a Scenario, overrides,
`--trials`, `--seed`, `--workers`, ...) into a `RunPlan`: the validated scenario with the
backend's options resolved into its ``backends.<name>`` section (so scenario.resolved.yaml
holds them), every sweep point validated, the executor, the worker count, the shard size, the
run directory, and an estimate of the run's size that refuses what cannot fit. `undulate
validate`, `undulate run`, `api.validate` and `api.run` all build the same plan; `resume`
builds one from what a run directory stores.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import shutil
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate import registry
from undulate.scenario import ScenarioError

if TYPE_CHECKING:
    from pydantic import BaseModel

    from undulate.backends.base import Backend
    from undulate.scenario import Configuration, Scenario

#: Where runs go when no run directory is given: ``runs/<scenario name>-<backend>``.
RUNS_DIR = Path("runs")
#: Bytes the parent process keeps per planned trial (manifest entry, bookkeeping), a bound.
_BOOKKEEPING_BYTES_PER_TRIAL = 200
#: Stored bytes per recorded float (float32 before compression: an upper bound).
_STORED_BYTES_PER_VALUE = 4
#: Bytes per float while a trial's record is in memory (float64).
_MEMORY_BYTES_PER_VALUE = 8


@dataclasses.dataclass(frozen=True)
class SizeEstimate:
    """How big a plan is: trials, samples per trial (the longest configuration), bytes."""

    n_configurations: int
    n_trials: int
    samples_per_trial: int
    values_per_sample: int

    @property
    def trial_memory_bytes(self) -> int:
        """One trial's record in memory (float64) [B]."""
        return self.samples_per_trial * self.values_per_sample * _MEMORY_BYTES_PER_VALUE

    @property
    def stored_bytes(self) -> int:
        """Every trial's record on disk, before compression (an upper bound) [B]."""
        return (
            self.n_trials
            * self.samples_per_trial
            * self.values_per_sample
            * (_STORED_BYTES_PER_VALUE)
        )

    def describe(self) -> str:
        """`N trials × M samples, about X stored` for messages."""
        return (
            f"{self.n_trials:,} trials ({self.n_configurations} configuration(s)) × "
            f"{self.samples_per_trial:,} samples, up to {_bytes(self.stored_bytes)} stored and "
            f"{_bytes(self.trial_memory_bytes)} in memory per trial"
        )


@dataclasses.dataclass(frozen=True)
class Execution:
    """Where the trials run: executor, worker count, Dask scheduler, and notes for the user.

    ``executor`` is ``"local"`` (worker processes), ``"dask"``, or ``"inline"`` (this process,
    for backends that draw while they run).
    """

    executor: str
    workers: int
    scheduler: str | None = None
    notes: tuple[str, ...] = ()
    cluster: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The facts `execute` takes and run.json records."""
        found: dict[str, Any] = {
            "executor": self.executor,
            "workers": self.workers,
            "scheduler": self.scheduler,
        }
        if self.cluster is not None:
            found["cluster"] = self.cluster
        return found


@dataclasses.dataclass(frozen=True)
class RunPlan:
    """Everything one run needs, decided once (see the module docstring)."""

    source: str
    scenario: Scenario
    configurations: list[Configuration]
    overrides: list[str]
    size: SizeEstimate
    backend: type[Backend] | None = None
    options: BaseModel | None = None
    execution: Execution | None = None
    run_dir: Path | None = None
    shard_size: int | None = None
    visualize: bool = False
    #: Backend options for watching, not part of the experiment (``{"visualize": True}``).
    watch_options: dict[str, Any] = dataclasses.field(default_factory=dict)


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def default_workers() -> int:
    """The machine's usable cores."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _memory_bytes() -> int | None:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def _free_disk_bytes(run_dir: Path) -> int | None:
    for folder in (run_dir.absolute(), *run_dir.absolute().parents):
        if folder.exists():
            try:
                return shutil.disk_usage(folder).free
            except OSError:
                return None
    return None


def safe_name(name: str) -> str:
    """A scenario name as one folder name: no separators, no `..`, nothing hidden."""
    cleaned = re.sub(r"[^A-Za-z0-9._+-]+", "_", name).strip("._") or "unnamed"
    return cleaned[:100]


def default_run_dir(scenario: Scenario, backend: type[Backend]) -> Path:
    """``runs/<scenario name>-<backend>``; the name is sanitized so it always lands in runs/."""
    return RUNS_DIR / f"{safe_name(scenario.name)}-{safe_name(backend.name)}"


def read_scenario(
    path: str | Path, overrides: Sequence[str], trials: int | None, seed: int | None
) -> dict[str, Any]:
    """A scenario file's data after the overrides (``--trials``/``--seed`` last), anchored."""
    from undulate.backends.base import BackendError, get_backend
    from undulate.scenario import apply_overrides, read_yaml

    data = apply_overrides(read_yaml(path), [*overrides, *_count_overrides(trials, seed)])
    sections = data.get("backends")
    if isinstance(sections, dict):
        for name, section in sections.items():
            try:
                backend = get_backend(name)
            except (registry.UnknownPluginError, BackendError):
                continue  # reported when the sections are checked
            if isinstance(section, dict):
                sections[name] = backend.anchor_section(section, Path(path).parent)
    return data


def _count_overrides(trials: int | None, seed: int | None) -> list[str]:
    found = []
    if trials is not None:
        found.append(f"trials.count={int(trials)}")
    if seed is not None:
        found.append(f"trials.seed={int(seed)}")
    return found


def _scenario(
    scenario_or_path: Scenario | str | Path,
    overrides: Sequence[str],
    trials: int | None,
    seed: int | None,
) -> tuple[Scenario, str]:
    from undulate.scenario import Scenario, apply_overrides, validate_scenario

    if isinstance(scenario_or_path, Scenario):
        source = scenario_or_path.name
        extra = [*overrides, *_count_overrides(trials, seed)]
        if not extra:
            return scenario_or_path, source
        data = apply_overrides(scenario_or_path.resolved_dict(), extra)
        return validate_scenario(data, source), source
    source = str(scenario_or_path)
    data = read_scenario(scenario_or_path, overrides, trials, seed)
    return validate_scenario(data, source), source


def _backend_options(
    scenario: Scenario, source: str, chosen: type[Backend] | None
) -> BaseModel | None:
    """Validate each ``backends.<name>`` section once; the chosen backend's options."""
    from undulate.backends.base import BackendError, get_backend

    found = None
    for name, section in scenario.backends.items():
        if chosen is not None and name == chosen.name:
            backend = chosen
        else:
            try:
                backend = get_backend(name)
            except (registry.UnknownPluginError, BackendError) as error:
                raise ScenarioError(f"{source}: backends.{name}: {error}") from None
        options = backend.options_from(section, source)
        if backend is chosen:
            found = options
    if chosen is not None and found is None:
        found = chosen.options_from(None, source)
    return found


def _with_options(scenario: Scenario, backend: type[Backend], options: BaseModel) -> Scenario:
    """The scenario whose ``backends.<name>`` section holds every resolved option.

    The options were validated by their backend just now, so the scenario is not validated
    again.
    """
    import json

    sections = dict(scenario.backends)
    sections[backend.name] = json.loads(options.model_dump_json())
    return scenario.model_copy(update={"backends": sections})


def estimate_size(configs: Sequence[Configuration], count: int) -> SizeEstimate:
    """Trials, samples per trial and values per sample of a plan, from its configurations."""
    samples = 0
    values = 0
    for config in configs:
        scenario = config.scenario
        duration_s = float(scenario.gait.duration_s)
        rate_Hz = float(scenario.recording.rate_Hz)
        n = duration_s * rate_Hz
        samples = max(samples, int(n) + 1 if math.isfinite(n) and n < 2**62 else 2**62)
        joints = scenario.robot.n_joints
        values = max(values, 1 + 3 + 3 * (joints + 1) + 3 * joints)
    return SizeEstimate(len(configs), len(configs) * count, samples, values)


def check_size(size: SizeEstimate, run_dir: Path | None, workers: int) -> None:
    """Refuse, in one line giving the estimate, a plan that cannot fit this machine."""
    memory = _memory_bytes()
    if memory is not None:
        if size.trial_memory_bytes * 2 * max(1, workers) > memory:
            raise ScenarioError(
                f"the plan cannot fit: {size.describe()}, but this machine has "
                f"{_bytes(memory)} of memory for {workers} worker(s); lower recording.rate_Hz "
                "or gait.cycles"
            )
        if size.n_trials * _BOOKKEEPING_BYTES_PER_TRIAL * 2 > memory:
            raise ScenarioError(
                f"the plan cannot fit: {size.describe()}; the run's bookkeeping alone would "
                f"exceed this machine's {_bytes(memory)} of memory; lower trials.count"
            )
    free = _free_disk_bytes(run_dir) if run_dir is not None else None
    if free is not None and size.stored_bytes > free:
        raise ScenarioError(
            f"the plan cannot fit: {size.describe()}, but {run_dir} has {_bytes(free)} free; "
            "lower trials.count, recording.rate_Hz or gait.cycles"
        )


def choose_execution(
    scenario: Scenario,
    executor: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    visualize: bool = False,
    cluster: str | Path | None = None,
    in_process: bool = False,
) -> Execution:
    """Executor, worker count and scheduler address, each from the first that gives it.

    The order: the arguments, the environment (the Dask scheduler address and cluster file
    only), the scenario's `execution` section, the defaults. A cluster file (SLURM, PBS)
    implies the Dask executor and is checked here. Local workers are capped at the usable
    cores; a backend that draws while it runs (``visualize``) runs inline in this process, and
    so does one local worker of a backend that may (`in_process`: `Backend.runs_in_process`).
    """
    from undulate.execution import CLUSTER_ENV, EXECUTORS, SCHEDULER_ENV

    cluster = cluster or os.environ.get(CLUSTER_ENV) or None
    if cluster is not None:
        from undulate.execution import ExecutionError
        from undulate.execution.dask_cluster import read_cluster_file

        try:
            read_cluster_file(cluster)
        except ExecutionError as error:
            raise ScenarioError(str(error)) from None
        if executor == "local":
            raise ScenarioError(f"cluster file {cluster} given for the local executor")
        executor = "dask"
    chosen = executor or scenario.execution.executor or "local"
    if chosen not in EXECUTORS:
        raise ScenarioError(f"executor {chosen!r}: expected one of {', '.join(EXECUTORS)}")
    if chosen == "local" and scheduler:
        raise ScenarioError(
            f"scheduler {scheduler!r} given for the local executor; add --executor dask"
        )
    count = workers or scenario.execution.workers or default_workers()
    if count < 1:
        raise ScenarioError(f"workers: expected at least 1, got {count}")
    notes: list[str] = []
    cores = default_workers()
    address = None
    if chosen == "dask":
        address = scheduler or os.environ.get(SCHEDULER_ENV) or scenario.execution.scheduler
    if visualize:
        if chosen == "dask":
            raise ScenarioError("--visualize draws in this process: use the local executor")
        if count > 1:
            notes.append("visualize: the trials run one at a time in this process")
        return Execution("inline", 1, None, tuple(notes))
    if count > cores and address is None and cluster is None:
        notes.append(f"workers: {count} asked for, {cores} core(s) available; using {cores}")
        count = cores
    if chosen == "local" and count == 1 and in_process:
        return Execution("inline", 1, None, tuple(notes))
    return Execution(
        chosen, count, address, tuple(notes), None if cluster is None else str(cluster)
    )


def default_shard_size(
    backend: type[Backend], n_trials: int | None = None, workers: int | None = None
) -> int:
    """Trials per shard of a new run: the backend's preference, cut to two shards per worker.

    Cutting keeps every core busy in a small run of a backend that prefers large shards.
    """
    from undulate.store.run_store import DEFAULT_SHARD_SIZE

    preferred = backend.preferred_shard_size
    size = int(preferred) if preferred else DEFAULT_SHARD_SIZE
    if n_trials and workers:
        size = min(size, max(1, math.ceil(n_trials / (2 * workers))))
    return size


def plan_scenario(
    scenario_or_path: Scenario | str | Path,
    overrides: Iterable[str] = (),
    *,
    backend: type[Backend] | None = None,
    trials: int | None = None,
    seed: int | None = None,
) -> RunPlan:
    """Read, anchor and validate a scenario once; check every backend section and sweep point.

    With a `backend`, its options are resolved and written into the scenario and
    `check_scenario` runs on it. The plan's size is estimated (not yet checked: that needs
    the worker count and the run directory, see `plan_run`).
    """
    from undulate.scenario import configurations

    overrides = list(overrides)
    scenario, source = _scenario(scenario_or_path, overrides, trials, seed)
    options = _backend_options(scenario, source, backend)
    if backend is not None and options is not None:
        scenario = _with_options(scenario, backend, options)
    configs = configurations(scenario, source=source)
    if backend is not None:
        backend.check_scenario(scenario)
    size = estimate_size(configs, scenario.trials.count)
    return RunPlan(source, scenario, configs, overrides, size, backend, options)


def plan_run(
    scenario_or_path: Scenario | str | Path,
    backend: type[Backend],
    *,
    overrides: Iterable[str] = (),
    trials: int | None = None,
    seed: int | None = None,
    workers: int | None = None,
    executor: str | None = None,
    scheduler: str | None = None,
    out: str | Path | None = None,
    shard_size: int | None = None,
    visualize: bool = False,
    cluster: str | Path | None = None,
) -> RunPlan:
    """The plan of a run: `plan_scenario`, then where it runs and where it is stored.

    ``visualize`` sets the backend's own `visualize` option where it has one (it draws each
    trial as it runs, so the trials run inline in this process). The option is set on the
    backend instance, not in the scenario: watching a run does not make it another experiment,
    so a visualized run resumes (or extends) the same run directory.
    """
    overrides = list(overrides)
    live = visualize and "visualize" in backend.Options.model_fields
    plan = plan_scenario(scenario_or_path, overrides, backend=backend, trials=trials, seed=seed)
    execution = choose_execution(
        plan.scenario,
        executor,
        workers,
        scheduler,
        visualize=live,
        cluster=cluster,
        in_process=backend.runs_in_process,
    )
    run_dir = Path(out) if out is not None else default_run_dir(plan.scenario, backend)
    check_size(plan.size, run_dir, execution.workers)
    if shard_size is None:
        shard_size = default_shard_size(backend, plan.size.n_trials, execution.workers)
    return dataclasses.replace(
        plan,
        execution=execution,
        run_dir=run_dir,
        shard_size=shard_size,
        visualize=visualize,
        watch_options={"visualize": True} if live else {},
    )
