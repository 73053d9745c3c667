"""One experiment stored as several runs: a sweep split by point, read back as one run.

A long sweep is often run a point or a few points at a time, one `undulate run ... --out
runs/golden/h0.5` each, so that every part resumes on its own, on several machines or over
several days. `combine_runs` reads such parts as the one sweep they make:

    golden = combine_runs(sorted(Path("runs/golden").glob("h*")))
    golden.per_config                 # one row per sweep point, from every part
    render_figures(golden, "figures") # the figures of the whole sweep

The parts must be the same experiment: one backend, and scenarios that differ only in their
name, description, sweep values, trial count and seed, and execution settings. Each sweep point
must come from one part, so that a point's trials share one seed sequence; a point run twice is
refused, not merged. Each part keeps its own tables (computed by `undulate.metrics` when the
part was written or loaded); the combination re-indexes them and reads trajectories from the
part that holds them.
"""

from __future__ import annotations

import functools
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from undulate.compare import IGNORED_SECTIONS, scenario_differences
from undulate.results import RunResults, load_run
from undulate.scenario import Configuration, Scenario, configurations, validate_scenario
from undulate.trajectory import Trajectory

if TYPE_CHECKING:
    import pandas as pd


def _sort_key(config: Configuration) -> tuple[Any, ...]:
    return tuple(config.values.values())


def _point_key(config: Configuration) -> tuple[str, ...]:
    """A sweep point's values, comparable across runs whatever their types."""
    return tuple(repr(v) for v in config.values.values())


class CombinedRuns:
    """Runs that split one sweep, read as one run (what `undulate.viz` and `compare` read).

    Attributes:
        parts: the runs, in the order given.
        run_dir: the parts' common parent folder (where the figures go by default).
        scenario: the first part's scenario with the sweep of every part (zip mode, one value
            per configuration) and the largest trial count.
        configurations: one per sweep point, in the order of the swept values (in the parts'
            order where the values do not compare, as "golden" beside numbers).
        backend: the parts' backend.
        info: the backend, the seed (a list if the parts' differ) and the parts' folders.
    """

    def __init__(self, parts: Sequence[RunResults]) -> None:
        if not parts:
            raise ValueError("combine_runs needs at least one run directory")
        self.parts = list(parts)
        first = self.parts[0]
        backends = {part.backend for part in self.parts}
        if len(backends) > 1:
            listing = "; ".join(f"{part.run_dir}: {part.backend}" for part in self.parts)
            raise ValueError(f"the runs were made on different backends: {listing}")
        swept = {tuple(axis.parameter for axis in p.scenario.sweep.axes) for p in self.parts}
        if len(swept) > 1 or not next(iter(swept)):
            listing = "; ".join(
                f"{p.run_dir}: {', '.join(a.parameter for a in p.scenario.sweep.axes) or 'none'}"
                for p in self.parts
            )
            raise ValueError(f"the runs must sweep the same parameters to combine: {listing}")
        # unlike runs compared side by side, parts may not differ in backend options: those
        # change the physics (names, execution, sweep and trials may differ)
        differences = scenario_differences(
            self.parts, ignored=[s for s in IGNORED_SECTIONS if s != "backends"]
        )
        if differences:
            raise ValueError(
                "the runs are not one experiment: their scenarios differ in "
                f"{', '.join(differences)}"
            )
        owner: dict[tuple[str, ...], tuple[RunResults, Configuration]] = {}
        for part in self.parts:
            for config in part.configurations:
                key = _point_key(config)
                if key in owner:
                    raise ValueError(
                        f"sweep point {config.label()} is in both {owner[key][0].run_dir} and "
                        f"{part.run_dir}: each point must come from one run"
                    )
                owner[key] = (part, config)
        found = list(owner.values())
        try:
            found.sort(key=lambda item: _sort_key(item[1]))
        except TypeError:
            pass  # values that do not compare: the parts' order
        parameters = list(found[0][1].values)
        data = first.scenario.resolved_dict()
        data["trials"]["count"] = max(part.scenario.trials.count for part in self.parts)
        data["sweep"] = {
            "mode": "zip",
            "axes": [
                {"parameter": p, "values": [config.values[p] for _, config in found]}
                for p in parameters
            ],
        }
        self.scenario: Scenario = validate_scenario(data, f"the combination of {first.run_dir}")
        self.configurations: list[Configuration] = configurations(self.scenario)
        #: combined configuration index -> (its part, the index in that part)
        self._origin = {
            combined.index: (part, config.index)
            for combined, (part, config) in zip(self.configurations, found, strict=True)
        }
        self.backend = first.backend
        seeds = [part.info.get("seed") for part in self.parts]
        self.info: dict[str, Any] = {
            "backend": self.backend,
            "seed": seeds[0] if len(set(map(repr, seeds))) == 1 else seeds,
            "parts": [str(part.run_dir) for part in self.parts],
        }
        self.run_dir = _common_parent([part.run_dir for part in self.parts])

    def __repr__(self) -> str:
        return (
            f"CombinedRuns({len(self.parts)} runs under {str(self.run_dir)!r}: "
            f"{len(self.configurations)} configurations, backend {self.backend!r})"
        )

    # -- counts ------------------------------------------------------------------------------

    @property
    def n_planned(self) -> int:
        """Trials the parts ask for, together."""
        return sum(part.n_planned for part in self.parts)

    @property
    def n_stored(self) -> int:
        """Trials the parts hold (failed ones included)."""
        return sum(part.n_stored for part in self.parts)

    @property
    def n_missing(self) -> int:
        """Trials not stored yet (each part resumes with `undulate resume PART`)."""
        return self.n_planned - self.n_stored

    @property
    def n_failed(self) -> int:
        """Stored trials whose outcome is FAILED."""
        return sum(part.n_failed for part in self.parts)

    # -- tables ------------------------------------------------------------------------------

    def _reindexed(self, table: pd.DataFrame, part: RunResults) -> pd.DataFrame:
        """The rows of a part's table, with config_index that of the combination."""
        mapping = {
            original: combined
            for combined, (owner, original) in self._origin.items()
            if owner is part
        }
        rows = table[table["config_index"].isin(list(mapping))].copy()
        rows["config_index"] = rows["config_index"].map(mapping).astype(int)
        return rows

    @functools.cached_property
    def _tables(self) -> tuple[pd.DataFrame, pd.DataFrame]:
        import pandas as pd

        per_trial = [self._reindexed(part.per_trial, part) for part in self.parts]
        per_config = [self._reindexed(part.per_config, part) for part in self.parts]
        return (
            pd.concat(per_trial, ignore_index=True)
            .sort_values(["config_index", "trial_index"])
            .reset_index(drop=True),
            pd.concat(per_config, ignore_index=True)
            .sort_values("config_index")
            .reset_index(drop=True),
        )

    @property
    def per_trial(self) -> pd.DataFrame:
        """Every part's per-trial table, one row per stored trial, configurations re-indexed."""
        return self._tables[0]

    @property
    def per_config(self) -> pd.DataFrame:
        """Every part's per-configuration table, one row per sweep point with stored trials."""
        return self._tables[1]

    # -- trajectories ------------------------------------------------------------------------

    def _relabel(self, trajectory: Trajectory, config_index: int) -> Trajectory:
        trajectory.attrs["config_index"] = config_index
        return trajectory

    def trajectory(
        self, config_index: int, trial_index: int, *, derived: bool = False
    ) -> Trajectory:
        """One stored trajectory, read from the part that holds it (`derived`: as RunResults)."""
        if config_index not in self._origin:
            raise KeyError(f"{self.run_dir}: no configuration {config_index} in the combination")
        part, original = self._origin[config_index]
        found = part.trajectory(original, trial_index, derived=derived)
        return self._relabel(found, config_index)

    def trajectories(self, config_index: int) -> Iterator[Trajectory]:
        """The stored trajectories of one configuration, in trial order."""
        part, original = self._origin[config_index]
        return (self._relabel(t, config_index) for t in part.trajectories(original))

    def groups(self) -> Iterator[tuple[Configuration, Iterator[Trajectory]]]:
        """(configuration, its trajectories) per configuration with stored trials."""
        present = set(self.per_trial["config_index"].astype(int)) if self.n_stored else set()
        for config in self.configurations:
            if config.index in present:
                yield config, self.trajectories(config.index)

    @property
    def outcome_counts(self) -> Counter[str]:
        """How many stored trials ended with each outcome, over every part."""
        return sum((part.outcome_counts for part in self.parts), Counter())


