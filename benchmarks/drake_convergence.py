"""Strict convergence of Drake settings against a 1 ms reference on the golden sweep.

    python benchmarks/drake_convergence.py run SETTING [SETTING ...] [--trials 16] [--heights H ...]
    python benchmarks/drake_convergence.py table [--reference ref_1ms] [SETTING ...]

A setting counts as converged only if, at every h/d in {0, 0.3, 0.5, 0.65, 1.0} of
scenarios/aa_golden.yaml with at least 16 trials per point on the same seeds, both <D>/period and
P(termination) agree with the 1 ms reference within two standard errors of their difference,
2 sqrt(SE_ref^2 + SE_setting^2) (docs/physics/drake.md, section 12). `run` runs each setting with
`undulate run ... --workers 1 --out runs/convergence/<setting>/h<h/d>`, one run per point, so a
killed run resumes where it stopped and points can be added one at a time; it prints the wall
time of each. `table` prints every point of every setting beside the
reference, with n, the means, their standard errors and the verdict.
"""

from __future__ import annotations

import argparse
import csv
import math
import subprocess
import sys
import time
from pathlib import Path

SCENARIO = "scenarios/aa_golden.yaml"
HEIGHTS_D = (0.0, 0.3, 0.5, 0.65, 1.0)
OUT_ROOT = Path("runs/convergence")

#: The servo as it is (docs/physics/drake.md, section 9), shared by every setting below.
SERVO = [
    "backends.drake.rotor_inertia_kg_m2=1e-8",
    "backends.drake.joint_damping_Nm_s_per_rad=0.110",
    "backends.drake.servo_torque_limit_Nm=0.93",
]
#: The paper's servo (massless, 20 N m cap, no back-EMF damping).
PAPER_SERVO = [
    "backends.drake.rotor_inertia_kg_m2=0",
    "backends.drake.joint_damping_Nm_s_per_rad=0",
    "backends.drake.servo_torque_limit_Nm=20",
]

#: Setting name -> overrides of the Drake options (on top of the scenario).
SETTINGS: dict[str, list[str]] = {
    "ref_1ms": [*SERVO, "backends.drake.time_step_s=0.001"],
    "sap_2ms": [*SERVO, "backends.drake.time_step_s=0.002"],
    "sap_5ms": [*SERVO, "backends.drake.time_step_s=0.005"],
    "sap_10ms": [*SERVO, "backends.drake.time_step_s=0.01"],
    "point_5ms": [*SERVO, "backends.drake.time_step_s=0.005", "backends.drake.contact_model=point"],
    "point_10ms": [*SERVO, "backends.drake.time_step_s=0.01", "backends.drake.contact_model=point"],
    "paper_servo_ref_0.5ms": [*PAPER_SERVO, "backends.drake.time_step_s=0.0005"],
    "paper_servo_ref_1ms": [*PAPER_SERVO, "backends.drake.time_step_s=0.001"],
    "paper_servo_1.5ms": [*PAPER_SERVO, "backends.drake.time_step_s=0.0015"],
    "paper_servo_2ms": [*PAPER_SERVO, "backends.drake.time_step_s=0.002"],
}


def sweep_override(height_d: float) -> str:
    return f"sweep.axes=[{{parameter: terrain.perturbing_top_height_d, values: [{height_d}]}}]"


def run_dir(name: str, height_d: float) -> Path:
    return OUT_ROOT / name / f"h{height_d:g}"


def run_setting(name: str, height_d: float, trials: int) -> float:
    """Run (or resume) one setting at one h/d; returns its wall time [s]."""
    command = [
        "undulate",
        "run",
        SCENARIO,
        "--backend",
        "drake",
        "--trials",
        str(trials),
        "--workers",
        "1",
        "--out",
        str(run_dir(name, height_d)),
        sweep_override(height_d),
        *SETTINGS[name],
    ]
    print("$", " ".join(f"'{c}'" if " " in c else c for c in command), flush=True)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall_s = time.perf_counter() - start
    print(f"{name} h/d = {height_d:g}: {wall_s:.0f} s wall", flush=True)
    return wall_s


