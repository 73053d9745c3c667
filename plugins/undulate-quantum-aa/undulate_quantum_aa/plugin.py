"""The metric plugin: the robot's inverse participation ratio, beside the quantum wave's.

The paper compares the robot's localization with the quantum Aubry-André transition (its
Discussion). The quantity that localizes in the quantum model is the eigenstate's weight over
lattice sites, measured by the inverse participation ratio. The same number for the robot is the
IPR of its *occupation*: the fraction p_c of the trial's time its center of mass spends in each
cell c of the base lattice (cells of a = lambda/2, the paper's base spacing), IPR = sum_c p_c^2.
A robot that moves ballistically through n cells spreads over them (IPR = 1/n), one trapped in a
cell stays there (IPR -> 1), just as an extended eigenstate has IPR ~ 1/L and a localized one
O(1). `figure` draws the two transitions side by side.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from undulate.plugin import Trajectory
from undulate_quantum_aa.model import GOLDEN_BETA, reference_curve

#: Per-trial columns this plugin adds (each prefixed ``quantum_aa__`` by the metrics tables).
COLUMNS = ("occupation_ipr", "cells_visited")


def _dwell_s(t: np.ndarray) -> np.ndarray:
    """Each sample stands for the time until the next one (the last for the mean interval)."""
    steps = np.diff(t)
    dwell_s = np.empty(t.size)
    dwell_s[:-1] = steps
    dwell_s[-1] = (t[-1] + steps.mean()) - t[-1]
    return dwell_s


class QuantumAAReference:
    """Metric plugin ``quantum_aa``: the occupation IPR per trial, and the quantum reference."""

    description: ClassVar[str] = (
        "robot's occupation IPR over base-lattice cells, beside the quantum AA eigenstate IPR"
    )
    #: Cell length in body wavelengths: the paper's base spacing a = lambda/2.
    cell_wavelengths: ClassVar[float] = 0.5

    def __call__(self, trajectory: Trajectory) -> dict[str, float | int]:
        """``occupation_ipr`` = sum_c p_c^2 and ``cells_visited`` for one trial."""
        from undulate.plugin import MetricUndefined  # lazily: the metrics bring pandas

        trajectory.require("com_m")
        assert trajectory.com_m is not None
        x = np.asarray(trajectory.com_m[:, 0], dtype=float)
        t = trajectory.time_s
        finite = np.isfinite(x)
        if finite.sum() < 2:
            raise MetricUndefined("fewer than two finite center-of-mass samples")
        dwell_s = _dwell_s(t)
        if not finite.all():
            x, dwell_s = x[finite], dwell_s[finite]
        cell = self._cells(x, trajectory.wavelength_m)
        offset = cell - cell.min()  # cells counted from the lowest visited; no sort needed
        visited = np.bincount(offset) > 0
        p = np.bincount(offset, weights=dwell_s)[visited] / dwell_s.sum()
        return {"occupation_ipr": float(np.sum(p**2)), "cells_visited": int(p.size)}

    def batch(self, trajectories: Sequence[Trajectory]) -> list[dict[str, float | int] | None]:
        """The call's columns of records on one time base with finite centers, all at once.

        The cells of every record are counted in one `np.bincount` (each record's cells offset
        past the previous record's), which adds each cell's dwell times in the call's order, so
        the values are the call's to the bit. Any other batch is left to the call (None).
        """
        first = trajectories[0] if trajectories else None
        if first is None or any(
            t.com_m is None
            or t.wavelength_m != first.wavelength_m
            or not np.array_equal(t.time_s, first.time_s)
            for t in trajectories
        ):
            return [None] * len(trajectories)
        x = np.stack([np.asarray(t.com_m[:, 0], dtype=float) for t in trajectories])  # type: ignore[index]
        t = first.time_s
        if t.size < 2 or not np.isfinite(x).all():
            return [None] * len(trajectories)
        dwell_s = _dwell_s(t)
        cell = self._cells(x, first.wavelength_m)
        offset = cell - cell.min(axis=1, keepdims=True)
        width = int(offset.max()) + 1
        flat = (offset + width * np.arange(len(trajectories))[:, None]).ravel()
        size = width * len(trajectories)
        visits = np.bincount(flat, minlength=size).reshape(-1, width)
        dwell = np.bincount(flat, weights=np.tile(dwell_s, len(trajectories)), minlength=size)
        total_s = dwell_s.sum()
        found: list[dict[str, float | int] | None] = []
        for visited, times in zip(visits > 0, dwell.reshape(-1, width), strict=True):
            p = times[visited] / total_s
            found.append({"occupation_ipr": float(np.sum(p**2)), "cells_visited": int(p.size)})
        return found

    def _cells(self, x_m: np.ndarray, wavelength_m: float) -> np.ndarray:
        """The base-lattice cell of each position."""
        return np.floor(x_m / (self.cell_wavelengths * wavelength_m)).astype(int)

    @staticmethod
    def reference(
        v_over_j: Sequence[float] | None = None, n_sites: int = 610, beta: float = GOLDEN_BETA
    ) -> dict[str, np.ndarray]:
        """The quantum mean IPR against V/J (see `undulate_quantum_aa.model.reference_curve`)."""
        values = np.linspace(0.0, 4.0, 33) if v_over_j is None else np.asarray(v_over_j)
        return reference_curve(values, n_sites=n_sites, beta=beta)

    def figure(
        self,
        per_config: Any,
        parameter: str,
        out_dir: str | Path,
        *,
        n_sites: int = 610,
        v_over_j: Sequence[float] | None = None,
        label: str | None = None,
    ) -> list[Path]:
        """PNG and SVG of the quantum IPR against V/J beside the robot's against `parameter`.

        `per_config` is a run's per-configuration table (pandas); it needs the column
        `parameter` and ``quantum_aa__occupation_ipr_mean`` (and ``_std`` for the band);
        `v_over_j` is the reference's grid (default 0 to 4 in steps of 1/8).
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        column = "quantum_aa__occupation_ipr"
        if f"{column}_mean" not in per_config.columns or parameter not in per_config.columns:
            raise KeyError(f"the table needs the columns {parameter!r} and {column}_mean")
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        fig, (wave, robot) = plt.subplots(1, 2, figsize=(7.0, 2.8), constrained_layout=True)
        for beta, style, name in ((GOLDEN_BETA, "-", "β = (√5−1)/2"), (0.5, "--", "β = 1/2")):
            curve = self.reference(v_over_j, n_sites=n_sites, beta=beta)
            wave.semilogy(curve["v_over_j"], curve["mean_ipr"], style, color="k", label=name)
        wave.axhline(1.5 / (n_sites + 1), color="0.6", lw=0.8, label="extended, 3/(2(L+1))")
        wave.axvline(2.0, color="tab:red", lw=0.8, ls=":", label="V/J = 2")
        wave.set(xlabel="V / J", ylabel="mean eigenstate IPR", title=f"quantum AA, L = {n_sites}")
        wave.legend(fontsize=7)
        table = per_config.sort_values(parameter)
        x = table[parameter].to_numpy(dtype=float)
        mean = table[f"{column}_mean"].to_numpy(dtype=float)
        robot.plot(x, mean, "o-", color="tab:blue", label=label or "robot")
        if f"{column}_std" in table.columns:
            std = table[f"{column}_std"].to_numpy(dtype=float)
            robot.fill_between(x, mean - std, mean + std, color="tab:blue", alpha=0.2)
        robot.set(xlabel=parameter.split(".")[-1], ylabel="occupation IPR", ylim=(0, 1.05))
        robot.set_title("robot: time per base-lattice cell")
        robot.legend(fontsize=7)
        paths = [out / "quantum_aa_ipr.png", out / "quantum_aa_ipr.svg"]
        for path in paths:
            fig.savefig(path, dpi=150)
        plt.close(fig)
        return paths


#: The object the ``undulate.metrics`` entry point ``quantum_aa`` names.
quantum_aa = QuantumAAReference()
