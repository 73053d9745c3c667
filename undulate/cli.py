"""The `undulate` command: a thin layer over `undulate.api` that parses arguments and reports.

Bad input (a malformed scenario, an unknown plugin, an override that does not validate) prints
one short message per problem on stderr and exits with status 2, with no traceback and nothing
written. A run in which some trials failed exits with status 1 after finishing the others.
"""

from __future__ import annotations

import errno
import sys
import time
import warnings
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

# Start-up stays fast (benchmarks/bench_startup.py): this module imports no numerical library,
# no pydantic model and no plugin; each command imports what it needs (tests/test_startup.py).

app = typer.Typer(
    name="undulate",
    help="Simulate undulating robots in heterogeneous terrain and measure how they localize.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,  # plain help: rich's help formatter imports markdown-it (0.4 s)
)


class _LazyConsole:
    """A rich Console made on first use (importing rich costs start-up time `--help` skips).

    Piped output (logs, CI) gets a wide console instead of rich's 80-column default. Output
    holds user text (names, paths, reasons): standard output prints it literally, never as
    rich markup; on stderr user text goes in `Text` or with ``markup=False``.
    """

    def __init__(self, stderr: bool) -> None:
        self._stderr = stderr
        self._console: Any = None

    def __getattr__(self, name: str) -> Any:
        if self._console is None:
            from rich.console import Console

            stream = sys.stderr if self._stderr else sys.stdout
            width = None if stream.isatty() else 160
            self._console = Console(
                stderr=self._stderr, width=width, emoji=False, markup=self._stderr
            )
        return getattr(self._console, name)


console: Any = _LazyConsole(stderr=False)
errors: Any = _LazyConsole(stderr=True)

#: The errors a full disk (or quota) raises: the store has kept every file whole.
_DISK_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT)

EXIT_FAILED_TRIALS = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130

Overrides = Annotated[
    list[str] | None,
    typer.Argument(
        help="Overrides applied to the YAML before validation, as key.path=value "
        "(for example terrain.perturbing_top_height_d=0.5 or trials.count=100).",
        show_default=False,
    ),
]
ScenarioPath = Annotated[Path, typer.Argument(help="The scenario YAML file.", show_default=False)]
ClusterOption = Annotated[
    Path | None,
    typer.Option(
        help="A cluster file: run the trials in SLURM or PBS batch jobs through dask-jobqueue "
        "(implies --executor dask; default: $UNDULATE_DASK_CLUSTER; docs/scaling.md)."
    ),
]


ExecutorOption = Annotated[
    str | None,
    typer.Option(
        help="Where trials run: local (worker processes) or dask (default: the scenario's "
        "execution.executor, else local)."
    ),
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        help="Dask scheduler address, e.g. tcp://10.0.0.1:8786 (with --executor dask; default: "
        "$UNDULATE_DASK_SCHEDULER, else the scenario's, else a LocalCluster)."
    ),
]


#: The longest error line printed, in characters; longer ones are cut and say so.
MAX_ERROR_CHARS = 1000


def one_line(message: str, limit: int = MAX_ERROR_CHARS) -> str:
    """A message as one line: its lines joined by "; ", cut to `limit` characters."""
    text = "; ".join(line.strip() for line in str(message).splitlines() if line.strip())
    text = text or "error"
    if len(text) > limit:
        text = f"{text[:limit]}... ({len(text) - limit} more characters)"
    return text


def _bad_input(message: str) -> NoReturn:
    """Print `message` as one line on stderr, literally (no markup), and exit 2."""
    from rich.text import Text

    line = Text("error: ", style="bold red")
    line.append(one_line(message))  # user text: never interpreted as rich markup
    errors.print(line, highlight=False, soft_wrap=True)
    raise typer.Exit(EXIT_BAD_INPUT)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: Any = None,
    line: str | None = None,
) -> None:
    """Print a warning as one literal line, without Python's source location."""
    from rich.text import Text

    text = Text("warning: ", style="yellow")
    text.append(one_line(str(message)))
    errors.print(text, highlight=False, soft_wrap=True)


def _disk_full(error: OSError, run_dir: Path | None) -> NoReturn:
    """A full disk: one line saying that what was stored is safe."""
    where = f"{run_dir}: " if run_dir is not None else ""
    resume = f"undulate resume {run_dir}" if run_dir is not None else "the same command"
    _bad_input(
        f"{where}the disk is full ({error.filename or error.strerror}); every file already "
        f"stored is whole and safe: free space and run `{resume}`"
    )


