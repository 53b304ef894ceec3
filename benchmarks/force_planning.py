"""The optimiser planning with forces, measured on flat and paper against its targets.

- A force bound 10% below the peak hip/knee actuator force of the unbounded plan on paper:
  whether paper is still reached and the largest force of any exported state.
- ``--objective work`` against the default objective on flat and paper: paces, actuator
  work, work per metre, cost of transport, peak forces, planning time.
- Payloads at the body centre, each planned with the bound of the unbounded no-payload
  plan's peak: the largest with which paper is still reached, and the cost of transport
  against the payload (a plot).

    python -m benchmarks.force_planning                     # payloads 0, 25, ..., 300 kg
    python -m benchmarks.force_planning --payloads 0,100,200 --out results/force_quick.md

Every run is checked (invariants and section 8's statics) as an export would be.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ptinto_opt import check_trajectory, load_terrain
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.planners.optimiser import PlannerParams, plan, prepare
from ptinto_opt.planners.optimiser.params import Formulation, Limits
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.stream import compute_statics

ROOT = Path(__file__).resolve().parent.parent
PAYLOADS = tuple(range(0, 325, 25))  # [kg]


def run(terrain_name: str, params: PlannerParams) -> dict:
    """One plan, its statics and its check."""
    terrain = load_terrain(terrain_name)
    result = plan(terrain, params=params)
    st = compute_statics(result.trajectory, params.loads)
    report = check_trajectory(result.trajectory, terrain, loads=params.loads)
    return {"terrain": terrain_name, "status": result.status, "paces": result.paces,
            "checker_ok": report.ok, "min_margin_m": report.min_margin_m,
            "distance_m": result.distance_m, "path_m": result.path_length_m,
            "work_j": st.work_j, "work_per_m": st.work_j / max(result.path_length_m, 1e-9),
            "cot": st.cost_of_transport, "peak_hip_n": st.peak_hip_force_n,
            "peak_knee_n": st.peak_knee_force_n, "peak_n": max(st.peak_hip_force_n,
                                                               st.peak_knee_force_n),
            "wall_time_s": result.wall_time_s}


def _params(objective: str = "progress", bound: float | None = None,
            payload: float = 0.0) -> PlannerParams:
    return PlannerParams(formulation=Formulation(statics=objective == "work",
                                                 objective=objective),
                         limits=Limits(max_actuator_force=bound),
                         loads=Loads.of(payload_kg=payload))


def _cot(v: float | None) -> str:
    return "-" if v is None else f"{v:.3f}"


def markdown(free: dict, bounded: dict, bound: float, objectives: list[dict],
             payloads: list[dict], unbounded: list[dict]) -> str:
    out = ["# Planning with forces (PTINTO.md section 8)", "",
           "Measured by `python -m benchmarks.force_planning`; every run checked "
           "(invariants and section 8's statics).", "",
           "## A force bound on paper", "",
           f"Unbounded plan: {free['status']} in {free['paces']} paces, peak actuator force "
           f"{free['peak_n']:.1f} N (hip {free['peak_hip_n']:.1f}, knee "
           f"{free['peak_knee_n']:.1f}).", "",
           f"With `--max-actuator-force-n {bound:.1f}` (10% below): {bounded['status']} in "
           f"{bounded['paces']} paces, checker ok {bounded['checker_ok']}, largest force of "
           f"any state {bounded['peak_n']:.1f} N (hip {bounded['peak_hip_n']:.1f}, knee "
           f"{bounded['peak_knee_n']:.1f}), cost of transport {_cot(bounded['cot'])} "
           f"(unbounded {_cot(free['cot'])}).", "",
           "## `--objective work` against the default", "",
           "| terrain | objective | status | paces | distance m | work J | work J/m | CoT | "
           "peak hip N | peak knee N | plan s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in objectives:
        out.append(f"| {r['terrain']} | {r['objective']} | {r['status']} | {r['paces']} | "
                   f"{r['distance_m']:.3f} | {r['work_j']:.0f} | {r['work_per_m']:.0f} | "
                   f"{_cot(r['cot'])} | {r['peak_hip_n']:.0f} | {r['peak_knee_n']:.0f} | "
                   f"{r['wall_time_s']:.2f} |")
    reached = [r for r in payloads if r["status"] == "reached" and r["checker_ok"]]
    best = max((r["payload_kg"] for r in reached), default=None)
    out += ["", "## Payload at the body centre, forces within the unbounded no-payload "
            f"peak ({free['peak_n']:.1f} N), on paper", "",
            "| payload kg | status | paces | CoT | peak N | min margin cm | without the bound: "
            "status | paces | CoT | peak N |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r, u in zip(payloads, unbounded, strict=True):
        out.append(f"| {r['payload_kg']:g} | {r['status']} | {r['paces']} | {_cot(r['cot'])} "
                   f"| {r['peak_n']:.0f} | {100 * r['min_margin_m']:.1f} | {u['status']} | "
                   f"{u['paces']} | {_cot(u['cot'])} | {u['peak_n']:.0f} |")
    tried = ", ".join(f"{r['payload_kg']:g}" for r in payloads)
    found = "none" if best is None else f"{best:g} kg"
    out += ["", f"Largest payload tried with which paper is reached: {found} (of {tried} "
            "kg).", ""]
    return "\n".join(out)


def plot(payloads: list[dict], unbounded: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4))
    try:
        for runs, style, label in ((unbounded, "s--", "optimiser, forces unbounded"),
                                   (payloads, "o-", "optimiser, forces within the "
                                                    "no-payload peak")):
            ok = [r for r in runs if r["status"] == "reached" and r["cot"] is not None]
            ax.plot([r["payload_kg"] for r in ok], [r["cot"] for r in ok], style,
                    label=label)
        ax.set_xlabel("payload at the body centre [kg]")
        ax.set_ylabel("cost of transport W / (m g path)")
        ax.set_title("paper: cost of transport against payload")
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
    finally:
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--payloads", default=",".join(str(p) for p in PAYLOADS),
                    help="payloads to try [kg], comma-separated")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "force_planning.md")
    args = ap.parse_args(argv)
    payload_values = [float(v) for v in args.payloads.split(",")]
    for params in (_params(), _params("work"), _params(bound=1e9)):
        prepare(params)
    free = run("paper", _params())
    bound = 0.9 * free["peak_n"]
    bounded = run("paper", _params(bound=bound))
    print(f"paper: unbounded peak {free['peak_n']:.1f} N; bound {bound:.1f} N: "
          f"{bounded['status']}, peak {bounded['peak_n']:.1f} N", file=sys.stderr)
    objectives = []
    for name in ("flat", "paper"):
        for objective in ("progress", "work"):
            objectives.append({**run(name, _params(objective)), "objective": objective})
            print(f"{name} {objective}: {objectives[-1]['work_per_m']:.0f} J/m",
                  file=sys.stderr)
    payloads, unbounded = [], []
    for p in payload_values:
        payloads.append({**run("paper", _params(bound=free["peak_n"], payload=p)),
                         "payload_kg": p})
        unbounded.append({**run("paper", _params(payload=p)), "payload_kg": p})
        print(f"payload {p:g} kg: {payloads[-1]['status']} (unbounded: "
              f"{unbounded[-1]['status']})", file=sys.stderr)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, markdown(free, bounded, bound, objectives, payloads,
                                         unbounded))
    atomic_write_text(args.out.with_suffix(".json"), json.dumps(
        {"unbounded": free, "bounded": bounded, "bound_n": bound, "objectives": objectives,
         "payloads": payloads, "payloads_unbounded": unbounded}, indent=1) + "\n")
    plot(payloads, unbounded, args.out.with_suffix(".png"))
    print(f"wrote {args.out} and its .json and .png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
