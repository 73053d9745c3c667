"""One Meshcat adapter for every backend: a Trajectory, its TerrainLayout and the RobotSpec in 3D.

The scene is built from plain data only (the trajectory record, the layout and the robot's
dimensions), so a Drake run, an RFT run and a replayed hardware log look the same. Drake's
Meshcat (`pydrake.geometry.Meshcat`) serves the scene live and records the motion as an
animation; `StaticHtml()` turns the recording into one self-contained HTML file.

Meshcat must be driven from the thread that created it: call these functions after the trials
have finished, in the main process, never inside a worker.
"""

from __future__ import annotations

import dataclasses
import html
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from undulate.terrain.layout import BoulderRow, TerrainLayout
from undulate.trajectory import MissingChannelError, Trajectory

if TYPE_CHECKING:
    from undulate.scenario.configuration import Configuration
    from undulate.scenario.schema import RobotSpec

#: Animation frames per second of trial time; the animation plays in real time.
DEFAULT_FPS = 30.0
#: Meshcat path under which everything this module draws lives.
ROOT = "/undulate"

FLOOR_THICKNESS_M = 0.01
WALL_THICKNESS_M = 0.01
#: Body points whose z never leaves this band are a planar model's (RFT) [m].
PLANAR_TOLERANCE_M = 1e-9

# Colors (r, g, b, a): robot warm, terrain cool, so a screenshot can tell them apart.
HEAD_RGBA = (0.85, 0.10, 0.10, 1.0)
MODULE_RGBA = (0.95, 0.55, 0.10, 1.0)
COM_RGBA = (0.85, 0.10, 0.10, 1.0)
FLOOR_RGBA = (0.78, 0.80, 0.82, 1.0)
WALL_RGBA = (0.55, 0.62, 0.70, 0.25)
#: Floor shading of a drag landscape: lowest xi light, highest xi dark (no warm colors).
DRAG_LOW_RGB = (0.95, 0.96, 0.97)
DRAG_HIGH_RGB = (0.10, 0.22, 0.45)
#: Samples of xi(x) per base lattice constant on the shaded floor.
DRAG_SAMPLES_PER_SPACING = 24
BOULDER_RGBA = {
    int(BoulderRow.BASE): (0.35, 0.45, 0.60, 1.0),
    int(BoulderRow.PERTURBING): (0.20, 0.60, 0.55, 1.0),
}


@dataclasses.dataclass
class TrajectoryView:
    """What `view_trajectory` drew.

    Attributes:
        meshcat: the `pydrake.geometry.Meshcat` holding the scene; keep it alive to keep serving.
        url: where a browser can watch it live.
        html_path: the self-contained HTML animation, if one was written.
        notes: what could not be shown and why (missing channels, planar body, ...).
        duration_s: length of the animation [s].
    """

    meshcat: Any
    url: str
    html_path: Path | None
    notes: list[str]
    duration_s: float


class MeshcatUnavailable(ImportError):
    """Drake (which provides Meshcat) is not installed."""


def new_meshcat(*, quiet: bool = False) -> Any:
    """A new `pydrake.geometry.Meshcat` serving on the first free port from 7000.

    `quiet` silences Drake's "Meshcat listening at ..." line: for a Meshcat that only
    records an animation into a static HTML file, no browser is meant to connect.
    """
    try:
        from pydrake.geometry import Meshcat
    except ImportError as error:
        raise MeshcatUnavailable(
            f"the 3D views use Drake's Meshcat, and Drake is not installed ({error}); "
            "install it with: pip install 'undulate[drake]'"
        ) from None
    if not quiet:
        return Meshcat()
    import logging

    drake_log = logging.getLogger("drake")  # where pydrake sends its C++ log lines
    previous = drake_log.level
    drake_log.setLevel(logging.WARNING)
    try:
        return Meshcat()
    finally:
        drake_log.setLevel(previous)


