"""The paper's figures at the paper's scale, for RFT, MuJoCo and Drake (docs/reproduction.md).

    python benchmarks/reproduction.py                       # everything, the paper's scale
    python benchmarks/reproduction.py --only rft            # one backend
    python benchmarks/reproduction.py --only mujoco --mujoco-trials 100
    python benchmarks/reproduction.py --report-only         # redraw from the finished runs

Each backend x scenario is one `undulate run SCENARIO --backend B --trials N --workers W --out
runs/reproduction/<name>` (the sweep points are overrides on the command line); the multibody
golden sweeps, at up to hours per point, are split: one run per point into
runs/reproduction/<name>/h<h/d>, read back as one sweep with `undulate.combine_runs`, so that
the sweep can be run a point at a time. A killed script
resumes through the run store when it is started again: a run whose trials and tables are all
stored is skipped, an unfinished one runs only its missing trials, and a larger trial count
extends a finished one. After each run the script draws its figures with `undulate.viz`
(`render_figures`, `fig5_family`) into docs/images/reproduction/<name>/, and at the end prints
and writes the tables (markdown, docs/images/reproduction/tables.md): each run's command and wall
time, then its per-configuration numbers with n and standard errors; a run not stored here keeps
its rows from the tables.md written before. Every number comes from the run's own per_config
table (`undulate.metrics`); nothing is computed here.

Points: h/d (boulders) or Gamma/Delta (RFT) from 0 to 1 in steps of 0.1, with steps of 0.05
around each backend's transition; RFT adds 1.25 and 1.5, past its trapping onset at about 0.9,
so that Fig. 6C's fall back after trapping is in the plot.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import subprocess
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
DEFAULT_RUNS = ROOT / "runs" / "reproduction"
DEFAULT_IMAGES = ROOT / "docs" / "images" / "reproduction"
BACKENDS = ("rft", "mujoco", "drake")
#: The issue's scale: trials per point for each backend.
DEFAULT_TRIALS = {"rft": 1000, "mujoco": 1000, "drake": 100}

#: Gamma/Delta for RFT: 0.1 steps, 0.05 over the trapping onset (about 0.9 golden, 0.8 for
#: beta = 2/3), and two points past it.
RFT_POINTS = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.25, 1.5)
#: h/d for the boulders: 0.1 steps, 0.05 over the transition (P(termination) crosses 1/2 at
#: about 0.45 in MuJoCo and 0.6 in Drake, docs/validation.md).
BOULDER_POINTS = (0.0, 0.1, 0.2, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8, 0.9, 1.0)
#: The typical trials drawn in the curve figures: the paper's Fig. 2A/3A (h/d = 0, 0.5, 0.65, 1)
#: and Fig. 4C/6A (Gamma/Delta = 0, 0.5, 1).
BOULDER_CURVES = (0.0, 0.5, 0.65, 1.0)
RFT_CURVES = (0.0, 0.5, 1.0)
#: The multibody backends' default straight-start ramp [gait cycles] (undulate/sim/start.py).
START_RAMP_CYCLES = 1.0
#: Fig. 5's three commensurabilities.
BETAS = 'golden, "1/2", "2/3"'
#: The seed of the published multibody golden runs (trials.seed; the scenarios' own is 1).
MULTIBODY_SEED = 3
#: The step of the published Drake runs, the backend's default when they were made
#: (docs/physics/drake.md, section 12.3): stated, so that they resume and extend as they were.
DRAKE_STEP = "backends.drake.time_step_s=0.002"


@dataclasses.dataclass(frozen=True)
class PlannedRun:
    """One `undulate run`: a scenario on a backend, its sweep points, and what it draws."""

    name: str
    backend: str
    scenario: str
    sweep_axis: int  # the index of the perturbation axis in the scenario's sweep.axes
    points: tuple[float, ...]
    curves: tuple[float, ...]
    paper: str  # the paper figures it makes
    family: bool = False  # a beta x perturbation grid (beta is axis 0): drawn as Fig. 5
    termination_from: str | None = None  # Fig. 6D: P(termination) from this run of the plan
    #: one run directory per point (runs/reproduction/<name>/h<point>), read back with
    #: `undulate.combine_runs`: each part resumes on its own, so a slow engine's sweep can be
    #: run a point at a time over several sessions or machines
    split: bool = False
    seed: int | None = None  # trials.seed, where it is not the scenario's

    def overrides(self, point: float | str | None = None) -> list[str]:
        values = ", ".join(f"{v:g}" for v in self.points) if point is None else _shown(point)
        overrides = [f"sweep.axes.{self.sweep_axis}.values=[{values}]"]
        if self.family:
            # beta spelled alike in every row: a column mixing "golden" and numbers cannot be
            # written to Parquet.
            overrides.insert(0, f"sweep.axes.0.values=[{BETAS}]")
        if self.backend != "rft":
            # The straight start's ramp, stated: the metrics measure from its end only when the
            # scenario names it (a default-only section gives a transient of 0 s).
            overrides.append(f"backends.{self.backend}.start_ramp_cycles={START_RAMP_CYCLES:g}")
        if self.backend == "drake":
            overrides.append(DRAKE_STEP)
        if self.seed is not None:
            overrides.append(f"trials.seed={self.seed}")
        return overrides

    def part_dirs(self, runs_dir: Path) -> list[Path]:
        """The run directories that hold this run: one, or one per point if split."""
        if not self.split:
            return [runs_dir / self.name]
        return [runs_dir / self.name / f"h{_shown(point)}" for point in self.points]

    def command(
        self, trials: int, workers: int, runs_dir: Path, point: float | str | None = None
    ) -> list[str]:
        """The `undulate run` of the whole run, or of one point's part (`point`) if split."""
        if runs_dir.is_absolute() and runs_dir.is_relative_to(ROOT):
            runs_dir = runs_dir.relative_to(ROOT)  # the command runs from the repository root
        out = runs_dir / self.name
        if point is not None:
            out = out / f"h{_shown(point)}"
        return [
            "undulate",
            "run",
            str(Path("scenarios") / self.scenario),
            *self.overrides(point),
            "--backend",
            self.backend,
            "--trials",
            str(trials),
            "--workers",
            str(workers),
            "--out",
            str(out),
            "--no-progress",
        ]


