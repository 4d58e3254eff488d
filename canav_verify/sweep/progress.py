"""Progress display for ``canav sweep`` and the function the command line calls."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator, Sequence

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from canav_verify.sweep.run import run_sweep

__all__ = ["rich_progress", "sweep_cli", "summary_lines"]


@contextlib.contextmanager
def rich_progress(description: str = "sweep", *, enabled: bool | None = None
                  ) -> Iterator:
    """A ``(done, total)`` callback drawing a rich progress bar on stderr.

    ``enabled=None`` draws only when stderr is a terminal; otherwise the callback does nothing.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        yield lambda done, total: None
        return

    with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), TimeRemainingColumn(),
                  console=Console(stderr=True), transient=False) as bar:
        task = bar.add_task(description, total=None)

        def update(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield update


def sweep_cli(ws, params: Sequence[str], *, what: str = "certify", executor: str = "local",
              scheduler: str | None = None, workers: int | None = None, out_dir,
              budget_s: float | None = None, max_boxes: int | None = None,
              runs: int = 1, seed: int | None = None, quiet: bool = False):
    """:func:`~canav_verify.sweep.run.run_sweep` with a progress bar when stderr is a terminal
    (never with ``quiet``). Raises :class:`~canav_verify.errors.ArgumentError` on bad input."""
    with rich_progress(f"sweep {ws.name or 'workspace'}",
                       enabled=False if quiet else None) as cb:
        return run_sweep(ws, params, what=what, executor=executor, scheduler=scheduler,
                         workers=workers, out_dir=out_dir, budget_s=budget_s,
                         max_boxes=max_boxes, runs=runs, seed=seed, progress=cb)


def summary_lines(result) -> list[str]:
    """Short human summary of a :class:`~canav_verify.sweep.run.SweepResult`."""
    counts = result.verdict_counts()
    lines = [f"{result.n_points} points ({result.computed} computed, {result.skipped} reused) "
             f"in {result.seconds:.1f} s; failed points: {result.n_failed}"]
    if counts:
        lines.append("verdicts: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
    lines += [f"wrote {p}" for name, p in result.files.items() if name != "sweep.json"]
    return lines