def module_frames(body_points_m: NDArray[np.floating]) -> NDArray[np.floating]:
    """Orientation of each module from the module centers of a chain.

    A module's long axis points toward the head along the chain's local tangent, estimated by
    the central difference of its neighbours' centers (one-sided at the head and the tail);
    its lateral axis stays horizontal (a record of centers carries no roll).

    Args:
        body_points_m: (F, P, 3) module centers, head first [m], P >= 2.

    Returns:
        (F, P, 3, 3) rotation matrices whose columns are the module's x (toward the head),
        y (left) and z (up) axes in the world frame.
    """
    p = np.asarray(body_points_m, dtype=float)
    tangent = np.empty_like(p)
    tangent[:, 1:-1] = p[:, :-2] - p[:, 2:]
    tangent[:, 0] = p[:, 0] - p[:, 1]
    tangent[:, -1] = p[:, -2] - p[:, -1]
    x_axis = _normalized(tangent, fallback=np.array([1.0, 0.0, 0.0]))
    up = np.array([0.0, 0.0, 1.0])
    y_axis = _normalized(np.cross(up, x_axis), fallback=np.array([0.0, 1.0, 0.0]))
    z_axis = np.cross(x_axis, y_axis)
    return np.stack([x_axis, y_axis, z_axis], axis=-1)


def _normalized(v: NDArray[np.floating], fallback: NDArray[np.floating]) -> NDArray[np.floating]:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    safe = np.where(norm > 1e-12, norm, 1.0)
    return np.where(norm > 1e-12, v / safe, fallback)


def frame_indices(
    time_s: NDArray[np.floating], fps: float
) -> tuple[NDArray[np.intp], NDArray[np.floating]]:
    """The samples shown at `fps` frames per second of trial time.

    Returns:
        (F,) index of the sample nearest each frame time, and (F,) the frame times [s]
        (from the first to the last sample).
    """
    t0, t1 = float(time_s[0]), float(time_s[-1])
    n_frames = max(int(math.floor((t1 - t0) * fps)) + 1, 1)
    frame_times = t0 + np.arange(n_frames) / fps
    right = np.clip(np.searchsorted(time_s, frame_times), 1, max(len(time_s) - 1, 1))
    left = right - 1
    if len(time_s) == 1:
        return np.zeros(n_frames, dtype=np.intp), frame_times
    nearer_left = (frame_times - time_s[left]) <= (time_s[right] - frame_times)
    return np.where(nearer_left, left, right).astype(np.intp), frame_times


def hold_last_finite(points_m: NDArray[np.floating]) -> tuple[NDArray[np.floating], int]:
    """Fill gaps (NaN samples, e.g. occluded markers) with each point's last known position.

    Args:
        points_m: (F, P, 3) positions [m]; a point is missing in a frame if any coordinate is NaN.

    Returns:
        (F, P, 3) positions with every gap held at the point's previous position (its first
        known one before it was first seen), and the number of frames that had a gap. A point
        never seen stays NaN.
    """
    finite = np.isfinite(points_m).all(axis=-1)
    frames = np.arange(points_m.shape[0])[:, None]
    last = np.maximum.accumulate(np.where(finite, frames, -1), axis=0)
    last = np.where(last < 0, finite.argmax(axis=0)[None, :], last)
    held = np.take_along_axis(points_m, last[..., None], axis=0)
    return held, int((~finite).any(axis=1).sum())


def _rgba(values: Sequence[float]) -> Any:
    from pydrake.geometry import Rgba

    return Rgba(*values)


def _transform(
    rotation: NDArray[np.floating] | None, position: Sequence[float] | NDArray[np.floating]
) -> Any:
    from pydrake.math import RigidTransform, RotationMatrix

    p: Any = np.asarray(position, dtype=float)
    if rotation is None:
        return RigidTransform(p)
    r: Any = np.asarray(rotation, dtype=float)
    return RigidTransform(RotationMatrix(r), p)