def _shown(point: float | str) -> str:
    """A sweep value as the command line and the part directories spell it (0.5, not 0.50)."""
    return point if isinstance(point, str) else f"{point:g}"


def plan(points: int | None = None) -> list[PlannedRun]:
    """Every run of the reproduction; `points` keeps that many sweep points (a small check)."""

    def cut(values: tuple[float, ...]) -> tuple[float, ...]:
        if points is None or points >= len(values):
            return values
        step = (len(values) - 1) / max(points - 1, 1)
        return tuple(values[round(i * step)] for i in range(points))

    runs = [
        PlannedRun(
            "rft_golden",
            "rft",
            "rft_golden.yaml",
            0,
            cut(RFT_POINTS),
            RFT_CURVES,
            "4C, 5A (golden), 6A-C; 2C, 3A-B in Gamma/Delta",
        ),
        PlannedRun(
            "rft_fig5_family",
            "rft",
            "rft_fig5_family.yaml",
            1,
            cut(RFT_POINTS),
            RFT_CURVES,
            "5A",
            family=True,
        ),
    ]
    for backend in ("mujoco", "drake"):
        # The golden sweeps are run a point at a time (Drake: hours per point at 100 trials;
        # MuJoCo: an hour per point at 1000 on a busy core), with the published runs' seed
        runs += [
            PlannedRun(
                f"aa_golden_{backend}",
                backend,
                "aa_golden.yaml",
                0,
                cut(BOULDER_POINTS),
                BOULDER_CURVES,
                "2A-C, 3A-B, 5B (golden)",
                split=True,
                seed=MULTIBODY_SEED,
            ),
            PlannedRun(
                f"aa_golden_torque_{backend}",
                backend,
                "aa_golden_torque.yaml",
                0,
                cut(BOULDER_POINTS),
                BOULDER_CURVES,
                "6D (with P(termination) from the aa_golden run)",
                termination_from=f"aa_golden_{backend}",
                split=True,
                seed=MULTIBODY_SEED,
            ),
            PlannedRun(
                f"aa_fig5_family_{backend}",
                backend,
                "aa_fig5_family.yaml",
                1,
                cut(BOULDER_POINTS),
                BOULDER_CURVES,
                "5B",
                family=True,
            ),
        ]
    return runs


# -- running ------------------------------------------------------------------------------------


