"""A run's results: its tables, and lazy access to every stored trajectory.

This layer sits above both the store and the metrics: it reads what the store holds and computes
the tables with `undulate.metrics` when the stored ones cannot be used.

`load_run` (re-exported as `undulate.load`) reads only run.json, the resolved scenario and the
manifest; trajectories are read from their shard file when asked for (after checking its
checksum), and the tables when first used. Tables whose checksum differs from the one recorded
when they were written are rebuilt from the shards, with a warning.
"""

from __future__ import annotations

import functools
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

from undulate.scenario import Configuration, Scenario, TrialSpec, configurations
from undulate.store.manifest import TABLE_FILES, ShardRecord, tables_problem
from undulate.store.run_store import iter_config_trajectories, read_run, read_shard
from undulate.store.tables import read_tables
from undulate.trajectory import Outcome, Trajectory

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr


def metrics_module() -> ModuleType | None:
    """`undulate.metrics`, imported when first needed (it brings pandas and scipy).

    Tests replace this function to give None, which stands for "no metrics": the tables then
    hold outcomes only.
    """
    import undulate.metrics

    return undulate.metrics


def outcome_rows(
    configurations_: Sequence[Configuration], records: Iterable[ShardRecord], run_seed: int
) -> list[dict[str, Any]]:
    """One row per stored trial from the manifest alone: indices, seed, sweep values, outcome."""
    by_index = {c.index: c for c in configurations_}
    rows = []
    for record in records:
        config = by_index.get(record.config_index)
        for trial, outcome, reason in zip(
            record.trials, record.outcomes, record.reasons, strict=True
        ):
            row: dict[str, Any] = {
                "config_index": record.config_index,
                "trial_index": trial,
                "seed": TrialSpec(record.config_index, trial, run_seed).seed,
            }
            row.update(config.values if config is not None else {})
            row.update({"outcome": outcome, "reason": reason, "shard": record.file})
            rows.append(row)
    rows.sort(key=lambda r: (r["config_index"], r["trial_index"]))
    return rows


def outcome_count_row(config: Configuration, outcomes: Mapping[str, int]) -> dict[str, Any]:
    """A per-configuration row of outcome counts (the summary when metrics are absent)."""
    row: dict[str, Any] = {
        "config_index": config.index,
        **config.values,
        "n_trials": int(sum(outcomes.values())),
    }
    for outcome in Outcome:
        row[f"n_{outcome.value}"] = int(outcomes.get(outcome.value, 0))
    return row