def draw_terrain(meshcat: Any, layout: TerrainLayout, x_range_m: tuple[float, float]) -> None:
    """The floor, the two walls and every boulder at its true height.

    A boulder is a whole sphere centered where the layout says (often below z = 0); the opaque
    floor slab whose top is z = 0 hides the part below the floor, leaving the spherical cap.

    Args:
        meshcat: the `pydrake.geometry.Meshcat` to draw into.
        layout: the channel and its boulders.
        x_range_m: the x extent the floor must cover (the channel and wherever the robot went) [m].
    """
    from pydrake.geometry import Box, Sphere

    x_lo, x_hi = x_range_m
    half_width = layout.channel_width_m / 2.0
    floor_width = layout.channel_width_m + 2.0 * WALL_THICKNESS_M + 0.2
    meshcat.SetObject(
        f"{ROOT}/terrain/floor", Box(x_hi - x_lo, floor_width, FLOOR_THICKNESS_M), _rgba(FLOOR_RGBA)
    )
    meshcat.SetTransform(
        f"{ROOT}/terrain/floor", _transform(None, [(x_lo + x_hi) / 2, 0.0, -FLOOR_THICKNESS_M / 2])
    )
    for side, sign in (("left", 1.0), ("right", -1.0)):
        path = f"{ROOT}/terrain/wall_{side}"
        meshcat.SetObject(
            path,
            Box(layout.channel_length_m, WALL_THICKNESS_M, layout.wall_height_m),
            _rgba(WALL_RGBA),
        )
        center = [
            layout.channel_length_m / 2,
            sign * (half_width + WALL_THICKNESS_M / 2),
            layout.wall_height_m / 2,
        ]
        meshcat.SetTransform(path, _transform(None, center))
    for i in range(layout.n_boulders):
        path = f"{ROOT}/terrain/boulders/{i:04d}"
        row = int(layout.boulder_rows[i])
        color = BOULDER_RGBA.get(row, BOULDER_RGBA[int(BoulderRow.BASE)])
        meshcat.SetObject(path, Sphere(float(layout.boulder_radii_m[i])), _rgba(color))
        meshcat.SetTransform(path, _transform(None, layout.boulder_centers_m[i]))


def draw_drag_landscape(
    meshcat: Any,
    drag_anisotropy: Callable[[NDArray[np.floating]], NDArray[np.floating]],
    layout: TerrainLayout,
    x_range_m: tuple[float, float],
) -> None:
    """Shade the channel floor by the drag anisotropy xi(x) an RFT model used (dark = high xi).

    Args:
        meshcat: the `pydrake.geometry.Meshcat` to draw into.
        drag_anisotropy: xi(x) [-] at positions x [m].
        layout: the channel (its width and base lattice constant a).
        x_range_m: the x extent to shade [m].
    """
    spacing = layout.base_spacing_m if math.isfinite(layout.base_spacing_m) else 0.05
    n = max(int((x_range_m[1] - x_range_m[0]) / spacing * DRAG_SAMPLES_PER_SPACING) + 1, 2)
    x = np.linspace(x_range_m[0], x_range_m[1], n)
    xi = np.asarray(drag_anisotropy(x), dtype=float)
    span = float(np.ptp(xi))
    level = (xi - xi.min()) / span if span > 0 else np.full_like(xi, 0.5)
    colors = (
        np.array(DRAG_LOW_RGB)[:, None] * (1 - level) + np.array(DRAG_HIGH_RGB)[:, None] * level
    )
    half = layout.channel_width_m / 2.0
    vertices = np.zeros((3, 2 * n))
    vertices[0] = np.repeat(x, 2)
    vertices[1] = np.tile([-half, half], n)
    vertices[2] = 0.0005  # just above the floor slab's top
    i = 2 * np.arange(n - 1)
    faces = np.concatenate([np.stack([i, i + 2, i + 1]), np.stack([i + 1, i + 2, i + 3])], axis=1)
    meshcat.SetTriangleColorMesh(
        f"{ROOT}/terrain/drag_landscape",
        np.asfortranarray(vertices),
        np.asfortranarray(faces.astype(np.int32)),
        np.asfortranarray(np.repeat(colors, 2, axis=1)),
    )


