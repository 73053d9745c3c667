"""The run directory: what was asked for, what has been stored, and the trajectories themselves.

Layout (docs/scaling.md, "The run directory")::

    RUN/
      run.json                 seed, backend, shard size, versions, command line, every invocation
      scenario.resolved.yaml   the scenario with every default filled in (trials.count: the largest
                               count asked for so far)
      overrides.txt            the command-line overrides of the run's first invocation
      manifest.json            every stored shard: file, configuration, trials, outcomes, reasons
      shards/c0000/t000000.h5  one trajectory file per shard (`undulate.store.format`), named by
                               configuration and first trial
      per_trial.csv, per_config.csv   the metrics tables (`undulate.metrics.write_tables`)
      .lock                    held (flock) by the one process writing the run

Every file is written under a temporary name, fsynced and renamed (`undulate.store.atomic`), so
a final name always holds a complete file. The shard files are the truth: the manifest is
rewritten every few seconds and at the end, and opening a run adds any shard that a killed
process stored after its last manifest write. A trial is stored exactly once, because only the
process holding the lock writes and a trial is run only if no shard holds it.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime
import hashlib
import json
import math
import os
import platform
import socket
import sys
import time
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any, TextIO

import yaml

from undulate.backends.base import Backend
from undulate.scenario import (
    Configuration,
    Scenario,
    ScenarioError,
    configurations,
    read_yaml,
    validate_scenario,
)
from undulate.store.atomic import (
    remove_temporaries,
    write_json_atomic,
    write_text_atomic,
)
from undulate.store.format import encode_trajectories, iter_trajectories, read_index, to_json
from undulate.trajectory import Outcome, Trajectory

RUN_FILE = "run.json"
SCENARIO_FILE = "scenario.resolved.yaml"
OVERRIDES_FILE = "overrides.txt"
MANIFEST_FILE = "manifest.json"
SHARDS_DIR = "shards"
LOCK_FILE = ".lock"
TABLE_FILES = ("per_trial.csv", "per_config.csv")
RUN_FORMAT = "undulate-run"
RUN_FORMAT_VERSION = 1

#: Trials per shard unless the run or the backend (`Backend.preferred_shard_size`) says
#: otherwise: a few, so that a shard of Drake trials lasts tens of seconds (scheduling overhead
#: far below 1 %) and a lost shard costs little.
DEFAULT_SHARD_SIZE = 4

#: Scenario keys that do not change any trial's result, so a run may be resumed with them
#: changed: the trial count (a larger one extends the run), where the trials run, and the labels.
IGNORED_KEYS = (("trials", "count"), ("execution",), ("name",), ("description",))

#: Distributions whose versions every run records.
VERSIONED = (
    "undulate",
    "numpy",
    "scipy",
    "pydantic",
    "h5py",
    "pandas",
    "pyyaml",
    "drake",
    "dask",
    "distributed",
    "rich",
)

_MANIFEST_INTERVAL_S = 2.0


class RunDirectoryMismatch(ScenarioError):
    """A run directory that holds another experiment (or is not a run directory at all)."""


class RunDirectoryBusy(ScenarioError):
    """A run directory that another process is writing."""


def scenario_identity(scenario: Scenario) -> dict[str, Any]:
    """The resolved scenario without the keys in `IGNORED_KEYS`: equal identities, equal trials."""
    data = copy.deepcopy(scenario.resolved_dict())
    for path in IGNORED_KEYS:
        node = data
        for key in path[:-1]:
            node = node.get(key, {})
        node.pop(path[-1], None)
    return data


def identity_key(scenario: Scenario) -> str:
    """A short stable hash of `scenario_identity`."""
    text = json.dumps(scenario_identity(scenario), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def differences(stored: Any, given: Any, prefix: str = "") -> list[str]:
    """`path: stored X, given Y` for every leaf where two plain-data trees differ."""
    if isinstance(stored, dict) and isinstance(given, dict):
        found = []
        for key in list(stored) + [k for k in given if k not in stored]:
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in given:
                found.append(f"{path}: stored {stored[key]!r}, given nothing")
            elif key not in stored:
                found.append(f"{path}: stored nothing, given {given[key]!r}")
            else:
                found.extend(differences(stored[key], given[key], path))
        return found
    if isinstance(stored, list) and isinstance(given, list) and len(stored) == len(given):
        found = []
        for i, (a, b) in enumerate(zip(stored, given, strict=True)):
            found.extend(differences(a, b, f"{prefix}[{i}]"))
        return found
    return (
        [] if stored == given else [f"{prefix or '(scenario)'}: stored {stored!r}, given {given!r}"]
    )


def package_versions() -> dict[str, str]:
    """Versions of undulate and its main dependencies that are installed (no imports)."""
    found = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            found[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            continue
    return found


def _backend_class(backend: str | type[Backend]) -> type[Backend]:
    if isinstance(backend, str):
        from undulate.backends.base import get_backend

        return get_backend(backend)
    return backend


def backend_names(backend: str | type[Backend]) -> tuple[str, str]:
    """A backend's registry name and its importable ``module:qualname``."""
    backend = _backend_class(backend)
    return backend.name, f"{backend.__module__}:{backend.__qualname__}"


