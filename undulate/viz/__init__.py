"""Seeing a run: Meshcat views of any backend's trajectories, the paper's figures, a report.

Nothing heavy is imported here: matplotlib and pydrake load when a function needs them.
Meshcat calls belong in the thread that created the Meshcat, after the trials have finished.
"""

from undulate.viz.figures import FIGURES, FigureSet, FigureSkipped, render_figures, write_figures
from undulate.viz.meshcat_view import (
    MeshcatUnavailable,
    RunViewer,
    TrajectoryView,
    ViewError,
    view_run,
    view_trajectory,
)
from undulate.viz.report import write_report

__all__ = [
    "FIGURES",
    "FigureSet",
    "FigureSkipped",
    "MeshcatUnavailable",
    "RunViewer",
    "TrajectoryView",
    "ViewError",
    "render_figures",
    "view_run",
    "view_trajectory",
    "write_figures",
    "write_report",
]
