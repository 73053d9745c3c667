"""The manifest: which shard files a run holds, their sizes and checksums, and the tables' mark.

The shard files are the truth and the manifest is their index. Each entry records the shard's
size and SHA-256, computed from the bytes as they were committed, so a truncated or bit-flipped
shard is found without opening it: `reconcile` compares sizes (a stat) and, when repairing,
checksums. The tables' mark records the row count and checksum of per_trial.csv and
per_config.csv, so a damaged table is rebuilt from the shards rather than used.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import warnings
from pathlib import Path
from typing import Any

from undulate.store.errors import RunDirectoryDamaged, repair_hint
from undulate.trajectory_format import read_index

MANIFEST_FILE = "manifest.json"
SHARDS_DIR = "shards"
TABLE_FILES = ("per_trial.csv", "per_config.csv")
CORRUPT_SUFFIX = ".corrupt"


@dataclasses.dataclass
class ShardRecord:
    """One stored shard: its file (relative to the run directory) and what its trials ended as.

    `size_bytes` and `sha256` are those of the file as committed (None in manifests written
    before they were recorded, whose shards are then checked only by reading them).
    """

    file: str
    config_index: int
    trials: list[int]
    outcomes: list[str]
    reasons: list[str]
    size_bytes: int | None = None
    sha256: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The manifest entry (its lists shared, not copied: the manifest is dumped at once)."""
        return {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}


def shard_file(config_index: int, first_trial: int) -> str:
    """The relative path of the shard of `config_index` that starts at trial `first_trial`."""
    return f"{SHARDS_DIR}/c{config_index:04d}/t{first_trial:06d}.h5"


def sha256_bytes(data: bytes) -> str:
    """The hex SHA-256 of `data`."""
    return hashlib.sha256(data).hexdigest()


