"""Capture the planner's real pace problems as the interior-point method meets them.

    PYTHONPATH=. python benchmarks/capture_pace_problems.py OUT.npz [--terrains random:1 ...]
        [--failures N] [--successes N]

Plans each terrain with the default parameters, recording every solve the interior-point
method attempts (tripod, samples, p, bounds, x0, lam0, its outcome and whether it showed
infeasibility); keeps every failure not shown infeasible, a spread of the other failures
and of the successes, solves each kept problem with Ipopt from the same start (its
outcome recorded too) and saves them for tests/test_captured_problems.py.
"""

from __future__ import annotations

import argparse

import numpy as np

from ptinto_opt.planners.optimiser import planner as planner_mod
from ptinto_opt.planners.optimiser.formulation import pace_problems
from ptinto_opt.planners.optimiser.params import Formulation
from ptinto_opt.planners.optimiser.solvers import solvers as solvers_mod
from ptinto_opt.robot.geometry import TRIPODS
from ptinto_opt.terrain.ground import load_terrain

TERRAINS = ["paper"] + [f"random:{i}" for i in range(1, 21)]


def capture(terrains: list[str]) -> list[dict]:
    form = planner_mod.DEFAULT_PARAMS.formulation
    where = {}
    for samples in (form.samples, 1):
        for tri, pp in pace_problems(Formulation(samples=samples)).items():
            where[id(pp.problem)] = (tri, samples)
    name = ""
    seen: list[dict] = []
    solve = solvers_mod.InteriorPoint.solve

    def recording(self, problem, lam0=None):
        rec = {"tripod": where[id(problem)][0][0], "samples": where[id(problem)][1],
               "p": problem.p.copy(), "lbx": problem.lbx.copy(), "ubx": problem.ubx.copy(),
               "lbg": problem.lbg.copy(), "ubg": problem.ubg.copy(),
               "x0": problem.x0.copy(), "lam0": lam0, "terrain": name}
        try:
            sol = solve(self, problem, lam0)
        except solvers_mod.NoSolutionFound as exc:
            rec.update(ok=False, f=np.nan, status=str(exc),
                       infeasible=bool(getattr(exc, "infeasible", False)))
            seen.append(rec)
            raise
        rec.update(ok=True, f=sol.objective, status="converged", infeasible=False)
        seen.append(rec)
        return sol

    solvers_mod.InteriorPoint.solve = recording
    try:
        for name in terrains:
            r = planner_mod.plan(load_terrain(name))
            print(name, r.status, r.paces, sum(not s["ok"] for s in seen), len(seen),
                  flush=True)
    finally:
        solvers_mod.InteriorPoint.solve = solve
    return seen


def save(path: str, recs: list[dict]) -> None:
    ng = max(len(r["lbg"]) for r in recs)
    nx = max(len(r["lbx"]) for r in recs)
    out: dict[str, np.ndarray] = {}
    for key in ("tripod", "samples", "ok", "f", "status", "terrain", "infeasible",
                "ipopt_ok", "ipopt_f"):
        out[key] = np.array([r[key] for r in recs])
    # Ragged vectors (two problem sizes) stored flat, with their lengths.
    for key in ("p", "lbx", "ubx", "lbg", "ubg", "x0"):
        out[key] = np.concatenate([r[key] for r in recs])
        out[key + "_n"] = np.array([len(r[key]) for r in recs])
    lam = [r["lam0"] if r["lam0"] is not None else np.zeros(0) for r in recs]
    out["lam0"] = np.concatenate(lam)
    out["lam0_n"] = np.array([len(v) for v in lam])
    assert nx and ng
    np.savez_compressed(path, **out)


def second_opinions(recs: list[dict]) -> None:
    """Ipopt's outcome on each record, from the start the interior-point method had."""
    ipopt = solvers_mod.Ipopt(max_iter=planner_mod.DEFAULT_PARAMS.solver.ipopt_max_iter)
    for r in recs:
        tri = next(t for t in TRIPODS if t[0] == r["tripod"])
        prob = pace_problems(Formulation(samples=r["samples"]))[tri].problem
        for key in ("p", "lbx", "ubx", "lbg", "ubg", "x0"):
            setattr(prob, key, r[key].copy())
        try:
            r.update(ipopt_ok=True, ipopt_f=ipopt.solve(prob).objective)
        except solvers_mod.NoSolutionFound:
            r.update(ipopt_ok=False, ipopt_f=np.nan)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--terrains", nargs="*", default=TERRAINS)
    ap.add_argument("--failures", type=int, default=30,
                    help="failures shown infeasible kept (all others are)")
    ap.add_argument("--successes", type=int, default=30)
    a = ap.parse_args()
    recs = capture(a.terrains)
    rng = np.random.default_rng(0)

    def spread(rs: list[dict], n: int) -> list[dict]:
        return [rs[i] for i in sorted(rng.choice(len(rs), min(n, len(rs)), replace=False))]

    doubtful = [r for r in recs if not r["ok"] and not r["infeasible"]]
    kept = doubtful + spread([r for r in recs if r["infeasible"]], a.failures) + spread(
        [r for r in recs if r["ok"]], a.successes)
    second_opinions(kept)
    print(f"{len(recs)} IPM solves, {sum(not r['ok'] for r in recs)} failures "
          f"({len(doubtful)} not shown infeasible); kept {len(kept)}")
    for r in kept:
        if not r["ok"] or not r["ipopt_ok"]:
            ipopt = f"f = {r['ipopt_f']:.6g}" if r["ipopt_ok"] else "failed"
            print(f"  {r['terrain']} samples {r['samples']}: {r['status']}; Ipopt {ipopt}")
    save(a.out, kept)


if __name__ == "__main__":
    main()