def backend_options(backend: str | type[Backend], scenario: Scenario) -> dict[str, Any]:
    """The backend's options for `scenario` with every default filled in, as plain data.

    Stored in run.json, so that a resumed run notices a backend default that changed since
    (scenario.resolved.yaml holds only what the scenario's ``backends`` section says).
    """
    cls = _backend_class(backend)
    options = cls.options_from(scenario.backends.get(cls.name), scenario.name)
    data: dict[str, Any] = json.loads(to_json(options.model_dump(mode="json")))
    return data


def check_backend_options(
    run_dir: Path, info: dict[str, Any], backend: str | type[Backend], scenario: Scenario
) -> None:
    """Raise `RunDirectoryMismatch` if the backend's resolved options differ from the stored."""
    stored = info.get("backend_options")
    if stored is None:  # a run made before the options were stored
        return
    name = _backend_class(backend).name
    found = differences(stored, backend_options(backend, scenario), f"backends.{name}")
    if found:
        raise RunDirectoryMismatch(
            f"{run_dir} was run with other {name} options ({'; '.join(found[:8])}); set them "
            f"in the scenario's backends.{name} section to resume it, or choose another --out "
            "directory"
        )


def default_shard_size(
    backend: str | type[Backend], n_trials: int | None = None, workers: int | None = None
) -> int:
    """Trials per shard of a new run: the backend's `preferred_shard_size`, else the default.

    Given the run's trial count and worker count, it is cut to leave at least two shards per
    worker, so that a small run of a backend that prefers large shards still uses every core.
    """
    preferred = _backend_class(backend).preferred_shard_size
    size = int(preferred) if preferred else DEFAULT_SHARD_SIZE
    if n_trials and workers:
        size = min(size, max(1, math.ceil(n_trials / (2 * workers))))
    return size


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def _command(command: Sequence[str] | str | None) -> list[str]:
    if command is None:
        return list(sys.argv)
    return [command] if isinstance(command, str) else list(command)


@dataclasses.dataclass
class ShardRecord:
    """One stored shard: its file (relative to the run directory) and what its trials ended as."""

    file: str
    config_index: int
    trials: list[int]
    outcomes: list[str]
    reasons: list[str]

    def to_json(self) -> dict[str, Any]:
        """The manifest entry."""
        return dataclasses.asdict(self)


def shard_file(config_index: int, first_trial: int) -> str:
    """The relative path of the shard of `config_index` that starts at trial `first_trial`."""
    return f"{SHARDS_DIR}/c{config_index:04d}/t{first_trial:06d}.h5"


def _load_manifest(run_dir: Path) -> tuple[list[ShardRecord], dict[str, Any] | None]:
    path = run_dir / MANIFEST_FILE
    if not path.exists():
        return [], None
    data = json.loads(path.read_text())
    return [ShardRecord(**entry) for entry in data.get("shards", [])], data.get("tables")


def _record_from_file(run_dir: Path, relative: str) -> ShardRecord:
    _, index = read_index(run_dir / relative)
    config_index = int(relative.split("/")[1][1:])
    return ShardRecord(
        file=relative,
        config_index=config_index,
        trials=[int(item["attrs"]["trial_index"]) for item in index],
        outcomes=[item["outcome"] for item in index],
        reasons=[item["reason"] for item in index],
    )


