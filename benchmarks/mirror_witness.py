"""The mirror witness: every step-up the optimiser climbs, reversed in time and mirrored
front to back, is a valid descent of the same step (PTinto is symmetric front to back).

For each H, plans ``step-up:H`` with the optimiser (straight, as the frontier does),
certifies it on its terrain, and checks its image (:func:`ptinto_opt.verify.mirror.
reverse_and_mirror`) on the mirrored terrain with the same checker. Writes
results/mirror_witness.md: per H the climb's verdict and time, and whether its image
passes, so that the step-downs the frontier reports can be read against the climbs.

    python benchmarks/mirror_witness.py [--values 10,20,30] [--out results/mirror_witness.md]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
H_VALUES = tuple(range(10, 55, 5))  # [cm]


def witness(h_cm: int) -> dict:
    """The climb of ``step-up:H`` and the check of its mirror image."""
    from ptinto_opt.planners.optimiser import PlannerParams, plan
    from ptinto_opt.planners.optimiser.params import Routing
    from ptinto_opt.terrain.ground import load_terrain
    from ptinto_opt.verify.checker import check_trajectory
    from ptinto_opt.verify.mirror import reverse_and_mirror

    terrain = load_terrain(f"step-up:{h_cm}")
    t0 = time.perf_counter()
    result = plan(terrain, params=PlannerParams(routing=Routing(routes=False)))
    seconds = time.perf_counter() - t0
    climb = check_trajectory(result.trajectory, terrain)
    row = {"h_cm": h_cm, "status": result.status, "paces": result.paces,
           "seconds": seconds, "climb_ok": climb.ok, "image_ok": None, "margin_m": None,
           "reason": result.reason}
    if result.status == "reached" and climb.ok:
        image, mirrored = reverse_and_mirror(result.trajectory, terrain)
        report = check_trajectory(image, mirrored, check_start=False)
        row.update(image_ok=report.ok, margin_m=report.min_margin_m,
                   problems="; ".join(report.problems[:2]))
    return row


def markdown(rows: list[dict], command: str) -> str:
    lines = ["# Mirror witness: each step-up climbed, descended backwards", "",
             f"`{command}`. Each climb of `step-up:H` by the optimiser (no routes, as in "
             "the frontier) is certified on its terrain; its image, reversed in time and "
             "mirrored front to back (x -> L - x, legs 1 <-> 3 and 4 <-> 6, A1 -> -A1), is "
             "checked by the same checker on the mirrored terrain (the step going down), "
             "from its first state (it does not start in the rest pose).", "",
             "| H cm | climb | paces | time s | image valid | image's least margin cm |",
             "|---:|---|---:|---:|---|---:|"]
    for r in rows:
        image = "-" if r["image_ok"] is None else ("yes" if r["image_ok"] else
                                                   f"no: {r['problems']}")
        margin = "-" if r["margin_m"] is None else f"{100 * r['margin_m']:.1f}"
        climb = r["status"] if r["climb_ok"] else f"{r['status']} (check failed)"
        lines.append(f"| {r['h_cm']} | {climb} | {r['paces']} | {r['seconds']:.1f} | "
                     f"{image} | {margin} |")
    climbed = [r["h_cm"] for r in rows if r["image_ok"]]
    lines += ["", "Descents witnessed: " + (f"every step of {min(climbed)}-{max(climbed)} cm"
                                             if climbed else "none") + "."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--values", default=",".join(map(str, H_VALUES)),
                    help="step heights H [cm], comma-separated")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "mirror_witness.md")
    args = ap.parse_args(argv)
    try:
        values = [int(v) for v in args.values.split(",")]
    except ValueError:
        ap.error(f"--values: integers like 10,20,30, got {args.values!r}")
    from ptinto_opt.fileio import atomic_write_text
    from ptinto_opt.planners.optimiser import PlannerParams, prepare

    prepare(PlannerParams())
    rows = []
    for h in values:
        rows.append(witness(h))
        r = rows[-1]
        print(f"step-up:{h}: {r['status']} in {r['seconds']:.1f} s, image "
              f"{r['image_ok']}", file=sys.stderr, flush=True)
    command = "python benchmarks/mirror_witness.py " + " ".join(
        argv if argv is not None else sys.argv[1:])
    text = markdown(rows, command.strip())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
