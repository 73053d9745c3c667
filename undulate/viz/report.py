"""One HTML page per run, made for sharing: a single folder that opens without a server or network.

RUN/report/ holds index.html (the scenario, the summary tables, every figure and one Meshcat
animation of a typical trial per configuration), the figures as PNG and SVG, the two metrics
tables as CSV, and the animations as static Meshcat pages that share one copy of the viewer's
script (meshcat.js), embedded in the page with iframes. Copy or zip the folder as it is.
"""

from __future__ import annotations

import html
import importlib.metadata
import math
import re
import shutil
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from undulate.trajectory import MissingChannelError
from undulate.viz.figures import FIGURES, RunLike, render_figures
from undulate.viz.meshcat_view import (
    DEFAULT_FPS,
    MeshcatUnavailable,
    drag_anisotropy,
    new_meshcat,
    view_trajectory,
)
from undulate.viz.selection import configuration_name, trial_layout, typical_trial

REPORT_DIR = "report"
#: The shared copy of the Meshcat viewer's script, beside the animations.
SCRIPT_FILE = "meshcat.js"
#: Configurations with an animation in the report at most (each is a WebGL view in the page).
MAX_ANIMATIONS = 12

#: The inline script of a static Meshcat page: the bundled viewer library (Drake's StaticHtml).
_BUNDLE = re.compile(
    r'<script type="text/javascript">(/\*! For license information.*?)</script>', re.S
)


def share_script(page: str, folder: Path) -> str:
    """The static page with its inline Meshcat library moved to `folder`/meshcat.js.

    Several animations in one folder then carry one copy of the 2 MB library instead of one
    each. A page whose layout is not recognized is returned unchanged (still self-contained).
    """
    match = _BUNDLE.search(page)
    if match is None:
        return page
    script = folder / SCRIPT_FILE
    if not script.exists():
        script.write_text(match.group(1), encoding="utf-8")
    return page[: match.start()] + f'<script src="{SCRIPT_FILE}"></script>' + page[match.end() :]


