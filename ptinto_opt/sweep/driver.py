"""A sweep from start to report: the rows not yet in the store run on the executor, each
stored whole as it finishes; when all are in, the final table and the report."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ptinto_opt.sweep.report import cells, summary_markdown, write_summary
from ptinto_opt.sweep.row import ERROR, run_task
from ptinto_opt.sweep.store import SWEEP_CSV, SweepStore
from ptinto_opt.sweep.tasks import Task


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did: its rows (task order), how many ran now and how many were found
    finished, the lines of sweep.csv dropped, the summary's text and the files written."""

    rows: list[dict]
    ran: int
    kept: int
    dropped: int
    summary: str
    files: list[Path]

    @property
    def errors(self) -> int:
        return sum(r["status"] == ERROR for r in self.rows)


def run_sweep(store: SweepStore, executor, progress: Callable[[int, int], None] | None = None,
              run: Callable[[Task], dict] = run_task) -> SweepOutcome:
    """Run what ``store`` lacks on ``executor`` (:mod:`.executors`); ``progress(done,
    total)`` after each row. ``store`` is opened here and closed at the end (also on an
    error or Ctrl-C: the rows stored so far stay, for a rerun to resume)."""
    todo = store.todo
    rows = dict(store.kept)
    try:
        store.open()
        total = len(store.tasks)
        if progress is not None:
            progress(len(rows), total)
        for task, row in executor.run(run, todo):
            store.add(row)
            rows[task.key] = row
            if progress is not None:
                progress(len(rows), total)
        ordered = store.finish(rows)
        table = cells(store.options, ordered)
        files = [write_summary(store.options, table, store.out)]
        from ptinto_opt.sweep.plots import plot_success, plot_time  # deferred: matplotlib

        files += [plot_success(store.options, table, store.out / "success.png"),
                  plot_time(store.options, table, store.out / "time.png")]
    finally:
        store.close()
    return SweepOutcome(ordered, len(todo), len(store.kept), store.dropped,
                        summary_markdown(store.options, table), [store.out / SWEEP_CSV, *files])
