"""The run directory: what was asked for, what has been stored, and the trajectories themselves.

Layout (docs/data-format.md)::

    RUN/
      run.json                 seed, backend, shard size, versions, command line, every invocation
      scenario.resolved.yaml   the scenario with every default filled in (trials.count: the largest
                               count asked for so far)
      overrides.txt            the command-line overrides of the run's first invocation
      manifest.json            every stored shard: file, configuration, trials, outcomes, reasons,
                               size and SHA-256; the tables' row counts and checksums
      shards/c0000/t000000.h5  one trajectory file per shard (`undulate.store.format`), named by
                               configuration and first trial
      per_trial.csv, per_config.csv   the metrics tables (`undulate.store.write_tables`)
      .lock                    held (flock) by the one process writing the run

Every file is written under a temporary name, fsynced and renamed (`undulate.store.atomic`), so
a final name always holds a complete file. The shard files are the truth: the manifest is
rewritten every few seconds and at the end, and opening a run adds any shard that a killed
process stored after its last manifest write. A trial is stored exactly once, because only the
process holding the lock writes and a trial is run only if no shard holds it.

Its parts: `record` (run.json and the stored scenario), `identity` (is it the same
experiment), `manifest` (the shard index and checksums), `lock`, `provenance`, `errors`.

Damage is found and named (`undulate.store.manifest`): a shard whose size or checksum differs
from the manifest's is set aside and its trials run again on `resume`; tables that differ from
their recorded checksums are rebuilt from the shards; a damaged manifest is rebuilt from the
shard files, and a damaged run.json from the shards' own metadata.

The store knows no backend: it is handed the backend's name, class path, resolved options and
engine distributions (`BackendFacts`) and the shard size, as data.
"""

from __future__ import annotations

import dataclasses
import json
import socket
import sys
import time
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

from undulate.scenario import (
    Configuration,
    Scenario,
    configurations,
    validate_scenario,
)
from undulate.store.atomic import (
    remove_temporaries,
    write_bytes_atomic,
)
from undulate.store.errors import (
    DISK_FULL,
    RunDirectoryBusy,
    RunDirectoryDamaged,
    RunDirectoryMismatch,
    RunStoreError,
    disk_full,
)
from undulate.store.identity import (
    check_same,
    differences,
    identity_key,
)
from undulate.store.lock import LOCK_FILE, acquire_lock, release_lock
from undulate.store.manifest import (
    MANIFEST_FILE,
    SHARDS_DIR,
    TABLE_FILES,
    ShardRecord,
    damaged,
    load_manifest,
    reconcile,
    sealed,
    sha256_bytes,
    shard_file,
    shard_problem,
    tables_mark,
    tables_problem,
)
from undulate.store.provenance import distributions_of, git_state, package_versions
from undulate.store.record import (
    OVERRIDES_FILE,
    RUN_FILE,
    RUN_FORMAT,
    RUN_FORMAT_VERSION,
    SCENARIO_FILE,
    now,
    read_head,
    scenario_yaml,
)
from undulate.trajectory import Outcome, Trajectory
from undulate.trajectory_format import iter_trajectories, to_json

#: Trials per shard unless the run or the backend (`Backend.preferred_shard_size`) says
#: otherwise: a few, so that a shard of Drake trials lasts tens of seconds (scheduling overhead
#: far below 1 %) and a lost shard costs little.
DEFAULT_SHARD_SIZE = 4

_MANIFEST_INTERVAL_S = 2.0

__all__ = [
    "DEFAULT_SHARD_SIZE",
    "LOCK_FILE",
    "MANIFEST_FILE",
    "SHARDS_DIR",
    "TABLE_FILES",
    "BackendFacts",
    "RunDirectoryBusy",
    "RunDirectoryDamaged",
    "RunDirectoryMismatch",
    "RunStore",
    "ShardRecord",
    "read_run",
    "shard_file",
]


