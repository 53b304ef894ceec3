"""Speed guard: the optimiser against the faster baseline, and against a fixed reference.

    python benchmarks/speed.py                        # 7 runs on flat/paper, 3 on random
    python benchmarks/speed.py --runs 5 --random-runs 2 --frontier-seeds 3
    python benchmarks/speed.py --reference none       # this checkout only

Every plan runs in a long-lived child process (this script with ``--child``, PYTHONPATH =
the checkout), driven by JSON lines over stdin/stdout, as in
``benchmarks/compare_commits.py``. The child of this checkout plans with the three methods
of :data:`ptinto_opt.COMPARED`; the child of the reference checkout (a ``git worktree
add --detach`` of ``--reference`` in a temporary directory, removed afterwards) plans with
its optimiser only. Each child makes an untimed warm-up plan first. In every round each
terrain is planned once by each (method, checkout), in an order rotated by one per round,
so load from elsewhere on the machine falls on all alike.

Terrains: flat and paper (``--runs`` rounds), random:1..20 (``--random-runs`` rounds) and,
with ``--frontier-seeds N``, the random terrains of benchmarks/frontier.py
(random:SEED:20x10:AMP, AMP 20, 25 and 30 cm, seeds 1..N, goal x >= 8 m).

Measures, per terrain, the medians over the rounds of: time per metre = wall_time_s over
the horizontal path length of the body centre (``path_length_m`` of summary.json), and
the optimiser's median pace time. Reported: optimiser / faster baseline per metre on flat
and on paper; on each random set the median terrain's ratio and the median pace time
over all its paces; and optimiser (this checkout) / optimiser (reference) per metre.
Writes the markdown to ``--out`` (results/speed.md) with the command and the date.
"""

from __future__ import annotations

import argparse
import datetime
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from checkouts import CheckoutChild, serve

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = "1dddfe4"  # fixed: slow accumulation since this commit shows
METHODS = ("optimised", "baseline", "baseline_lift25")
TARGET_RATIO = 0.5  # optimiser per metre at most this share of the faster baseline's
TARGET_PACE_S = 0.008  # [s] median time per pace on rough ground
FRONTIER_AMPS = (20, 25, 30)  # [cm]
FRONTIER_GOAL_X = 8.0  # [m]


def child(root: str) -> int:
    """Serve plan requests for the checkout at ``root`` (the child process).

    Args:
        root: the checkout whose ``ptinto_opt`` must be the one imported.

    Returns:
        The exit code (0).
    """
    from ptinto_opt import load_terrain, plan

    def run(method: str, terrain, goal_x):
        kwargs = {} if goal_x is None else {"goal_x": goal_x}
        if method == "optimised":
            return plan(terrain, **kwargs)
        from ptinto_opt import run_method

        return run_method(method, terrain, **kwargs)

    def warm_up() -> str:
        run("optimised", load_terrain("flat"), None)  # builds the pace problems
        return ""

    def answer(req: dict) -> dict:
        r = run(req["method"], load_terrain(req["terrain"]), req["goal_x"])
        xy = np.asarray(r.trajectory.body_pos)[:, :2]
        path = float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())  # [m]
        return {"status": r.status, "paces": r.paces, "path_m": path,
                "wall_time_s": r.wall_time_s,
                "pace_times_s": list(getattr(r, "pace_times_s", ()) or ())}

    return serve(root, warm_up, answer)


class Child(CheckoutChild):
    """A child process planning with the checkout at ``root``."""

    def __init__(self, label: str, root: Path):
        super().__init__(label, root, __file__)

    def plan(self, method: str, terrain: str, goal_x: float | None) -> dict:
        """One run's status, paces, path length [m], wall time [s] and pace times [s]."""
        return self.ask({"method": method, "terrain": terrain, "goal_x": goal_x})


