"""The report and a static Meshcat page as a person sees them: in headless Chromium, offline.

Needs Debian's chromium at /usr/bin/chromium (CI: `apt-get install -y chromium`); skipped
without it. Every page is opened with the network made unreachable (a dead proxy and a
resolver that finds nothing), so a page that needed anything from outside would show it.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from undulate.scenario import TrialSpec, configurations, validate_scenario
from undulate.viz import view_trajectory, write_report
from undulate.viz.meshcat_view import ROOT, _with_caption

from .synthetic import scenario_data, synthetic_trajectory

CHROMIUM = Path("/usr/bin/chromium")

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.drake,
    pytest.mark.skipif(
        not CHROMIUM.exists(),
        reason="needs Debian's chromium at /usr/bin/chromium (apt-get install -y chromium)",
    ),
]

#: Virtual time the page gets before the capture [ms]: enough for the script to build the scene
#: and the first animation frames; software WebGL renders every frame, so more is only slower.
BUDGET_MS = 2500


def chromium(url: str, profile: Path, *, screenshot: Path | None = None, size=(1000, 700)) -> str:
    """Open `url` headless, offline; return the DOM after the budget (or take a screenshot)."""
    args = [
        str(CHROMIUM),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={profile}",
        f"--window-size={size[0]},{size[1]}",
        f"--virtual-time-budget={BUDGET_MS}",
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
        "--hide-scrollbars",
        "--proxy-server=http://127.0.0.1:9",
        "--host-resolver-rules=MAP * ~NOTFOUND",
    ]
    args.append(f"--screenshot={screenshot}" if screenshot is not None else "--dump-dom")
    done = subprocess.run(args + [url], capture_output=True, text=True, timeout=180)
    if screenshot is not None:
        assert screenshot.exists(), f"chromium wrote no screenshot:\n{done.stderr[-2000:]}"
    return done.stdout


def pixels(path: Path) -> np.ndarray:
    import matplotlib.image

    return matplotlib.image.imread(path)[..., :3]


def warm(image: np.ndarray) -> np.ndarray:
    """Pixels of the robot's orange and red, even in shade: red exceeds blue by 0.15 or more.

    The floor and background are grey (red = blue to within a few hundredths) and the boulders
    and walls blue or teal (blue above red), so nothing else in the scene passes.
    """
    return image[..., 0] - image[..., 2] > 0.15


@pytest.fixture(scope="module")
def config():
    return configurations(validate_scenario(scenario_data([0.65], 2, cycles=4), "test"))[0]


def test_a_static_meshcat_page_shows_the_robot_in_the_terrain(config, tmp_path) -> None:
    trajectory = synthetic_trajectory(config, TrialSpec(0, 0, 3))
    view = view_trajectory(
        trajectory, config.layout(), config.scenario.robot, html_path=tmp_path / "robot.html"
    )
    # The same page with the robot hidden: where the two differ is where the robot is drawn.
    view.meshcat.SetProperty(f"{ROOT}/robot", "visible", False)
    hidden = tmp_path / "hidden.html"
    caption = re.search(r"<title>(.*?)</title>", view.html_path.read_text()).group(1)
    hidden.write_text(_with_caption(view.meshcat.StaticHtml(), caption, view.notes))

    shots = {}
    for page in (view.html_path, hidden):
        shots[page.stem] = tmp_path / f"{page.stem}.png"
        chromium(page.as_uri(), tmp_path / f"profile-{page.stem}", screenshot=shots[page.stem])
    with_robot, without = pixels(shots["robot"]), pixels(shots["hidden"])

    assert with_robot.std() > 0.03, "the 3D view is blank"
    assert len(np.unique((with_robot * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 100
    differs = np.abs(with_robot - without).max(axis=-1) > 0.1
    assert differs.sum() > 150, f"only {differs.sum()} pixels show the robot"
    assert warm(with_robot)[differs].mean() > 0.7, "what differs is not the robot's color"
    assert warm(without).sum() < 0.01 * warm(with_robot).sum()


def test_the_report_shows_its_figures_and_its_animations_offline(swept_run, tmp_path) -> None:
    index = write_report(swept_run, out_dir=tmp_path / "report")

    dom = chromium(index.as_uri(), tmp_path / "profile-dom")
    status = re.search(r'<p id="asset-status"[^>]*data-missing="(\d+)"[^>]*>(.*?)</p>', dom)
    assert status is not None, "the page's load check did not run"
    assert status.group(1) == "0", status.group(2)
    assert re.fullmatch(r"All \d+ figures loaded\.", status.group(2))

    # The same page with its figures folder gone (as if the report were split): the two
    # screenshots differ where the figures are, and the figure-less page says what is missing.
    shown, gone = tmp_path / "shown.png", tmp_path / "gone.png"
    chromium(index.as_uri(), tmp_path / "profile-shown", screenshot=shown, size=(1200, 2400))
    (index.parent / "figures").rename(index.parent / "elsewhere")
    chromium(index.as_uri(), tmp_path / "profile-gone", screenshot=gone, size=(1200, 2400))
    dom = chromium(index.as_uri(), tmp_path / "profile-dom-gone")
    (index.parent / "elsewhere").rename(index.parent / "figures")
    with_figures, without = pixels(shown), pixels(gone)
    differs = (np.abs(with_figures - without).max(axis=-1) > 0.1).mean()
    assert differs > 0.1, f"the figures change only {differs:.1%} of the page"
    assert "could not be loaded" in dom and "keep the report folder together" in dom
    # Without the figures the animations move up into the screenshot: the robot is in them.
    assert warm(without).sum() > 100, "the embedded animations show no robot"
