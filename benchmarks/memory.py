"""Peak memory and planning time per metre of long flat walks (the streamed export).

    python benchmarks/memory.py [--distances 100,1000,10000] [--repeats 3] [--out FILE.md]

Each walk is one ``ptinto-opt plan --terrain flat --goal-x-m X`` under ``/usr/bin/time -v``
(its peak resident set) in a fresh process, written to a temporary directory; the time per
metre is the summary's ``wall_time_s`` over its ``distance_m``, the median of the repeats
(the walks taking turns), the peak the largest. Targets: a 10 km walk under
300 MB, time per metre within 20% from 100 m to 10 km.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
START_X = 1.0  # [m] the flat terrain's start


def walk(distance: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        paces = int(distance / 0.5) + 50  # a flat pace is ~0.85 m
        cmd = ["/usr/bin/time", "-v", sys.executable, "-m", "ptinto_opt.cli", "plan",
               "--terrain", "flat", "--goal-x-m", str(START_X + distance), "--paces",
               str(paces), "--out", str(out), "--quiet"]
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
        peak = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
        if proc.returncode != 0 or peak is None:
            raise SystemExit(f"walk of {distance:g} m failed ({proc.returncode}):\n"
                             f"{proc.stdout}\n{proc.stderr}")
        summary = json.loads((out / "summary.json").read_text())
        csv_bytes = (out / "trajectory.csv").stat().st_size
    return {"distance_m": summary["distance_m"], "status": summary["status"],
            "paces": summary["paces"], "rows": summary["rows"],
            "peak_mb": int(peak.group(1)) / 1024.0, "csv_mb": csv_bytes / 2**20,
            "s_per_m": summary["wall_time_s"] / summary["distance_m"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--distances", default="100,1000,10000", help="walk lengths [m]")
    ap.add_argument("--repeats", type=int, default=3, help="walks of each length")
    ap.add_argument("--out", type=Path, default=None, help="write the table here (markdown)")
    args = ap.parse_args()
    distances = [float(v) for v in args.distances.split(",")]
    runs: dict[float, list[dict]] = {d: [] for d in distances}
    for k in range(args.repeats):
        for d in distances:
            print(f"walking {d:g} m ({k + 1}/{args.repeats}) ...", file=sys.stderr, flush=True)
            runs[d].append(walk(d))
    rows = []
    for d in distances:
        one = dict(runs[d][0])
        one["s_per_m"] = statistics.median(r["s_per_m"] for r in runs[d])
        one["peak_mb"] = max(r["peak_mb"] for r in runs[d])
        rows.append(one)
    base = rows[0]["s_per_m"]
    lines = ["| walk | status | paces | rows | CSV MB | peak RSS MB | planning s/m | "
             "vs first |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['distance_m']:.0f} m | {r['status']} | {r['paces']} | {r['rows']} "
                     f"| {r['csv_mb']:.0f} | {r['peak_mb']:.0f} | {r['s_per_m']:.5f} | "
                     f"{r['s_per_m'] / base:.2f} |")
    longest = rows[-1]
    ok = (longest["peak_mb"] < 300 and all(r["status"] == "reached" for r in rows)
          and all(abs(r["s_per_m"] / base - 1) <= 0.2 for r in rows))
    lines.append("")
    lines.append(f"verdict: {'pass' if ok else 'FAIL'} (peak under 300 MB on the longest "
                 "walk, every walk reached, time per metre within 20% of the first)")
    table = "\n".join(lines) + "\n"
    print(table)
    if args.out is not None:
        args.out.write_text(table)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
