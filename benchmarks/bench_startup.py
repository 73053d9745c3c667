"""Start-up time of the command line: `--help`, `plugins` and `validate`, medians of 5 runs.

Each command runs in a fresh interpreter (as a user types it), so the figures include Python's
own start-up. The commands take turns, so a change in the machine's load falls on all of them
alike, after one discarded warm-up run each. Targets (issue 15): --help <= 0.3 s, plugins
<= 1 s, validate <= 0.8 s, in wall time.

Wall time counts the time a busy machine gives to other processes; the CPU time (user + system)
of the command does not, and is close to what the wall time is on an idle machine. Both are
printed, with the load average before and after.

The interpreters keep compiled bytecode in a temporary folder, as an installed package has it
(pip compiles at install); ``--no-bytecode-cache`` runs them as the environment says instead
(with PYTHONDONTWRITEBYTECODE set, every start compiles the project's modules again).

    python benchmarks/bench_startup.py [--repeats 5] [--no-bytecode-cache]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = {
    "--help": (["--help"], 0.3),
    "plugins": (["plugins"], 1.0),
    "validate": (["validate", str(ROOT / "scenarios" / "aa_golden.yaml")], 0.8),
}


def timed_s(command: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall time and CPU time (user + system) of one command [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(
        command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT, env=env
    )
    wall_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_s = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall_s, cpu_s


def load() -> str:
    """The 1-minute load average and the cores it is shared by."""
    return f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} core(s)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-bytecode-cache", action="store_true")
    args = parser.parse_args()
    env = dict(os.environ)
    with tempfile.TemporaryDirectory(prefix="undulate-bench-pyc-") as cache:
        if not args.no_bytecode_cache:
            env.pop("PYTHONDONTWRITEBYTECODE", None)
            env["PYTHONPYCACHEPREFIX"] = cache
        commands = {"python -c pass": ([sys.executable, "-c", "pass"], None)}
        for name, (command, target_s) in COMMANDS.items():
            cli = [sys.executable, "-m", "undulate.cli", *command]
            commands[f"undulate {name}"] = (cli, target_s)
        bytecode = "as the environment says" if args.no_bytecode_cache else "cached"
        print(f"before: {load()}; bytecode {bytecode}")
        for command, _ in commands.values():
            timed_s(command, env)  # warm-up: fills the bytecode cache and the file cache
        runs: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        for _ in range(args.repeats):
            for name, (command, _) in commands.items():
                runs[name].append(timed_s(command, env))
        print(f"after:  {load()}")
    print(f"medians of {args.repeats} (min-max); a target is met by the median wall time")
    for name, (_, target_s) in commands.items():
        walls = [wall for wall, _ in runs[name]]
        cpus = [cpu for _, cpu in runs[name]]
        line = (
            f"{name:<18} wall {statistics.median(walls):.3f} s "
            f"({min(walls):.3f}-{max(walls):.3f}), "
            f"CPU {statistics.median(cpus):.3f} s ({min(cpus):.3f}-{max(cpus):.3f})"
        )
        if target_s is not None:
            wall_met = "met" if statistics.median(walls) <= target_s else "NOT met"
            cpu_met = "within" if statistics.median(cpus) <= target_s else "beyond"
            line += f"; target {target_s} s: {wall_met} (CPU {cpu_met} it)"
        print(line)


if __name__ == "__main__":
    main()