def _x_extent(trajectory: Trajectory, layout: TerrainLayout) -> tuple[float, float]:
    """Floor extent [m]: the channel plus wherever any body point or the COM went, with margin."""
    lo, hi = 0.0, layout.channel_length_m
    for channel in (trajectory.body_points_m, trajectory.com_m):
        if channel is not None and channel.size:
            xs = np.asarray(channel)[..., 0]
            finite = xs[np.isfinite(xs)]
            if finite.size:
                lo, hi = min(lo, float(finite.min())), max(hi, float(finite.max()))
    margin = 0.1
    return lo - margin, hi + margin


def _camera(meshcat: Any, trajectory: Trajectory, layout: TerrainLayout) -> None:
    """An oblique view from above and beside the channel, framing where the robot went."""
    points = trajectory.body_points_m if trajectory.body_points_m is not None else trajectory.com_m
    if points is not None and np.isfinite(points[..., 0]).any():
        xs = np.asarray(points)[..., 0]
        lo, hi = float(np.nanmin(xs)), float(np.nanmax(xs))
    else:
        lo, hi = 0.0, layout.channel_length_m
    span = max(hi - lo, 0.5)
    center = np.array([(lo + hi) / 2.0, 0.0, 0.0])
    meshcat.SetCameraPose(center + np.array([-0.15 * span, -0.45 * span, 0.55 * span]), center)


def view_trajectory(
    trajectory: Trajectory,
    layout: TerrainLayout,
    robot: RobotSpec,
    *,
    html_path: str | Path | None = None,
    meshcat: Any | None = None,
    fps: float = DEFAULT_FPS,
    title: str | None = None,
    drag_anisotropy: Callable[[NDArray[np.floating]], NDArray[np.floating]] | None = None,
) -> TrajectoryView:
    """Draw the terrain and animate the robot's modules along the trajectory's time line.

    Body points drive one box per module, oriented along the chain. A record without body
    points but with a center of mass shows the COM as a marker (and says so in `notes`); a
    record with neither cannot be shown and raises `MissingChannelError`. Body points that
    all lie at z = 0 come from a planar model (RFT): the modules are drawn resting on the floor.

    Args:
        trajectory: the record to show.
        layout: the terrain the trial ran in (`config.layout(...)`).
        robot: module dimensions (`scenario.robot`).
        html_path: if given, also write a self-contained HTML animation there.
        meshcat: an existing `pydrake.geometry.Meshcat` to draw into (it is cleared first);
            by default a new one is started.
        fps: animation frames per second of trial time.
        title: a caption shown over the animation.
        drag_anisotropy: xi(x) [-] at x [m] of an RFT run, shading the floor (dark = high).

    Returns:
        The view: the Meshcat instance (keep it alive to keep serving), its URL, the HTML path
        and the notes.
    """
    if trajectory.body_points_m is None and trajectory.com_m is None:
        raise MissingChannelError(["body_points_m", "com_m"], _source(trajectory))
    if meshcat is None:
        meshcat = new_meshcat()
    meshcat.Delete(ROOT)
    meshcat.DeleteRecording()
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)

    notes: list[str] = []
    extent = _x_extent(trajectory, layout)
    draw_terrain(meshcat, layout, extent)
    if drag_anisotropy is not None:
        draw_drag_landscape(meshcat, drag_anisotropy, layout, extent)
    indices, frame_times = frame_indices(trajectory.time_s, fps)
    frame_times = frame_times - frame_times[0]
    if trajectory.body_points_m is not None:
        source = str(trajectory.attrs.get("body_points_source", ""))
        if source.endswith("_kinematics"):
            notes.append(
                f"the body points come from {source.replace('_', ' ')} (the log has no "
                "positions): the shape is the one the angles imply, placed at the origin"
            )
        if "body_points_m" in trajectory.attrs.get("derived_channels", ()):
            notes.append(
                f"the body points are rebuilt by the {trajectory.attrs.get('backend', '')} "
                "backend from the stored center path (the run did not record them)"
            )
        notes += _animate_modules(meshcat, trajectory, robot, indices, frame_times, fps)
    else:
        notes.append(
            f"{_source(trajectory)} has no body_points_m channel: the modules cannot be drawn; "
            "the red marker is the center of mass"
        )
        _animate_com(meshcat, trajectory, robot, indices, frame_times, fps)
    if trajectory.com_m is not None:
        _draw_com_path(meshcat, trajectory.com_m)
    _camera(meshcat, trajectory, layout)

    written: Path | None = None
    if html_path is not None:
        written = Path(html_path)
        written.parent.mkdir(parents=True, exist_ok=True)
        caption = title or _default_title(trajectory)
        written.write_text(_with_caption(meshcat.StaticHtml(), caption, notes), encoding="utf-8")
    return TrajectoryView(
        meshcat=meshcat,
        url=meshcat.web_url(),
        html_path=written,
        notes=notes,
        duration_s=float(frame_times[-1]),
    )


