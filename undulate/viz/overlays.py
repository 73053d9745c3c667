"""Per-configuration data a backend attaches to its run, for the viewers to draw.

A backend class may define ``configuration_data(config) -> dict`` (plain JSON data); the shard
of each configuration's first trial then carries it in its metadata under
``configuration_data``, and the viewers read it back from the run directory without building
the backend. One entry is understood:

``drag_anisotropy``: ``{"x_m": [...], "xi": [...]}``, the drag anisotropy ξ(x) [-] sampled
at increasing positions x [m] along the channel, fine enough to draw (RFT: its landscape;
paper Eq. 4). The floor of the 3D views is shaded by it and Fig. 4B draws it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: The shard metadata key the data is stored under.
CONFIGURATION_DATA_KEY = "configuration_data"

DragAnisotropy = Callable[[NDArray[np.floating]], NDArray[np.floating]]


def configuration_data(run_dir: str | Path, config_index: int) -> dict[str, Any]:
    """What the backend attached to one configuration (empty if nothing), from its first shard.

    The executors attach it to the shard of the configuration's first trial only (runs of
    earlier versions, to every shard).
    """
    from undulate.store.format import read_index

    folder = Path(run_dir) / "shards" / f"c{config_index:04d}"
    for path in sorted(folder.glob("t*.h5")):
        metadata, _ = read_index(path)
        found = metadata.get(CONFIGURATION_DATA_KEY)
        return dict(found) if isinstance(found, dict) else {}
    return {}


def sampled_drag_anisotropy(data: dict[str, Any]) -> DragAnisotropy | None:
    """ξ(x) from attached samples (linear between them, held beyond the ends), or None."""
    entry = data.get("drag_anisotropy")
    if not isinstance(entry, dict):
        return None
    x_m = np.asarray(entry.get("x_m", []), dtype=float)
    xi = np.asarray(entry.get("xi", []), dtype=float)
    if x_m.ndim != 1 or x_m.shape != xi.shape or x_m.size < 2 or np.any(np.diff(x_m) <= 0):
        return None

    def evaluate(x: NDArray[np.floating]) -> NDArray[np.floating]:
        return np.interp(np.asarray(x, dtype=float), x_m, xi)

    return evaluate