def is_finished(run_dir: Path, trials: int) -> bool:
    """Whether the run directory holds every trial of `trials` per point and its tables."""
    if not (run_dir / "run.json").exists():
        return False
    import undulate

    results = undulate.load(run_dir)
    return (
        results.scenario.trials.count >= trials
        and results.n_missing == 0
        and len(results.per_config) == len(results.configurations)
    )


def read_timings(runs_dir: Path) -> dict[str, Any]:
    path = runs_dir / "timings.json"
    return json.loads(path.read_text()) if path.exists() else {}


def record_timing(
    runs_dir: Path, name: str, command: str, wall_s: float, trials: int, shown: str | None = None
) -> None:
    """Add one invocation's wall time to runs/reproduction/timings.json (resumes add up).

    `shown` is the command the tables give for the whole run (a split run's, with its point
    written <h/d>); by default the invocation's own.
    """
    timings = read_timings(runs_dir)
    entry = timings.setdefault(name, {"invocations": []})
    entry["invocations"].append({"command": command, "wall_s": round(wall_s, 1), "trials": trials})
    entry["command"] = shown or command
    entry["wall_s"] = round(sum(i["wall_s"] for i in entry["invocations"]), 1)
    (runs_dir / "timings.json").write_text(json.dumps(timings, indent=1) + "\n")


def execute(run: PlannedRun, trials: int, workers: int, runs_dir: Path) -> bool:
    """Run (or resume) one planned run, part by part if split; False if all were finished."""
    points: list[float | None] = list(run.points) if run.split else [None]
    ran = False
    for point, run_dir in zip(points, run.part_dirs(runs_dir), strict=True):
        label = run.name if point is None else f"{run.name}/{run_dir.name}"
        if is_finished(run_dir, trials):
            print(f"[{label}] finished ({trials} trials per point): skipped", flush=True)
            continue
        command = run.command(trials, workers, runs_dir, point)
        executable = shutil.which("undulate")
        argv = [executable, *command[1:]] if executable else [sys.executable, "-m", "undulate.cli"]
        if not executable:
            argv += command[1:]
        shown = " ".join(command)
        print(f"[{label}] {shown}", flush=True)
        wall = time.perf_counter()
        completed = subprocess.run(argv, cwd=ROOT, check=False)
        elapsed = time.perf_counter() - wall
        template = (
            None if point is None else " ".join(run.command(trials, workers, runs_dir, "<h/d>"))
        )
        record_timing(runs_dir, run.name, shown, elapsed, trials, template)
        print(f"[{label}] exit {completed.returncode}, {elapsed:.1f} s wall", flush=True)
        if completed.returncode != 0 and not is_finished(run_dir, trials):
            raise SystemExit(f"error: {label}: `{shown}` exited {completed.returncode}")
        ran = True
    return ran


def is_present(run: PlannedRun, runs_dir: Path) -> bool:
    """Whether any of the run's directories holds a run."""
    return any((d / "run.json").exists() for d in run.part_dirs(runs_dir))


def load(run: PlannedRun, runs_dir: Path) -> Any:
    """The run's results: `undulate.load`, or the combination of the parts stored so far."""
    import undulate

    if not run.split:
        return undulate.load(runs_dir / run.name)
    return undulate.combine_runs(d for d in run.part_dirs(runs_dir) if (d / "run.json").exists())


# -- figures ------------------------------------------------------------------------------------


def _config_indices(results: Any, column: str, values: Sequence[float]) -> list[int]:
    """The stored configurations whose swept `column` is nearest each of `values`."""
    table = results.per_config
    if column not in table or not len(table):
        return []
    chosen: list[int] = []
    for value in values:
        distance = (table[column].astype(float) - value).abs()
        index = int(table.loc[distance.idxmin(), "config_index"])
        if index not in chosen:
            chosen.append(index)
    return chosen


class _WithTermination:
    """A run whose per_config table takes its termination probability from another run.

    Fig. 6D draws P_broad/P_0 from the torque study (no termination rules, so every record
    has the spectrum's 5 periods) beside the termination probability of the run with the
    paper's rules, matched by the swept value; the figure itself is undulate.viz's Fig. 6C.
    """

    def __init__(self, torque: Any, rules: Any, column: str) -> None:
        self._torque = torque
        self.run_dir = torque.run_dir
        self.scenario = torque.scenario
        self.configurations = torque.configurations
        self.backend = torque.backend
        per_config = torque.per_config.copy()
        probability = dict(
            zip(
                rules.per_config[column].astype(float).round(9),
                rules.per_config["termination_probability"],
                strict=True,
            )
        )
        per_config["termination_probability"] = [
            probability.get(round(float(v), 9), math.nan) for v in per_config[column]
        ]
        self.per_trial = torque.per_trial
        self.per_config = per_config

    def trajectory(self, config_index: int, trial_index: int) -> Any:
        return self._torque.trajectory(config_index, trial_index)

    def trajectories(self, config_index: int) -> Any:
        return self._torque.trajectories(config_index)


