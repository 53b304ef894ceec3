"""Export sweep: every planner's run on many seeded random terrains, exported and re-checked.

Each run goes through ``certify_and_export`` (the path the CLI takes) into a temporary
directory; the exported CSV is read back and checked again. Prints one line per failure
and a summary; exits 1 if any exported trajectory fails the checker.

    python benchmarks/export_sweep.py                      # random:1..60, all three methods
    python benchmarks/export_sweep.py --seeds 120 --methods baseline,baseline_lift25
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections import Counter
from pathlib import Path

from tqdm import tqdm

from ptinto_opt import (
    COMPARED,
    certify_and_export,
    check_trajectory,
    load_terrain,
    read_csv,
    run_method,
)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=60, help="random terrains random:1..N")
    ap.add_argument("--methods", default=",".join(COMPARED))
    args = ap.parse_args(argv)
    methods = args.methods.split(",")
    statuses: dict[str, Counter] = {m: Counter() for m in methods}
    failures = 0
    for seed in tqdm(range(1, args.seeds + 1), desc="terrains", file=sys.stderr):
        terrain = load_terrain(f"random:{seed}")
        for method in methods:
            result = run_method(method, terrain)
            with tempfile.TemporaryDirectory() as d:
                record = certify_and_export(result, terrain, d)
                name = "trajectory.csv" if record["checker_ok"] else "trajectory_rejected.csv"
                report = check_trajectory(read_csv(Path(d) / name), terrain)
            statuses[method][record["status"]] += 1
            if not (record["checker_ok"] and report.ok):
                failures += 1
                print(f"random:{seed} {method}: {record['checker_problems'][:2]}")
    for method in methods:
        print(f"{method}: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses[method].items())))
    print(f"{failures} exported trajectories failed the checker")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
