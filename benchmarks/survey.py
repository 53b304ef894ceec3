"""Survey import time and peak memory against area (GeoTIFFs at 5 cm written here by
windows), a 200 m walk planned with a route across a 200 m x 50 m survey, and the
overview of a plan on the river bank of tests/survey_scenes.py; writes results/survey.md,
results/survey_walk_overview.png and results/survey_overview.png.

    PYTHONPATH=. nice python benchmarks/survey.py [--no-walk] [SIDE_M ...]
        (default sides 10 50 100 250 500 1000; a 1 km side is a 1.6 GB file in $TMPDIR)
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from ptinto_opt.fileio import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
PIXEL = 0.05  # [m]
WEST, SOUTH = 400000.0, 5000000.0  # [m] UTM 33N
WALK_SIZE = (200.0, 50.0)  # [m] east, north
BOULDERS = ((50.0, 25.0), (100.0, 27.0), (150.0, 23.0))  # [m] on the straight line
# The walk's --paces: it reaches in about 240 paces of 0.85-0.9 m (results/survey.md); the
# cap ends a walk whose paces shrink within minutes instead of hours.
WALK_PACES = 300
_IMPORT = """
import resource, sys, time
from ptinto_opt.terrain.survey import import_survey
t0 = time.perf_counter(); t = import_survey(sys.argv[1]).terrain
print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
      t.heights_cm.size, int(t.no_foothold.sum()))
