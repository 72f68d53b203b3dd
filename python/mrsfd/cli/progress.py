"""Progress on the terminal (rich): a bar on stderr, the study's steps and the sweep's
points on stdout. Nothing when it is not a terminal or rich is missing."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any


class _progress:
    """A rich progress bar on stderr when it is a terminal; nothing otherwise."""

    def __init__(self, enabled: bool, what: str, total: int) -> None:
        self.enabled = enabled and sys.stderr.isatty()
        self.what, self.total = what, total
        self.bar: Any = None

    def __enter__(self) -> Callable[[], None]:
        if not self.enabled:
            return lambda: None
        try:
            from rich.console import Console
            from rich.progress import BarColumn, Progress, SpinnerColumn, TimeElapsedColumn
        except ImportError:
            return lambda: None
        self.bar = Progress(
            SpinnerColumn(),
            "[progress.description]{task.description}",
            BarColumn(),
            "{task.completed}/{task.total}",
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        self.bar.start()
        task = self.task = self.bar.add_task(self.what, total=self.total)
        return lambda: self.bar.advance(task)

    def update(self, done: int, total: int) -> None:
        """Set the bar (for work whose total grows as it runs)."""
        if self.bar is not None:
            self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


class _StudyProgress:
    """The study's steps on the terminal (rich): the running one with a spinner, each finished
    one with its time. Nothing when stdout is not a terminal or rich is missing."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None
        self.tasks: dict[str, Any] = {}

    def __enter__(self) -> _StudyProgress:
        if not self.enabled:
            return self
        try:
            from rich.console import Console
            from rich.progress import Progress, SpinnerColumn, TextColumn
        except ImportError:
            return self
        self.bar = Progress(
            SpinnerColumn(finished_text="[green]done"),
            TextColumn("{task.description}"),
            TextColumn("{task.elapsed:7.2f} s"),
            console=Console(file=sys.stdout),
        )
        self.bar.start()
        return self

    def event(self, event: Any) -> None:
        if self.bar is None:
            return
        if event.kind == "started":
            description = f"[{event.index}/{event.total}] {event.title}"
            self.tasks[event.step] = self.bar.add_task(description, total=1)
        elif event.step in self.tasks:
            self.bar.update(self.tasks[event.step], completed=1)
            self.bar.stop_task(self.tasks[event.step])  # its clock stops at the step's end

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()


class _SweepBar:
    """The sweep's progress on the terminal (rich): points done, rate, elapsed time and ETA.
    Nothing when stdout is not a terminal or rich is missing."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.bar: Any = None
        self.task: Any = None
        self.waiting: Any = None

    def __enter__(self) -> _SweepBar:
        if not self.enabled:
            return self
        try:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                ProgressColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            from rich.text import Text
        except ImportError:
            return self

        class Rate(ProgressColumn):
            def render(self, task: Any) -> Any:
                speed = task.finished_speed or task.speed
                return Text(f"{speed:6.1f} points/s" if speed else "     - points/s")

        self.bar = Progress(
            "{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            Rate(),
            TimeElapsedColumn(),
            "ETA",
            TimeRemainingColumn(),
            console=Console(file=sys.stdout),
            transient=True,
        )
        self.bar.start()
        self.waiting = self.bar.add_task("checking the design", total=None)
        return self

    def preparing(self, what: str) -> None:
        """The line shown until the first chunk's event."""
        if self.bar is not None and self.waiting is not None:
            self.bar.update(self.waiting, description=what)

    def event(self, progress: Any) -> None:
        if self.bar is None:
            return
        if self.waiting is not None:
            self.bar.remove_task(self.waiting)
            self.waiting = None
        if self.task is None:  # the points of earlier runs do not count in the rate
            self.task = self.bar.add_task("sweep", total=progress.points, completed=progress.done)
        else:
            self.bar.update(self.task, completed=progress.done)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()
