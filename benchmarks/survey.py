"""Survey import time and peak memory against area (GeoTIFFs at 5 cm written here), and
a walk planned across the river bank survey; writes results/survey.md.

    PYTHONPATH=. python benchmarks/survey.py [SIDE_M ...]   (default 10 25 50)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
_CHILD = """
import resource, sys, time
from ptinto_opt.terrain.survey import import_survey
t0 = time.perf_counter(); t = import_survey(sys.argv[1]).terrain
print(time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
      t.heights_cm.size, int(t.no_foothold.sum()))
"""


def write_dem(path: Path, side_m: float) -> None:
    """A GeoTIFF of side ``side_m`` at 5 cm, written in row bands (bounded memory)."""
    import rasterio
    from affine import Affine
    from rasterio.windows import Window

    n = round(side_m / 0.05)
    rng = np.random.default_rng(0)
    with rasterio.open(path, "w", driver="GTiff", height=n, width=n, count=1,
                       dtype="float32", crs="EPSG:32633", nodata=-9999.0, tiled=True,
                       transform=Affine(0.05, 0.0, 400000.0, 0.0, -0.05, 5000000.0 + side_m)) as ds:
        step = 512
        for r in range(0, n, step):
            h = min(step, n - r)
            z = 100.0 + 0.01 * rng.random((h, n)) + 0.001 * np.arange(n)[None, :]
            ds.write(z.astype(np.float32), 1, window=Window(0, r, n, h))


def main(sides: list[float]) -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for side in sides:
            path = Path(tmp) / f"dem{side:g}.tif"
            write_dem(path, side)
            out = subprocess.run([sys.executable, "-c", _CHILD, str(path)], check=True,
                                 capture_output=True, text=True, cwd=ROOT).stdout.split()
            secs, mib, blocks, bad = float(out[0]), float(out[1]), int(out[2]), int(out[3])
            rows.append((side, (side / 0.05) ** 2, blocks, secs, mib, bad))
            path.unlink()
    lines = ["# Survey import: time and peak memory against area", "",
             "GeoTIFFs at 5 cm pixels (UTM 33N, float32), each imported in a fresh process "
             "(peak memory: its maximum resident set, Python and the libraries included).",
             "", "| side [m] | samples | blocks | import [s] | peak memory [MiB] | "
             "no foothold |", "| --- | --- | --- | --- | --- | --- |"]
    lines += [f"| {s:g} | {n:.3g} | {b} | {t:.2f} | {m:.0f} | {k} |"
              for s, n, b, t, m, k in rows]
    (ROOT / "results").mkdir(exist_ok=True)
    (ROOT / "results" / "survey.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))



if __name__ == "__main__":
    main([float(a) for a in sys.argv[1:]] or [10.0, 25.0, 50.0])