def _bad_input_types(*extra: type[Exception]) -> tuple[type[Exception], ...]:
    """The exceptions that mean "bad input" (and `extra`): one line, exit 2.

    Evaluated only once an exception is raised, so that start-up imports none of them.
    """
    from undulate import registry
    from undulate.scenario.loading import ScenarioError

    found: list[type[Exception]] = [ScenarioError, registry.UnknownPluginError, *extra]
    for module, name in (
        ("undulate.viz.meshcat_view", "ViewError"),
        ("undulate.viz.meshcat_view", "MeshcatUnavailable"),
        ("undulate.export", "ExportUnavailable"),
    ):
        loaded = sys.modules.get(module)
        if loaded is not None:
            found.append(getattr(loaded, name))
    return tuple(found)


def _version_callback(value: bool) -> None:
    if value:
        from importlib.metadata import PackageNotFoundError, version

        try:
            shown = version("undulate")
        except PackageNotFoundError:
            shown = "0+unknown"
        console.print(f"undulate {shown}", highlight=False)
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version_callback, is_eager=True, help="Print the version."
        ),
    ] = False,
) -> None:
    """Simulate undulating robots in heterogeneous terrain and measure how they localize."""
    warnings.showwarning = _show_warning


@app.command()
def validate(scenario: ScenarioPath, overrides: Overrides = None) -> None:
    """Print the fully resolved scenario (every default filled in), or what is wrong with it.

    Every sweep point is validated exactly as `run` validates it, and a plan too big for this
    machine is refused with its size.
    """
    from undulate import api

    try:
        resolved = api.validate(scenario, overrides or [])
    except _bad_input_types() as error:
        _bad_input(str(error))
    import yaml

    typer.echo(yaml.safe_dump(resolved.resolved_dict(), sort_keys=False), nl=False)


@app.command()
def plugins(
    check: Annotated[
        bool, typer.Option(help="Import every plugin to find those that fail at import time.")
    ] = False,
) -> None:
    """List every registered plugin of every kind: name, where it comes from, what it is.

    Each plugin's module and object are found without importing them (fast); `--check`
    imports each, as a run would.
    """
    from undulate import registry

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for kind in registry.KINDS:
            typer.echo(kind)
            found = registry.entries(kind)
            if not found:
                typer.echo("  (none)")
            width = max((len(entry.name) for entry in found), default=0)
            for entry in found:
                about = _describe_entry(entry, load=check)
                typer.echo(f"  {entry.name:<{width}}  {entry.source}  {entry.target}  {about}")
    for warning in caught:
        errors.print("[yellow]warning:[/] ", end="")
        errors.print(one_line(str(warning.message)), markup=False, highlight=False)


def _describe_entry(entry: Any, load: bool) -> str:
    """A plugin's one-line description, or ``BROKEN: why`` if it cannot be found or loaded.

    Without `load`, the module's source is read (not imported): its docstrings are parsed.
    """
    from undulate import registry

    if load or entry.loaded is not None:
        obj, problem = registry.try_load(entry)
        if problem:
            return f"BROKEN: {problem}"
        text = getattr(obj, "description", "") or (getattr(obj, "__doc__", "") or "")
        return _first_line(str(text))
    module_name, _, attribute = entry.target.partition(":")
    try:
        source = _module_source(module_name)
    except (ImportError, OSError, ValueError) as error:
        return f"BROKEN: {type(error).__name__}: {error}"
    found = _docstring(source, attribute)
    if found is None:
        return f"BROKEN: AttributeError: module {module_name!r} has no attribute {attribute!r}"
    return _first_line(found)


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else ""


def _module_source(module_name: str) -> str:
    """The source of a module, found along its packages' paths without importing any of them."""
    import importlib.machinery
    import importlib.util

    parts = module_name.split(".")
    search: list[str] | None = None
    spec = None
    for depth in range(1, len(parts) + 1):
        name = ".".join(parts[:depth])
        loaded = sys.modules.get(name)
        spec = loaded.__spec__ if loaded is not None and loaded.__spec__ else None
        if spec is None:
            if search is None:
                spec = importlib.util.find_spec(name)  # a top-level name imports nothing
            else:
                spec = importlib.machinery.PathFinder.find_spec(name, search)
        if spec is None:
            raise ModuleNotFoundError(f"No module named {name!r}")
        search = list(spec.submodule_search_locations or [])
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        raise ImportError(f"{module_name}: no Python source to read")
    return Path(spec.origin).read_text(encoding="utf-8")


