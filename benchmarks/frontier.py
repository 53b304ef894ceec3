"""Frontier: how high a step, bump, trench or random relief each method can cross.

Runs the terrain families of docs/terrains.md (``step-up:H``, ``step-down:H``, ``bump:H``,
``trench:H``; one terrain per H, the families being deterministic) and random terrains
``random:SEED:20x10:AMP`` (goal x >= 8 m) for two sets of seeds side by side: 1-50, on
which the search's numbers are tuned, and 101-150, which nothing is tuned on. Each runs
with the optimiser and both baselines; per family x value x seed set x method it records
the success rate (status reached and the checker passing), the verdicts of the other runs,
the mean paces and the planning time per metre (total time over total x advance), and for
the optimiser's runs that do not reach, how long each took to say so. Writes a markdown
table, a CSV and a plot (success rate vs value, one panel per family) next to ``--out``.

    python benchmarks/frontier.py                 # H 10..50, AMP 20..40, seeds 1-50, 101-150
    python benchmarks/frontier.py --seeds 3 --quick        # a short look: seeds 1-3
    python benchmarks/frontier.py --seeds 1-10,101-110 --methods optimised --amps 30

(``python -m benchmarks.frontier ...`` from a checkout plans with that checkout's package.)

Runs are those of ``ptinto-opt sweep`` (``ptinto_opt.sweep``: each certified as ``plan``
certifies it), on its local process pool (``--jobs``); each process builds the
optimiser's problems once, before its first optimised run (not in that run's time). For a
single family with resumable output, use ``ptinto-opt sweep``.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import statistics
import sys
import time
from pathlib import Path

from ptinto_opt import COMPARED
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.sweep import LocalPool, SweepOptions, Task
from ptinto_opt.sweep.report import SHORT
from ptinto_opt.sweep.row import STATUSES, run_task
from ptinto_opt.sweep.tasks import RANDOM, RANDOM_GOAL_X, RANDOM_SHAPE

ROOT = Path(__file__).resolve().parent.parent
FAMILIES = ("step-up", "step-down", "bump", "trench")
H_VALUES = tuple(range(10, 55, 5))  # [cm]
AMP_VALUES = tuple(range(20, 45, 5))  # [cm]
QUICK_H, QUICK_AMP = (10, 30, 50), (20, 30, 40)
VERDICTS = STATUSES  # reached, impassable, blocked, paces_exhausted, check_failed, error
COLUMNS = ("family", "value_cm", "seeds", "terrain", "method", "status", "checker_ok",
           "paces", "distance_m", "wall_time_s", "reason")
SEED_SETS = ((1, 50), (101, 150))  # tuning, held out
VERDICT_LIMIT_S = 30.0  # a run that cannot reach should say so within this [s]


def seed_label(seed: int | None, seed_sets: tuple[tuple[int, int], ...]) -> str:
    """The seed set a random terrain's seed belongs to, e.g. ``1-50`` (``-``: none)."""
    for a, b in seed_sets:
        if seed is not None and a <= seed <= b:
            return f"{a}-{b}"
    return "-"


def tasks(values: tuple[int, ...], amps: tuple[int, ...],
          seed_sets: tuple[tuple[int, int], ...], methods: tuple[str, ...]) -> list[Task]:
    """The runs: each family for every H (the tasks of ``ptinto-opt sweep``), random
    terrains for every AMP and every seed of each set, ordered by AMP, seed, method."""
    out = [t for f in FAMILIES for t in SweepOptions(f, values, None, methods).tasks()]
    seeds = [s for a, b in seed_sets for s in range(a, b + 1)]
    out += [Task(m, RANDOM, v, s) for v in amps for s in seeds for m in methods]
    return out


def frontier_row(task: Task, row: dict, seed_sets=SEED_SETS) -> dict:
    """A sweep row (:func:`ptinto_opt.sweep.row.run_task`: planned and certified as
    ``plan`` certifies) as a row of this table."""
    def num(key: str, kind: type):
        return kind(row[key]) if row[key] else 0  # empty: undefined, an error row

    return {"family": task.family, "value_cm": task.value,
            "seeds": seed_label(task.seed, seed_sets), "terrain": task.terrain_spec,
            "method": task.method, "status": row["status"],
            "checker_ok": row["status"] not in ("check_failed", "error"),
            "paces": num("paces", int), "distance_m": num("distance_m", float),
            "wall_time_s": num("wall_time_s", float), "reason": row["reason"]}


