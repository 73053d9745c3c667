"""Fig. 5B in Drake: the three beta curves from the per-point runs of docs/reproduction.md.

The beta = 1/2 and 2/3 curves come from the runs `fam_drake_half100/h<h/d>` and
`fam_drake_two_thirds100/h<h/d>` (100 trials per point, seed 3, the 2 ms step; their commands are
in docs/reproduction.md's runs table), read as they are stored. The golden curve comes from the
per-point runs `aa_golden_drake/h<h/d>` where they are stored, else from their per-point table
in docs/reproduction.md (mean and standard error per point, all 15 heights, h/d = 0.8 and 1 from
an earlier session's runs; the standard deviation taken back as SE * sqrt(n)).

    .venv/bin/python benchmarks/drake_fig5_family.py [--runs runs/reproduction] [--out PNG]
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import pandas as pd

import undulate
from undulate.viz.fig5_family import fig5_family

ROOT = Path(__file__).resolve().parents[1]
BETA_RUNS = ("fam_drake_half100", "fam_drake_two_thirds100")
GOLDEN_RUN = "aa_golden_drake"
TABLES = ROOT / "docs" / "reproduction.md"
COLUMNS = [
    "terrain.beta",
    "terrain.perturbing_top_height_d",
    "D_per_period_mean_lambda",
    "D_per_period_std_lambda",
    "n_D_per_period",
]
_ROW = re.compile(
    r"^\| golden \| (?P<h>[0-9.]+)(?: \(earlier\))? \| (?P<n>\d+) \| "
    r"(?P<mean>[-0-9.]+) ± (?P<se>[0-9.]+) \|"
)


def stored_points(runs_dir: Path, name: str) -> pd.DataFrame:
    """The per-configuration rows of every finished part `name/h*` (empty if none)."""
    parts = sorted(p for p in (runs_dir / name).glob("h*") if (p / "per_config.csv").exists())
    frames = [undulate.load(part).per_config for part in parts]
    return pd.concat(frames, ignore_index=True)[COLUMNS] if frames else pd.DataFrame()


def golden_from_table(tables: Path) -> pd.DataFrame:
    """The golden Drake rows of the reproduction's per-point table: mean, SE and n per point."""
    text = tables.read_text(encoding="utf-8")
    section = text.split(f"### {GOLDEN_RUN} (", 1)[1].split("\n### ", 1)[0]
    rows = []
    for line in section.splitlines():
        found = _ROW.match(line)
        if found:
            n = int(found["n"])
            rows.append(
                {
                    "terrain.beta": "golden",
                    "terrain.perturbing_top_height_d": float(found["h"]),
                    "D_per_period_mean_lambda": float(found["mean"]),
                    "D_per_period_std_lambda": float(found["se"]) * math.sqrt(n),
                    "n_D_per_period": n,
                }
            )
    if not rows:
        raise SystemExit(f"no golden rows under '### {GOLDEN_RUN} (' in {tables}")
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=Path, default=ROOT / "runs" / "reproduction")
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "docs" / "images" / "reproduction" / "fam_drake" / "fig5_family.png",
    )
    args = parser.parse_args()
    golden = stored_points(args.runs, GOLDEN_RUN)
    source = "stored runs"
    if golden.empty:
        golden, source = golden_from_table(TABLES), f"{TABLES.relative_to(ROOT)}"
    betas = [stored_points(args.runs, name) for name in BETA_RUNS]
    if any(frame.empty for frame in betas):
        raise SystemExit(f"no finished runs of {' or '.join(BETA_RUNS)} under {args.runs}")
    per_config = pd.concat([golden, *betas], ignore_index=True)
    for beta, rows in per_config.groupby("terrain.beta"):
        points = ", ".join(f"{h:g}" for h in sorted(rows["terrain.perturbing_top_height_d"]))
        print(f"beta = {beta}: h/d = {points}")
    print(f"golden from {source}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure = fig5_family(per_config, title="Drake, n = 100 per point, seed 3, 2 ms step")
    figure.savefig(args.out, dpi=200)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