def _docstring(source: str, attribute: str) -> str | None:
    """The `description` or docstring of `attribute` (a class or function) in `source`.

    None if the module does not define it; "" if it defines it without either. A name the
    module imports or assigns counts as defined.
    """
    import ast

    tree = ast.parse(source)
    name = attribute.split(".")[0]
    for node in tree.body:
        if isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            if node.name != name:
                continue
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if (
                        isinstance(item, ast.Assign | ast.AnnAssign)
                        and any(
                            isinstance(t, ast.Name) and t.id == "description"
                            for t in (
                                item.targets if isinstance(item, ast.Assign) else [item.target]
                            )
                        )
                        and isinstance(item.value, ast.Constant)
                        and isinstance(item.value.value, str)
                    ):
                        return item.value.value
            return ast.get_docstring(node) or ""
        if isinstance(node, ast.ImportFrom) and node.module and not node.level:
            for alias in node.names:
                if (alias.asname or alias.name) == name:  # a package re-exporting it
                    try:
                        return _docstring(_module_source(node.module), alias.name) or ""
                    except (ImportError, OSError, ValueError, SyntaxError):
                        return ""
        if isinstance(node, ast.Import | ast.ImportFrom):
            if any((alias.asname or alias.name.split(".")[0]) == name for alias in node.names):
                return ""
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == name for t in node.targets
        ):
            return ""
    return None


def _rich_table(title: str, headers: list[str], rows: list[list[str]]) -> Any:
    """A table whose cells never wrap or shorten: only the headers wrap (80 columns).

    Every text is shown literally (a unit such as ``[rad]`` is not markup).
    """
    from rich.table import Table
    from rich.text import Text

    shown = Table(title=Text(title), padding=(0, 1))
    for position, header in enumerate(headers):
        widest = max([1, *(len(row[position]) for row in rows)])
        shown.add_column(Text(header), justify="right", overflow="fold", min_width=widest)
    for row in rows:
        shown.add_row(*(Text(value, no_wrap=True) for value in row))
    return shown


def _print_summary(per_config: Any, title: str) -> None:
    from undulate import api

    for table in api.summary_tables(per_config, title):
        console.print(_rich_table(table.title, table.headers, table.rows), highlight=False)