def aggregate(rows: list[dict]) -> list[dict]:
    """Per family x value x seed set x method: runs, success rate, mean paces, time per
    metre."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["family"], r["value_cm"], r["seeds"], r["method"]), []).append(r)
    order = {f: k for k, f in enumerate(FAMILIES + (RANDOM,))}
    out = []
    for (family, value, seeds, method), rs in sorted(
            groups.items(), key=lambda kv: (order[kv[0][0]], kv[0][1], _first(kv[0][2]),
                                            COMPARED.index(kv[0][3]))):
        wins = sum(r["status"] == "reached" and r["checker_ok"] for r in rs)
        dist = sum(max(r["distance_m"], 0.0) for r in rs)
        out.append({"family": family, "value_cm": value, "seeds": seeds, "method": method,
                    "runs": len(rs),
                    "success": wins / len(rs),
                    "verdicts": {v: sum(r["status"] == v for r in rs) for v in VERDICTS},
                    "checker_failed": sum(not r["checker_ok"] for r in rs),
                    "mean_paces": sum(r["paces"] for r in rs) / len(rs),
                    "time_per_m_s": sum(r["wall_time_s"] for r in rs) / dist
                    if dist > 0.01 else float("nan")})
    return out


def _first(label: str) -> int:
    return int(label.split("-")[0]) if label != "-" else 0


def markdown(stats: list[dict], title: str, note: str, rows: list[dict] = ()) -> str:
    values = {}
    for s in stats:
        values.setdefault((s["family"], s["value_cm"], s["seeds"]), {})[s["method"]] = s
    head = " | ".join(f"{m} success | others | paces | s/m" for m in COMPARED)
    lines = [f"# {title}", "", note, "",
             "Success: status reached and the invariant checker passing; others: the verdicts "
             "of the runs that did not reach (i impassable, b blocked, p paces_exhausted, "
             "c check_failed); paces: mean paces; s/m: planning time over x advance, all "
             "runs together. Random terrains: seeds 1-50 are the ones the search's numbers "
             "are tuned on, 101-150 held out (nothing is tuned on them).", "",
             f"| family | value cm | seeds | runs | {head} |",
             "|---|---:|---|---:|" + "---:|---|---:|---:|" * len(COMPARED)]
    for (family, value, seeds), by in values.items():
        cells = []
        for m in COMPARED:
            s = by.get(m)
            cells += (["-"] * 4 if s is None else
                      [f"{100 * s['success']:.0f}%", _others(s["verdicts"]),
                       f"{s['mean_paces']:.1f}", f"{s['time_per_m_s']:.3f}"])
        runs = max(s["runs"] for s in by.values())
        lines.append(f"| {family} | {value} | {seeds} | {runs} | " + " | ".join(cells) + " |")
    failed = sum(s["checker_failed"] for s in stats)
    lines += ["", f"Runs the checker refused: {failed}.", *limits(rows), *verdict_times(rows)]
    return "\n".join(lines) + "\n"


def limits(rows: list[dict], report_chars: int = 400) -> list[str]:
    """Per family and method: the largest member crossed, and for the first member not
    crossed its verdict and the planner's report (an ``impassable`` one holds the bound
    that proves it)."""
    out = []
    for family in FAMILIES:
        for method in COMPARED:
            rs = sorted((r for r in rows if r["family"] == family and r["method"] == method),
                        key=lambda r: r["value_cm"])
            if not rs:
                continue
            crossed = [r["value_cm"] for r in rs if r["status"] == "reached" and r["checker_ok"]]
            failed = [r for r in rs if r["value_cm"] not in crossed]
            first = failed[0] if failed else None
            report = "-" if first is None else first["reason"][:report_chars].replace("|", "/")
            out.append(f"| {family} | {method} | {max(crossed) if crossed else '-'} | "
                       f"{first['value_cm'] if first else '-'} | "
                       f"{first['status'] if first else '-'} | {report} |")
    if not out:
        return []
    return ["", "## The limit of each family", "",
            "The largest member crossed, and the first one not crossed with the planner's "
            "report. A step-down is also witnessed by the step-up of the same height "
            "climbed, reversed in time and mirrored (`python benchmarks/mirror_witness.py`, "
            "results/mirror_witness.md).", "",
            "| family | method | largest crossed cm | first not crossed cm | verdict | report |",
            "|---|---|---:|---:|---|---|", *out]


def verdict_times(rows: list[dict]) -> list[str]:
    """The optimiser's runs that did not reach, with how long each took to say so."""
    late = sorted((r for r in rows if r["method"] == "optimised" and r["status"] != "reached"),
                  key=lambda r: -r["wall_time_s"])
    if not late:
        return []
    times = sorted(r["wall_time_s"] for r in late)
    median = statistics.median(times)
    over = sum(t > VERDICT_LIMIT_S for t in times)
    out = ["", "## The optimiser's verdicts that say no", "",
           f"{len(late)} runs did not reach: median {median:.1f} s, longest {times[-1]:.1f} s, "
           f"{over} over {VERDICT_LIMIT_S:g} s.", "",
           "| terrain | seeds | status | time s | paces |", "|---|---|---|---:|---:|"]
    out += [f"| {r['terrain']} | {r['seeds']} | {r['status']} | {r['wall_time_s']:.1f} | "
            f"{r['paces']} |" for r in late]
    return out


def _others(verdicts: dict) -> str:
    """The verdicts other than reached, e.g. ``2b 1p`` (or ``-``)."""
    text = " ".join(f"{n}{SHORT[v]}" for v, n in verdicts.items() if v != "reached" and n)
    return text or "-"


