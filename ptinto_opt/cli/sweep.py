"""``ptinto-opt sweep``: a terrain family over several values for several methods, one
table (a resumable sweep directory; the sweep itself is :mod:`ptinto_opt.sweep`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ptinto_opt.cli.options import add_load_options, finite_float, integer, loads_of
from ptinto_opt.planners.methods import COMPARED
from ptinto_opt.sweep import LocalPool, SweepStore, executor, run_sweep, sweep_options
from ptinto_opt.sweep.executors import MAX_JOBS, SCHEDULER_TIMEOUT_S
from ptinto_opt.sweep.tasks import MAX_RUNS, SWEEP_FAMILIES


def _note(quiet: bool, text: str) -> None:
    if not quiet:
        print(f"ptinto-opt: {text}", file=sys.stderr)


def _resume_note(store: SweepStore) -> str | None:
    if not store.exists or store.restart:
        return None
    done, total = len(store.kept), len(store.tasks)
    extra = [f"{n} {what}" for n, what in ((store.dropped, "unfinished line(s) dropped"),
                                            (store.retried, "error row(s) to run again"))
             if n]
    more = f" ({', '.join(extra)})" if extra else ""
    return f"resuming {store.out}: {done} of {total} runs already done{more}"


def _prepare_here(quiet: bool, task) -> None:
    """Build the optimiser's problems in this process first: a machine's first compile
    happens once, with its note, instead of in every worker."""
    from ptinto_opt.planners.optimiser import prepare  # deferred: casadi
    from ptinto_opt.sweep.row import planner_params

    prepare(planner_params(task), on_compile=lambda: _note(
        quiet, "compiling the optimiser's evaluations for this machine (once, a few "
               "minutes)"))


def cmd_sweep(args: argparse.Namespace) -> int:
    loads = loads_of(args)
    options = sweep_options(args.family, args.values, args.seeds, args.methods,
                            (loads.payload_kg, loads.payload_at, loads.mu))
    store = SweepStore(args.out, options, args.restart)  # checked, nothing written yet
    try:
        with executor(args.jobs, args.scheduler, args.scheduler_timeout_s) as pool:
            note = _resume_note(store)
            if note:
                _note(args.quiet, note)
            todo = store.todo
            optimised = [t for t in todo if t.method == "optimised"]
            if isinstance(pool, LocalPool) and optimised:
                _prepare_here(args.quiet, optimised[0])
            elif todo and not isinstance(pool, LocalPool) and pool.workers == 0:
                _note(args.quiet, f"the scheduler at {args.scheduler} has no workers yet; "
                                  "the sweep waits for them")
            from tqdm import tqdm

            with tqdm(total=len(store.tasks), initial=len(store.kept), desc="sweep",
                      unit="run", file=sys.stderr, disable=args.quiet,
                      dynamic_ncols=True) as bar:
                outcome = run_sweep(store, pool, lambda done, total: bar.update(done - bar.n))
    finally:
        store.close()
    print(outcome.summary, end="")
    errors = f"; {outcome.errors} ended in error" if outcome.errors else ""
    print(f"ran {outcome.ran} runs, {outcome.kept} were done before{errors}; wrote "
          + ", ".join(str(p) for p in outcome.files))
    return 0


def register(sub) -> None:
    p = sub.add_parser("sweep", help="a terrain family for several methods: one table "
                                     "(resumable; local processes or a Dask cluster)")
    p.add_argument("--family", required=True, help=" | ".join(SWEEP_FAMILIES))
    p.add_argument("--values", required=True,
                   help="V1,V2,... in integer cm: the amplitude AMP for random "
                        "(random:SEED:20x10:AMP, goal x >= 8 m), H for the others")
    p.add_argument("--seeds", type=integer(1, MAX_RUNS), default=None,
                   help="random terrains per value, seeds 1..N (random only; default 1)")
    p.add_argument("--methods", default=",".join(COMPARED),
                   help=f"comma-separated, from {','.join(COMPARED)} (default: all)")
    p.add_argument("--out", required=True, type=Path,
                   help="sweep directory: sweep.json, sweep.csv, summary.md, success.png, "
                        "time.png; rerun with the same options to resume")
    p.add_argument("--jobs", type=integer(1, MAX_JOBS), default=None,
                   help="local worker processes (default: the number of cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the Dask cluster whose scheduler is at ADDRESS "
                        "(e.g. tcp://host:8786) instead of local processes")
    p.add_argument("--scheduler-timeout-s", type=finite_float, default=SCHEDULER_TIMEOUT_S,
                   help=f"how long to wait for the scheduler to answer (default "
                        f"{SCHEDULER_TIMEOUT_S:g} s)")
    p.add_argument("--restart", action="store_true",
                   help="replace the sweep in --out (made with other options)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    add_load_options(p)
    p.set_defaults(func=cmd_sweep)