def terrain_sets(runs: int, random_runs: int, frontier_seeds: int
                 ) -> list[tuple[str, list[tuple[str, float | None]], int]]:
    """The terrain sets: (name, [(terrain spec, goal x [m] or None)], rounds)."""
    sets = [("flat", [("flat", None)], runs), ("paper", [("paper", None)], runs),
            ("random:1..20", [(f"random:{s}", None) for s in range(1, 21)], random_runs)]
    if frontier_seeds > 0:
        sets.append((f"frontier random AMP 20-30 cm, seeds 1..{frontier_seeds}",
                     [(f"random:{s}:20x10:{a}", FRONTIER_GOAL_X) for a in FRONTIER_AMPS
                      for s in range(1, frontier_seeds + 1)], random_runs))
    return sets


def measure(sides: list[tuple[Child, str]], terrains: list[tuple[str, float | None]],
            rounds: int) -> dict[tuple[str, str], list[dict]]:
    """Every (side, terrain)'s runs, the sides taking turns in an order rotated per round.

    Args:
        sides: (child, method) pairs; the key of a side is ``child.label/method``.
        terrains: (spec, goal x [m] or None) pairs.
        rounds: how many times each side plans each terrain.

    Returns:
        {(side key, spec): [reply per round]}.
    """
    out: dict[tuple[str, str], list[dict]] = {}
    for k in range(rounds):
        order = sides[k % len(sides):] + sides[:k % len(sides)]
        for spec, goal_x in terrains:
            for side, method in order:
                r = side.plan(method, spec, goal_x)
                out.setdefault((f"{side.label}/{method}", spec), []).append(r)
                print(f"round {k + 1}/{rounds} {spec} {side.label}/{method}: "
                      f"{r['wall_time_s']:.4f} s, {r['path_m']:.2f} m", file=sys.stderr)
    return out


def per_metre(replies: list[dict]) -> float:
    """The median time per metre [s/m] of one side's runs of one terrain."""
    return float(np.median([r["wall_time_s"] / r["path_m"] if r["path_m"] > 0.01
                            else float("inf") for r in replies]))


def set_rows(name: str, terrains: list[str], runs: dict, has_ref: bool) -> tuple[list[str],
                                                                              dict]:
    """Table rows of one terrain set and its summary numbers.

    Args:
        name: the set's name.
        terrains: its terrain specs.
        runs: :func:`measure`'s output.
        has_ref: whether the reference optimiser ran.

    Returns:
        (markdown rows, {"ratio", "pace_s", "ref_ratio"}): the median over terrains of
        optimiser / faster baseline per metre, the median pace time [s] over all the
        optimiser's paces, and the median over terrains of this / reference per metre.
    """
    rows, ratios, refs, paces = [], [], [], []
    for spec in terrains:
        pm = {key: per_metre(runs[(key, spec)]) for key in
              [f"NEW/{m}" for m in METHODS] + (["REF/optimised"] if has_ref else [])}
        fast = min(pm["NEW/baseline"], pm["NEW/baseline_lift25"])
        ratios.append(pm["NEW/optimised"] / fast)
        mine = runs[("NEW/optimised", spec)]
        pace_med = float(np.median([np.median(r["pace_times_s"]) for r in mine
                                    if r["pace_times_s"]] or [np.nan]))
        paces += [t for r in mine for t in r["pace_times_s"]]
        ref_cell = "- | -"
        if has_ref:
            refs.append(pm["NEW/optimised"] / pm["REF/optimised"])
            ref_cell = f"{1e3 * pm['REF/optimised']:.1f} | {refs[-1]:.2f}"
        rows.append(f"| {spec} | {mine[0]['status']} ({mine[0]['paces']}) | "
                    f"{1e3 * pm['NEW/optimised']:.1f} | {1e3 * pm['NEW/baseline']:.1f} | "
                    f"{1e3 * pm['NEW/baseline_lift25']:.1f} | {ratios[-1]:.2f} | "
                    f"{1e3 * pace_med:.1f} | {ref_cell} |")
    summary = {"ratio": float(np.median(ratios)),
               "pace_s": float(np.median(paces)) if paces else float("nan"),
               "ref_ratio": float(np.median(refs)) if refs else float("nan")}
    return rows, summary