@dataclasses.dataclass(frozen=True)
class BackendFacts:
    """What the store records about a run's backend, handed to it as data.

    Attributes:
        name: the registry name (how `resume` finds the backend again).
        class_path: ``module:qualname``, recorded for information only.
        options: the backend's options for the scenario with every default filled in, as plain
            JSON data (a resumed run refuses options that now resolve otherwise).
        distributions: the distributions whose versions the run records besides the core ones:
            the backend's engine, the plugin that supplied it.
    """

    name: str
    class_path: str = ""
    options: dict[str, Any] | None = None
    distributions: tuple[str, ...] = ()

    @classmethod
    def of(cls, backend: BackendFacts | str | type) -> BackendFacts:
        """Facts as given, or the name and class path of a backend name or class (no options).

        Nothing is looked up or called: a backend given this way records no resolved options,
        so a resumed run cannot check them (`undulate.api.backend_facts` gives them all).
        """
        if isinstance(backend, BackendFacts):
            return backend
        if isinstance(backend, str):
            return cls(name=backend)
        return cls(
            name=str(getattr(backend, "name", backend.__name__)),
            class_path=f"{backend.__module__}:{backend.__qualname__}",
        )


def plain_options(options: Any) -> dict[str, Any]:
    """A backend's options model (or mapping) as the plain JSON data run.json stores."""
    data = options.model_dump(mode="json") if hasattr(options, "model_dump") else dict(options)
    plain: dict[str, Any] = json.loads(to_json(data))
    return plain


def check_backend_options(run_dir: Path, info: dict[str, Any], backend: BackendFacts) -> None:
    """Raise `RunDirectoryMismatch` if the backend's resolved options differ from the stored."""
    stored = info.get("backend_options")
    if stored is None or backend.options is None:  # a run made before the options were stored
        return
    found = differences(stored, backend.options, f"backends.{backend.name}")
    if found:
        raise RunDirectoryMismatch(
            f"{run_dir} was run with other {backend.name} options ({'; '.join(found[:8])}); set "
            f"them in the scenario's backends.{backend.name} section to resume it, or choose "
            "another --out directory"
        )


def _command(command: Sequence[str] | str | None) -> list[str]:
    if command is None:
        return list(sys.argv)
    return [command] if isinstance(command, str) else list(command)


def _scenario_distributions(scenario: Scenario) -> list[str]:
    """The distributions that supplied the scenario's plugin sections (terrain, gait, ...)."""
    return distributions_of(
        [scenario.gait, scenario.terrain, scenario.controller, *scenario.termination]
    )


def _run_versions(info: dict[str, Any]) -> dict[str, str]:
    return package_versions(info.get("distributions", ()))


def read_run(
    run_dir: str | Path,
) -> tuple[dict[str, Any], Scenario, list[ShardRecord], dict[str, Any] | None]:
    """What a run directory holds, read-only: run.json, scenario, shards, tables mark.

    A listed shard whose size differs from the stored raises `RunDirectoryDamaged` naming it and
    the command that repairs it; a damaged manifest or run.json is rebuilt in memory, warned.
    """
    run_dir = Path(run_dir)
    if not (run_dir / RUN_FILE).exists():
        raise FileNotFoundError(f"{run_dir}: not an undulate run directory (no {RUN_FILE})")
    info, scenario = read_head(run_dir, repair=False)
    records, tables = load_manifest(run_dir)
    records, _ = reconcile(run_dir, records, repair=False)
    return info, scenario, records, tables


def _prepare_directory(run_dir: Path) -> bool:
    """Create `run_dir` if needed (True if created), or raise one line saying why it cannot be."""
    if run_dir.exists() and not run_dir.is_dir():
        raise RunStoreError(f"{run_dir} is a file, not a directory; choose another --out")
    if run_dir.is_dir() and not (run_dir / RUN_FILE).exists():
        _check_fresh(run_dir)
    created = not run_dir.exists()
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        probe = run_dir / f".write-probe.{time.monotonic_ns()}.tmp"
        probe.touch()
        probe.unlink()
    except OSError as error:
        if error.errno in DISK_FULL:
            raise disk_full(run_dir, run_dir) from None
        raise RunStoreError(
            f"{run_dir}: cannot write a run directory here ({error.strerror or error}); "
            "choose another --out"
        ) from None
    return created


