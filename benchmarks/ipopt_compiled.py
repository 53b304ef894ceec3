"""Ipopt on interpreted vs compiled evaluations, on the captured real pace problems.

    PYTHONPATH=. python benchmarks/ipopt_compiled.py [--runs 7]

Solves every problem of tests/data/pace_problems.npz with the planner's Ipopt, on CasADi's
interpreted SX evaluations and on the compiled library, the two taking turns problem by
problem for each of ``--runs`` passes (solvers built beforehand, compiled libraries
waited for); prints the median pass time of each, the time inside the evaluations (from
CasADi's statistics), the ratio, and whether the outcomes agree.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.formulation import pace_problems
from ptinto_opt.planners.optimiser.params import Formulation, PlannerParams
from ptinto_opt.planners.optimiser.solvers import Ipopt
from ptinto_opt.robot.geometry import TRIPODS

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "pace_problems.npz"
VECTORS = ("p", "lbx", "ubx", "lbg", "ubg", "x0")
EVALS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def captured() -> list[tuple]:
    """(problem, its vectors) of each captured solve."""
    d = np.load(DATA)
    cut = {k: np.concatenate([[0], np.cumsum(d[f"{k}_n"])]) for k in VECTORS}
    out = []
    for i in range(len(d["ok"])):
        tri = next(t for t in TRIPODS if t[0] == d["tripod"][i])
        prob = pace_problems(Formulation(samples=int(d["samples"][i])))[tri].problem
        out.append((prob, {k: d[k][cut[k][i]:cut[k][i + 1]] for k in VECTORS}))
    return out


def solve(solver: Ipopt, prob, vectors: dict) -> tuple[float, float, float | None, int]:
    """(wall time, time in evaluations [s], objective or None, iterations) of one solve."""
    for key, value in vectors.items():
        setattr(prob, key, value.copy())
    t = time.perf_counter()
    try:
        sol = solver.solve(prob)
        f, its = sol.objective, sol.iterations
    except NoSolutionFound:
        f, its = None, -1
    wall = time.perf_counter() - t
    stats = solver.function(prob).stats()
    return wall, sum(stats.get(f"t_wall_{e}", 0.0) for e in EVALS), f, its


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    max_iter = PlannerParams().solver.ipopt_max_iter
    solvers = {"interpreted": Ipopt(max_iter=max_iter, compiled=False),
               "compiled": Ipopt(max_iter=max_iter)}
    cases = captured()
    probs = {id(p): p for p, _ in cases}.values()
    if not all(p.ipopt_evals.wait() for p in probs):
        raise SystemExit("no compiled evaluations (no compiler, or PTINTO_OPT_COMPILE=0)")
    for prob in probs:
        for solver in solvers.values():
            solver.function(prob)  # built outside the timing
    passes = {k: [] for k in solvers}
    evals = {k: [] for k in solvers}
    outcome = {}
    for _ in range(args.runs):
        total = {k: [0.0, 0.0] for k in solvers}
        for i, (prob, vectors) in enumerate(cases):
            for name, solver in solvers.items():  # alternating, problem by problem
                wall, ev, f, its = solve(solver, prob, vectors)
                total[name][0] += wall
                total[name][1] += ev
                outcome[name, i] = (f, its)
        for name in solvers:
            passes[name].append(total[name][0])
            evals[name].append(total[name][1])
    n = len(cases)
    solved = [outcome["compiled", i][0] is not None for i in range(n)]
    same_set = solved == [outcome["interpreted", i][0] is not None for i in range(n)]
    rel = max((abs(outcome["compiled", i][0] - outcome["interpreted", i][0])
               / max(1.0, abs(outcome["interpreted", i][0])) for i in range(n) if solved[i]),
              default=0.0)
    same_its = sum(outcome["compiled", i][1] == outcome["interpreted", i][1] for i in range(n))
    med = {k: statistics.median(v) for k, v in passes.items()}
    med_ev = {k: statistics.median(v) for k, v in evals.items()}
    print(f"Ipopt on {n} captured pace problems ({sum(solved)} solved), {args.runs} passes, "
          "medians")
    print(f"{'evaluations':<12} {'pass [s]':>9} {'per solve [ms]':>15} {'in evaluations [s]':>19}")
    for name in solvers:
        print(f"{name:<12} {med[name]:>9.3f} {1e3 * med[name] / n:>15.1f} "
              f"{med_ev[name]:>19.3f}")
    print(f"ratio interpreted / compiled: {med['interpreted'] / med['compiled']:.2f} "
          f"(evaluations alone {med_ev['interpreted'] / med_ev['compiled']:.2f})")
    print(f"same successes: {same_set}; largest relative objective difference {rel:.1e}; "
          f"same iteration count on {same_its} of {n}")


if __name__ == "__main__":
    main()
