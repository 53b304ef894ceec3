"""Walking anywhere: turns in place, goal points, a U-turn, and routes
around obstacles too tall to climb, for the optimiser (and the baseline's ``rotate``).

- Turn in place by 90 and 180 deg on flat: the optimiser's paces (a point goal at the
  start with a heading) against the baseline's ``rotate`` (literal and lift 25 cm).
- A goal point 2.5 m to the side on flat, and a U-turn (a point 2 m behind the start,
  heading 180 deg).
- ``wall-gap``, ``wall-corner`` and ``pillars`` (150 cm obstacles, docs/terrains.md): the
  body path's length against the shortest path that keeps the body centre 1.2 m from every
  such block (``ptinto_opt.navigation.routes.shortest_clear_length``, the same for every method).

    python -m benchmarks.navigation [--out results/navigation.md]

Every trajectory is checked (``check_trajectory``) as an export would be.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from ptinto_opt import check_trajectory, load_terrain
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.navigation.routes import shortest_clear_length
from ptinto_opt.planners.optimiser import plan, prepare
from ptinto_opt.runs.metrics import path_length_m

ROOT = Path(__file__).resolve().parent.parent
OBSTACLES = ("wall-gap", "wall-corner", "pillars")
TARGET_RATIO = 1.3


def _row(name: str, terrain, result, extra: dict | None = None) -> dict:
    report = check_trajectory(result.trajectory, terrain)
    end = result.trajectory.body_pos[-1]
    rot = result.trajectory.body_rot[-1]
    return {"case": name, "method": result.method, "status": result.status,
            "paces": result.paces, "path_m": round(path_length_m(result.trajectory), 3),
            "end_xy_m": [round(float(end[0]), 3), round(float(end[1]), 3)],
            "heading_deg": round(math.degrees(math.atan2(rot[1][0], rot[0][0])), 2),
            "plan_s": round(result.wall_time_s, 2), "checker_ok": bool(report.ok),
            "min_margin_cm": round(100 * report.min_margin_m, 1),
            "reason": result.reason, **(extra or {})}


def turns(rows: list[dict]) -> None:
    flat = load_terrain("flat")
    x, y = flat.start_xy
    for angle in (90, 180):
        name = f"turn {angle} deg in place"
        r = plan(flat, goal=Goal(x, y, heading=math.radians(angle)))
        rows.append(_row(name, flat, r))
        for lift in ("", " lift=25"):
            moves = parse_movement_list(f"rotate {angle}{lift}\n")
            b = run_movement_list(moves, flat)
            row = _row(name, flat, b)
            row["method"] = "baseline rotate" + lift
            rows.append(row)


def points(rows: list[dict]) -> None:
    flat = load_terrain("flat")
    x, y = flat.start_xy
    for name, goal in (("point 2.5 m to the side", Goal(x, y - 2.5)),
                       ("U-turn: 2 m behind, heading 180", Goal(x - 2.0, y,
                                                                heading=math.pi))):
        rows.append(_row(name, flat, plan(flat, goal=goal)))


def obstacles(rows: list[dict]) -> None:
    for name in OBSTACLES:
        t = load_terrain(name)
        ref = shortest_clear_length(t, t.start_xy, Goal(t.goal_x))
        r = plan(t)
        row = _row(f"around: {name}", t, r, {"shortest_clear_m": round(ref, 3)})
        row["ratio"] = round(row["path_m"] / ref, 3) if ref > 0 else None
        row["reroutes"] = r.extra.get("reroutes")
        rows.append(row)


def table(rows: list[dict]) -> str:
    heads = ("case", "method", "status", "paces", "path m", "shortest clear m", "ratio",
             "end heading deg", "plan s", "checked", "min margin cm")
    out = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for r in rows:
        vals = (r["case"], r["method"], r["status"], r["paces"], r["path_m"],
                r.get("shortest_clear_m", "-"), r.get("ratio", "-"), r["heading_deg"],
                r["plan_s"], "yes" if r["checker_ok"] else "NO", r["min_margin_cm"])
        out.append("| " + " | ".join(str(v) for v in vals) + " |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "navigation.md")
    args = ap.parse_args(argv)
    prepare()
    rows: list[dict] = []
    for part in (turns, points, obstacles):
        part(rows)
        print(f"{part.__name__}: done", file=sys.stderr)
    text = ("# Navigation\n\n`python -m benchmarks.navigation`\n\n"
            + table(rows) + "\n\nTarget ratio for the obstacles: at most "
            f"{TARGET_RATIO} (body path / shortest path keeping 1.2 m from every 150 cm "
            "block).\n")
    atomic_write_text(args.out, text)
    atomic_write_text(args.out.with_suffix(".json"), json.dumps(rows, indent=1) + "\n")
    print(text)
    ok = all(r["checker_ok"] for r in rows) and all(
        r["status"] in ("reached", "completed") for r in rows) and all(
        r.get("ratio") is None or r["ratio"] <= TARGET_RATIO for r in rows)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
