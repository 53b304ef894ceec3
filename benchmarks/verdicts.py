"""How long a "no" takes: the frontier's runs that do not reach, planned again, timed.

    python benchmarks/verdicts.py                       # the not-reached rows of the CSV
    python benchmarks/verdicts.py step-up:50 random:6:20x10:40 --jobs 2
    python benchmarks/verdicts.py --frontier results/frontier_optimiser.csv

Each terrain is planned as the frontier plans it (the optimiser with its default
parameters, straight: no routes, as a sweep row; random terrains to the frontier's goal
x), one process per run, ``--jobs`` at a time (1 by default: on 2 cores, two at a time
slow each other). Without terrains, the runs are those of ``--frontier``'s CSV
(benchmarks/frontier.py) whose status is not ``reached``; ``random:A..B:ROWSxCOLS:AMP``
stands for the seeds A to B.

Writes ``--out`` (results/verdicts.md): each run's status, paces, wall time and solves,
and the targets of the routes-and-search issue: every run that does not reach ends
within 30 s, and their median is at most 10 s.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import shlex
import statistics
import sys
from pathlib import Path

try:  # run as a script (benchmarks/ on the path), or imported as benchmarks.verdicts
    from foresight import expand, plan_spec
    from frontier import VERDICT_LIMIT_S as MAX_S  # [s] the longest a "no" may take
except ImportError:
    from benchmarks.foresight import expand, plan_spec
    from benchmarks.frontier import VERDICT_LIMIT_S as MAX_S

ROOT = Path(__file__).resolve().parent.parent
MEDIAN_S = 10.0  # [s] the median a "no" may take


def run_one(spec: str) -> dict:
    """Plan ``spec`` as the frontier does; its verdict, paces, wall time [s] and solves."""
    r, seconds = plan_spec("default", spec)
    return {"terrain": spec, "status": r.status, "paces": r.paces, "wall_s": seconds,
            "solves": r.extra.get("solves", 0),
            "widened": r.extra.get("search_widened", False)}


def not_reached(path: Path) -> list[str]:
    """The optimiser's terrains in a frontier CSV whose status is not ``reached``."""
    with path.open(newline="") as f:
        return [row["terrain"] for row in csv.DictReader(f)
                if row["method"] == "optimised" and row["status"] != "reached"]


def table(rows: list[dict], command: str) -> str:
    """The markdown of the runs and of the targets."""
    noes = [r["wall_s"] for r in rows if r["status"] != "reached"]
    median = statistics.median(noes) if noes else float("nan")
    longest = max(noes, default=float("nan"))
    met = (f"longest {longest:.1f} s (target <= {MAX_S:g} s: "
           f"{'met' if longest <= MAX_S else 'NOT met'}), median {median:.1f} s (target <= "
           f"{MEDIAN_S:g} s: {'met' if median <= MEDIAN_S else 'NOT met'})")
    lines = [
        "# Verdicts: how long a run that does not reach takes", "",
        f"`{command}`, {datetime.date.today().isoformat()}, one run at a time unless "
        "`--jobs` says otherwise; wall time includes everything `plan` does.", "",
        f"Runs that did not reach: {len(noes)} of {len(rows)}; {met}.", "",
        "| terrain | status | paces | wall s | solves | widened | within 30 s |",
        "|---|---|---:|---:|---:|---|---|"]
    for r in sorted(rows, key=lambda r: -r["wall_s"]):
        within = "" if r["status"] == "reached" else ("yes" if r["wall_s"] <= MAX_S else "no")
        lines.append(f"| {r['terrain']} | {r['status']} | {r['paces']} | {r['wall_s']:.1f} | "
                     f"{r['solves']} | {'yes' if r['widened'] else 'no'} | {within} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("terrains", nargs="*", help="terrain specs (default: --frontier's)")
    ap.add_argument("--frontier", type=Path,
                    default=ROOT / "results" / "frontier_optimiser.csv")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "verdicts.md")
    a = ap.parse_args(argv)
    specs = [t for s in a.terrains for t in expand(s)] or not_reached(a.frontier)
    if not specs:
        raise SystemExit("no terrains: none given and none not reached in the CSV")
    rows: list[dict] = []
    if a.jobs <= 1:
        for spec in specs:
            rows.append(run_one(spec))
            print(rows[-1], flush=True)
    else:
        import multiprocessing

        with multiprocessing.get_context("spawn").Pool(a.jobs, maxtasksperchild=10) as pool:
            for row in pool.imap(run_one, specs):
                rows.append(row)
                print(row, flush=True)
    command = "python benchmarks/verdicts.py " + shlex.join(argv)
    a.out.write_text(table(rows, command.strip()), encoding="utf-8")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
