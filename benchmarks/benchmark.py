"""Benchmark: the optimiser against the paper's method, literal and with lift = 25 cm.

One run plans ``flat``, ``paper`` and 20 seeded random terrains (``random:1`` ..
``random:20``) with the three methods, checks every trajectory with the invariant checker,
and writes ``results/benchmark.csv`` and ``results/benchmark.md`` (the table the README
quotes). All three methods run side by side in the same process, so their times compare.

    python benchmarks/benchmark.py            # everything (a few minutes on 2 cores)
    python benchmarks/benchmark.py --seeds 3  # a quicker look

Planning time is the wall time of the planner's call (the optimiser's includes its
dense re-sampling and per-pace certification; its one-time problem construction, and the
compilation of their evaluations on a machine's first run, is done before any timing and
reported separately). Each terrain is planned ``--repeats`` times by each method, the
methods taking turns, and the run of median time is kept: the machine's noise is of the
order of the differences measured.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ptinto_opt import COMPARED, check_trajectory, load_terrain, prepare, run_method
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.planners.methods import BASELINES
from ptinto_opt.runs.metrics import path_length_m, per_metre, run_metrics

ROOT = Path(__file__).resolve().parent.parent
COLUMNS = ("terrain", "method", "status", "checker_ok", "paces", "distance_m",
           "mean_stride_m", "best_stride_m", "min_margin_m", "median_pace_time_s",
           "wall_time_s", "time_per_m_s", "solves", "ipopt_solves")


def run_interleaved(terrain, repeats: int) -> dict[str, object]:
    """Each method's run of median planning time among ``repeats`` runs, the methods
    taking turns (so that the machine's slow spells fall on all of them alike; the plans
    themselves are deterministic)."""
    runs: dict[str, list] = {m: [] for m in COMPARED}
    for _ in range(repeats):
        for method in COMPARED:
            runs[method].append(run_method(method, terrain))
    return {m: sorted(rs, key=lambda r: r.wall_time_s)[len(rs) // 2]
            for m, rs in runs.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="random terrains random:1..N")
    ap.add_argument("--out", type=Path, default=ROOT / "results")
    ap.add_argument("--repeats", type=int, default=5,
                    help="runs per terrain and method, interleaved; the median is kept")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    # Builds every pace problem the planner uses, once, and compiles (or loads) their
    # evaluations: a one-time cost per process (per machine for the compilation).
    compiled = prepare()
    build_time = time.perf_counter() - t0
    names = ["flat", "paper"] + [f"random:{s}" for s in range(1, args.seeds + 1)]
    rows = []
    for name in tqdm(names, desc="terrains", file=sys.stderr):
        terrain = load_terrain(name)
        results = run_interleaved(terrain, args.repeats)
        for method in COMPARED:
            result = results[method]
            report = check_trajectory(result.trajectory, terrain)
            m = run_metrics(result, report.min_margin_m)
            m.update(terrain=name, checker_ok=report.ok,
                     ipopt_solves=result.extra.get("ipopt_solves", ""),
                     solves=result.extra.get("solves", ""),
                     time_per_m_exact=per_metre(result.wall_time_s,
                                                path_length_m(result.trajectory)))
            rows.append(m)
    limit_path = ROOT / "results" / "kinematic_limit.json"
    limit = None
    if limit_path.exists():  # written by benchmarks/kinematic_limit.py (no angle margin)
        limits = json.loads(limit_path.read_text())["limits"]
        limit = next(lim["stride_m"] for lim in limits if lim["margin_rad"] == 0.0)

    lines = [",".join(COLUMNS)] + [",".join(str(r[c]) for c in COLUMNS) for r in rows]
    atomic_write_text(args.out / "benchmark.csv", "\n".join(lines) + "\n")
    atomic_write_text(args.out / "benchmark.md", markdown(rows, names, limit, build_time,
                                                                compiled, args.repeats))
    print(markdown(rows, names, limit, build_time, compiled, args.repeats))
    return 0


def _num(v: float | None) -> str:
    return "-" if v is None else f"{v:.4f}"


def markdown(rows: list[dict], names: list[str], limit: float | None,
             build_time: float, compiled: bool = True, repeats: int = 1) -> str:
    def pick(method, terrain=None, pred=None):
        return [r for r in rows if r["method"] == method
                and (terrain is None or r["terrain"] == terrain) and (pred is None or pred(r))]

    out = ["| terrain | method | status | paces | distance m | mean stride m | min margin cm "
           "| median s/pace | s per m |", "|---|---|---|---|---|---|---|---|---|"]
    for name in ("flat", "paper"):
        for method in COMPARED:
            for r in pick(method, name):
                out.append(f"| {name} | {method} | {r['status']} | {r['paces']} | "
                           f"{r['distance_m']:.3f} | {r['mean_stride_m']:.3f} | "
                           f"{100 * r['min_margin_m']:.1f} | {r['median_pace_time_s']:.4f} | "
                           f"{_num(r['time_per_m_s'])} |")
    randoms = [n for n in names if n.startswith("random:")]
    title = (f"Random terrains ({len(randoms)} of them, {randoms[0]} .. {randoms[-1]}):"
             if randoms else "")
    out += ["", title, "", "| method | reached | checker ok | min margin cm | mean stride m "
            "| median s/pace | s per m (median) |", "|---|---|---|---|---|---|---|"]
    for method in COMPARED:
        rs = [r for r in pick(method) if r["terrain"] in randoms]
        if not rs:
            continue
        reached = sum(r["status"] == "reached" for r in rs)
        ok = sum(bool(r["checker_ok"]) for r in rs)
        tpm = [r["time_per_m_s"] for r in rs if r["time_per_m_s"] is not None]
        out.append(f"| {method} | {reached}/{len(rs)} | {ok}/{len(rs)} | "
                   f"{100 * min(r['min_margin_m'] for r in rs):.1f} | "
                   f"{np.mean([r['mean_stride_m'] for r in rs]):.3f} | "
                   f"{np.median([r['median_pace_time_s'] for r in rs]):.4f} | "
                   f"{np.median(tpm) if tpm else float('nan'):.4f} |")
    if limit:
        flat = pick("optimised", "flat")
        if flat:
            out += ["", f"Kinematic limit of the stride (benchmarks/kinematic_limit.py): "
                    f"{limit:.3f} m; optimiser on flat: mean stride {flat[0]['mean_stride_m']:.3f}"
                    f" m = {100 * flat[0]['mean_stride_m'] / limit:.1f}% of it."]
    out += ["", "Planning time per metre, optimiser vs the faster baseline on the same "
            "terrain (target: not more):", ""]

    def per_m(r):  # the exact time per metre (the CSV's column is rounded)
        return r.get("time_per_m_exact", r["time_per_m_s"])

    verdicts = {}  # terrain: (optimiser's, faster baseline's) s/m
    for name in names:
        opt = pick("optimised", name)
        base = [per_m(r) for m in BASELINES for r in pick(m, name)
                if per_m(r) is not None]
        if opt and base and per_m(opt[0]) is not None:
            verdicts[name] = (per_m(opt[0]), min(base))
    for name in ("flat", "paper"):
        if name in verdicts:
            o, b = verdicts[name]
            out.append(f"- {name}: {o:.4f} vs {b:.4f} s/m: {'met' if o <= b else 'not met'} "
                       f"(ratio {o / b:.2f})")
    rand = [verdicts[t] for t in randoms if t in verdicts]
    if rand:  # per terrain, against the faster baseline there
        o, b = np.median([v[0] for v in rand]), np.median([v[1] for v in rand])
        faster = sum(vo <= vb for vo, vb in rand)
        out.append(f"- random: median {o:.4f} vs {b:.4f} s/m; the optimiser is at least as "
                   f"fast on {faster} of {len(rand)} (ratio of the medians {o / b:.2f})")
    fb = pick("optimised")
    out += ["", f"Optimiser solves: {sum(r['solves'] for r in fb)}, of which "
            f"{sum(r['ipopt_solves'] for r in fb)} by Ipopt (the rest by the dense "
            f"interior-point method). Evaluations {'compiled' if compiled else 'interpreted'}; "
            f"times are the median of {repeats} runs per method, the methods taking turns.",
            "", f"One-time construction of the optimiser's pace problems: {build_time:.2f} s "
            "(not in the times above; includes compiling their evaluations on the first "
            "run on a machine)."]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    sys.exit(main())