def _animate_modules(
    meshcat: Any,
    trajectory: Trajectory,
    robot: RobotSpec,
    indices: NDArray[np.intp],
    frame_times: NDArray[np.floating],
    fps: float,
) -> list[str]:
    from pydrake.geometry import Box

    assert trajectory.body_points_m is not None
    notes = []
    points, gaps = hold_last_finite(np.array(trajectory.body_points_m[indices], dtype=float))
    seen = np.isfinite(points).all(axis=(0, 2))
    if not seen.any():
        raise MissingChannelError(["body_points_m (every sample is NaN)"], _source(trajectory))
    if gaps:
        notes.append(f"{gaps} frames have gaps in the body points: the last known pose is held")
    if not seen.all():
        notes.append(f"body points {np.flatnonzero(~seen).tolist()} are never seen: not drawn")
    n_points = points.shape[1]
    if n_points != robot.n_modules:
        notes.append(
            f"the record has {n_points} body points but the robot has {robot.n_modules} modules; "
            "one box is drawn per body point"
        )
    if np.all(np.abs(np.nan_to_num(points[..., 2])) <= PLANAR_TOLERANCE_M):
        points[..., 2] = robot.module_height_m / 2.0
        notes.append("planar body points (z = 0): the modules are drawn resting on the floor")
    if n_points >= 2:
        rotations = module_frames(points)
    else:
        rotations = np.broadcast_to(np.eye(3), (*points.shape[:2], 3, 3))
    box = Box(robot.module_length_m, robot.module_width_m, robot.module_height_m)
    shown = np.flatnonzero(seen)
    paths = {i: f"{ROOT}/robot/module_{i:02d}" for i in shown}
    for i, path in paths.items():
        meshcat.SetObject(path, box, _rgba(HEAD_RGBA if i == 0 else MODULE_RGBA))
        meshcat.SetTransform(path, _transform(rotations[0, i], points[0, i]))
    _record(
        meshcat,
        fps,
        frame_times,
        lambda frame, time_s: [
            meshcat.SetTransform(
                path,
                _transform(rotations[frame, i], points[frame, i]),
                time_in_recording=time_s,
            )
            for i, path in paths.items()
        ],
    )
    return notes


