"""Where the optimiser's planning time goes: a breakdown by kind of work, and cProfile.

    python benchmarks/profile_planner.py                     # flat, paper, random:3
    python benchmarks/profile_planner.py --runs 5 --terrains flat,random:7 --out FILE.md
    python benchmarks/profile_planner.py --runs 1 --terrains random:3:20x10:30@8

(``SPEC@X``: the terrain planned to the goal line x >= X [m], as benchmarks/frontier.py does.)

Each terrain is planned ``--runs`` times after an untimed warm-up plan. (a) The
breakdown: the functions below are wrapped with a timer that charges each call's own time
(its time less that of the wrapped calls inside it) to its category, so the categories add
up to the plan's wall time. (b) cProfile of the same plans (a separate pass, its overhead
inflates what it lists): the functions with the most own time. Markdown goes to stdout and
to ``--out``.
"""

from __future__ import annotations

import argparse
import cProfile
import datetime
import functools
import io
import pstats
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from ptinto_opt import load_terrain
from ptinto_opt.planners.optimiser import candidates, pace, planner, problem, search, warmstart
from ptinto_opt.planners.optimiser.solvers import solvers

CATEGORIES = {  # category: the (owner, attribute) pairs it is charged for
    "interior-point solves": [(solvers.InteriorPoint, "solve")],
    "Ipopt": [(solvers.Ipopt, "solve")],
    "problem setup (bounds, parameters, guesses, warm starts)": [
        (problem.PaceProblem, "configure"), (problem.PaceProblem, "initial_guess"),
        (warmstart.WarmStarts, "across"), (pace.PacePlanner, "setting")],
    "candidate generation": [
        (candidates.LandingChooser, n) for n in ("candidates", "free_landing", "look_lift",
                                                 "rough_ahead", "obstacles")],
    "certification: re-sampling": [(pace.PacePlanner, "densify")],
    "certification: checker": [(pace, "check_trajectory")],
    "certification: statics (force bound)": [(pace, "force_bound_breach")],
    "certification: other (joining rows, acceptance)": [(pace.PacePlanner, "certify")],
    "pace bookkeeping (attempts, candidate loop)": [
        (pace.PacePlanner, n) for n in ("plan_pace", "try_landings", "keep_out", "solve",
                                        "second_opinion")],
    "search bookkeeping": [(search.PaceSearch, "run"), (pace.PacePlanner, "plan_request")],
    "output and set-up (routes, bounds, joining the plan)": [(planner, "plan")],
}


class Breakdown:
    """Own time per category [s], charged by the wrappers :meth:`install` puts in."""

    def __init__(self) -> None:
        self.own = dict.fromkeys(CATEGORIES, 0.0)
        self.calls = dict.fromkeys(CATEGORIES, 0)
        self.stack: list[list] = []  # [category, start time [s], time of wrapped callees]

    def wrap(self, fn, category: str):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self.stack.append([category, time.perf_counter(), 0.0])
            try:
                return fn(*args, **kwargs)
            finally:
                cat, start, inner = self.stack.pop()
                spent = time.perf_counter() - start
                self.own[cat] += spent - inner
                self.calls[cat] += 1
                if self.stack:
                    self.stack[-1][2] += spent
        return timed

    def install(self) -> None:
        """Wrap every function of :data:`CATEGORIES` (for this process)."""
        for cat, targets in CATEGORIES.items():
            for owner, name in targets:
                setattr(owner, name, self.wrap(getattr(owner, name), cat))

    def reset(self) -> None:
        self.own = dict.fromkeys(CATEGORIES, 0.0)
        self.calls = dict.fromkeys(CATEGORIES, 0)


def breakdown_table(name: str, b: Breakdown, paces: int, path_m: float, wall: float,
                    runs: int) -> list[str]:
    """The markdown rows of one terrain's breakdown.

    Args:
        name: the terrain.
        b: its breakdown over ``runs`` plans.
        paces: paces of all runs together.
        path_m: path length of all runs together [m].
        wall: wall time of all runs together [s].
        runs: the plans measured.

    Returns:
        Lines of markdown.
    """
    lines = [f"### {name}", "",
             f"{runs} plans, {paces // runs} paces, {path_m / runs:.2f} m of path each: "
             f"{1e3 * wall / path_m:.1f} ms/m, {1e3 * wall / paces:.1f} ms per pace.", "",
             "| category | ms/m | ms per pace | share | calls per pace |",
             "|---|---:|---:|---:|---:|"]
    total = sum(b.own.values())
    for cat in sorted(CATEGORIES, key=lambda c: -b.own[c]):
        lines.append(f"| {cat} | {1e3 * b.own[cat] / path_m:.2f} | "
                     f"{1e3 * b.own[cat] / paces:.2f} | {100 * b.own[cat] / total:.0f}% | "
                     f"{b.calls[cat] / paces:.1f} |")
    return lines + [""]


def top_functions(terrain, goal_x: float | None, runs: int, count: int) -> list[str]:
    """cProfile's functions with the most own time over ``runs`` plans of ``terrain``
    (to the goal line x >= ``goal_x`` [m], None: the terrain's goal)."""
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(runs):
        planner.plan(terrain, goal_x=goal_x)
    prof.disable()
    out = io.StringIO()
    st = pstats.Stats(prof, stream=out)
    rows = ["| function | own s | cumulative s | calls |", "|---|---:|---:|---:|"]
    entries = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:count]
    for (file, line, fn), (_cc, nc, tt, ct, _callers) in entries:
        where = "/".join(Path(file).parts[-2:]) if file != "~" else "built-in"
        rows.append(f"| `{where}:{line} {fn}` | {tt:.3f} | {ct:.3f} | {nc} |")
    return rows + [""]


def main(argv: list[str] | None = None) -> int:
    """Profile; write the markdown."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--terrains", default="flat,paper,random:3")
    ap.add_argument("--runs", type=int, default=5, help="plans per terrain")
    ap.add_argument("--top", type=int, default=12, help="cProfile rows per terrain")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    names = args.terrains.split(",")
    planner.plan(load_terrain("flat"))  # warm-up: builds the pace problems
    b = Breakdown()
    b.install()
    command = "python benchmarks/profile_planner.py " + shlex.join(
        argv if argv is not None else sys.argv[1:])
    lines = ["## Breakdown", "", f"`{command.strip()}`, {datetime.date.today()}.", ""]
    tops = ["## cProfile: most own time", ""]
    for name in names:
        spec, _, goal = name.partition("@")
        goal_x = float(goal) if goal else None
        terrain = load_terrain(spec)
        planner.plan(terrain, goal_x=goal_x)  # this terrain's first plan (untimed)
        b.reset()
        paces, path, wall = 0, 0.0, 0.0
        for _ in range(args.runs):
            r = planner.plan(terrain, goal_x=goal_x)
            xy = np.asarray(r.trajectory.body_pos)[:, :2]
            paces += r.paces
            path += float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum())
            wall += r.wall_time_s
        lines += breakdown_table(name, b, paces, path, wall, args.runs)
        tops += [f"### {name}", "", *top_functions(terrain, goal_x, args.runs, args.top)]
    text = "\n".join(lines + tops)
    print(text)
    if args.out:
        args.out.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