def reconcile(
    run_dir: Path, records: list[ShardRecord], *, repair: bool
) -> tuple[list[ShardRecord], bool]:
    """Bring the manifest's shard list in line with the shard files present.

    A shard renamed into place after the last manifest write (the process was killed) is added;
    an entry whose file is gone is dropped with a warning (its trials will run again). With
    `repair`, an unreadable shard file is moved aside to ``*.corrupt``. Returns the records and
    whether they changed.
    """
    shards_dir = run_dir / SHARDS_DIR
    present = (
        sorted(p.relative_to(run_dir).as_posix() for p in shards_dir.glob("c*/t*.h5"))
        if shards_dir.exists()
        else []
    )
    present_set = set(present)
    kept = [record for record in records if record.file in present_set]
    changed = len(kept) != len(records)
    for record in records:
        if record.file not in present_set:
            warnings.warn(
                f"{run_dir}: {record.file} is listed but missing; its trials will run again",
                stacklevel=3,
            )
    listed = {record.file for record in kept}
    seen = {(r.config_index, t) for r in kept for t in r.trials}
    for relative in present:
        if relative in listed:
            continue
        try:
            record = _record_from_file(run_dir, relative)
        except Exception as error:  # a damaged file must not stop the run: its trials run again
            warnings.warn(
                f"{run_dir}: {relative} is unreadable ({error}); its trials will run again",
                stacklevel=3,
            )
            if repair:
                path = run_dir / relative
                path.rename(path.with_name(path.name + ".corrupt"))
            continue
        if any((record.config_index, t) in seen for t in record.trials):
            warnings.warn(
                f"{run_dir}: {relative} repeats stored trials and is ignored", stacklevel=3
            )
            continue
        seen.update((record.config_index, t) for t in record.trials)
        kept.append(record)
        changed = True
    return kept, changed


def _read_head(run_dir: Path) -> tuple[dict[str, Any], Scenario]:
    info = json.loads((run_dir / RUN_FILE).read_text())
    if (
        info.get("format") != RUN_FORMAT
        or int(info.get("format_version", -1)) != RUN_FORMAT_VERSION
    ):
        raise RunDirectoryMismatch(
            f"{run_dir}: {RUN_FILE} is not an undulate run of format version {RUN_FORMAT_VERSION}"
        )
    scenario = validate_scenario(read_yaml(run_dir / SCENARIO_FILE), str(run_dir / SCENARIO_FILE))
    return info, scenario


def _check_same(
    run_dir: Path, info: dict[str, Any], stored: Scenario, scenario: Scenario, backend: str
) -> None:
    """Raise `RunDirectoryMismatch` naming, on one line, what would change trial results."""
    found = []
    if backend != info["backend"]:
        found.append(f"backend: stored {info['backend']!r}, given {backend!r}")
    found += differences(scenario_identity(stored), scenario_identity(scenario))
    if found:
        shown = found[:8] + ([f"... and {len(found) - 8} more"] if len(found) > 8 else [])
        raise RunDirectoryMismatch(
            f"{run_dir} holds a different experiment ({'; '.join(shown)}); choose another "
            "--out directory or resume it with its own scenario"
        )