def plot(stats: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = [f for f in FAMILIES + (RANDOM,) if any(s["family"] == f for s in stats)]
    fig, axes = plt.subplots(1, len(families), figsize=(3.2 * len(families), 3.2),
                             sharey=True, squeeze=False)
    for ax, family in zip(axes[0], families, strict=True):
        labels = sorted({s["seeds"] for s in stats if s["family"] == family}, key=_first)
        for method in COMPARED:
            for seeds in labels:
                pts = [(s["value_cm"], 100 * s["success"]) for s in stats
                       if s["family"] == family and s["method"] == method
                       and s["seeds"] == seeds]
                held_out = seeds != "-" and _first(seeds) > SEED_SETS[0][1]
                if pts:
                    ax.plot(*zip(*pts, strict=True), marker="o",
                            linestyle="--" if held_out else "-",
                            label=method if seeds == "-" else f"{method}, seeds {seeds}")
        ax.set_title(family if family != RANDOM else "random (AMP)")
        ax.set_xlabel("H [cm]" if family != RANDOM else "AMP [cm]")
        ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success [%]")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, path)  # atomic, as every other result file


def _seed_sets(text: str) -> tuple[tuple[int, int], ...]:
    """``N`` (seeds 1..N) or ranges like ``1-50,101-150``; ``0``: no random terrains."""
    try:
        if text.strip().isdigit():
            n = int(text)
            return ((1, n),) if n > 0 else ()
        sets = tuple(tuple(int(v) for v in part.split("-")) for part in text.split(","))
    except ValueError:
        sets = ((),)
    if not all(len(r) == 2 and 1 <= r[0] <= r[1] for r in sets):
        raise argparse.ArgumentTypeError(f"expected N or ranges like 1-50,101-150: {text!r}")
    return sets


def _ints(text: str) -> tuple[int, ...]:
    try:
        values = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers like 10,20,30: {text!r}") from None
    if any(v < 0 or v % 5 for v in values):
        raise argparse.ArgumentTypeError(f"values are cm in 5 cm steps: {text!r}")
    return values


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=_seed_sets, default=SEED_SETS,
                    help="random terrains per AMP: N (seeds 1..N) or ranges, default "
                         "1-50,101-150 (tuned on, held out)")
    ap.add_argument("--values", type=_ints, default=None,
                    help="family heights H [cm], e.g. 10,20,30 (default 10..50 by 5)")
    ap.add_argument("--amps", type=_ints, default=None,
                    help="random AMP values [cm] (default 20..40 by 5)")
    ap.add_argument("--quick", action="store_true",
                    help=f"H {QUICK_H} and AMP {QUICK_AMP} unless given")
    ap.add_argument("--methods", default=",".join(COMPARED))
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "frontier.md")
    args = ap.parse_args(argv)
    values = args.values or (QUICK_H if args.quick else H_VALUES)
    amps = args.amps or (QUICK_AMP if args.quick else AMP_VALUES)
    given = [m for m in args.methods.split(",") if m]
    methods = tuple(m for m in COMPARED if m in given)  # the table's order
    if args.jobs < 1 or not set(given) <= set(COMPARED):
        ap.error(f"--jobs >= 1, --methods from {','.join(COMPARED)}")
    jobs = tasks(values, amps, args.seeds, methods)

    t0 = time.perf_counter()
    rows: list[dict] = []
    with LocalPool(args.jobs) as pool:
        for k, (task, row) in enumerate(pool.run(run_task, jobs), start=1):
            rows.append(frontier_row(task, row, args.seeds))
            print(f"\rfrontier: {k}/{len(jobs)} runs, {time.perf_counter() - t0:.0f} s",
                  end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    elapsed = time.perf_counter() - t0
    rows.sort(key=lambda r: (r["family"], r["value_cm"], r["terrain"], r["method"]))

    stats = aggregate(rows)
    out = args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    atomic_write_text(out.with_suffix(".csv"), text.getvalue())
    quick = (args.quick or args.values is not None or args.amps is not None
             or args.seeds != SEED_SETS or methods != COMPARED)
    title = "Frontier" + (" (a partial run: a smaller setting than the full sweep)"
                          if quick else "")
    given = " ".join(argv if argv is not None else sys.argv[1:])
    sets = ", ".join(f"{a}-{b}" for a, b in args.seeds) or "none"
    note = (f"`python -m benchmarks.frontier {given}`: H {list(values)} cm, AMP "
            f"{list(amps)} cm with seeds {sets} (random:SEED:{RANDOM_SHAPE}:AMP, "
            f"goal x >= {RANDOM_GOAL_X:g} m), "
            f"{len(jobs)} runs on {args.jobs} processes in {elapsed:.0f} s. Plot: "
            f"`{out.with_suffix('.png').name}`, runs: `{out.with_suffix('.csv').name}`. "
            "Each method has its default pace limit (the baselines' is 400 paces).")
    atomic_write_text(out, markdown(stats, title, note, rows))
    plot(stats, out.with_suffix(".png"))
    print(markdown(stats, title, note, rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