def sweep_column(run: PlannedRun) -> str:
    return "terrain.gamma_over_delta" if run.backend == "rft" else "terrain.perturbing_top_height_d"


def draw(run: PlannedRun, runs_dir: Path, images_dir: Path) -> list[Path]:
    """The run's figures into images_dir/<name>/ (PNG only); returns the files."""
    from undulate.viz import render_figures
    from undulate.viz.fig5_family import fig5_family

    results = load(run, runs_dir)
    out = images_dir / run.name
    out.mkdir(parents=True, exist_ok=True)
    if run.family:
        path = out / "fig5_family.png"
        title = f"{run.backend}, n = {results.scenario.trials.count} per point"
        fig5_family(results.per_config, title=title).savefig(path, dpi=200)
        return [path]
    column = sweep_column(run)
    source: Any = results
    if run.termination_from is not None:
        rules = next(r for r in plan() if r.name == run.termination_from)
        if is_present(rules, runs_dir):
            source = _WithTermination(results, load(rules, runs_dir), column)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        produced = render_figures(
            source, out, configs=_config_indices(results, column, run.curves) or None
        )
    written = []
    for paths in produced.written.values():
        for path in paths:
            if path.suffix == ".svg":
                path.unlink()
            else:
                written.append(path)
    for name, reason in produced.skipped.items():
        print(f"[{run.name}] {name} skipped: {reason}", flush=True)
    return written


# -- tables -------------------------------------------------------------------------------------


def _number(value: Any, digits: int = 3) -> str:
    value = float(value)
    return "NaN" if not math.isfinite(value) else f"{value:.{digits}f}"


def _with_error(mean: Any, error: Any, digits: int = 3) -> str:
    text = _number(mean, digits)
    return text if not math.isfinite(float(error)) else f"{text} ± {_number(error, digits)}"


