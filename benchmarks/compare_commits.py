"""Compare two checkouts of ptinto-opt: are the optimiser's plans unchanged, is it as fast?

    git worktree add /tmp/old <commit>
    python benchmarks/compare_commits.py /tmp/old . [--runs 7] [--out FILE.md]

Each checkout runs in its own long-lived child process (this script with ``--child``,
PYTHONPATH = the checkout), driven by JSON lines over stdin/stdout; a checkout may expose
``from ptinto_opt import plan, load_terrain`` or only the old modules. (a) flat, paper and
random:1..20 are planned by both; the states must agree within 1e-6 (m, rad) and the
discrete columns, status and row counts exactly. (b) flat and paper are planned --runs
times by each child, OLD and NEW taking turns (the first in each round alternating), after
an untimed warm-up plan; time per metre = RunResult.wall_time_s / distance_m, as in
benchmarks/benchmark.py. Speed passes when NEW's median is not above OLD's by more than
5% of it or by OLD's interquartile range, whichever is larger. Exit 0 on pass, 1 if the
plans differ or speed fails. Progress goes to stderr, the markdown table to stdout.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
from checkouts import CheckoutChild, serve

TOL = 1e-6  # [m] for positions, [rad] for angles (and the rotation matrices' entries)
PLAN_TERRAINS = ["flat", "paper"] + [f"random:{s}" for s in range(1, 21)]
SPEED_TERRAINS = ["flat", "paper"]
FLOATS = {"body_pos": "m", "feet_world": "m", "body_rot": "rad", "angles": "rad"}
EXACT = ("supp", "pace", "section")


def child(root: str) -> int:
    """Serve plan requests for the checkout at ``root`` (the child process)."""
    try:
        from ptinto_opt import load_terrain, plan
        api = "from ptinto_opt import plan, load_terrain"
    except ImportError:  # a checkout from before the public API, in its flat layout
        from ptinto_opt.ground import load_terrain
        from ptinto_opt.optimiser.planner import plan
        api = "ptinto_opt.optimiser.planner.plan, ptinto_opt.ground.load_terrain"

    def warm_up() -> str:
        plan(load_terrain("flat"))  # builds the pace problems (untimed)
        return f" ({api})"

    def answer(req: dict) -> dict:
        r = plan(load_terrain(req["terrain"]))
        if req.get("npz"):
            t = r.trajectory
            np.savez(req["npz"], section=np.asarray(t.section, dtype=str),
                     **{k: getattr(t, k) for k in (*FLOATS, "supp", "pace")})
        return {"status": r.status, "paces": r.paces, "rows": len(r.trajectory),
                "wall_time_s": r.wall_time_s, "distance_m": r.distance_m}

    return serve(root, warm_up, answer)


class Checkout(CheckoutChild):
    """A child process planning with the checkout at ``root``."""

    def __init__(self, label: str, root: Path):
        super().__init__(label, root, __file__)

    def plan(self, terrain: str, npz: Path | None = None) -> dict:
        return self.ask({"terrain": terrain, "npz": str(npz or "")})


def compare_plans(a: dict, b: dict, fa: Path, fb: Path) -> tuple[dict, list[str]]:
    """The largest differences of two plans [m, rad] and what differs."""
    diff = {"m": 0.0, "rad": 0.0}
    bad = [f"{k} {a[k]} vs {b[k]}" for k in ("status", "paces", "rows") if a[k] != b[k]]
    if a["rows"] != b["rows"]:
        return {"m": float("nan"), "rad": float("nan")}, bad
    with np.load(fa) as x, np.load(fb) as y:
        for key, unit in FLOATS.items():
            diff[unit] = max(diff[unit], float(np.abs(x[key] - y[key]).max(initial=0.0)))
        bad += [f"{key} differs in {int((x[key] != y[key]).sum())} entries"
                for key in EXACT if not np.array_equal(x[key], y[key])]
    bad += [f"max {unit} difference {d:.2e}" for unit, d in diff.items() if not d <= TOL]
    return diff, bad


def plans_table(old: Checkout, new: Checkout, tmp: Path) -> tuple[list[str], bool]:
    lines = ["| terrain | status (paces, rows) | max diff m | max diff rad | verdict |",
             "|---|---|---|---|---|"]
    ok = True
    for name in PLAN_TERRAINS:
        print(f"plans: {name}", file=sys.stderr)
        files = [tmp / f"{side.label}-{name.replace(':', '_')}.npz" for side in (old, new)]
        a, b = old.plan(name, files[0]), new.plan(name, files[1])
        diff, bad = compare_plans(a, b, *files)
        ok &= not bad
        lines.append(f"| {name} | {a['status']} ({a['paces']}, {a['rows']}) | "
                     f"{diff['m']:.1e} | {diff['rad']:.1e} | "
                     f"{'same' if not bad else 'DIFFERENT: ' + '; '.join(bad)} |")
    return lines, ok


def speed_table(old: Checkout, new: Checkout, runs: int) -> tuple[list[str], bool]:
    times: dict[tuple[str, str], list[float]] = {}
    for k in range(runs):
        for name in SPEED_TERRAINS:
            for side in ((old, new) if k % 2 == 0 else (new, old)):
                r = side.plan(name)
                per_m = r["wall_time_s"] / r["distance_m"] if r["distance_m"] > 1e-9 \
                    else float("inf")
                times.setdefault((side.label, name), []).append(per_m)
                print(f"speed run {k + 1}/{runs} {name} {side.label}: {per_m:.5f} s/m",
                      file=sys.stderr)
    lines = ["| terrain | OLD median s/m (IQR) | NEW median s/m (IQR) | new/old | "
             "NEW may be slower by | verdict |", "|---|---|---|---|---|---|"]
    ok = True
    for name in SPEED_TERRAINS:
        (o25, o50, o75), (n25, n50, n75) = (np.percentile(times[(s, name)], [25, 50, 75])
                                            for s in ("OLD", "NEW"))
        allowed = max(0.05 * o50, o75 - o25)  # how much slower NEW may be [s/m]
        passed = n50 - o50 <= allowed
        ok &= bool(passed)
        lines.append(f"| {name} | {o50:.5f} ({o25:.5f}-{o75:.5f}) | "
                     f"{n50:.5f} ({n25:.5f}-{n75:.5f}) | {n50 / o50:.3f} | "
                     f"+{100 * allowed / o50:.1f}% | {'pass' if passed else 'FAIL'} |")
    return lines, ok


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path, help="checkout of the old commit")
    ap.add_argument("new", type=Path, help="checkout of the new commit")
    ap.add_argument("--runs", type=int, default=7, help="timed plans per terrain and side")
    ap.add_argument("--out", type=Path, help="also write the markdown report here")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    old = Checkout("OLD", args.old.resolve())
    try:
        new = Checkout("NEW", args.new.resolve())
    except BaseException:
        old.close()
        raise
    try:
        print(f"OLD: {old.package}\nNEW: {new.package}", file=sys.stderr)
        with tempfile.TemporaryDirectory() as tmp:
            plan_lines, plans_ok = plans_table(old, new, Path(tmp))
        speed_lines, speed_ok = speed_table(old, new, args.runs)
    finally:
        old.close()
        new.close()
    report = "\n".join([
        f"OLD: `{old.root}`  NEW: `{new.root}`", "",
        f"Plans (tolerance {TOL:g} m / rad): "
        f"{'unchanged' if plans_ok else 'DIFFERENT'}", "", *plan_lines, "",
        f"Planning time per metre, {args.runs} runs each, taking turns; median and "
        f"interquartile range (p25-p75): {'pass' if speed_ok else 'FAIL'}", "",
        *speed_lines, ""])
    print(report)
    if args.out:
        args.out.write_text(report)
    return 0 if plans_ok and speed_ok else 1


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        sys.exit(child(sys.argv[2]))
    sys.exit(main())