def _format(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "–"
        return f"{value:.4g}"
    return html.escape(str(value))


def _table(frame: Any, columns: Sequence[str] | None = None) -> str:
    """An HTML table of a DataFrame's rows (numbers to 4 significant digits)."""
    shown = [c for c in (columns or list(frame.columns)) if c in frame.columns]
    head = "".join(f"<th>{html.escape(c)}</th>" for c in shown)
    body = "".join(
        "<tr>" + "".join(f"<td>{_format(row[c])}</td>" for c in shown) + "</tr>"
        for _, row in frame.iterrows()
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _summary(results: RunLike) -> str:
    per_config = results.per_config
    try:
        from undulate.metrics import summary_table

        frame = summary_table(per_config)
    except (ImportError, KeyError):
        frame = per_config
    return _table(frame)


def _outcomes(results: RunLike) -> str:
    per_trial = results.per_trial
    if "outcome" not in per_trial or len(per_trial) == 0:
        return "<p>No trial is stored.</p>"
    counts = per_trial.groupby(["config_index", "outcome"]).size().unstack(fill_value=0)
    counts = counts.reset_index()
    return _table(counts)


def _animations(
    results: RunLike, folder: Path, fps: float, on_step: Callable[[str], None]
) -> tuple[str, list[str]]:
    """An iframe per configuration showing its typical trial; notes for those not shown."""
    try:
        meshcat = new_meshcat(quiet=True)  # it records the files; nobody is to connect
    except MeshcatUnavailable as error:
        return "", [f"no animations: {error}"]
    folder.mkdir(parents=True, exist_ok=True)
    stale = folder / SCRIPT_FILE
    stale.unlink(missing_ok=True)
    parts, notes = [], []
    present = (
        set(results.per_config["config_index"].astype(int)) if len(results.per_config) else set()
    )
    configs = [c for c in results.configurations if c.index in present]
    for config in configs[:MAX_ANIMATIONS]:
        trial = typical_trial(results.per_trial, config.index)
        if trial is None:
            notes.append(f"configuration {config.index}: every trial failed; nothing to animate")
            continue
        on_step(f"animation of configuration {config.index}, trial {trial}")
        trajectory = results.trajectory(config.index, trial, derived=True)
        name = f"config_{config.index:04d}_trial_{trial:06d}.html"
        title = f"{configuration_name(config)}, trial {trial}: {trajectory.outcome.value}"
        try:
            view = view_trajectory(
                trajectory,
                trial_layout(config, trial),
                config.scenario.robot,
                html_path=folder / name,
                meshcat=meshcat,
                fps=fps,
                title=title,
                drag_anisotropy=drag_anisotropy(results, config),
            )
        except MissingChannelError as error:
            notes.append(f"configuration {config.index}: {error}")
            continue
        assert view.html_path is not None
        page = view.html_path.read_text(encoding="utf-8")
        view.html_path.write_text(share_script(page, folder), encoding="utf-8")
        remarks = "".join(f"<li>{html.escape(n)}</li>" for n in view.notes)
        parts.append(
            f'<section class="animation"><h3>{html.escape(title)}</h3>'
            f'<iframe src="{folder.name}/{name}" title="{html.escape(title)}" loading="lazy">'
            f'</iframe><p><a href="{folder.name}/{name}">open full window</a> · typical trial: '
            f"the one whose travel distance is nearest the configuration's median (the first "
            f"trial, if the record has no positions)</p>"
            + (f"<ul>{remarks}</ul>" if remarks else "")
            + "</section>"
        )
    if len(configs) > MAX_ANIMATIONS:
        notes.append(
            f"{len(configs) - MAX_ANIMATIONS} more configurations are not animated here; "
            "`undulate view RUN --config K --html FILE` writes any of them"
        )
    return "\n".join(parts), notes


def _run_facts(results: RunLike) -> str:
    info: dict[str, Any] = getattr(results, "info", {}) or {}
    facts = [
        ("scenario", results.scenario.name),
        ("backend", info.get("backend", "")),
        ("created", info.get("created", "")),
        ("run seed", info.get("seed", results.scenario.trials.seed)),
        *([("runs combined", ", ".join(info["parts"]))] if info.get("parts") else []),
        ("configurations", len(results.configurations)),
        ("trials per configuration", results.scenario.trials.count),
        ("trials stored", len(results.per_trial)),
        ("command", " ".join(info.get("command", []) or [])),
        ("overrides", " ".join(info.get("overrides", []) or []) or "none"),
    ]
    rows = "".join(f"<tr><th>{html.escape(k)}</th><td>{_format(v)}</td></tr>" for k, v in facts)
    return f'<table class="facts">{rows}</table>'


_STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1100px;
       padding: 1em 2em; color: #222; }
h1 { margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; font-size: 13px; margin: 0.5em 0; }
.wide { overflow-x: auto; }
th, td { border: 1px solid #ddd; padding: 2px 6px; text-align: right; }
table.facts th { text-align: left; background: #f6f6f6; } table.facts td { text-align: left; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(480px, 1fr));
           gap: 1.2em; }
figure { margin: 0; } figure img { width: 100%; max-width: 510px; border: 1px solid #eee; }
figcaption { font-size: 13px; color: #444; }
iframe { width: 100%; height: 460px; border: 1px solid #ccc; }
pre { background: #f6f6f6; padding: 0.8em; overflow: auto; font-size: 12px; max-height: 30em; }
.note { color: #8a5300; } #asset-status { font-size: 13px; color: #555; }
"""

#: Says on the page whether every figure loaded, so a report copied without its folder is obvious.
_ASSET_CHECK = """
<script>
window.addEventListener("load", function () {
  var images = Array.prototype.slice.call(document.querySelectorAll("figure img"));
  var missing = images.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var status = document.getElementById("asset-status");
  status.textContent = missing.length === 0
    ? "All " + images.length + " figures loaded."
    : missing.length + " of " + images.length + " figures could not be loaded (" +
      missing.map(function (i) { return i.getAttribute("src"); }).join(", ") +
      "): keep the report folder together.";
  status.setAttribute("data-missing", String(missing.length));
});
</script>
"""


def write_report(
    run: str | Path | RunLike,
    *,
    out_dir: str | Path | None = None,
    configs: Sequence[int] | None = None,
    fps: float = DEFAULT_FPS,
    on_step: Callable[[str], None] | None = None,
) -> Path:
    """Write RUN/report/index.html with everything beside it; returns the page's path.

    Args:
        run: a run directory (`undulate run` wrote it), or loaded results such as several
            runs that split one sweep (`undulate.combine_runs`).
        out_dir: the report folder (default RUN/report); it is rewritten.
        configs: configurations whose typical trials the curve figures show (default: spread).
        fps: animation frames per second of trial time.
        on_step: told, in a few words, what is being drawn next (progress).

    Meshcat is started here, in the calling thread, after the run has finished.
    """
    import yaml

    from undulate.results import load_run

    step = on_step or (lambda text: None)
    step("reading the run")
    results: RunLike
    if isinstance(run, str | Path):
        directory: Path | None = Path(run)
        results = load_run(run)
    else:
        directory, results = None, run
    folder = Path(out_dir) if out_dir is not None else Path(results.run_dir) / REPORT_DIR
    folder.mkdir(parents=True, exist_ok=True)

    shown = folder / "figures"
    if directory is not None:  # a run's figures live in it, and the report takes copies
        figures = render_figures(results, directory / "figures", configs=configs, on_step=step)
        shutil.rmtree(shown, ignore_errors=True)
        shown.mkdir()
        for paths in figures.written.values():
            for path in paths:
                shutil.copyfile(path, shown / path.name)
    else:
        shutil.rmtree(shown, ignore_errors=True)
        figures = render_figures(results, shown, configs=configs, on_step=step)
    figure_parts = []
    for name, paths in figures.written.items():
        info = FIGURES[name][0]
        png, svg = (f"figures/{p.name}" for p in paths)
        figure_parts.append(
            f'<figure id="{name}"><img src="{png}" alt="{html.escape(info.paper)}">'
            f"<figcaption><b>{html.escape(info.paper)}.</b> {html.escape(info.caption)} "
            f'<a href="{svg}">SVG</a></figcaption></figure>'
        )
    skipped = "".join(
        f"<li><b>{html.escape(FIGURES[n][0].paper)}</b> ({n}): {html.escape(r)}</li>"
        for n, r in figures.skipped.items()
    )

    tables = {"per_trial.csv": results.per_trial, "per_config.csv": results.per_config}
    for table, frame in tables.items():
        if directory is None:
            frame.to_csv(folder / table, index=False)
        elif (directory / table).exists():
            shutil.copyfile(directory / table, folder / table)
    animations, animation_notes = _animations(results, folder / "animations", fps, step)
    notes = "".join(f'<li class="note">{html.escape(n)}</li>' for n in animation_notes)
    scenario_yaml = yaml.safe_dump(results.scenario.resolved_dict(), sort_keys=False)
    try:
        version = importlib.metadata.version("undulate")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"

    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{html.escape(results.scenario.name)}: undulate report</title>
<style>{_STYLE}</style></head>
<body>
<h1>{html.escape(results.scenario.name)}</h1>
<p>{html.escape(results.scenario.description)}</p>
{_run_facts(results)}

<h2 id="summary">Summary</h2>
<p>One row per configuration (sweep point); the column definitions are in the project's
docs/metrics.md. The full tables: <a href="per_config.csv">per_config.csv</a>,
<a href="per_trial.csv">per_trial.csv</a>.</p>
<div class="wide">{_summary(results)}</div>
<h3>Outcomes</h3>
{_outcomes(results)}

<h2 id="figures">Figures</h2>
<div class="figures">
{"".join(figure_parts) or "<p>No figure could be drawn from this run.</p>"}
</div>
{f"<p>Not drawn, for lack of data:</p><ul>{skipped}</ul>" if skipped else ""}

<h2 id="animations">Animations</h2>
<p>A typical trial of each configuration, replayed from its stored trajectory (drag to turn the
view, scroll to zoom; "Open Controls" holds the animation's play and time controls).</p>
{animations or "<p>No configuration has a trajectory that can be animated.</p>"}
{f"<ul>{notes}</ul>" if notes else ""}

<h2 id="scenario">Scenario</h2>
<p>The resolved scenario (every default filled in), as stored in the run directory.</p>
<pre>{html.escape(scenario_yaml)}</pre>

<hr><p id="asset-status">Checking the figures…</p>
<p style="font-size:12px;color:#777">Written by undulate {html.escape(version)}.</p>
{_ASSET_CHECK}
</body></html>
"""
    index = folder / "index.html"
    index.write_text(page, encoding="utf-8")
    return index