def run_table(run: PlannedRun, results: Any) -> str:
    """The run's per-configuration numbers (of its loaded `results`), with n and standard
    errors, as markdown."""
    table = results.per_config
    column = sweep_column(run)
    symbol = "Γ/Δ" if run.backend == "rft" else "h/d"
    lines = [
        f"| β | {symbol} | n | ⟨D⟩/period [λ] ± SE | P(term.) | b ± SE | α [60 % interval] "
        "| n_P | P_broad/P_0 mean ± SE | pooled ± SE |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, row in table.sort_values(["config_index"]).iterrows():
        n_d = int(row["n_D_per_period"])
        se_d = row["D_per_period_std_lambda"] / math.sqrt(n_d) if n_d > 1 else math.nan
        n_p = int(row["n_P_broad_over_P0"])
        se_p = row["P_broad_over_P0_std"] / math.sqrt(n_p) if n_p > 1 else math.nan
        beta = str(row["terrain.beta"]) if "terrain.beta" in table else "golden"
        alpha = (
            f"{_number(row['alpha'], 2)} [{_number(row['alpha_ci_low'], 2)}, "
            f"{_number(row['alpha_ci_high'], 2)}]"
        )
        lines.append(
            f"| {beta} | {float(row[column]):g} | {int(row['n_trials'])} "
            f"| {_with_error(row['D_per_period_mean_lambda'], se_d)} "
            f"| {_number(row['termination_probability'], 3)} "
            f"| {_with_error(row['msd_exponent'], row['msd_exponent_se'], 2)} | {alpha} | {n_p} "
            f"| {_with_error(row['P_broad_over_P0_mean'], se_p, 2)} "
            f"| {_with_error(row['P_broad_over_P0_pooled'], row['P_broad_over_P0_pooled_se'], 2)} |"
        )
    return "\n".join(lines)


def _stored_sections(previous: str) -> tuple[dict[str, str], dict[str, str]]:
    """From a tables.md written before: each run's summary row and its section, by run name."""
    rows, sections = {}, {}
    for line in previous.splitlines():
        if line.startswith("| ") and not line.startswith(("| run |", "| β |")):
            name = line[2:].split(" |", 1)[0]
            if name.isidentifier():
                rows[name] = line
    for chunk in previous.split("\n## ")[1:]:
        sections[chunk.split(" ", 1)[0]] = "## " + chunk.rstrip("\n")
    return rows, sections


def tables(runs: Sequence[PlannedRun], runs_dir: Path, previous: str = "") -> str:
    """Each finished run's command and wall time, then its numbers, as one markdown text.

    A run that is not in `runs_dir` keeps its row and section from `previous` (the tables.md
    written before), so redrawing one backend's runs on a machine that holds only those loses
    none of the others' published numbers.
    """
    timings = read_timings(runs_dir)
    old_rows, old_sections = _stored_sections(previous)
    parts = [
        "# Reproduction tables",
        "",
        "Written by `python benchmarks/reproduction.py`; SE is the standard error of the mean "
        "(s/sqrt(n)); b's is the jackknife's; P_broad/P_0 pooled is <P_broad>/<P_0> with its "
        "delta-method SE (docs/metrics.md). A split run is one run directory per point "
        "(`<h/d>` in its command), read with `undulate.combine_runs`.",
        "",
        "| run | paper figures | trials per point | wall [s] | command |",
        "|---|---|---|---|---|",
    ]
    sections = []
    for run in runs:
        if is_present(run, runs_dir):
            entry = timings.get(run.name, {})
            results = load(run, runs_dir)
            # a split run's parts may hold different counts (some points extended)
            counts = sorted({p.scenario.trials.count for p in getattr(results, "parts", [results])})
            shown = f"{counts[0]}" if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
            point = "<h/d>" if run.split else None
            command = entry.get("command", " ".join(run.command(counts[0], 1, runs_dir, point)))
            parts.append(
                f"| {run.name} | {run.paper} | {shown} | {entry.get('wall_s', 'NaN')} "
                f"| `{command}` |"
            )
            heading = f"## {run.name} ({run.backend}, {run.scenario})"
            sections += ["", heading, "", run_table(run, results)]
        elif run.name in old_rows:
            parts.append(old_rows[run.name])
            if run.name in old_sections:
                sections += ["", old_sections[run.name]]
    return "\n".join(parts + sections) + "\n"


# -- main ---------------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for backend in BACKENDS:
        parser.add_argument(
            f"--{backend}-trials",
            type=int,
            default=DEFAULT_TRIALS[backend],
            help=f"trials per point for {backend} (default {DEFAULT_TRIALS[backend]})",
        )
    parser.add_argument("--only", choices=BACKENDS, help="run and draw one backend only")
    parser.add_argument("--workers", type=int, default=1, help="worker processes per run")
    parser.add_argument("--points", type=int, help="keep this many sweep points (a quick check)")
    parser.add_argument("--runs-dir", type=Path, default=DEFAULT_RUNS, help="run directories")
    parser.add_argument("--images-dir", type=Path, default=DEFAULT_IMAGES, help="figures, tables")
    parser.add_argument(
        "--report-only", action="store_true", help="run nothing: draw the runs already stored"
    )
    parser.add_argument(
        "--skip", default="", help="comma-separated run names to leave out (e.g. a long family)"
    )
    args = parser.parse_args(argv)
    for backend in BACKENDS:
        if getattr(args, f"{backend}_trials") < 1:
            parser.error(f"--{backend}-trials must be at least 1")
    if args.points is not None and args.points < 2:
        parser.error("--points must be at least 2")
    skipped = {name for name in args.skip.split(",") if name}
    runs = [
        r
        for r in plan(args.points)
        if (args.only is None or r.backend == args.only) and r.name not in skipped
    ]
    args.runs_dir.mkdir(parents=True, exist_ok=True)
    args.images_dir.mkdir(parents=True, exist_ok=True)
    for run in runs:
        trials = getattr(args, f"{run.backend}_trials")
        if not args.report_only:
            execute(run, trials, args.workers, args.runs_dir)
        if is_present(run, args.runs_dir):
            for path in draw(run, args.runs_dir, args.images_dir):
                print(f"[{run.name}] wrote {path}", flush=True)
    written = args.images_dir / "tables.md"
    previous = written.read_text() if written.exists() else ""
    kept = [r for r in plan(args.points) if r.name not in skipped]
    text = tables(kept, args.runs_dir, previous)
    written.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
