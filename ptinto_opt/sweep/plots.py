"""A sweep's plots (matplotlib, Agg): success rate against the family's value per method,
with its 95 % interval when a value has several terrains, and planning time per run."""

from __future__ import annotations

from pathlib import Path
from statistics import median

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ptinto_opt.sweep.report import Cell  # noqa: E402
from ptinto_opt.sweep.tasks import SweepOptions  # noqa: E402
from ptinto_opt.viz.output import save_figure  # noqa: E402

MARKERS = {"optimised": "o", "baseline": "s", "baseline_lift25": "^"}


def _by_method(options: SweepOptions, table: list[Cell]) -> dict[str, list[Cell]]:
    return {m: [c for c in table if c.method == m] for m in options.methods}


def _dodge(options: SweepOptions) -> float:
    """How far apart the methods' points are drawn at one value (their bars not on top of
    each other)."""
    vals = options.values
    step = min((b - a for a, b in zip(vals[:-1], vals[1:], strict=True)), default=10)
    return 0.06 * step


def _axes(ax, options: SweepOptions) -> None:
    ax.set_xlabel(f"{options.value_name} [cm]")
    if len(options.values) <= 15:
        ax.set_xticks(list(options.values))
    ax.grid(alpha=0.3, which="both")


def plot_success(options: SweepOptions, table: list[Cell], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    methods = _by_method(options, table)
    for k, (method, cs) in enumerate(methods.items()):
        shift = (k - (len(methods) - 1) / 2) * _dodge(options)
        xs = [c.value + shift for c in cs]
        ys = [100 * c.success for c in cs]
        lo = [max(0.0, 100 * (c.success - c.interval[0])) for c in cs]
        hi = [max(0.0, 100 * (c.interval[1] - c.success)) for c in cs]
        bars = [lo, hi] if any(c.runs > 1 for c in cs) else None
        ax.errorbar(xs, ys, yerr=bars, marker=MARKERS.get(method, "o"), capsize=3,
                    elinewidth=0.8, label=method)
    _axes(ax, options)
    ax.set_ylabel("success [%]")
    ax.set_ylim(-5, 105)
    runs = f", {options.seeds} terrains per value (bars: 95 % CI)" if options.seeds else ""
    ax.set_title(f"{options.family}: runs that reached the goal{runs}", fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, out)


def _save(fig, out: Path) -> Path:
    fig.tight_layout()
    try:
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def plot_time(options: SweepOptions, table: list[Cell], out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for k, (method, cs) in enumerate(_by_method(options, table).items()):
        colour = f"C{k}"
        pts = [(c.value, t) for c in cs for t in c.times_s if t > 0]
        if pts:
            ax.scatter(*zip(*pts, strict=True), s=10, alpha=0.35, color=colour)
        med = [(c.value, median(c.times_s)) for c in cs if c.times_s]
        med = [(v, t) for v, t in med if t > 0]
        if med:
            ax.plot(*zip(*med, strict=True), marker=MARKERS.get(method, "o"), color=colour,
                    label=f"{method} (median)")
    ax.set_yscale("log")
    _axes(ax, options)
    ax.set_ylabel("planning time per run [s]")
    ax.set_title(f"{options.family}: planning time (dots: runs)", fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return _save(fig, out)