def read_run(
    run_dir: str | Path,
) -> tuple[dict[str, Any], Scenario, list[ShardRecord], dict[str, Any] | None]:
    """What a run directory holds, read-only: run.json, scenario, shards, tables mark."""
    run_dir = Path(run_dir)
    run_path = run_dir / RUN_FILE
    if not run_path.exists():
        raise FileNotFoundError(f"{run_dir}: not an undulate run directory (no {RUN_FILE})")
    info, scenario = _read_head(run_dir)
    records, tables = _load_manifest(run_dir)
    records, _ = reconcile(run_dir, records, repair=False)
    return info, scenario, records, tables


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
        backend: str | type[Backend],
        overrides: Iterable[str] = (),
        command: Sequence[str] | str | None = None,
        shard_size: int | None = None,
    ) -> RunStore:
        """Create a run directory, or reopen one that holds the same scenario and backend.

        Reopening with a different scenario (trials.count, execution, name and description
        aside) or backend raises `RunDirectoryMismatch` naming what differs. A larger
        trials.count extends the run; a smaller one leaves it as it is (nothing is deleted).
        `shard_size` (default: the backend's `preferred_shard_size`, else
        `DEFAULT_SHARD_SIZE`) applies to a new run only: an existing run keeps its own.
        """
        run_dir = Path(run_dir)
        backend = _backend_class(backend)
        overrides = list(overrides)
        run_dir.mkdir(parents=True, exist_ok=True)
        lock = _acquire_lock(run_dir)
        try:
            if (run_dir / RUN_FILE).exists():
                info, stored = _read_head(run_dir)
                _check_same(run_dir, info, stored, scenario, backend.name)
                check_backend_options(run_dir, info, backend, stored)
                store = cls._open_locked(run_dir, lock)
                store._extend(scenario.trials.count)
            else:
                _check_fresh(run_dir)
                store = cls._create(
                    run_dir,
                    lock,
                    scenario,
                    backend,
                    overrides,
                    _command(command),
                    shard_size or default_shard_size(backend),
                )
            store._add_invocation(_command(command), overrides)
        except BaseException:
            _release_lock(lock)
            raise
        return store

    @classmethod
    def reopen(cls, run_dir: str | Path, *, command: Sequence[str] | str | None = None) -> RunStore:
        """Reopen an existing run to finish it, with its stored scenario and backend."""
        run_dir = Path(run_dir)
        if not (run_dir / RUN_FILE).exists():
            raise FileNotFoundError(f"{run_dir}: not an undulate run directory (no {RUN_FILE})")
        lock = _acquire_lock(run_dir)
        try:
            store = cls._open_locked(run_dir, lock)
            store._add_invocation(_command(command), [])
        except BaseException:
            _release_lock(lock)
            raise
        return store

    @classmethod
    def _create(
        cls,
        run_dir: Path,
        lock: TextIO | None,
        scenario: Scenario,
        backend: type[Backend],
        overrides: list[str],
        command: list[str],
        shard_size: int,
    ) -> RunStore:
        if shard_size < 1:
            raise ValueError(f"shard_size must be at least 1, got {shard_size}")
        name, path = backend_names(backend)
        versions = package_versions()
        info: dict[str, Any] = {
            "format": RUN_FORMAT,
            "format_version": RUN_FORMAT_VERSION,
            "created": _now(),
            "scenario_name": scenario.name,
            "scenario_key": identity_key(scenario),
            "seed": scenario.trials.seed,
            "seed_derivation": "numpy SeedSequence(entropy=seed, spawn_key=(trial_index,))",
            "backend": name,
            "backend_class": path,
            "backend_options": backend_options(backend, scenario),
            "shard_size": shard_size,
            "versions": versions,
            "host": socket.gethostname(),
            "command": command,
            "overrides": overrides,
            "invocations": [],
        }
        write_text_atomic(run_dir / SCENARIO_FILE, _scenario_yaml(scenario))
        write_text_atomic(run_dir / OVERRIDES_FILE, "".join(f"{o}\n" for o in overrides))
        (run_dir / SHARDS_DIR).mkdir(exist_ok=True)
        store = cls(run_dir, lock, info, scenario, [], None)
        store.flush(force=True)
        write_json_atomic(run_dir / RUN_FILE, info)  # last: its presence marks a run directory
        return store

    @classmethod
    def _open_locked(cls, run_dir: Path, lock: TextIO | None) -> RunStore:
        remove_temporaries(run_dir)
        for directory in (run_dir / SHARDS_DIR).glob("c*"):
            remove_temporaries(directory)
        (run_dir / SHARDS_DIR).mkdir(exist_ok=True)
        info, scenario = _read_head(run_dir)
        records, tables = _load_manifest(run_dir)
        records, changed = reconcile(run_dir, records, repair=True)
        store = cls(run_dir, lock, info, scenario, records, tables)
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
            write_text_atomic(self.run_dir / SCENARIO_FILE, _scenario_yaml(self.scenario))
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
                "time": _now(),
                "command": command,
                "overrides": overrides,
                "trials_per_configuration": self.scenario.trials.count,
                "versions": package_versions(),
                "host": socket.gethostname(),
            }
        )
        write_json_atomic(self.run_dir / RUN_FILE, self.info)

    def check_backend(self, backend: type[Backend]) -> None:
        """Raise `RunDirectoryMismatch` if `backend`'s options now resolve otherwise."""
        check_backend_options(self.run_dir, self.info, backend, self.scenario)

    def note(self, **facts: Any) -> None:
        """Add facts (executor, workers) to this invocation's entry in run.json."""
        self.info["invocations"][-1].update(facts)
        write_json_atomic(self.run_dir / RUN_FILE, self.info)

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
            "config_scenario_yaml": _scenario_yaml(config.scenario),
            "versions_json": to_json(self.info["versions"]),
        }

    # -- writing -----------------------------------------------------------------------------

    def write_shard(self, config_index: int, trajectories: Sequence[Trajectory]) -> Path:
        """Store the trajectories of one configuration as one shard, atomically."""
        config = self.configurations[config_index]
        payload = encode_trajectories(trajectories, self.shard_metadata(config))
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
        """Store a shard a worker already encoded (`encode_trajectories`), atomically."""
        from undulate.store.atomic import write_bytes_atomic

        if not trials:
            raise ValueError("a shard holds at least one trial")
        again = [t for t in trials if (config_index, t) in self._stored]
        if again:
            raise ValueError(f"configuration {config_index}: trials {again} are already stored")
        relative = shard_file(config_index, min(trials))
        path = self.run_dir / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        write_bytes_atomic(path, payload)
        self._records.append(
            ShardRecord(
                relative,
                config_index,
                list(map(int, trials)),
                [str(Outcome(o).value) for o in outcomes],
                list(reasons),
            )
        )
        self._stored.update((config_index, int(t)) for t in trials)
        self._tables = None
        self._dirty = True
        self.flush()
        return path

    @property
    def tables_current(self) -> bool:
        """Whether per_trial.csv and per_config.csv describe exactly the trials stored now."""
        return (
            self._tables is not None
            and self._tables.get("n_stored") == len(self._stored)
            and all((self.run_dir / name).exists() for name in TABLE_FILES)
        )

    def mark_tables_written(self) -> None:
        """Record that the metrics tables describe exactly the trials stored now."""
        self._tables = {"n_stored": len(self._stored), "written": _now()}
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
            "updated": _now(),
            "n_configurations": len(self.configurations),
            "trials_per_configuration": self.scenario.trials.count,
            "n_planned": len(self.configurations) * self.scenario.trials.count,
            "n_stored": len(self._stored),
            "n_failed": counts.get(Outcome.FAILED.value, 0),
            "outcomes": dict(sorted(counts.items())),
            "tables": self._tables,
            "shards": [record.to_json() for record in self._records],
        }
        write_json_atomic(self.run_dir / MANIFEST_FILE, manifest)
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
            _release_lock(self._lock)
            self._lock = None

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def iter_config_trajectories(
    run_dir: Path, records: Sequence[ShardRecord], config_index: int
) -> Iterator[Trajectory]:
    """One configuration's stored trajectories in trial order, reading one shard at a time."""
    mine = sorted(
        (r for r in records if r.config_index == config_index), key=lambda r: min(r.trials)
    )
    for record in mine:
        yield from sorted(
            iter_trajectories(run_dir / record.file), key=lambda t: int(t.attrs["trial_index"])
        )


def _scenario_yaml(scenario: Scenario) -> str:
    return yaml.safe_dump(scenario.resolved_dict(), sort_keys=False)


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


def _acquire_lock(run_dir: Path) -> TextIO | None:
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock, one writer is the user's responsibility
        return None
    handle = open(run_dir / LOCK_FILE, "a+")  # noqa: SIM115 - held until close()
    try:
        fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise RunDirectoryBusy(
            f"{run_dir} is being written by {holder}; wait for it or stop it"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"pid {os.getpid()} on {socket.gethostname()}\n")
    handle.flush()
    return handle


def _release_lock(handle: TextIO | None) -> None:
    if handle is not None:
        handle.close()  # closing the file releases the flock
