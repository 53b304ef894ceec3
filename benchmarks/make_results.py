"""Regenerate the committed results: comparisons, views, the GIF, the notebook's pictures.

    python benchmarks/make_results.py                 # everything below (about a minute)
    python benchmarks/make_results.py --skip-notebook # without results/notebook/

Writes, under ``results/``:

- ``compare_paper/``, ``compare_flat/``, ``compare_random7/``: ``ptinto-opt compare`` on
  ``paper``, ``flat`` and ``random:7`` (three runs each, tables and plots). The baseline
  trajectories are gzipped (``trajectory.csv.gz``) to keep the repository small; the
  optimised ones stay plain CSV.
- ``view_<terrain>_optimised.png``: four views of each optimised run at the last row of its
  middle pace.
- ``walk_paper_optimised.gif``: the optimised run on ``paper``, side view, <= 150 frames.
- ``notebook/``: the pictures of ``notebooks/walkthrough.ipynb`` (executed, not saved).
- ``README.md``: what each file is, with a table read back from the comparison CSVs.

``benchmark.csv``/``benchmark.md`` (``benchmarks/benchmark.py``) and
``kinematic_limit.json`` (``benchmarks/kinematic_limit.py``) are left alone.
"""

from __future__ import annotations

import argparse
import csv
import gzip
import shutil
import sys
import time
from pathlib import Path

from ptinto_opt import load_terrain, read_csv
from ptinto_opt.cli import main as ptinto_main
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.planners.methods import BASELINES
from ptinto_opt.viz import render_animation, render_views, row_for_pace

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "results"
NOTEBOOK = ROOT / "notebooks" / "walkthrough.ipynb"
TERRAINS = (("paper", "paper"), ("flat", "flat"), ("random:7", "random7"))  # spec, key
GIF_FRAMES = 150
OTHER_SCRIPTS = {
    "benchmark.csv": "benchmarks/benchmark.py",
    "benchmark.md": "benchmarks/benchmark.py",
    "kinematic_limit.json": "benchmarks/kinematic_limit.py",
}


def gzip_file(path: Path) -> Path:
    """Replace ``path`` by ``path.gz`` (reproducible: no name, mtime 0)."""
    out = path.with_name(path.name + ".gz")
    with path.open("rb") as src, out.open("wb") as raw, \
            gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0, compresslevel=9) as dst:
        shutil.copyfileobj(src, dst)
    path.unlink()
    return out


def run_compare(spec: str, out: Path) -> None:
    if out.exists():
        shutil.rmtree(out)  # no stale files from an earlier run
    code = ptinto_main(["compare", "--terrain", spec, "--out", str(out), "--quiet"])
    if code != 0:
        raise SystemExit(f"ptinto-opt compare --terrain {spec} exited with {code}")
    for method in BASELINES:
        csv_path = out / method / "trajectory.csv"
        if csv_path.is_file():
            gzip_file(csv_path)


