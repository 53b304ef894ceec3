"""Print PTinto's kinematic stride limit and write ``results/kinematic_limit.json``.

Usage: ``python benchmarks/kinematic_limit.py [--margins-deg 0 1 2] [--no-check]``.

The limit is defined in :mod:`ptinto_opt.planners.optimiser.stride_limit`. With the check
(default), the
Ipopt optimum at zero margin is compared with a brute-force grid scan (1 mm in x, 2 mm in
y) of the best per-leg range at a few heights around the optimum.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ptinto_opt.planners.optimiser.stride_limit import kinematic_stride_limit, max_leg_range
from ptinto_opt.robot.geometry import DEG, PTINTO

OUT = Path(__file__).resolve().parent.parent / "results" / "kinematic_limit.json"


def _write_json_atomic(path: Path, data: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            json.dump(data, f, indent=2)
            f.write("\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _brute_force(h_opt: float, stride: float) -> list[dict]:
    """min over legs of the grid-best range, at heights around h_opt (legs 1 and 2 only:
    legs 3, 4, 6 mirror leg 1 and leg 5 mirrors leg 2 in the reconstructed geometry)."""
    rows = []
    for dh in (-0.02, -0.01, 0.0, 0.01, 0.02):
        h = h_opt + dh
        corner, y1 = max_leg_range(0, h, y_step=2e-3, x_step=1e-3, y_span=0.4)
        middle, y2 = max_leg_range(1, h, y_step=2e-3, x_step=1e-3, y_span=0.5)
        rows.append({"height_m": h, "leg1_range_m": corner, "leg1_y_m": y1,
                     "leg2_range_m": middle, "leg2_y_m": y2,
                     "stride_grid_m": min(corner, middle), "nlp_stride_m": stride})
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--margins-deg", type=float, nargs="*", default=[0.0, 1.0, 2.0])
    ap.add_argument("--no-check", action="store_true", help="skip the brute-force check")
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args(argv)

    results = []
    for m_deg in args.margins_deg:
        lim = kinematic_stride_limit(PTINTO, margin=m_deg * DEG)
        results.append(lim.to_dict())
        print(f"margin {m_deg:g} deg: stride {lim.stride_m * 100:.3f} cm at body height "
              f"{lim.body_height_m * 100:.3f} cm (Ipopt {lim.nlp_stride_m * 100:.4f} cm, "
              f"{len(lim.solver['starts'])} starts, {lim.solver['wall_time_s']:.2f} s); "
              f"binding legs {list(lim.binding_legs)}")
        for j in range(6):
            a0 = np.degrees(lim.angles_start_rad[j])
            a1 = np.degrees(lim.angles_end_rad[j])
            print(f"  leg {j + 1}: x {lim.x_start_m[j] * 100:8.3f} -> {lim.x_end_m[j] * 100:8.3f}"
                  f" cm, y {lim.y_m[j] * 100:8.3f} cm, range {lim.leg_range_m[j] * 100:7.3f} cm"
                  f", angles start {np.round(a0, 3).tolist()} end {np.round(a1, 3).tolist()} deg")

    data: dict = {
        "definition": "largest stride per pace of a steady alternating-tripod gait on flat "
                      "ground, body level at constant height, each foot sweeping a straight "
                      "local-x segment at local z = -h during stance, all angles inside "
                      "Table I less the margin; see ptinto_opt/planners/optimiser/stride_limit.py",
        "limits": results,
    }
    if not args.no_check and results:
        zero = next((r for r in results if r["margin_rad"] == 0.0), results[0])
        rows = _brute_force(zero["body_height_m"], zero["stride_m"])
        data["brute_force_check"] = rows
        print("brute-force grid check (1 mm x, 2 mm y; grid ranges run short by ~1-3 mm):")
        for r in rows:
            print(f"  h {r['height_m'] * 100:7.3f} cm: leg 1 {r['leg1_range_m'] * 100:6.1f} cm,"
                  f" leg 2 {r['leg2_range_m'] * 100:6.1f} cm")
    _write_json_atomic(args.out, data)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
