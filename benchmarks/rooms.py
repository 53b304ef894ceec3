"""Where the robot fits: the optimiser on the ``corridor:W`` and ``clutter:SEED`` families
(docs/terrains.md), tuning seeds and held-out seeds side by side.

    python benchmarks/rooms.py [--tune 1..5] [--held-out 101..105] [--widths 0.5 1.0 2.0 3.0]
        [--out results/rooms.md]

Each run is planned once with the default parameters and checked (``check_trajectory``,
invariant 8 included). For a corridor the table gives the least body turn inside the
corridor (|heading| folded into [0, 90] deg: 90 is walking sideways). Seeds 1-50 of
``clutter`` are the ones route parameters may be tuned on; 101-150 are held out.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from ptinto_opt import check_trajectory, load_terrain
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.planners.optimiser import plan

ROOT = Path(__file__).resolve().parent.parent
CORRIDOR_X = (4.5, 9.5)  # [m] the corridor's extent along x in ``corridor:W``


def seeds(text: str) -> list[int]:
    """``A..B`` or ``A`` as a list of seeds."""
    a, _, b = text.partition("..")
    return list(range(int(a), int(b or a) + 1))


def run(spec: str) -> dict:
    """Plan ``spec`` and describe the run (status, paces, time [s], checker, turn)."""
    terrain = load_terrain(spec)
    t0 = time.perf_counter()
    result = plan(terrain)
    wall = time.perf_counter() - t0
    report = check_trajectory(result.trajectory, terrain)
    rot = result.trajectory.body_rot
    yaw = np.degrees(np.arctan2(rot[:, 1, 0], rot[:, 0, 0]))
    x = result.trajectory.body_pos[:, 0]
    inside = (x > CORRIDOR_X[0]) & (x < CORRIDOR_X[1])
    turn = None
    if spec.startswith("corridor") and inside.any():
        turn = float(np.abs((yaw[inside] + 90.0) % 180.0 - 90.0).min())
    return {"spec": spec, "status": result.status, "paces": result.paces,
            "s": wall, "checker_ok": bool(report.ok), "turn_deg": turn,
            "reason": result.reason}


def table(rows: list[dict]) -> list[str]:
    out = ["| terrain | status | paces | plan s | checker | least turn in corridor deg |",
           "|---|---|---|---|---|---|"]
    for r in rows:
        turn = "" if r["turn_deg"] is None else f"{r['turn_deg']:.1f}"
        out.append(f"| {r['spec']} | {r['status']} | {r['paces']} | {r['s']:.1f} | "
                   f"{'ok' if r['checker_ok'] else 'FAILED'} | {turn} |")
    return out


def summary(name: str, rows: list[dict]) -> str:
    reached = sum(r["status"] == "reached" and r["checker_ok"] for r in rows)
    times = [r["s"] for r in rows]
    worst = max(times) if times else math.nan
    return (f"| {name} | {reached}/{len(rows)} | {np.median(times):.1f} | {worst:.1f} |"
            if rows else f"| {name} | 0/0 | - | - |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tune", default="1..5", help="clutter seeds that may be tuned on")
    ap.add_argument("--held-out", default="101..105", help="clutter seeds never tuned on")
    ap.add_argument("--widths", type=float, nargs="*", default=[0.5, 1.0, 2.0, 3.0],
                    help="corridor widths [m]")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "rooms.md")
    args = ap.parse_args(argv)
    groups = {"corridor": [f"corridor:{w:g}" for w in args.widths],
              f"clutter {args.tune} (tuning)": [f"clutter:{s}" for s in seeds(args.tune)],
              f"clutter {args.held_out} (held out)":
                  [f"clutter:{s}" for s in seeds(args.held_out)]}
    done: dict[str, list[dict]] = {}
    for name, specs in groups.items():
        done[name] = []
        for spec in specs:
            row = run(spec)
            print(f"{spec}: {row['status']} in {row['s']:.1f} s", file=sys.stderr)
            done[name].append(row)
    text = ["# Where the robot fits: corridors and clutter", "",
            f"`python benchmarks/rooms.py --tune {args.tune} --held-out {args.held_out} "
            f"--widths {' '.join(f'{w:g}' for w in args.widths)}` "
            f"({time.strftime('%Y-%m-%d')}, 2 cores; times include first compiles)", "",
            "| set | reached and valid | median plan s | longest plan s |",
            "|---|---|---|---|"]
    text += [summary(name, rows) for name, rows in done.items()]
    for name, rows in done.items():
        text += ["", f"## {name}", "", *table(rows)]
        text += [f"- {r['spec']}: {r['reason']}" for r in rows if r["status"] != "reached"]
    atomic_write_text(args.out, "\n".join(text) + "\n")
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
