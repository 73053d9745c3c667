"""Writes that a crash cannot tear: a temporary name, fsync, then rename over the final name.

A reader (or a resumed run) therefore sees either the complete old file, the complete new
file, or no file, whatever moment the writer was killed at (SIGKILL and power loss included,
on a file system that honours fsync). Temporary files start with a dot and end in ``.tmp``;
`remove_temporaries` deletes those a killed writer left behind.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

TEMP_SUFFIX = ".tmp"


def _temporary_name(path: Path) -> Path:
    return path.with_name(f".{path.name}.{os.getpid()}{TEMP_SUFFIX}")


def fsync_directory(directory: Path) -> None:
    """Make a rename inside `directory` durable (POSIX: the directory entry is data too)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # some platforms cannot open a directory; the rename is still atomic there
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write `data` to `path` so that `path` is never seen half-written."""
    path = Path(path)
    temporary = _temporary_name(path)
    try:
        with open(temporary, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    fsync_directory(path.parent)
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    """`write_bytes_atomic` for UTF-8 text."""
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_json_atomic(path: str | Path, data: Any) -> Path:
    """`write_bytes_atomic` for a JSON document (indented, keys in insertion order)."""
    return write_text_atomic(path, json.dumps(data, indent=1) + "\n")


def remove_temporaries(directory: Path) -> list[Path]:
    """Delete the temporary files a killed writer left in `directory` (not recursive)."""
    removed = []
    for path in directory.glob(f".*{TEMP_SUFFIX}"):
        path.unlink(missing_ok=True)
        removed.append(path)
    return removed