"""
_PLAN = """
import resource, sys, time
from ptinto_opt.cli import main
t0 = time.perf_counter(); code = main(sys.argv[1:])
print(code, time.perf_counter() - t0,
      resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
"""


def write_dem(path: Path, east_m: float, north_m: float, boulders=()) -> None:
    """A tiled float32 GeoTIFF of ``east_m`` x ``north_m`` at 5 cm pixels, written in
    bands of 512 rows (bounded memory): level ground with 0-9 mm of noise and 2 m wide,
    1 m tall ``boulders`` at (x, y) [m] from the south-west corner."""
    import rasterio
    from affine import Affine
    from rasterio.windows import Window

    cols, rows = round(east_m / PIXEL), round(north_m / PIXEL)
    rng = np.random.default_rng(0)
    x = (np.arange(cols) + 0.5) * PIXEL
    with rasterio.open(path, "w", driver="GTiff", height=rows, width=cols, count=1,
                       dtype="float32", crs="EPSG:32633", nodata=-9999.0, tiled=True,
                       blockxsize=512, blockysize=512, BIGTIFF="IF_SAFER",
                       transform=Affine(PIXEL, 0.0, WEST, 0.0, -PIXEL, SOUTH + north_m)) as ds:
        for r in range(0, rows, 512):
            h = min(512, rows - r)
            y = north_m - (r + np.arange(h) + 0.5) * PIXEL
            z = 100.0 + 0.009 * (rng.random((h, cols)) if not boulders else 0.0)
            z = np.broadcast_to(z, (h, cols)).copy()
            for bx, by in boulders:
                near = (np.abs(x - bx) < 1.0)[None, :] & (np.abs(y - by) < 1.0)[:, None]
                z[near] = 101.0
            ds.write(z.astype(np.float32), 1, window=Window(0, r, cols, h))


def _child(code: str, *argv: str) -> list[str]:
    return subprocess.run([sys.executable, "-c", code, *argv], check=True,
                          capture_output=True, text=True, cwd=ROOT).stdout.split()


def imports(sides: list[float], tmp: Path) -> list[str]:
    rows = []
    for side in sides:
        path = tmp / f"dem{side:g}.tif"
        write_dem(path, side, side)
        size = path.stat().st_size
        secs, mib, blocks, bad = _child(_IMPORT, str(path))
        rows.append(f"| {side:g} | {(side / PIXEL) ** 2:.3g} | {size / 2**20:.0f} | "
                    f"{int(blocks)} | {float(secs):.1f} | {float(mib):.0f} | {bad} |")
        print(rows[-1], flush=True)
        path.unlink()
    return ["| side [m] | samples | file [MiB] | blocks | import [s] | peak memory [MiB] | "
            "no foothold |", "| --- | --- | --- | --- | --- | --- | --- |", *rows]


def walk(tmp: Path) -> list[str]:
    """The 200 m walk with a route, planned by ``plan`` in a fresh process with at most
    WALK_PACES paces: its status and reason as the run reports them, the checker's
    verdict, paces, distance, route corners, wall time and peak memory."""
    path = tmp / "walk.tif"
    write_dem(path, *WALK_SIZE, boulders=BOULDERS)
    start, goal = f"{WEST + 2.0},{SOUTH + 25.0}", f"{WEST + 198.0},{SOUTH + 25.0}"
    out = tmp / "walk"
    command = ["plan", "--terrain", str(path), "--start-map", start, "--goal-map", goal,
               "--paces", str(WALK_PACES), "--out", str(out), "--quiet"]
    run = subprocess.run([sys.executable, "-c", _PLAN, *command], capture_output=True,
                         text=True, cwd=ROOT)
    shown = " ".join(["plan", "--terrain", "walk.tif", *command[3:9]])
    if not (out / "summary.json").is_file():  # an error line: say what it was
        said = (run.stderr.strip().splitlines() or ["(nothing on stderr)"])[-1]
        return [f"The 200 m walk (`{shown}`) wrote no run: exit {run.returncode}: {said}"]
    code, secs, mib = run.stdout.split()[-3:]
    rec = json.loads((out / "summary.json").read_text())
    shutil.copy(out / "overview.png", ROOT / "results" / "survey_walk_overview.png")
    return [f"A 200 m walk across a 200 m x 50 m survey (5 cm pixels, {len(BOULDERS)} "
            "boulders 2 m wide and 1 m tall on the straight line), planned with a route by "
            f"`{shown}` in a fresh process (times include the import, the route and the "
            "export).", "",
            "| status | checker | paces | distance [m] | route corners | route and set-up "
            "[s] | median pace planning [s] | wall [s] | peak memory [MiB] |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
            f"| {rec['status']} (exit {code}) | {rec['checker_ok']} | {rec['paces']} | "
            f"{rec['distance_m']:.1f} | {len(rec.get('route') or [])} | "
            f"{rec.get('build_time_s', float('nan')):.0f} | "
            f"{rec.get('median_pace_time_s', float('nan')):.2f} | {float(secs):.0f} "
            f"| {float(mib):.0f} |", "",
            f"The run's reason: {rec['reason']}", "",
            *pace_lengths(out / "trajectory.csv"), "",
            "Its overview: `survey_walk_overview.png`."]


def pace_lengths(csv_path: Path, bands: int = 5) -> list[str]:
    """How far the body moved per pace along the walk: the median pace length [m] in
    ``bands`` equal runs of paces, and where each run ended [m east]."""
    if not csv_path.is_file():
        return []
    import csv

    ends: dict[int, tuple[float, float]] = {}
    with open(csv_path, newline="") as fh:
        rows = csv.reader(fh)
        head = next(rows)
        k, x, y = head.index("pace"), head.index("body_x_m"), head.index("body_y_m")
        for row in rows:
            ends[int(row[k])] = (float(row[x]), float(row[y]))
    xy = np.array([ends[p] for p in sorted(ends)])
    if len(xy) < 2 * bands:
        return []
    step = np.hypot(*np.diff(xy, axis=0).T)
    cells = [f"{np.median(c):.2f} m to x = {xy[1:][i[-1]][0]:.0f} m"
             for c, i in zip(np.array_split(step, bands),
                             np.array_split(np.arange(len(step)), bands), strict=True)]
    return [f"Median pace length in {bands} equal runs of its paces: " + "; ".join(cells)
            + "."]


def bank_overview(tmp: Path) -> list[str]:
    sys.path.insert(0, str(ROOT / "tests"))
    from survey_scenes import write_river_bank_tif

    write_river_bank_tif(tmp / "bank.tif")
    args = ["plan", "--terrain", str(tmp / "bank.tif"), "--start-map", "400011.5,5000022.5",
            "--goal-map", "400016.5,5000022.5", "--out", str(tmp / "bank"), "--quiet"]
    _child(_PLAN, *args)
    shutil.copy(tmp / "bank" / "overview.png", ROOT / "results" / "survey_overview.png")
    return ["The overview of the optimiser's plan across the river bank survey of "
            "tests/survey_scenes.py, from a map start to a map goal around a boulder "
            f"(`{' '.join(args[:1] + ['--terrain', 'bank.tif'] + args[3:7])}`): "
            "`survey_overview.png`."]


def main(argv: list[str]) -> None:
    no_walk = "--no-walk" in argv
    sides = [float(a) for a in argv if a != "--no-walk"] or [10, 50, 100, 250, 500, 1000]
    (ROOT / "results").mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        lines = ["# Survey import and planning: time and peak memory", "",
                 "Square GeoTIFFs at 5 cm pixels (UTM 33N, float32, tiled 512 x 512, "
                 "written by windows), each imported in a fresh process (peak memory: its "
                 "maximum resident set, Python and the libraries included). Measured with "
                 "`PYTHONPATH=. nice python benchmarks/survey.py` on a 2-core machine "
                 "shared with other work.", "",
                 *imports(sides, tmp), ""]
        if not no_walk:
            lines += [*walk(tmp), ""]
        lines += bank_overview(tmp)
    atomic_write_text(ROOT / "results" / "survey.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