def report(sets, runs: dict, has_ref: bool, command: str, ref_label: str) -> str:
    """The markdown of results/speed.md."""
    head = ["| terrain | optimiser status (paces) | optimiser ms/m | baseline ms/m | "
            "baseline_lift25 ms/m | optimiser / faster baseline | optimiser median "
            "pace ms | reference optimiser ms/m | this / reference |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    summary = ["| terrain set | optimiser / faster baseline per metre (median terrain) | "
               f"target | median pace ms (all paces) | this / reference ({ref_label}) |",
               "|---|---:|---:|---:|---:|"]
    body = []
    for name, terrains, rounds in sets:
        specs = [s for s, _ in terrains]
        rows, s = set_rows(name, specs, runs, has_ref)
        rough = name.startswith(("random", "frontier"))
        ok = s["ratio"] <= TARGET_RATIO and (not rough or s["pace_s"] <= TARGET_PACE_S)
        target = f"<= {TARGET_RATIO}" + (f", pace <= {1e3 * TARGET_PACE_S:.0f} ms"
                                         if rough else "")
        summary.append(f"| {name} ({rounds} rounds) | {s['ratio']:.2f} | {target}: "
                       f"{'met' if ok else 'NOT met'} | {1e3 * s['pace_s']:.1f} | "
                       f"{s['ref_ratio']:.2f} |".replace("nan", "-"))
        body += [f"### {name}", "", *head, *rows, ""]
    date = datetime.date.today().isoformat()
    return "\n".join([
        "# Speed", "", f"`{command}`, {date}, on {os.cpu_count()} cores.", "",
        "Time per metre: wall_time_s over the body centre's horizontal path length, the "
        "median of the rounds; the methods and the reference take turns within each "
        "round. Median pace: the optimiser's median pace time. This / reference: the "
        f"optimiser of this checkout over that of {ref_label} per metre.", "",
        *summary, "", *body])


def main(argv: list[str] | None = None) -> int:
    """Run the guard; exit 0 whether or not the targets are met (it measures)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="rounds on flat and paper")
    ap.add_argument("--random-runs", type=int, default=3, help="rounds on random terrains")
    ap.add_argument("--frontier-seeds", type=int, default=0,
                    help="seeds per AMP of the frontier's random 20-30 cm terrains")
    ap.add_argument("--reference", default=REFERENCE,
                    help=f"commit to compare the optimiser with (default {REFERENCE}); "
                         "'none' for none")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "speed.md")
    args = ap.parse_args(argv)
    if min(args.runs, args.random_runs) < 1:
        ap.error("--runs and --random-runs must be at least 1")
    command = "python benchmarks/speed.py " + shlex.join(argv if argv is not None
                                                         else sys.argv[1:])
    sets = terrain_sets(args.runs, args.random_runs, args.frontier_seeds)
    with tempfile.TemporaryDirectory() as tmp:
        ref_root = None
        if args.reference != "none":
            ref_root = Path(tmp) / "reference"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach",
                            str(ref_root), args.reference], check=True,
                           stdout=subprocess.DEVNULL)
        children: list[Child] = []
        try:
            children.append(Child("NEW", ROOT))
            sides = [(children[0], m) for m in METHODS]
            if ref_root is not None:
                children.append(Child("REF", ref_root))
                sides.append((children[1], "optimised"))
            for c in children:
                print(f"{c.label}: {c.package}", file=sys.stderr)
            runs: dict = {}
            for _, terrains, rounds in sets:
                runs.update(measure(sides, terrains, rounds))
        finally:
            for c in children:
                c.close()
            if ref_root is not None:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(ref_root)], check=False)
    text = report(sets, runs, ref_root is not None, command.strip(), args.reference)
    print(text)
    args.out.write_text(text)
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        sys.exit(child(sys.argv[2]))
    sys.exit(main())
