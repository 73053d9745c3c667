"""What made a run: the project's commit, and the version of every distribution that took part.

Recorded in run.json when a run is created and again at each invocation, so that a result can be
traced to the code that computed it: the project's git commit and whether the tree had
uncommitted changes, Python, the core dependencies, and the distributions the caller names (the
backend's engine, the plugins that supplied a kind), found from the modules of the objects used.
"""

from __future__ import annotations

import functools
import platform
import subprocess
from collections.abc import Iterable
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

#: Distributions every run records: the project and the libraries every backend uses.
CORE_DISTRIBUTIONS = (
    "undulate",
    "numpy",
    "scipy",
    "pydantic",
    "h5py",
    "pandas",
    "pyyaml",
    "rich",
)

_GIT_TIMEOUT_S = 5.0


def _version(name: str) -> str | None:
    try:
        return importlib_metadata.version(name)
    except importlib_metadata.PackageNotFoundError:
        return None


def package_versions(extra: Iterable[str] = ()) -> dict[str, str]:
    """Python's version and each installed distribution's, core first, then `extra`."""
    found = {"python": platform.python_version()}
    for name in (*CORE_DISTRIBUTIONS, *extra):
        version = _version(name)
        if version is not None:
            found[name] = version
    return found


@functools.cache
def _module_distributions() -> dict[str, list[str]]:
    return dict(importlib_metadata.packages_distributions())


@functools.cache
def _distribution_providing(top: str) -> str | None:
    """The distribution providing top-level module `top`.

    First the one named like the module, if its top_level.txt lists it: that needs no scan of
    every installed distribution's file list, which costs a run a fifth of a second.
    """
    for candidate in dict.fromkeys((top, top.replace("_", "-"))):
        try:
            found = importlib_metadata.distribution(candidate)
        except importlib_metadata.PackageNotFoundError:
            continue
        if top in (found.read_text("top_level.txt") or "").split():
            return str(found.metadata["Name"])
    names = _module_distributions().get(top)
    return names[0] if names else None


def distribution_of(obj: Any) -> str | None:
    """The installed distribution that provides the module defining `obj` (a class or object)."""
    module = getattr(obj, "__module__", None) or type(obj).__module__
    return _distribution_providing(str(module).split(".")[0])


def distributions_of(objects: Iterable[Any]) -> list[str]:
    """The distinct distributions providing `objects`, in first-seen order."""
    found: dict[str, None] = {}
    for obj in objects:
        name = distribution_of(obj)
        if name is not None:
            found[name] = None
    return list(found)


@functools.cache
def git_state(directory: str | None = None) -> dict[str, Any] | None:
    """The commit of the git tree holding `directory` (default: this package) and if it is dirty.

    None when the code is not in a git tree (an installed wheel) or git is absent.
    """
    where = Path(directory) if directory else Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "-C", str(where), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=_GIT_TIMEOUT_S,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(where), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=_GIT_TIMEOUT_S,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": bool(status.strip())} if commit else None