def _common_parent(paths: Sequence[Path]) -> Path:
    resolved = [Path(path).resolve() for path in paths]
    common = resolved[0].parent
    while not all(path.is_relative_to(common) for path in resolved):
        common = common.parent
    return common


def combine_runs(run_dirs: Iterable[str | Path | RunResults]) -> CombinedRuns:
    """The runs (directories, or loaded runs) that split one sweep, read as one run."""
    return CombinedRuns([r if isinstance(r, RunResults) else load_run(r) for r in run_dirs])


def join_split_sweeps(runs: Sequence[RunResults]) -> list[RunResults | CombinedRuns]:
    """The runs, with each backend's runs combined where they split one sweep between them.

    What `undulate compare` reads: runs of one backend whose sweep points are disjoint and
    which are one experiment become one `CombinedRuns` (at the place of the first); runs of a
    backend that share a point (two settings of one engine, say) stay apart, one column each.
    """
    groups: dict[str, list[RunResults]] = {}
    for run in runs:
        groups.setdefault(run.backend, []).append(run)
    combined: dict[str, CombinedRuns] = {}
    for backend, group in groups.items():
        points = [{_point_key(c) for c in run.configurations} for run in group]
        if len(group) > 1 and sum(map(len, points)) == len(set().union(*points)):
            try:
                combined[backend] = CombinedRuns(group)
            except ValueError:
                pass  # not one experiment: each run keeps its own column
    joined: list[RunResults | CombinedRuns] = []
    for run in runs:
        if run.backend not in combined:
            joined.append(run)
        elif all(part is not combined[run.backend] for part in joined):
            joined.append(combined[run.backend])
    return joined