class RunStore:
    """A run directory opened for writing by this process (it holds the directory's lock).

    Use `RunStore.open` (create, or reopen with the same scenario) or `RunStore.reopen` (resume
    with what the directory says); close it (or use it as a context manager) to write the
    manifest and release the lock.
    """

    def __init__(
        self,
        run_dir: Path,
        lock: TextIO | None,
        info: dict[str, Any],
        scenario: Scenario,
        records: list[ShardRecord],
        tables: dict[str, Any] | None,
    ) -> None:
        self.run_dir = run_dir
        self.info = info
        self.scenario = scenario
        self._lock = lock
        self._records = records
        self._tables = tables
        self._stored = {(r.config_index, t) for r in records for t in r.trials}
        self._dirty = False
        self._last_flush = time.monotonic()
        self._configurations: list[Configuration] | None = None

    # -- opening -----------------------------------------------------------------------------

    @classmethod
    def open(
        cls,
        run_dir: str | Path,
        scenario: Scenario,
        *,
        backend: BackendFacts | str | type,
        overrides: Iterable[str] = (),
        command: Sequence[str] | str | None = None,
        shard_size: int = DEFAULT_SHARD_SIZE,
    ) -> RunStore:
        """Create a run directory, or reopen one that holds the same scenario and backend.

        Reopening with a different scenario (trials.count, execution, name and description
        aside) or backend raises `RunDirectoryMismatch` naming what differs. A larger
        trials.count extends the run; a smaller one leaves it as it is (nothing is deleted).
        `shard_size` applies to a new run only: an existing run keeps its own. A directory that
        cannot hold a run (a file, foreign content, not writable) is refused in one line, and
        nothing is left in it.
        """
        run_dir = Path(run_dir)
        backend = BackendFacts.of(backend)
        overrides = list(overrides)
        created = _prepare_directory(run_dir)
        had_lock_file = (run_dir / LOCK_FILE).exists()
        lock = acquire_lock(run_dir)
        try:
            if (run_dir / RUN_FILE).exists():
                info, stored = read_head(run_dir, repair=True)
                check_same(run_dir, info, stored, scenario, backend.name)
                check_backend_options(run_dir, info, backend)
                store = cls._open_locked(run_dir, lock)
                store._extend(scenario.trials.count)
            else:
                _check_fresh(run_dir)
                store = cls._create(
                    run_dir, lock, scenario, backend, overrides, _command(command), shard_size
                )
            store._add_invocation(_command(command), overrides)
        except BaseException as error:
            release_lock(lock)
            if not (run_dir / RUN_FILE).exists() and not isinstance(error, RunDirectoryBusy):
                _remove_refused(run_dir, created, had_lock_file)
            raise
        return store

    @classmethod
    def reopen(cls, run_dir: str | Path, *, command: Sequence[str] | str | None = None) -> RunStore:
        """Reopen an existing run to finish it, with its stored scenario and backend."""
        run_dir = Path(run_dir)
        if not (run_dir / RUN_FILE).exists():
            raise FileNotFoundError(f"{run_dir}: not an undulate run directory (no {RUN_FILE})")
        lock = acquire_lock(run_dir)
        try:
            store = cls._open_locked(run_dir, lock)
            store._add_invocation(_command(command), [])
        except BaseException:
            release_lock(lock)
            raise
        return store

    @classmethod
    def _create(
        cls,
        run_dir: Path,
        lock: TextIO | None,
        scenario: Scenario,
        backend: BackendFacts,
        overrides: list[str],
        command: list[str],
        shard_size: int,
    ) -> RunStore:
        if shard_size < 1:
            raise ValueError(f"shard_size must be at least 1, got {shard_size}")
        distributions = list(
            dict.fromkeys([*backend.distributions, *_scenario_distributions(scenario)])
        )
        info: dict[str, Any] = {
            "format": RUN_FORMAT,
            "format_version": RUN_FORMAT_VERSION,
            "created": now(),
            "scenario_name": scenario.name,
            "scenario_key": identity_key(scenario),
            "scenario_sha256": "",
            "seed": scenario.trials.seed,
            "seed_derivation": "numpy SeedSequence(entropy=seed, spawn_key=(trial_index,))",
            "backend": backend.name,
            "backend_class": backend.class_path,
            "backend_options": backend.options,
            "shard_size": shard_size,
            "git": git_state(),
            "distributions": distributions,
            "versions": package_versions(distributions),
            "host": socket.gethostname(),
            "command": command,
            "overrides": overrides,
            "invocations": [],
        }
        store = cls(run_dir, lock, info, scenario, [], None)
        store._write_scenario()
        store._write(run_dir / OVERRIDES_FILE, "".join(f"{o}\n" for o in overrides).encode())
        (run_dir / SHARDS_DIR).mkdir(exist_ok=True)
        store.flush(force=True)
        store._write_info()  # last: its presence marks a run directory
        return store

    @classmethod
    def _open_locked(cls, run_dir: Path, lock: TextIO | None) -> RunStore:
        remove_temporaries(run_dir)
        for directory in (run_dir / SHARDS_DIR).glob("c*"):
            remove_temporaries(directory)
        (run_dir / SHARDS_DIR).mkdir(exist_ok=True)
        info, scenario = read_head(run_dir, repair=True)
        records, tables = load_manifest(run_dir)
        records, changed = reconcile(run_dir, records, repair=True)
        store = cls(run_dir, lock, info, scenario, records, tables)
        if tables is not None and not changed:
            problem = tables_problem(run_dir, tables, len(store._stored))
            if problem is not None and "damaged" in problem:
                warnings.warn(
                    f"{run_dir}: {problem}; the tables are rebuilt from the shards", stacklevel=3
                )
        if changed:
            store._tables = None
            store.flush(force=True)
        return store

    def _extend(self, count: int) -> None:
        stored_count = self.scenario.trials.count
        if count > stored_count:
            data = self.scenario.resolved_dict()
            data["trials"]["count"] = count
            self.scenario = validate_scenario(data, str(self.run_dir / SCENARIO_FILE))
            self._configurations = None
            self._write_scenario()
            self._write_info()
            self.flush(force=True)
        elif count < stored_count:
            warnings.warn(
                f"{self.run_dir} already has {stored_count} trials per configuration; asked for "
                f"{count}, it keeps all {stored_count}",
                stacklevel=3,
            )

    def _add_invocation(self, command: list[str], overrides: list[str]) -> None:
        self.info["invocations"].append(
            {
                "time": now(),
                "command": command,
                "overrides": overrides,
                "trials_per_configuration": self.scenario.trials.count,
                "git": git_state(),
                "versions": _run_versions(self.info),
                "host": socket.gethostname(),
            }
        )
        self._write_info()

    def check_backend(self, backend: BackendFacts | str | type) -> None:
        """Raise `RunDirectoryMismatch` if `backend`'s options now resolve otherwise."""
        check_backend_options(self.run_dir, self.info, BackendFacts.of(backend))

    def note(self, **facts: Any) -> None:
        """Add facts (executor, workers) to this invocation's entry in run.json."""
        self.info["invocations"][-1].update(facts)
        self._write_info()

    # -- writing files -------------------------------------------------------------------------

    def _write(self, path: Path, data: bytes) -> None:
        """Write a file atomically; a full disk raises `DiskFull` (the stored data is safe)."""
        try:
            write_bytes_atomic(path, data)
        except OSError as error:
            if error.errno in DISK_FULL:
                raise disk_full(
                    self.run_dir, path.relative_to(self.run_dir), len(self._stored)
                ) from None
            raise

    def _write_info(self) -> None:
        text = json.dumps(sealed(self.info), indent=1) + "\n"
        self._write(self.run_dir / RUN_FILE, text.encode())

    def _write_scenario(self) -> None:
        text = scenario_yaml(self.scenario).encode()
        self.info["scenario_sha256"] = sha256_bytes(text)
        self._write(self.run_dir / SCENARIO_FILE, text)

    # -- what the run holds ------------------------------------------------------------------

    @property
    def backend(self) -> str:
        """The backend's registry name."""
        return str(self.info["backend"])

    @property
    def shard_size(self) -> int:
        """Trials per shard (fixed when the run was created)."""
        return int(self.info["shard_size"])

    @property
    def configurations(self) -> list[Configuration]:
        """The run's configurations (sweep points)."""
        if self._configurations is None:
            self._configurations = configurations(self.scenario)
        return self._configurations

    @property
    def records(self) -> list[ShardRecord]:
        """The stored shards."""
        return list(self._records)

    def completed(self) -> set[tuple[int, int]]:
        """(config_index, trial_index) of every stored trial, failed ones included."""
        return set(self._stored)

    def missing(self, config_index: int) -> list[int]:
        """Trial indices of `config_index` that no shard holds yet, ascending."""
        return [
            t for t in range(self.scenario.trials.count) if (config_index, t) not in self._stored
        ]

    def counts(self) -> Counter[str]:
        """How many stored trials ended with each outcome."""
        return Counter(o for r in self._records for o in r.outcomes)

    def shard_metadata(self, config: Configuration) -> dict[str, Any]:
        """The root attributes of a shard file of `config`: enough to read it on its own."""
        return {
            "run_seed": int(self.info["seed"]),
            "scenario_name": self.scenario.name,
            "scenario_key": self.info["scenario_key"],
            "backend": self.backend,
            "config_index": config.index,
            "config_values_json": to_json(config.values),
            "config_scenario_yaml": scenario_yaml(config.scenario),
            "versions_json": to_json(self.info["versions"]),
        }

    # -- writing -----------------------------------------------------------------------------

    def write_shard(
        self,
        config_index: int,
        trajectories: Sequence[Trajectory],
        attached: dict[str, Any] | None = None,
    ) -> Path:
        """Store the trajectories of one configuration as one shard, atomically.

        `attached` is what the backend attaches to the configuration for the viewers
        (`configuration_data`), stored in the shard's metadata as the executors store it.
        """
        from undulate.trajectory_format import encode_trajectories

        config = self.configurations[config_index]
        metadata = self.shard_metadata(config)
        if attached is not None:
            metadata = {**metadata, "configuration_data": attached}
        payload = encode_trajectories(trajectories, metadata)
        return self.write_encoded(
            config_index,
            [int(t.attrs["trial_index"]) for t in trajectories],
            [str(t.outcome.value) for t in trajectories],
            [t.reason for t in trajectories],
            payload,
        )

    def write_encoded(
        self,
        config_index: int,
        trials: Sequence[int],
        outcomes: Sequence[str],
        reasons: Sequence[str],
        payload: bytes,
    ) -> Path:
        """Store a shard a worker already encoded (`encode_trajectories`), atomically.

        Its size and checksum go into the manifest with it, from the bytes committed.
        """
        if not trials:
            raise ValueError("a shard holds at least one trial")
        again = [t for t in trials if (config_index, t) in self._stored]
        if again:
            raise ValueError(f"configuration {config_index}: trials {again} are already stored")
        relative = shard_file(config_index, min(trials))
        path = self.run_dir / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        self._write(path, payload)
        self._records.append(
            ShardRecord(
                relative,
                config_index,
                list(map(int, trials)),
                [str(Outcome(o).value) for o in outcomes],
                list(reasons),
                size_bytes=len(payload),
                sha256=sha256_bytes(payload),
            )
        )
        self._stored.update((config_index, int(t)) for t in trials)
        self._tables = None
        self._dirty = True
        self.flush()
        return path

    def tables_current(self, metrics_version: int | None = None) -> bool:
        """Whether per_trial.csv and per_config.csv describe exactly the trials stored now.

        Tables whose size or checksum differs from the ones recorded when they were written
        (truncated, edited), or that another version of the metric definitions computed, are
        not current, so they are rebuilt from the shards.
        """
        problem = tables_problem(self.run_dir, self._tables, len(self._stored), metrics_version)
        return problem is None

    def mark_tables_written(self, metrics_version: int | None = None) -> None:
        """Record that the metrics tables describe exactly the trials stored now.

        `metrics_version` is the version of the metric definitions that computed them.
        """
        self._tables = tables_mark(self.run_dir, len(self._stored), now(), metrics_version)
        self.flush(force=True)

    def flush(self, force: bool = False) -> None:
        """Rewrite the manifest if trials were stored, at most every couple of seconds."""
        if not force and (
            not self._dirty or time.monotonic() - self._last_flush < _MANIFEST_INTERVAL_S
        ):
            return
        counts = self.counts()
        manifest = {
            "format": "undulate-run-manifest",
            "format_version": RUN_FORMAT_VERSION,
            "updated": now(),
            "n_configurations": len(self.configurations),
            "trials_per_configuration": self.scenario.trials.count,
            "n_planned": len(self.configurations) * self.scenario.trials.count,
            "n_stored": len(self._stored),
            "n_failed": counts.get(Outcome.FAILED.value, 0),
            "outcomes": dict(sorted(counts.items())),
            "tables": self._tables,
            "shards": [record.to_json() for record in self._records],
        }
        # compact: the C encoder writes it several times faster than an indented dump, and a
        # long run rewrites it every couple of seconds (`undulate info` shows what it holds)
        text = json.dumps(sealed(manifest), separators=(",", ":")) + "\n"
        self._write(self.run_dir / MANIFEST_FILE, text.encode())
        self._dirty = False
        self._last_flush = time.monotonic()

    # -- reading -----------------------------------------------------------------------------

    def trajectories(self, config_index: int) -> Iterator[Trajectory]:
        """The stored trajectories of one configuration, in trial order."""
        yield from iter_config_trajectories(self.run_dir, self._records, config_index)

    def close(self) -> None:
        """Write the manifest and release the lock."""
        if self._lock is None:
            return
        try:
            self.flush(force=True)
        finally:
            release_lock(self._lock)
            self._lock = None

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_shard(
    run_dir: Path, record: ShardRecord, trial_indices: Iterable[int] | None = None
) -> list[Trajectory]:
    """A shard's trajectories (or those listed), after checking its size and checksum.

    A damaged shard raises `RunDirectoryDamaged` naming it and the command that repairs it.
    """
    problem = shard_problem(run_dir, record, checksum=True)
    if problem is not None:
        raise damaged(run_dir, record, problem)
    try:
        return list(iter_trajectories(run_dir / record.file, trial_indices))
    except Exception as error:  # h5py's errors for a damaged file are of many types
        raise damaged(run_dir, record, f"unreadable: {type(error).__name__}") from None