def sha256_file(path: Path) -> str:
    """The hex SHA-256 of a file, read in blocks."""
    with open(path, "rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()


SEAL_KEY = "sha256_of_content"


def _content_digest(data: dict[str, Any]) -> str:
    body = {key: value for key, value in data.items() if key != SEAL_KEY}
    return sha256_bytes(json.dumps(body, sort_keys=True, separators=(",", ":")).encode())


def sealed(data: dict[str, Any]) -> dict[str, Any]:
    """`data` with the SHA-256 of its own content added, so that an edit or bit flip shows."""
    return {**data, SEAL_KEY: _content_digest(data)}


def unsealed(data: Any) -> dict[str, Any] | None:
    """A sealed JSON document without its seal, or None if it is not one or was altered.

    A document written before seals were added (no seal key) is taken as it is.
    """
    if not isinstance(data, dict):
        return None
    seal = data.get(SEAL_KEY)
    if seal is not None and seal != _content_digest(data):
        return None
    return {key: value for key, value in data.items() if key != SEAL_KEY}


def load_manifest(run_dir: Path) -> tuple[list[ShardRecord], dict[str, Any] | None]:
    """The manifest's shard records and tables mark; a damaged manifest gives none, warned.

    Nothing is lost with a damaged manifest: `reconcile` rebuilds the list from the shard files.
    """
    path = run_dir / MANIFEST_FILE
    if not path.exists():
        return [], None
    try:
        data = unsealed(json.loads(path.read_bytes()))
        if data is None:
            raise ValueError("its content differs from its checksum")
        records = [ShardRecord(**entry) for entry in data.get("shards", [])]
        tables = data.get("tables")
        if tables is not None and not isinstance(tables, dict):
            raise TypeError("tables is not a mapping")
    except (ValueError, TypeError, AttributeError) as error:
        warnings.warn(
            f"{path} is damaged ({error}); the shard list is rebuilt from the shard files",
            stacklevel=3,
        )
        return [], None
    return records, tables


def record_from_file(run_dir: Path, relative: str) -> ShardRecord:
    """A shard's record read from the file itself (its index, size and checksum)."""
    path = run_dir / relative
    _, index = read_index(path)
    return ShardRecord(
        file=relative,
        config_index=int(relative.split("/")[1][1:]),
        trials=[int(item["attrs"]["trial_index"]) for item in index],
        outcomes=[item["outcome"] for item in index],
        reasons=[item["reason"] for item in index],
        size_bytes=path.stat().st_size,
        sha256=sha256_file(path),
    )


def shard_problem(run_dir: Path, record: ShardRecord, *, checksum: bool) -> str | None:
    """What is wrong with a listed shard's file (None if nothing): its size, then checksum."""
    path = run_dir / record.file
    try:
        size = path.stat().st_size
    except OSError:
        return "missing"
    if record.size_bytes is not None and size != record.size_bytes:
        return f"{size} bytes where {record.size_bytes} were stored"
    if checksum and record.sha256 is not None and sha256_file(path) != record.sha256:
        return "its checksum differs from the one stored"
    return None


def damaged(run_dir: Path, record: ShardRecord, problem: str) -> RunDirectoryDamaged:
    """The one-line error for a damaged shard, with the command that repairs it."""
    return RunDirectoryDamaged(
        f"{run_dir}: shard {record.file} is damaged ({problem}); {repair_hint(run_dir)}"
    )


def set_aside(path: Path) -> Path:
    """Rename a damaged file to ``*.corrupt`` (numbered if that exists), keeping its bytes."""
    target = path.with_name(path.name + CORRUPT_SUFFIX)
    n = 1
    while target.exists():
        target = path.with_name(f"{path.name}{CORRUPT_SUFFIX}{n}")
        n += 1
    path.rename(target)
    return target


def reconcile(
    run_dir: Path, records: list[ShardRecord], *, repair: bool
) -> tuple[list[ShardRecord], bool]:
    """Bring the manifest's shard list in line with the shard files present.

    A shard renamed into place after the last manifest write (the process was killed) is added;
    an entry whose file is gone is dropped with a warning (its trials will run again). Read-only
    (`repair` false), a listed shard whose size differs from the stored is an error naming it
    (`RunDirectoryDamaged`); with `repair`, its checksum is verified too, and a damaged or
    unreadable shard is set aside as ``*.corrupt`` with one warning, so that its trials run
    again. Returns the records and whether they changed.
    """
    shards_dir = run_dir / SHARDS_DIR
    present = (
        sorted(p.relative_to(run_dir).as_posix() for p in shards_dir.glob("c*/t*.h5"))
        if shards_dir.exists()
        else []
    )
    present_set = set(present)
    kept = []
    changed = False
    for record in records:
        if record.file not in present_set:
            warnings.warn(
                f"{run_dir}: {record.file} is listed but missing; its trials will run again",
                stacklevel=3,
            )
            changed = True
            continue
        problem = shard_problem(run_dir, record, checksum=repair)
        if problem is None:
            kept.append(record)
            continue
        if not repair:
            raise damaged(run_dir, record, problem)
        aside = set_aside(run_dir / record.file)
        warnings.warn(
            f"{run_dir}: shard {record.file} is damaged ({problem}); set aside as {aside.name}, "
            "its trials will run again",
            stacklevel=3,
        )
        present_set.discard(record.file)
        changed = True
    listed = {record.file for record in kept}
    seen = {(r.config_index, t) for r in kept for t in r.trials}
    for relative in present:
        if relative in listed or relative not in present_set:
            continue
        try:
            record = record_from_file(run_dir, relative)
        except Exception as error:  # a damaged file must not stop the run: its trials run again
            note = f"{run_dir}: shard {relative} is unreadable ({type(error).__name__})"
            if repair:
                aside = set_aside(run_dir / relative)
                warnings.warn(
                    f"{note}; set aside as {aside.name}, its trials will run again", stacklevel=3
                )
            else:
                warnings.warn(f"{note}; its trials count as missing", stacklevel=3)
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


def count_csv_rows(path: Path) -> int:
    """Data rows of a CSV file (quoted newlines inside a field do not count)."""
    with open(path, newline="", encoding="utf-8") as handle:
        return max(sum(1 for _ in csv.reader(handle)) - 1, 0)


def tables_mark(
    run_dir: Path, n_stored: int, written: str, metrics_version: int | None
) -> dict[str, Any]:
    """The manifest's record of the tables just written.

    It holds the trials covered, the version of the metric definitions that computed them, and
    each file's rows and checksum.
    """
    files = {}
    for name in TABLE_FILES:
        path = run_dir / name
        files[name] = {
            "rows": count_csv_rows(path),
            "size_bytes": path.stat().st_size,
            "sha256": sha256_file(path),
        }
    return {
        "n_stored": n_stored,
        "written": written,
        "metrics_version": metrics_version,
        "files": files,
    }


def tables_problem(
    run_dir: Path, mark: dict[str, Any] | None, n_stored: int, metrics_version: int | None = None
) -> str | None:
    """Why the tables on disk cannot be used as the run's tables (None if they can).

    `metrics_version` is the version of the metric definitions at hand (None: not checked, for
    a reader without the metrics); tables computed by another version are out of date.
    """
    if mark is None or mark.get("n_stored") != n_stored:
        return "they do not describe the trials stored now"
    if metrics_version is not None and mark.get("metrics_version") != metrics_version:
        written_by = mark.get("metrics_version") or 1  # marks before versioning were version 1
        return (
            f"they were computed by version {written_by} of the metric definitions; "
            f"this undulate computes version {metrics_version}"
        )
    files = mark.get("files")
    for name in TABLE_FILES:
        path = run_dir / name
        if not path.exists():
            return f"{name} is missing"
        if not isinstance(files, dict):
            continue  # tables marked before their checksums were recorded
        stored = files.get(name) or {}
        if stored.get("size_bytes") not in (None, path.stat().st_size):
            return f"{name} is damaged (its size differs from the one written)"
        if stored.get("sha256") not in (None, sha256_file(path)):
            return f"{name} is damaged (its checksum differs from the one written)"
    return None
