"""Survey terrain on the command line (PTINTO.md section 9): the import options every
``--terrain`` takes, starts and goals in map coordinates, ``ptinto-opt terrain import``
and ``terrain info``, and what a run on a survey writes beside its trajectory."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ptinto_opt.cli.options import add_import_options, check_out, survey_options
from ptinto_opt.errors import GoalError, PtintoError, StartError
from ptinto_opt.fileio import atomic_write_text
from ptinto_opt.terrain.georef import is_survey_source
from ptinto_opt.terrain.ground import (
    Terrain,
    check_footholds,
    load_terrain,
    rest_feet_world,
)

SURVEY_RUN_FILES = ("terrain.csv", "terrain.json", "path.geojson", "route.geojson",
                    "overview.png")


def terrain_of(args: argparse.Namespace) -> Terrain:
    """The terrain ``--terrain`` names (a survey source imported with the options), with
    ``--start-map`` and ``--goal-map`` turned into the local start and goal options."""
    spec = args.terrain
    if is_survey_source(spec) and not Path(spec).is_dir():
        from ptinto_opt.terrain.survey import import_survey

        terrain = import_survey(spec, survey_options(args)).terrain
    else:
        terrain = load_terrain(spec)
    start, goal = getattr(args, "start_map", None), getattr(args, "goal_map", None)
    if (start or goal) and terrain.georef is None:
        raise PtintoError(f"{terrain.name}: --start-map and --goal-map need a survey "
                          "(a terrain with map coordinates)")
    if start is not None:
        args.start_x_m, args.start_y_m = terrain.georef.to_local(*start)
        _inside(terrain, (args.start_x_m, args.start_y_m), "start", StartError, start)
    if goal is not None:
        x, y = terrain.georef.to_local(*goal)
        args.goal_x_m = x
        if hasattr(args, "goal_y_m"):
            args.goal_y_m = y
            _inside(terrain, (x, y), "goal", GoalError, goal)
    return terrain


def _inside(terrain: Terrain, xy, what: str, error, given) -> None:
    """``error`` when the rest footprints at ``xy`` (local [m]) fall outside the survey or
    on blocks without a foothold."""
    feet = rest_feet_world(xy, 0.0)
    check_footholds(terrain, feet, f"{what} ({given[0]:.2f} E, {given[1]:.2f} N)", error)


def write_survey_outputs(stage: Path, record: dict, terrain: Terrain) -> None:
    """Beside a run on a survey: terrain.csv, terrain.json, path.geojson, route.geojson
    (where a route was used), overview.png, and the summary's start, goal and end in map
    coordinates."""
    if terrain.georef is None:
        return
    from ptinto_opt.robot.trajectory import read_csv, write_json
    from ptinto_opt.terrain.georef import path_geojson, route_geojson
    from ptinto_opt.terrain.survey import write_terrain_files
    from ptinto_opt.viz.overview import draw_overview

    write_terrain_files(terrain, stage)
    name = "trajectory.csv" if (stage / "trajectory.csv").is_file() else \
        "trajectory_rejected.csv"
    traj = read_csv(stage / name)
    body = traj.body_pos[:, :2]
    feet = traj.feet_world[traj.supp][:, :2]
    holds = np.unique(np.round(feet, 4), axis=0)
    frame = terrain.georef
    atomic_write_text(stage / "path.geojson", json.dumps(path_geojson(frame, body, holds)))
    route = record.get("route")
    if route:
        atomic_write_text(stage / "route.geojson",
                          json.dumps(route_geojson(frame, np.asarray(route, float))))
    e, n = frame.to_map(body[[0, -1], 0], body[[0, -1], 1])
    record["map"] = {"crs": frame.crs, "origin_m": list(frame.origin_m),
                     "datum_m": frame.datum_m,
                     "start_m": [round(float(e[0]), 4), round(float(n[0]), 4)],
                     "end_m": [round(float(e[1]), 4), round(float(n[1]), 4)]}
    goal = record.get("goal")
    if isinstance(goal, dict) and goal.get("x_m") is not None:
        ge, gn = frame.to_map(goal["x_m"], goal.get("y_m") or 0.0)
        record["map"]["goal_m"] = [round(float(ge), 4),
                                   round(float(gn), 4) if goal.get("y_m") is not None
                                   else None]
    draw_overview(terrain, body, holds, None if not route else np.asarray(route, float),
                  stage / "overview.png")
    files = record.get("files", [])
    out = Path(files[0]).parent if files else Path(".")
    record["files"] = files + [str(out / f) for f in SURVEY_RUN_FILES
                               if (stage / f).is_file()]
    write_json(stage / "summary.json", record)


def cmd_terrain_import(args: argparse.Namespace) -> int:
    from ptinto_opt.terrain.survey import IMPORT_FILES, import_survey, write_import

    check_out(args.out, IMPORT_FILES)
    t = import_survey(args.src, survey_options(args)).terrain
    write_import(t, args.out)
    rows, cols = t.heights_cm.shape
    f = t.georef
    print(f"{args.src}: {rows} x {cols} blocks of 50 cm ({rows * 0.5:g} m E x "
          f"{cols * 0.5:g} m N) from ({f.origin_m[0]:.2f} E, {f.origin_m[1]:.2f} N) "
          f"{f.crs}, datum {f.datum_m:.3f} m, heights {t.heights_cm.min()}-"
          f"{t.heights_cm.max()} cm, {int(t.no_foothold.sum())} without a foothold")
    print(f"  wrote {args.out / 'terrain.csv'} and {args.out / 'terrain.json'}")
    return 0


def cmd_terrain_info(args: argparse.Namespace) -> int:
    from ptinto_opt.terrain.survey import survey_info

    info = survey_info(args.src, survey_options(args))
    w, s, e, n = info["extent_m"]
    print(f"{info['source']}: {info['crs'] if len(info['crs']) < 60 else 'WKT CRS'}")
    print(f"  extent {w:.2f} - {e:.2f} E, {s:.2f} - {n:.2f} N ({e - w:.2f} m x "
          f"{n - s:.2f} m), {info['samples']} samples")
    if info["spacing_m"] is not None:
        print(f"  spacing {info['spacing_m'][0]:.4g} m x {info['spacing_m'][1]:.4g} m, "
              f"no data {100 * info['nodata_share']:.1f}%")
    rows, cols = info["blocks"]
    print(f"  blocks {rows} x {cols} from ({info['origin_m'][0]:.2f} E, "
          f"{info['origin_m'][1]:.2f} N), datum {info['datum_m']:.3f} m, heights "
          f"{info['height_cm'][0]}-{info['height_cm'][1]} cm, "
          f"{info['no_foothold_blocks']} without a foothold")
    return 0


def register(sub) -> None:
    p = sub.add_parser("terrain", help="survey terrain: import a DEM or point cloud as "
                                       "blocks, or describe one")
    tsub = p.add_subparsers(dest="terrain_command", required=True,
                            parser_class=type(p))
    imp = tsub.add_parser("import", help="write DIR/terrain.csv and DIR/terrain.json")
    imp.add_argument("src", help="a raster, point cloud or array with its sidecar")
    imp.add_argument("--out", required=True, type=Path, help="output directory")
    add_import_options(imp)
    imp.set_defaults(func=cmd_terrain_import)
    info = tsub.add_parser("info", help="CRS, extent, spacing, no data and the blocks")
    info.add_argument("src", help="a raster, point cloud or array with its sidecar")
    add_import_options(info)
    info.set_defaults(func=cmd_terrain_info)