def point_statistics(name: str) -> dict[float, dict[str, float]]:
    """Per finished h/d: n, <D>/period and its SE, P(termination) and its SE, failures."""
    by_height: dict[float, list[dict[str, str]]] = {}
    for table in sorted((OUT_ROOT / name).glob("h*/per_trial.csv")):
        with open(table, newline="") as handle:
            for row in csv.DictReader(handle):
                by_height.setdefault(float(row["terrain.perturbing_top_height_d"]), []).append(row)
    stats = {}
    for height, rows in by_height.items():
        d = [float(r["D_per_period_lambda"]) for r in rows]
        n = len(d)
        mean = sum(d) / n
        var = sum((x - mean) ** 2 for x in d) / (n - 1) if n > 1 else math.nan
        p = sum(r["outcome"] == "terminated" for r in rows) / n
        stats[height] = {
            "n": n,
            "D": mean,
            "D_se": math.sqrt(var / n),
            "P": p,
            "P_se": math.sqrt(p * (1 - p) / n),
            "failed": sum(r["outcome"] == "failed" for r in rows),
            "median_duration_periods": sorted(float(r["duration_periods"]) for r in rows)[n // 2],
            "reasons": ", ".join(
                f"{reason} {count}"
                for reason, count in sorted(
                    {
                        x: [r["reason"] for r in rows].count(x) for x in {r["reason"] for r in rows}
                    }.items()
                )
            ),
        }
    return stats


def agrees(a: float, se_a: float, b: float, se_b: float) -> bool:
    """|a - b| within two standard errors of the difference (equal if both are exact)."""
    return abs(a - b) <= 2.0 * math.hypot(se_a, se_b) + 1e-12


def print_table(reference: str, settings: list[str]) -> None:
    ref = point_statistics(reference)
    print(f"reference {reference}: {' '.join(SETTINGS[reference])}")
    print(
        f"{'setting':20s} {'h/d':>5s} {'n':>3s} {'<D>/period ± SE':>18s} {'ref':>18s} "
        f"{'P(term) ± SE':>14s} {'ref':>14s} {'fail':>4s} agree"
    )
    for name in [reference, *settings]:
        stats = point_statistics(name)
        verdict = True
        for height in HEIGHTS_D:
            s, r = stats.get(height), ref.get(height)
            if s is None or r is None:
                print(f"{name:20s} {height:5.2f}  (missing)")
                verdict = False
                continue
            ok = agrees(s["D"], s["D_se"], r["D"], r["D_se"]) and agrees(
                s["P"], s["P_se"], r["P"], r["P_se"]
            )
            ok = ok and s["n"] >= 16 and r["n"] >= 16
            verdict = verdict and ok
            print(
                f"{name:20s} {height:5.2f} {s['n']:3d} {s['D']:9.3f} ± {s['D_se']:.3f}  "
                f"{r['D']:9.3f} ± {r['D_se']:.3f}  {s['P']:5.2f} ± {s['P_se']:.2f}  "
                f"{r['P']:5.2f} ± {r['P_se']:.2f} {s['failed']:4d} {'yes' if ok else 'NO'}  "
                f"(median {s['median_duration_periods']:.1f} periods; {s['reasons']})"
            )
        print(f"{name:20s} converged: {'yes' if verdict else 'no'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or resume) settings one after the other")
    run.add_argument("settings", nargs="+", choices=sorted(SETTINGS))
    run.add_argument("--trials", type=int, default=16)
    run.add_argument("--heights", type=float, nargs="+", default=list(HEIGHTS_D))
    table = sub.add_parser("table", help="compare settings with the reference")
    table.add_argument("settings", nargs="*")
    table.add_argument("--reference", default="ref_1ms", choices=sorted(SETTINGS))
    args = parser.parse_args()
    if args.command == "run":
        if args.trials < 16:
            print("error: --trials must be at least 16 for the convergence criterion")
            sys.exit(2)
        for height_d in args.heights:
            for name in args.settings:
                run_setting(name, height_d, args.trials)
    else:
        unknown = [s for s in args.settings if s not in SETTINGS]
        if unknown:
            print(f"error: unknown setting(s) {unknown}; known: {sorted(SETTINGS)}")
            sys.exit(2)
        print_table(args.reference, args.settings)


if __name__ == "__main__":
    main()