class RunResults:
    """What a run directory holds.

    Attributes:
        run_dir: the run directory.
        scenario: the resolved scenario (trials.count: the trials per configuration planned).
        configurations: one per sweep point, in index order.
        backend: the backend's registry name.
        info: run.json (seed, versions, command lines, shard size).
    """

    def __init__(
        self,
        run_dir: Path,
        info: dict[str, Any],
        scenario: Scenario,
        records: list[ShardRecord],
        tables: dict[str, Any] | None,
    ) -> None:
        self.run_dir = run_dir
        self.info = info
        self.scenario = scenario
        self.configurations: list[Configuration] = configurations(scenario)
        self.backend = str(info["backend"])
        self._records = records
        self._tables_mark = tables
        self._where = {(r.config_index, t): r for r in records for t in r.trials}

    def __repr__(self) -> str:
        return (
            f"RunResults({str(self.run_dir)!r}: {self.n_stored} of {self.n_planned} trials, "
            f"{self.n_failed} failed, backend {self.backend!r})"
        )

    # -- counts ------------------------------------------------------------------------------

    @property
    def n_planned(self) -> int:
        """Trials the run asks for: configurations x trials per configuration."""
        return len(self.configurations) * self.scenario.trials.count

    @property
    def n_stored(self) -> int:
        """Trials stored (failed ones included)."""
        return len(self._where)

    @property
    def n_missing(self) -> int:
        """Trials not stored yet (`undulate resume` runs them)."""
        return self.n_planned - self.n_stored

    @property
    def outcome_counts(self) -> Counter[str]:
        """How many stored trials ended with each outcome."""
        return Counter(o for r in self._records for o in r.outcomes)

    @property
    def n_failed(self) -> int:
        """Stored trials whose outcome is FAILED."""
        return self.outcome_counts.get(Outcome.FAILED.value, 0)

    @functools.cached_property
    def outcomes(self) -> pd.DataFrame:
        """One row per stored trial, from the manifest alone (no trajectory is read).

        Columns: config_index, trial_index, seed, the sweep values, outcome, reason, shard.
        """
        import pandas as pd

        return pd.DataFrame(
            outcome_rows(self.configurations, self._records, int(self.info["seed"]))
        )

    # -- tables ------------------------------------------------------------------------------

    @property
    def per_trial(self) -> pd.DataFrame:
        """The per-trial metrics table (`undulate.metrics`), one row per stored trial."""
        return self._tables[0]

    @property
    def per_config(self) -> pd.DataFrame:
        """The per-configuration metrics table, one row per configuration with stored trials."""
        return self._tables[1]

    @functools.cached_property
    def _tables(self) -> tuple[pd.DataFrame, pd.DataFrame]:
        import pandas as pd

        metrics = metrics_module()
        version = None if metrics is None else metrics.TABLES_VERSION
        problem = tables_problem(self.run_dir, self._tables_mark, self.n_stored, version)
        if problem is None:
            if metrics is not None:
                per_trial, per_config = read_tables(self.run_dir)
                return per_trial, per_config
            paths = [self.run_dir / name for name in TABLE_FILES]
            return pd.read_csv(paths[0]), pd.read_csv(paths[1])
        if "damaged" in problem or "version" in problem:
            warnings.warn(
                f"{self.run_dir}: {problem}; the tables are rebuilt from the shards "
                f"(`undulate resume {self.run_dir}` writes them again)",
                stacklevel=3,
            )
        if metrics is not None:
            per_trial, per_config = metrics.build_tables(self.groups())
            return per_trial, per_config
        warnings.warn(
            "undulate.metrics is not available: the tables hold outcomes only", stacklevel=3
        )
        counts: dict[int, Counter[str]] = {}
        for record in self._records:
            counts.setdefault(record.config_index, Counter()).update(record.outcomes)
        rows = [
            outcome_count_row(c, counts[c.index]) for c in self.configurations if c.index in counts
        ]
        return self.outcomes, pd.DataFrame(rows)

    # -- trajectories ------------------------------------------------------------------------

    def to_xarray(self) -> xr.Dataset:
        """Every stored trajectory as one Dataset: configuration × trial × time (`undulate.export`).

        NaN-padded where a trial ended early, units in each variable's attrs, the swept
        parameters as coordinates; needs the ``export`` extra.
        """
        from undulate.export import to_xarray

        return to_xarray(self)

    def trajectory(
        self, config_index: int, trial_index: int, *, derived: bool = False
    ) -> Trajectory:
        """One stored trajectory, read from its shard file.

        `derived`: also the channels the run's backend rebuilds from the record
        (`Backend.derived_channels`: RFT's prescribed body points), named in
        ``attrs["derived_channels"]``; for the viewers, never for the metrics, which see what
        was recorded.
        """
        record = self._where.get((config_index, trial_index))
        if record is None:
            raise KeyError(
                f"{self.run_dir}: no stored trial {trial_index} of configuration {config_index}"
            )
        trajectory = read_shard(self.run_dir, record, [trial_index])[0]
        return self._with_derived(config_index, trajectory) if derived else trajectory

    def _with_derived(self, config_index: int, trajectory: Trajectory) -> Trajectory:
        import dataclasses

        from undulate import registry

        try:
            backend = registry.get("backends", self.backend)
        except registry.UnknownPluginError:  # a run of a backend not installed here
            return trajectory
        config = self.configurations[config_index]
        try:
            extra = backend.for_configuration(config).derived_channels(config, trajectory)
        except Exception as error:  # drawing aids only: the record stands without them
            warnings.warn(
                f"{self.backend} cannot rebuild the channels this record lacks: {error}",
                stacklevel=3,
            )
            return trajectory
        if not extra:
            return trajectory
        attrs = {**trajectory.attrs, "derived_channels": sorted(extra)}
        return dataclasses.replace(trajectory, attrs=attrs, **extra)

    def trajectories(self, config_index: int) -> Iterator[Trajectory]:
        """The stored trajectories of one configuration, in trial order, one shard at a time."""
        return iter_config_trajectories(self.run_dir, self._records, config_index)

    def groups(self) -> Iterator[tuple[Configuration, Iterator[Trajectory]]]:
        """(configuration, its trajectories) per configuration with stored trials.

        This is the input of `undulate.metrics.build_tables`.
        """
        present = {r.config_index for r in self._records}
        for config in self.configurations:
            if config.index in present:
                yield config, self.trajectories(config.index)


