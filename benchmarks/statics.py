"""Benchmark: the statics of PTINTO.md section 8 on flat and paper, all three methods.

For each terrain and method the trajectory is planned once; its statics are then computed
``--repeats`` times (median kept) in the two ways the exports compute them: the whole
trajectory at once (``certify_and_export``: baselines, ``compare``, movement lists) and,
for the optimiser, part by part as its planner hands the rows over (``plan``'s streamed
export). Writes ``results/statics.md`` (the table the README quotes) and
``results/statics.json``.

    python benchmarks/statics.py              # a few seconds after the first compile
    python benchmarks/statics.py --repeats 3
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from ptinto_opt import COMPARED, load_terrain, prepare, run_method
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.statics.stream import StaticsStream, compute_statics

ROOT = Path(__file__).resolve().parent.parent
TERRAINS = ("flat", "paper")
BUDGET_US = 20.0  # the statics target: at most 20 us per recorded state on average


def streamed_us(parts: list, repeats: int) -> float:
    """Median statics time per state [us] of the parts handed over one by one."""
    times = []
    for _ in range(repeats):
        stream = StaticsStream()
        for part in parts:
            stream.add(part)
        times.append(stream.time_s / stream.rows)
    return 1e6 * statistics.median(times)


def measure(terrain_name: str, method: str, repeats: int) -> dict:
    terrain = load_terrain(terrain_name)
    parts: list = []
    kwargs = {"sink": parts.append} if method == "optimised" else {}
    result = run_method(method, terrain, **kwargs)
    traj = result.trajectory if not parts else type(result.trajectory).concatenate(parts)
    runs = [compute_statics(traj) for _ in range(repeats)]
    st = runs[0]
    row = {
        "terrain": terrain_name, "method": method, "status": result.status,
        "rows": len(traj), "distance_m": round(float(traj.body_pos[-1, 0]
                                                     - traj.body_pos[0, 0]), 3),
        "path_length_m": round(st.path_length_m, 3),
        "us_per_state": round(1e6 * statistics.median(r.time_s for r in runs) / len(traj), 2),
        "us_per_state_streamed": round(streamed_us(parts, repeats), 2) if parts else None,
        "parts": len(parts) or 1,
        "qp_states": st.qp_states,
        "actuator_work_J": round(st.work_j, 1),
        "cost_of_transport": None if st.cost_of_transport is None
        else round(st.cost_of_transport, 4),
        "peak_hip_force_N": round(st.peak_hip_force_n, 1),
        "peak_knee_force_N": round(st.peak_knee_force_n, 1),
        "peak_a1_torque_Nm": round(st.peak_a1_torque_nm, 1),
    }
    return row


def table(rows: list[dict]) -> str:
    heads = ["terrain", "method", "status", "rows", "us/state (whole)",
             "us/state (streamed)", "QP states", "path m", "work J", "CoT",
             "peak hip N", "peak knee N", "peak A1 N m"]
    keys = ["terrain", "method", "status", "rows", "us_per_state", "us_per_state_streamed",
            "qp_states", "path_length_m", "actuator_work_J", "cost_of_transport",
            "peak_hip_force_N", "peak_knee_force_N", "peak_a1_torque_Nm"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for r in rows:
        lines.append("| " + " | ".join("-" if r[k] is None else str(r[k]) for k in keys)
                     + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", type=Path, default=ROOT / "results")
    args = ap.parse_args(argv)
    prepare()
    rows = [measure(t, m, args.repeats) for t in TERRAINS for m in COMPARED]
    by = {(r["terrain"], r["method"]): r for r in rows}
    verdicts = []
    for t in TERRAINS:
        states = sum(by[t, m]["rows"] for m in COMPARED)
        mean = sum(by[t, m]["us_per_state"] * by[t, m]["rows"] for m in COMPARED) / states
        verdicts.append(f"- {t}: {mean:.2f} us per state over the three methods' "
                        f"{states} states (budget {BUDGET_US:g} us); the optimiser's "
                        f"streamed export {by[t, 'optimised']['us_per_state_streamed']} us "
                        f"in {by[t, 'optimised']['parts']} parts")
    opt, lift = by["flat", "optimised"], by["flat", "baseline_lift25"]
    below = (opt["cost_of_transport"] is not None and lift["cost_of_transport"] is not None
             and opt["cost_of_transport"] < lift["cost_of_transport"])
    verdicts.append(f"- flat: the optimiser's cost of transport {opt['cost_of_transport']} "
                    f"{'is below' if below else 'is NOT below'} the lift-25 baseline's "
                    f"{lift['cost_of_transport']}")
    text = ("# Statics (PTINTO.md section 8)\n\n"
            "Written by `python benchmarks/statics.py` (median of "
            f"{args.repeats} computations per trajectory; planning not timed). No state "
            "of these runs lacks static equilibrium; `QP states` counts those whose forces "
            "needed OSQP (an active inequality), the rest are the closed form.\n\n"
            + table(rows) + "\n\n" + "\n".join(verdicts) + "\n")
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "statics.md", text)
    atomic_write_text(args.out / "statics.json", json.dumps(rows, indent=2) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