def middle_pace_row(traj) -> tuple[int, int]:
    paces = sorted(set(int(p) for p in traj.pace))
    pace = paces[(len(paces) - 1) // 2]
    return pace, row_for_pace(traj, pace)


def run_notebook() -> None:
    import nbformat
    from nbclient import NotebookClient

    out = RESULTS / "notebook"
    if out.exists():
        shutil.rmtree(out)
    nb = nbformat.read(str(NOTEBOOK), as_version=4)  # executed in memory, never saved
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()


def read_rows(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _size(path: Path) -> str:
    n = path.stat().st_size if path.is_file() else sum(
        p.stat().st_size for p in path.rglob("*") if p.is_file())
    return f"{n / 1e6:.1f} MB" if n >= 1e5 else f"{n / 1e3:.0f} kB"


def write_readme(views: dict[str, tuple[int, int, Path]], gif: Path, times: dict[str, float],
                 notebook: bool) -> Path:
    lines = [
        "# Results",
        "",
        "Everything here is generated; do not edit by hand. This file is written by",
        "`benchmarks/make_results.py`, and its numbers are read back from the files it",
        "describes. Regenerate everything with:",
        "",
        "```sh",
        "python benchmarks/make_results.py       # comparisons, views, GIF, notebook, this file",
        "python benchmarks/benchmark.py          # benchmark.csv, benchmark.md (a few minutes)",
        "python benchmarks/kinematic_limit.py    # kinematic_limit.json",
        "```",
        "",
        "Planning times are wall-clock seconds on the machine that ran the script; they vary",
        "from machine to machine and from run to run.",
        "",
        "## Optimiser vs the paper's method",
        "",
        "`ptinto-opt compare` runs the optimiser, the paper's stepwise method as published",
        "(`baseline`) and the stepwise method with the raise ended at 25 cm",
        "(`baseline_lift25`, PTINTO.md section 4). A trajectory that breaks an invariant of",
        "PTINTO.md section 5 is reported as `check_failed`. Strides are the body's x",
        "advance per pace; the margin is the smallest static stability margin of the run.",
        "",
        "| terrain | method | status | paces | distance [m] | mean stride [m] | "
        "best stride [m] | min margin [cm] | plan time [s] |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for spec, key in TERRAINS:
        for r in read_rows(RESULTS / f"compare_{key}" / "comparison.csv"):
            lines.append(
                f"| `{spec}` | {r['method']} | {r['status']} | {r['paces']} | "
                f"{float(r['distance_m']):.3f} | {float(r['mean_stride_m']):.3f} | "
                f"{float(r['best_stride_m']):.3f} | {100 * float(r['min_margin_m']):.1f} | "
                f"{float(r['wall_time_s']):.2f} |")
    lines += [
        "",
        "The full tables (posture, motor travel, time per metre) are in each directory's",
        "`comparison.txt`.",
        "",
        "## Files",
        "",
        "Each `compare_<terrain>/` directory holds what `ptinto-opt compare` writes:",
        "",
        "- `comparison.csv`, `comparison.txt`: the comparison table (CSV; aligned text).",
        "- `compare_paths.png`: the body paths over the terrain's height map;",
        "  `compare_strides.png`: the stride of every pace; `compare_margins.png`: the static",
        "  stability margin along each run; `compare_angles.png`: the angles' distance from",
        "  mid-range; `compare_forces.png`: the largest actuator loads and the cumulative",
        "  work along each run (PTINTO.md section 8).",
        "- `optimised/`, `baseline/`, `baseline_lift25/`: each run's `summary.json`, its",
        "  `forces.png` and its trajectory (PTINTO.md sections 6 and 8): `trajectory.csv` for",
        "  the optimiser, `trajectory.csv.gz` (gzipped, to keep the repository small) for the",
        "  baselines.",
        "",
        "| file | what it is | size |",
        "| --- | --- | ---: |",
    ]
    for spec, key in TERRAINS:
        lines.append(f"| `compare_{key}/` | `ptinto-opt compare --terrain {spec}` | "
                     f"{_size(RESULTS / f'compare_{key}')} |")
    for spec, key in TERRAINS:
        pace, row, path = views[key]
        lines.append(f"| `{path.name}` | four views (front, side, top, 3-D) of the optimised "
                     f"run on `{spec}`, row {row} (end of pace {pace}) | {_size(path)} |")
    lines.append(f"| `{gif.name}` | the optimised run on `paper`, side view, at most "
                 f"{GIF_FRAMES} frames | {_size(gif)} |")
    nb_dir = RESULTS / "notebook"
    if notebook or nb_dir.is_dir():
        lines.append("| `notebook/` | written by `notebooks/walkthrough.ipynb`: views of the "
                     "optimised `paper` run (mid-run, end) and its comparison plots | "
                     f"{_size(nb_dir)} |")
    for name, script in OTHER_SCRIPTS.items():
        status = "" if (RESULTS / name).is_file() else " (not generated yet)"
        lines.append(f"| `{name}` | written by `{script}`{status} | "
                     f"{_size(RESULTS / name) if not status else ''} |")
    lines += [
        "",
        "The CLI reads plain CSV: unpack a baseline trajectory first, e.g.",
        "`gunzip -k results/compare_paper/baseline/trajectory.csv.gz && ptinto-opt check "
        "results/compare_paper/baseline/trajectory.csv --terrain paper`.",
        "",
        "Generation time of the last run: " + ", ".join(
            f"{k} {v:.0f} s" for k, v in times.items()) + ".",
        "",
    ]
    path = RESULTS / "README.md"
    atomic_write_text(path, "\n".join(lines))
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-notebook", action="store_true",
                    help="do not execute the walkthrough notebook")
    args = ap.parse_args(argv)
    RESULTS.mkdir(exist_ok=True)
    times: dict[str, float] = {}

    t0 = time.perf_counter()
    for spec, key in TERRAINS:
        print(f"compare {spec} ...", file=sys.stderr)
        run_compare(spec, RESULTS / f"compare_{key}")
    times["comparisons"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    views = {}
    for spec, key in TERRAINS:
        terrain = load_terrain(spec)
        traj = read_csv(RESULTS / f"compare_{key}" / "optimised" / "trajectory.csv")
        pace, row = middle_pace_row(traj)
        views[key] = (pace, row, render_views(traj, terrain, row,
                                              RESULTS / f"view_{key}_optimised.png"))
        print(f"wrote {views[key][2]}", file=sys.stderr)
    terrain = load_terrain("paper")
    traj = read_csv(RESULTS / "compare_paper" / "optimised" / "trajectory.csv")
    gif = render_animation(traj, terrain, RESULTS / "walk_paper_optimised.gif", fps=10,
                           view="side", max_frames=GIF_FRAMES, progress=False)
    print(f"wrote {gif}", file=sys.stderr)
    times["pictures"] = time.perf_counter() - t0

    if not args.skip_notebook:
        t0 = time.perf_counter()
        print("executing notebooks/walkthrough.ipynb ...", file=sys.stderr)
        run_notebook()
        times["notebook"] = time.perf_counter() - t0

    readme = write_readme(views, gif, times, not args.skip_notebook)
    print(f"wrote {readme}; results/ is {_size(RESULTS)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
