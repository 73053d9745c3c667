"""What the quick commands import: `--help`, `plugins` and `validate` load no more than they use.

Start-up time is measured by benchmarks/bench_startup.py; these tests check its cause, which
a loaded machine cannot blur: each command runs in a fresh interpreter, which then lists the
modules it holds.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "scenarios" / "aa_golden.yaml"

#: Numerical and storage libraries, the backends' engines, and the optional plugins' modules.
HEAVY = (
    "numpy",
    "scipy",
    "pandas",
    "h5py",
    "matplotlib",
    "numba",
    "pydrake",
    "mujoco",
    "rosbags",
    "dask",
    "distributed",
    "xarray",
    "pyarrow",
    "rich.markdown",
    "undulate_anderson",
    "undulate_mujoco",
    "undulate_quantum_aa",
)
#: The parts of undulate that running, storing and reading a run need, and validating does not.
DOWNSTREAM = (
    "undulate.backends.drake",
    "undulate.backends.replay",
    "undulate.backends.rft",
    "undulate.execution",
    "undulate.logs",
    "undulate.metrics",
    "undulate.results",
    "undulate.sim",
    "undulate.store",
    "undulate.viz",
)

_RUN_AND_LIST = """
import json, sys
from undulate import cli

sys.argv = ["undulate", *sys.argv[1:]]
try:
    cli.main()
except SystemExit as exit:
    code = exit.code
else:
    code = 0
sys.stdout.flush()
print(json.dumps({"exit": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""


def imported_by(*args: object, cwd: Path = ROOT) -> tuple[set[str], str]:
    """The modules `undulate ARGS` holds when it is done, and what it printed."""
    result = subprocess.run(
        [sys.executable, "-c", _RUN_AND_LIST, *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )
    report = json.loads(result.stderr.strip().splitlines()[-1])
    assert report["exit"] == 0, result.stderr
    return set(report["modules"]), result.stdout


def loaded(modules: set[str], names: tuple[str, ...]) -> list[str]:
    """Which of `names` (packages included) are among `modules`."""
    return sorted(n for n in names if any(m == n or m.startswith(f"{n}.") for m in modules))


def test_validate_of_built_in_kinds_imports_no_numerical_library_store_or_plugin():
    modules, printed = imported_by("validate", GOLDEN)
    assert printed.startswith("name: aa_golden\n")  # it did validate and print
    assert loaded(modules, HEAVY) == []
    assert loaded(modules, DOWNSTREAM) == []


@pytest.mark.parametrize("command", [["--help"], ["plugins"], ["validate", "--help"]])
def test_help_and_plugins_import_no_numerical_library_or_plugin(command):
    modules, _ = imported_by(*command)
    assert loaded(modules, HEAVY) == []
    assert loaded(modules, (*DOWNSTREAM, "undulate.api", "undulate.scenario")) == []
    if command == ["--help"]:
        assert "pydantic" not in modules  # the command-line parser takes it for typed options


@pytest.mark.parametrize(
    ("scenario", "engine", "backend_module"),
    [
        ("aa_golden_xc330.yaml", "pydrake", "undulate.backends.drake"),
        ("rft_golden.yaml", "numba", "undulate.backends.rft"),
    ],
)
def test_validate_runs_a_named_backend_check_without_its_engine(scenario, engine, backend_module):
    modules, _ = imported_by("validate", ROOT / "scenarios" / scenario)
    assert backend_module in modules  # its options were validated and check_scenario ran
    assert loaded(modules, (engine, "undulate.store", "undulate.results", "scipy", "pandas")) == []


def test_validate_imports_only_the_plugin_a_scenario_names(tmp_path):
    scenario = tmp_path / "anderson.yaml"
    scenario.write_text("name: plugin_kinds\nterrain:\n  kind: anderson\nbackends:\n  mujoco: {}\n")
    modules, printed = imported_by("validate", scenario, cwd=tmp_path)
    assert "kind: anderson" in printed
    assert {"undulate_anderson", "undulate_mujoco"} <= modules
    assert loaded(modules, ("undulate_quantum_aa", "mujoco", "pydrake", "numba", "scipy")) == []