def _animate_com(
    meshcat: Any,
    trajectory: Trajectory,
    robot: RobotSpec,
    indices: NDArray[np.intp],
    frame_times: NDArray[np.floating],
    fps: float,
) -> None:
    from pydrake.geometry import Sphere

    assert trajectory.com_m is not None
    com = hold_last_finite(np.array(trajectory.com_m[indices], dtype=float)[:, None, :])[0][:, 0]
    if not np.isfinite(com).all():
        raise MissingChannelError(["com_m (every sample is NaN)"], _source(trajectory))
    com[..., 2] = np.maximum(np.nan_to_num(com[..., 2]), robot.module_height_m / 2.0)
    path = f"{ROOT}/robot/com"
    meshcat.SetObject(path, Sphere(robot.module_width_m), _rgba(COM_RGBA))
    meshcat.SetTransform(path, _transform(None, com[0]))
    _record(
        meshcat,
        fps,
        frame_times,
        lambda frame, time_s: meshcat.SetTransform(
            path, _transform(None, com[frame]), time_in_recording=time_s
        ),
    )


def _record(meshcat: Any, fps: float, frame_times: NDArray[np.floating], set_frame: Any) -> None:
    """Record one call of `set_frame(frame_index, time_in_recording_s)` per frame; publish, looping.

    The recording files an event under frame floor(time * fps); frame k is given the time
    (k + 1/2) / fps, so rounding can never file two frames under one number and skip one.
    """
    from pydrake.geometry import MeshcatAnimation

    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
    for frame in range(len(frame_times)):
        set_frame(frame, (frame + 0.5) / fps)
    meshcat.StopRecording()
    animation = meshcat.get_mutable_recording()
    animation.set_loop_mode(MeshcatAnimation.LoopMode.kLoopRepeat)
    animation.set_autoplay(True)
    meshcat.PublishRecording()


def _draw_com_path(meshcat: Any, com_m: NDArray[np.floating]) -> None:
    """The center of mass's path, drawn just above the floor."""
    path = np.array(com_m, dtype=float)
    path = path[np.all(np.isfinite(path), axis=1)]
    if len(path) < 2:
        return
    path[:, 2] = 0.002
    meshcat.SetLine(f"{ROOT}/com_path", np.asfortranarray(path.T), 2.0, _rgba((0.1, 0.1, 0.1, 1.0)))


def _source(trajectory: Trajectory) -> str:
    attrs = trajectory.attrs
    if "config_index" in attrs and "trial_index" in attrs:
        return f"configuration {attrs['config_index']} trial {attrs['trial_index']}"
    return str(attrs.get("source", "this trajectory"))


def _default_title(trajectory: Trajectory) -> str:
    backend = trajectory.attrs.get("backend", "")
    parts = [_source(trajectory), f"outcome: {trajectory.outcome.value} ({trajectory.reason})"]
    if backend:
        parts.insert(1, f"backend: {backend}")
    return ", ".join(parts)


def _with_caption(page: str, caption: str, notes: Sequence[str]) -> str:
    """The static page with a caption box (and any notes) over the 3D view and a page title."""
    lines = [f"<b>{html.escape(caption)}</b>"] + [html.escape(note) for note in notes]
    box = (
        '<div id="undulate-caption" style="position:fixed;left:8px;bottom:8px;max-width:60vw;'
        "padding:4px 8px;background:rgba(255,255,255,0.85);font:12px sans-serif;"
        'border-radius:4px;z-index:10">' + "<br>".join(lines) + "</div>\n"
    )
    page = page.replace("<title>Drake MeshCat</title>", f"<title>{html.escape(caption)}</title>", 1)
    marker = page.rfind("</body>")
    if marker < 0:
        return page + box
    return page[:marker] + box + page[marker:]


class ViewError(LookupError):
    """The run directory has no such configuration or trial to show."""


