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
- ``cap=C,alt=D``: both, the cap C for every pace and the expansion asking for D.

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
    from ptinto_opt.planners.optimiser.params import PaceParams, PlannerParams, Routing, Search

    out = PlannerParams(routing=Routing(routes=False))
    if variant == "default":
        return out
    for part in variant.split(","):
        kind, _, value = part.partition("=")
        try:
            cap = float(value)
        except ValueError:
            kind = ""
        if kind == "cap":
            out = replace(out, pace=PaceParams(max_look_lift=cap))
        elif kind == "alt":
            ahead = EXPANSIONS[:2] + (Expansion("foresight", look_lift=cap),) + EXPANSIONS[2:]
            out = replace(out, search=Search(expansions=ahead))
        else:
            raise SystemExit(f"unknown variant {variant!r}: default, cap=C, alt=C or "
                             "cap=C,alt=D")
    return out


def main(argv: list[str]) -> int:
    from ptinto_opt.planners.optimiser import plan, prepare
    from ptinto_opt.sweep.tasks import RANDOM_GOAL_X
    from ptinto_opt.terrain.ground import load_terrain

    if "--" not in argv:
        raise SystemExit(__doc__)
    cut = argv.index("--")
    variants, terrains = argv[:cut], argv[cut + 1:]
    for variant in variants:
        params = params_of(variant)
        prepare(params)
        for spec in terrains:
            goal = RANDOM_GOAL_X if spec.startswith("random:") else None  # the frontier's
            t0 = time.perf_counter()
            r = plan(load_terrain(spec), params=params, goal_x=goal)
            e = r.extra
            print(f"{variant} {spec}: {r.status}, {r.paces} paces, "
                  f"{time.perf_counter() - t0:.1f} s, {e['solves']} solves, widened "
                  f"{e['search_widened']}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