def iter_config_trajectories(
    run_dir: Path, records: Sequence[ShardRecord], config_index: int
) -> Iterator[Trajectory]:
    """One configuration's stored trajectories in trial order, reading one shard at a time."""
    mine = sorted(
        (r for r in records if r.config_index == config_index), key=lambda r: min(r.trials)
    )
    for record in mine:
        yield from sorted(read_shard(run_dir, record), key=lambda t: int(t.attrs["trial_index"]))


def _check_fresh(run_dir: Path) -> None:
    """Refuse to turn a directory with other content into a run directory."""
    ours = {LOCK_FILE, SCENARIO_FILE, OVERRIDES_FILE, MANIFEST_FILE, SHARDS_DIR}
    foreign = [
        p.name for p in run_dir.iterdir() if p.name not in ours and not p.name.endswith(".tmp")
    ]
    shards = run_dir / SHARDS_DIR
    if foreign or (shards.exists() and any(shards.iterdir())):
        raise RunDirectoryMismatch(
            f"{run_dir} is not empty and is not an undulate run directory (no {RUN_FILE}); "
            "choose another --out directory"
        )


def _remove_refused(run_dir: Path, created: bool, had_lock_file: bool) -> None:
    """Leave a directory that was refused as it was: no lock file, and gone if we made it."""
    if not had_lock_file:
        (run_dir / LOCK_FILE).unlink(missing_ok=True)
    if created:
        for name in (SCENARIO_FILE, OVERRIDES_FILE, MANIFEST_FILE):
            (run_dir / name).unlink(missing_ok=True)
        for path in (run_dir / SHARDS_DIR, run_dir):
            try:
                path.rmdir()
            except OSError:
                pass