@app.command()
def run(
    scenario: ScenarioPath,
    overrides: Overrides = None,
    backend: Annotated[
        str,
        typer.Option(
            "--backend", "-b", help="Backend to run: rft, drake, replay, or a plugin's name."
        ),
    ] = "rft",
    trials: Annotated[
        int | None, typer.Option(help="Trials per configuration (overrides trials.count).", min=1)
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option(help="Worker processes (default and maximum: the machine's cores).", min=1),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Run directory (default: runs/<scenario name>-<backend>); an existing one is "
            "resumed."
        ),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="The run's seed (overrides trials.seed).", min=0)
    ] = None,
    executor: ExecutorOption = None,
    scheduler: SchedulerOption = None,
    visualize: Annotated[
        bool,
        typer.Option(
            help="Show the run in Meshcat: Drake draws each trial live, in this process; other "
            "backends show each configuration's typical trial once it is stored. The view "
            "stays up until Ctrl-C when run from a terminal."
        ),
    ] = False,
    retry_failed: Annotated[
        bool, typer.Option(help="Run again the trials an existing run holds as FAILED.")
    ] = False,
    cluster: ClusterOption = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Run a scenario on a backend, store every trial, and print the per-configuration summary."""
    from undulate import api

    viewer: Any = None
    try:
        plan = api.plan_run(
            scenario,
            api.resolve_backend(backend),
            overrides=overrides or [],
            trials=trials,
            seed=seed,
            workers=workers,
            executor=executor,
            scheduler=scheduler,
            out=out,
            visualize=visualize,
            cluster=cluster,
        )
        live = plan.execution is not None and plan.execution.executor == "inline"
        if visualize and not live:  # show each configuration's typical trial once stored
            viewer = api.live_viewer(plan.run_dir or Path("runs"))
            console.print(f"Meshcat: {viewer.url}", highlight=False)

        def on_config_complete(config: Any, rows: Any) -> None:
            console.print(api.config_line(config, rows), highlight=False)
            if viewer is not None:
                viewer(config, rows)

        results = api.run_plan(
            plan,
            progress=progress,
            on_config_complete=on_config_complete,
            retry_failed=retry_failed,
        )
    except _bad_input_types() as error:
        _bad_input(str(error))
    except OSError as error:
        if error.errno not in _DISK_FULL_ERRNOS:
            raise
        _disk_full(error, out or None)
    except KeyboardInterrupt:
        errors.print(
            "[yellow]interrupted:[/] finished trials are kept; run the same command to resume"
        )
        raise typer.Exit(EXIT_INTERRUPTED) from None
    _report_run(results, hold=visualize)


def _report_run(results: Any, hold: bool = False) -> None:
    _print_summary(results.per_config, results.scenario.name)
    console.print(f"run directory: {results.run_dir}", highlight=False)
    console.print(
        f"next: undulate report {results.run_dir} (the figures and one HTML page); "
        f"undulate view {results.run_dir} (a trial in 3-D)",
        highlight=False,
        markup=False,
    )
    if hold:
        _wait_for_interrupt("the Meshcat view stays open")
    failed = int(results.n_failed)
    if failed:
        reasons = results.per_trial.loc[results.per_trial["outcome"] == "failed", "reason"]
        first = reasons.iloc[0] if len(reasons) else "see per_trial.csv"
        errors.print(f"[red]{failed} trial(s) failed[/]; first reason: ", end="")
        errors.print(first, markup=False, highlight=False)
        errors.print(
            f"retry them with: undulate resume {results.run_dir} --retry-failed",
            markup=False,
            highlight=False,
        )
        raise typer.Exit(EXIT_FAILED_TRIALS)


#: Set to 1 to never wait for Ctrl-C after a visualized run or `view` (scripts, CI).
NO_HOLD_ENV = "UNDULATE_NO_HOLD"


def _wait_for_interrupt(what: str) -> None:
    """Keep the process (and its Meshcat server) alive until Ctrl-C.

    Only in a terminal: with no TTY on stdin (tests, CI, pipes) or with UNDULATE_NO_HOLD=1,
    it returns at once.
    """
    import os

    if not sys.stdin.isatty() or os.environ.get(NO_HOLD_ENV, "") not in ("", "0"):
        return
    console.print(f"{what}; press Ctrl-C to quit", highlight=False)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass


@app.command()
def resume(
    run_dir: Annotated[Path, typer.Argument(help="An existing run directory.")],
    workers: Annotated[
        int | None,
        typer.Option(help="Worker processes (default and maximum: the machine's cores).", min=1),
    ] = None,
    executor: ExecutorOption = None,
    scheduler: SchedulerOption = None,
    retry_failed: Annotated[
        bool, typer.Option(help="Run again the trials the run holds as FAILED.")
    ] = False,
    cluster: ClusterOption = None,
    progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
) -> None:
    """Run the trials a run directory is still missing."""
    from undulate import api

    try:
        results = api.resume(
            run_dir,
            workers=workers,
            executor=executor,
            scheduler=scheduler,
            progress=progress,
            retry_failed=retry_failed,
            cluster=cluster,
        )
    except _bad_input_types(FileNotFoundError) as error:
        _bad_input(str(error))
    except OSError as error:
        if error.errno not in _DISK_FULL_ERRNOS:
            raise
        _disk_full(error, run_dir)
    except KeyboardInterrupt:
        errors.print("[yellow]interrupted:[/] finished trials are kept")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    _report_run(results)


RunDir = Annotated[Path, typer.Argument(help="A run directory written by `undulate run`.")]


def _steps() -> Any:
    """A status line on stderr that shows the step in progress (nothing when not a TTY)."""
    return errors.status("starting", spinner="dots")


@app.command()
def view(
    run_dir: RunDir,
    config: Annotated[
        int, typer.Option("--config", help="Configuration index (see the summary).")
    ] = 0,
    trial: Annotated[
        int | None, typer.Option("--trial", help="Trial index (default: the typical trial).")
    ] = None,
    html: Annotated[
        Path | None,
        typer.Option(help="Write a self-contained HTML animation here instead of serving it."),
    ] = None,
) -> None:
    """Replay a recorded trajectory of any backend in Meshcat, or write it as one HTML file."""
    from undulate import api

    if html is not None and html.is_dir():
        _bad_input(f"--html {html}: is a folder; expected the path of an HTML file to write")
    try:
        with _steps() as status:
            status.update(f"drawing configuration {config} of {run_dir}")
            shown = api.view(run_dir, config, trial, html=html)
    except _bad_input_types(FileNotFoundError) as error:
        _bad_input(str(error))
    except OSError as error:
        _bad_input(f"{error.filename or html}: cannot write ({error.strerror or error})")
    for note in shown.notes:
        console.print(f"note: {note}", highlight=False)
    if html is not None:
        console.print(f"wrote {shown.html_path}", highlight=False)
        return
    console.print(f"Meshcat: {shown.url}", highlight=False)
    _wait_for_interrupt("serving the animation")


@app.command()
def report(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(
            help="A run directory written by `undulate run`; several that split one sweep (one "
            "per point) make one report.",
            show_default=False,
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            help="Folder for the report (default: RUN_DIR/report; for several runs, report/ in "
            "their common folder)."
        ),
    ] = None,
) -> None:
    """Write the run's figures and one shareable HTML page (no server, no network needed)."""
    from undulate import api

    if out is not None and out.exists() and not out.is_dir():
        _bad_input(f"--out {out}: is a file; expected a folder for the report")
    try:
        with _steps() as status:
            page = api.report(run_dirs, out, on_step=lambda text: status.update(text))
    except _bad_input_types(FileNotFoundError, ValueError) as error:
        _bad_input(str(error))
    except OSError as error:
        _bad_input(f"{error.filename or out}: cannot write ({error.strerror or error})")
    console.print(f"wrote {page}", highlight=False)