def view_run(
    run_dir: str | Path,
    config_index: int = 0,
    trial_index: int | None = None,
    *,
    html_path: str | Path | None = None,
    meshcat: Any | None = None,
    fps: float = DEFAULT_FPS,
) -> TrajectoryView:
    """Replay one stored trial of a run in Meshcat (`undulate view RUN [--config K] [--trial I]`).

    Args:
        run_dir: a run directory of any backend.
        config_index: the configuration (sweep point).
        trial_index: the trial; default the configuration's typical trial (the one whose travel
            distance is nearest the median).
        html_path: also write a self-contained HTML animation there (`--html FILE`).
        meshcat: an existing Meshcat to draw into; default a new one.
        fps: animation frames per second of trial time.

    Returns:
        The view; keep it (its Meshcat) alive while a browser watches `view.url`.
    """
    from undulate.results import load_run

    results = load_run(run_dir)
    if meshcat is None and html_path is not None:
        meshcat = new_meshcat(quiet=True)  # it only records the file; nobody is to connect
    return _view_stored(
        results,
        config_index,
        trial_index,
        lambda: results.per_trial,
        html_path=html_path,
        meshcat=meshcat,
        fps=fps,
    )


def _view_stored(
    results: Any,
    config_index: int,
    trial_index: int | None,
    per_trial: Callable[[], Any],
    **view: Any,
) -> TrajectoryView:
    """Show a stored trial; `per_trial()` gives the table the typical trial is chosen from."""
    from undulate.viz.selection import configuration_name, trial_layout, typical_trial

    by_index = {c.index: c for c in results.configurations}
    if config_index not in by_index:
        raise ViewError(
            f"{results.run_dir}: no configuration {config_index}; it has 0 to {len(by_index) - 1}"
        )
    config = by_index[config_index]
    if trial_index is None:
        trial_index = typical_trial(per_trial(), config_index)
        if trial_index is None:
            raise ViewError(
                f"{results.run_dir}: configuration {config_index} has no stored trial that did "
                "not fail"
            )
    try:
        trajectory = results.trajectory(config_index, trial_index, derived=True)
    except KeyError as error:
        raise ViewError(str(error.args[0]) if error.args else str(error)) from None
    title = (
        f"{results.scenario.name}: {configuration_name(config)}, trial "
        f"{trial_index}, {trajectory.attrs.get('backend', results.backend)}: "
        f"{trajectory.outcome.value} ({trajectory.reason})"
    )
    return view_trajectory(
        trajectory,
        trial_layout(config, trial_index),
        config.scenario.robot,
        title=title,
        drag_anisotropy=drag_anisotropy(results, config),
        **view,
    )


class RunViewer:
    """Each configuration's typical trial in one Meshcat as soon as its trials are stored.

    An `on_config_complete` callback for `undulate.api.run` (`undulate run --visualize` with
    any backend): `api.run` calls it in the main thread after storing a configuration's last
    trial, so Meshcat is never touched from a worker. The typical trial is chosen from that
    configuration's trials alone, so each call costs one configuration, not the whole run.
    """

    def __init__(
        self, run_dir: str | Path, *, meshcat: Any | None = None, fps: float = DEFAULT_FPS
    ):
        if meshcat is None:
            meshcat = new_meshcat()
        self.run_dir = Path(run_dir)
        self.meshcat = meshcat
        self.fps = fps

    @property
    def url(self) -> str:
        """Where a browser can watch."""
        return str(self.meshcat.web_url())

    def __call__(self, config: Configuration, rows: Any = None) -> TrajectoryView:
        """Show `config`'s typical trial (`rows`, the per-configuration summary, is not needed)."""
        from undulate.metrics import build_tables
        from undulate.results import load_run

        results = load_run(self.run_dir)

        def per_trial() -> Any:
            return build_tables([(config, results.trajectories(config.index))])[0]

        return _view_stored(
            results, config.index, None, per_trial, meshcat=self.meshcat, fps=self.fps
        )


def drag_anisotropy(
    results: Any, config: Configuration
) -> Callable[[NDArray[np.floating]], NDArray[np.floating]] | None:
    """ξ(x) of a configuration for the views: what its backend attached to the run, else None.

    The data comes from the run directory (`undulate.viz.overlays`); RFT attaches its
    landscape, so no view builds a backend.
    """
    from undulate.viz.overlays import configuration_data, sampled_drag_anisotropy

    return sampled_drag_anisotropy(configuration_data(results.run_dir, config.index))
