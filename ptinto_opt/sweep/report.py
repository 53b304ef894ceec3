"""A finished sweep's report: per method x value the success rate (with its 95 % Wilson
interval), the other verdicts, paces, distance and planning time, as ``summary.md``; and
the plots ``success.png`` (success rate against the family's value, per method) and
``time.png`` (planning time per run against the value, per method)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from statistics import median

from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.sweep.row import ERROR, STATUSES
from ptinto_opt.sweep.tasks import RANDOM, RANDOM_GOAL_X, RANDOM_SHAPE, SweepOptions

SHORT = {"impassable": "i", "blocked": "b", "paces_exhausted": "p", "check_failed": "c",
         ERROR: "e"}
Z95 = 1.959964  # the normal quantile of a two-sided 95 % interval


@dataclass(frozen=True)
class Cell:
    """The runs of one method at one value."""

    method: str
    value: int
    runs: int
    counts: dict
    mean_paces: float
    mean_distance_m: float
    advance_m: float  # x advance of all its runs together (a run going back counts 0)
    times_s: tuple[float, ...]

    @property
    def time_per_m_s(self) -> float:
        """Planning time over x advance, all its runs together."""
        return sum(self.times_s) / self.advance_m if self.advance_m > 0.01 else math.nan

    @property
    def reached(self) -> int:
        return self.counts["reached"]

    @property
    def success(self) -> float:
        return self.reached / self.runs

    @property
    def interval(self) -> tuple[float, float]:
        """The 95 % Wilson score interval of the success rate."""
        n, p = self.runs, self.success
        centre = (p + Z95**2 / (2 * n)) / (1 + Z95**2 / n)
        half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / (1 + Z95**2 / n)
        return max(0.0, centre - half), min(1.0, centre + half)


def _num(text: str) -> float:
    return float(text) if text else math.nan


def _mean(xs: list[float]) -> float:
    xs = [x for x in xs if not math.isnan(x)]
    return sum(xs) / len(xs) if xs else math.nan


def cells(options: SweepOptions, rows: list[dict]) -> list[Cell]:
    """Per method (in the sweep's order) and value (ascending), what its runs did."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["method"], r["value"]), []).append(r)
    out = []
    for method in options.methods:
        for value in options.values:
            rs = groups.get((method, str(value)))
            if not rs:
                continue
            counts = {s: sum(r["status"] == s for r in rs) for s in STATUSES}
            ran = [r for r in rs if r["status"] != ERROR]
            dists = [_num(r["distance_m"]) for r in ran]
            out.append(Cell(method, value, len(rs), counts,
                            _mean([_num(r["paces"]) for r in ran]), _mean(dists),
                            sum(max(0.0, d) for d in dists if not math.isnan(d)),
                            tuple(_num(r["wall_time_s"]) for r in ran)))
    return out


def terrains_note(options: SweepOptions) -> str:
    if options.family == RANDOM:
        return (f"terrains `random:SEED:{RANDOM_SHAPE}:AMP` for SEED 1..{options.seeds}, "
                f"goal x >= {RANDOM_GOAL_X:g} m")
    return f"terrains `{options.family}:H`, goal x >= 7 m (docs/terrains.md)"


def summary_markdown(options: SweepOptions, table: list[Cell]) -> str:
    """The summary table, with what the sweep was and how to read the table."""
    v = options.value_name
    lines = [f"# Sweep: {options.describe()}", "",
             f"{_capital(terrains_note(options))}. Success: status reached (the invariant "
             "checker passing); 95 % CI: Wilson score interval; others: the other statuses "
             "(i impassable, b blocked, p paces_exhausted, c check_failed, e error); paces "
             "and distance: means over the runs that did not end in error; plan s: median "
             "planning time per run; s/m: total planning time over total x advance.", "",
             f"| method | {v} cm | runs | success | 95 % CI | others | paces | distance m "
             "| plan s | s/m |",
             "|---|---:|---:|---:|---|---|---:|---:|---:|---:|"]
    for c in table:
        lo, hi = c.interval
        others = " ".join(f"{c.counts[s]}{k}" for s, k in SHORT.items() if c.counts[s])
        lines.append(
            f"| {c.method} | {c.value} | {c.runs} | {c.reached}/{c.runs} "
            f"({100 * c.success:.0f}%) | {100 * lo:.0f}-{100 * hi:.0f}% | {others or '-'} | "
            f"{_fmt(c.mean_paces, 1)} | {_fmt(c.mean_distance_m, 2)} | "
            f"{_fmt(median(c.times_s) if c.times_s else math.nan, 3)} | "
            f"{_fmt(c.time_per_m_s, 3)} |")
    errors = sum(c.counts[ERROR] for c in table)
    if errors:
        lines += ["", f"{errors} runs ended in error (see their reason in sweep.csv); a "
                      "rerun of the sweep runs them again."]
    return "\n".join(lines) + "\n"


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def _fmt(x: float, digits: int) -> str:
    return "-" if math.isnan(x) else f"{x:.{digits}f}"


def write_summary(options: SweepOptions, table: list[Cell], out: Path) -> Path:
    """Write ``summary.md`` into ``out`` (atomically); its path."""
    atomic_write_text(out / "summary.md", summary_markdown(options, table))
    return out / "summary.md"