@app.command()
def info(run_dir: RunDir) -> None:
    """Say what a run directory holds: scenario, backend, trials stored, shards, tables."""
    from undulate import api

    try:
        facts = api.info(run_dir)
    except _bad_input_types(FileNotFoundError) as error:
        _bad_input(str(error))
    for line in api.format_run_info(facts):
        console.print(line, highlight=False, markup=False)


@app.command()
def compare(
    run_dirs: Annotated[
        list[Path],
        typer.Argument(
            help="Run directories, one per backend; a backend's runs that split the sweep "
            "(one per point) count as one."
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(
            help="Folder for comparison.csv and the figures (default: compare-<runs> beside "
            "the runs)."
        ),
    ] = None,
    metric: Annotated[
        list[str] | None,
        typer.Option("--metric", help="A per-configuration column to compare (repeatable)."),
    ] = None,
    every_metric: Annotated[
        bool, typer.Option("--all", help="Compare every per-configuration metric.")
    ] = False,
) -> None:
    """Put the same scenario's results from several runs (backends) side by side.

    By default the paper's headline metrics, with their n and uncertainties.
    """
    from undulate import api

    try:
        with _steps() as status:
            found = api.compare(
                run_dirs,
                out,
                metrics=metric or None,
                every_metric=every_metric,
                on_step=lambda text: status.update(text),
            )
    except _bad_input_types(FileNotFoundError, ValueError) as error:
        _bad_input(str(error))
    if found.differences:
        errors.print(
            "[yellow]warning:[/] the runs' scenarios also differ in: ", end="", markup=True
        )
        errors.print(", ".join(found.differences), markup=False, highlight=False)
    for title, headers, rows in found.tables:
        console.print(_rich_table(title, headers, rows), highlight=False)
    console.print(f"wrote {len(found.written)} files to {found.out_dir}", highlight=False)


@app.command()
def export(
    run_dir: RunDir,
    format: Annotated[
        str, typer.Option("--format", help="netcdf (through h5netcdf) or zarr.")
    ] = "netcdf",
    out: Annotated[
        Path | None,
        typer.Option(help="Where to write (default: RUN_DIR/trajectories.nc or .zarr)."),
    ] = None,
) -> None:
    """Write a run's trajectories as one labelled array: configuration × trial × time."""
    from undulate import api

    if format not in ("netcdf", "zarr"):
        _bad_input(f"--format {format!r}: expected netcdf or zarr")
    try:
        with _steps() as status:
            status.update(f"reading {run_dir}")
            path = api.export(run_dir, format, out)
    except _bad_input_types(FileNotFoundError) as error:
        _bad_input(str(error))
    console.print(f"wrote {path}", highlight=False)


def main() -> None:
    """Entry point of the `undulate` console script."""
    try:
        app()
    except BrokenPipeError:  # `undulate validate x.yaml | head`
        sys.exit(0)


if __name__ == "__main__":
    main()
