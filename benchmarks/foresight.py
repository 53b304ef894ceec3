"""Foresight variants on the frontier's hard terrains: how high a look-ahead lift the pace
before a step should demand.

A pace's look-ahead lifts the next pace's swing feet enough to clear the blocks ahead of
them, capped at ``PaceParams.max_look_lift``. This plans each terrain (straight, as the
frontier does) under each variant and prints one line per run:

- ``default``: the planner's parameters;
- ``cap=C``: ``max_look_lift = C`` [m] for every pace;
- ``alt=C``: the default cap, with an expansion ``foresight`` asking for the cap C right
  after the first attempt (and its Ipopt-alone retry), so the search tries it where a
  pace leads into a dead end;
- ``cap=C,alt=D``: both, the cap C for every pace and the expansion asking for D;
- ``budget=B/W`` (alone or after the others): the search's budget B and wide budget W
  [solves] (a run whose ``most stuck`` count stays below B plans the same under any
  budget above it).

A terrain ``random:A..B:ROWSxCOLS:AMP`` stands for the seeds A to B. ``--jobs N`` runs N
terrains at a time (one process each).

    python benchmarks/foresight.py cap=0.5 alt=0.5 cap=0.5,alt=0.3 -- step-up:40 bump:35
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace


def params_of(variant: str):
    """The planner's parameters of ``variant`` (``default``, ``cap=C``, ``alt=C`` or
    ``cap=C,alt=D``)."""
    from ptinto_opt.planners.optimiser.expansions import EXPANSIONS, Expansion
    from ptinto_opt.planners.optimiser.params import PaceParams, PlannerParams, Routing

    out = PlannerParams(routing=Routing(routes=False))
    if variant == "default":
        return out
    for part in variant.split(","):
        kind, _, value = part.partition("=")
        if kind == "budget":
            b, _, w = value.partition("/")
            try:
                out = replace(out, search=replace(out.search, budget=int(b),
                                                  wide_budget=int(w or b)))
            except ValueError:
                kind = ""
            else:
                continue
        try:
            cap = float(value)
        except ValueError:
            kind = ""
        if kind == "cap":
            out = replace(out, pace=PaceParams(max_look_lift=cap))
        elif kind == "alt":
            k = [e.name for e in EXPANSIONS].index("ipopt") + 1
            ahead = EXPANSIONS[:k] + (Expansion("foresight", look_lift=cap),) + EXPANSIONS[k:]
            out = replace(out, search=replace(out.search, expansions=ahead))
        else:
            raise SystemExit(f"unknown variant {variant!r}: default, cap=C, alt=C, "
                             "cap=C,alt=D or budget=B/W after any of them")
    return out


def expand(spec: str) -> list[str]:
    """``spec``, or the terrains ``random:A..B:...`` stands for (one per seed)."""
    parts = spec.split(":")
    if parts[0] == "random" and len(parts) > 1 and ".." in parts[1]:
        a, b = (int(v) for v in parts[1].split(".."))
        return [":".join(["random", str(k), *parts[2:]]) for k in range(a, b + 1)]
    return [spec]


def plan_spec(variant: str, spec: str):
    """Plan one terrain under one variant, straight as the frontier plans it (random
    terrains to its goal x); the run and its wall time [s]."""
    from ptinto_opt.planners.optimiser import plan, prepare
    from ptinto_opt.sweep.tasks import RANDOM_GOAL_X
    from ptinto_opt.terrain.ground import load_terrain

    params = params_of(variant)
    prepare(params)
    goal = RANDOM_GOAL_X if spec.startswith("random:") else None  # the frontier's
    t0 = time.perf_counter()
    r = plan(load_terrain(spec), params=params, goal_x=goal)
    return r, time.perf_counter() - t0


def run_one(job: tuple[str, str]) -> str:
    """Plan one terrain under one variant; its line."""
    variant, spec = job
    r, seconds = plan_spec(variant, spec)
    e = r.extra
    return (f"{variant} {spec}: {r.status}, {r.paces} paces, {seconds:.1f} s, "
            f"{e['solves']} solves, most stuck {e['search_most_stuck']}, widened "
            f"{e['search_widened']}")


def main(argv: list[str]) -> int:
    jobs = 1
    if "--jobs" in argv:
        k = argv.index("--jobs")
        jobs = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    if "--" not in argv:
        raise SystemExit(__doc__)
    cut = argv.index("--")
    variants, terrains = argv[:cut], [t for s in argv[cut + 1:] for t in expand(s)]
    for v in variants:
        params_of(v)  # refuse a bad variant before any run
    work = [(v, t) for v in variants for t in terrains]
    if jobs <= 1:
        for job in work:
            print(run_one(job), flush=True)
        return 0
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(jobs, maxtasksperchild=20) as pool:
        for line in pool.imap(run_one, work):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