def load_run(run_dir: str | Path) -> RunResults:
    """The results of a run directory (a finished, interrupted or running one)."""
    run_dir = Path(run_dir)
    info, scenario, records, tables = read_run(run_dir)
    return RunResults(run_dir, info, scenario, records, tables)


def run_info(run_dir: str | Path) -> dict[str, Any]:
    """What a run directory holds, from its record and manifest alone (no trajectory is read).

    The keys: run_dir, scenario, backend, seed, created, git, configurations, sweep, planned,
    stored, failed, missing, outcomes, shards, shard_bytes, tables (``"current"``, or why they
    are not), distributions and their versions.
    """
    run_dir = Path(run_dir)
    info, scenario, records, tables = read_run(run_dir)
    configs = configurations(scenario)
    stored = {(r.config_index, t) for r in records for t in r.trials}
    planned = len(configs) * scenario.trials.count
    outcomes = Counter(o for r in records for o in r.outcomes)
    problem = tables_problem(run_dir, tables, len(stored))
    versions = info.get("versions", {})
    return {
        "run_dir": str(run_dir),
        "scenario": scenario.name,
        "backend": info["backend"],
        "seed": info["seed"],
        "created": info.get("created"),
        "git": info.get("git"),
        "configurations": len(configs),
        "sweep": [axis.parameter for axis in scenario.sweep.axes],
        "trials_per_configuration": scenario.trials.count,
        "planned": planned,
        "stored": len(stored),
        "failed": outcomes.get(Outcome.FAILED.value, 0),
        "missing": planned - len(stored),
        "outcomes": dict(sorted(outcomes.items())),
        "shards": len(records),
        "shard_bytes": sum(r.size_bytes or 0 for r in records),
        "tables": "current" if problem is None else problem,
        "distributions": {
            name: versions.get(name, "?") for name in ("undulate", *info.get("distributions", []))
        },
    }


def format_run_info(facts: Mapping[str, Any]) -> list[str]:
    """`run_info` as the short lines `undulate info` prints."""
    git = facts["git"]
    commit = f"{git['commit'][:12]}{' (dirty)' if git['dirty'] else ''}" if git else "not recorded"
    sweep = ", ".join(facts["sweep"]) or "none"
    outcomes = ", ".join(f"{n} {o}" for o, n in facts["outcomes"].items()) or "none"
    versions = ", ".join(f"{name} {v}" for name, v in facts["distributions"].items())
    return [
        f"run directory: {facts['run_dir']}",
        f"scenario: {facts['scenario']}   backend: {facts['backend']}   seed: {facts['seed']}",
        f"created: {facts['created']}   commit: {commit}",
        f"configurations: {facts['configurations']} (sweep: {sweep}), "
        f"{facts['trials_per_configuration']} trials each",
        f"trials: {facts['stored']} of {facts['planned']} stored, {facts['missing']} missing, "
        f"{facts['failed']} failed ({outcomes})",
        f"shards: {facts['shards']}, {facts['shard_bytes'] / 1e6:.3g} MB",
        f"tables: {facts['tables']}",
        f"versions: {versions}",
    ]
