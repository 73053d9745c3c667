"""The progress bar of a run: trials done, failed, rate, time left (rich, on stderr)."""

from __future__ import annotations

from types import TracebackType
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text


class _RateColumn(ProgressColumn):
    """Trials per second, or per minute when slower than one a second."""

    def render(self, task: Task) -> Text:
        speed = task.finished_speed or task.speed
        if not speed:
            return Text("-- trials/s", style="progress.data.speed")
        if speed < 1.0:
            return Text(f"{speed * 60:.1f} trials/min", style="progress.data.speed")
        return Text(f"{speed:.1f} trials/s", style="progress.data.speed")


class RunProgress:
    """A progress bar over the trials of one run (a no-op when disabled).

    `done` counts trials stored before this call (a resumed run starts part-way).
    """

    def __init__(
        self,
        total: int,
        done: int = 0,
        failed: int = 0,
        enabled: bool = True,
        label: str = "trials",
    ) -> None:
        self.enabled = enabled
        self.failed = failed
        self.console = Console(stderr=True)
        self._progress: Progress | None = None
        self._task: Any = None
        self._total, self._done, self._label = total, done, label

    def __enter__(self) -> RunProgress:
        if self.enabled:
            self._progress = Progress(
                TextColumn("[progress.description]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("[red]{task.fields[failed]} failed"),
                _RateColumn(),
                TimeElapsedColumn(),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=self.console,
            )
            self._progress.start()
            self._task = self._progress.add_task(
                self._label, total=self._total, completed=self._done, failed=self.failed
            )
        return self

    def advance(self, trials: int, failed: int) -> None:
        """Count `trials` more stored trials, `failed` of them failed."""
        self.failed += failed
        if self._progress is not None:
            self._progress.update(self._task, advance=trials, failed=self.failed)

    def print(self, text: str) -> None:
        """A line above the bar (or on stderr when the bar is off)."""
        self.console.print(text, highlight=False)

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()
