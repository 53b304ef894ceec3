"""Generated terrains (docs/terrains.md): the obstacle families and the random terrains.

- ``step-up:H``, ``step-down:H``, ``bump:H``, ``trench:H`` (H in integer cm): 20 x 10
  blocks with one feature at row 6 (x from 3.0 m); rows 0-5 at the start level, which is
  0 for a step-up and a bump, H (a plateau) for a step-down and a trench.
  Start (1.0 m, 2.5 m), goal x >= 7.0 m.
- ``wall-gap[:H]``, ``wall-corner[:H]``, ``pillars[:H]``: navigation terrains, obstacles
  H cm tall (default 150: beyond any climb), each with its own grid, start and goal
  (docs/terrains.md); every passage is at least 2.5 m wide.
- ``clutter:SEED[:ROWSxCOLS]``: single and double blocks of 60-150 cm placed at random,
  at least 3 m apart, on a 30 x 20 grid by default; start (1.0 m, COLS / 4), goal x
  2 m before the far end.
- ``corridor:W``: a room of 4 m walls whose only door is a corridor W m wide (a multiple
  of 0.5 m) and 6 m long; the goal is a point inside the room.
- ``random:SEED``, ``random:SEED:ROWSxCOLS``: heights 0-20 cm in 5 cm steps;
  ``random:SEED:ROWSxCOLS:AMP``: heights 0-AMP cm (AMP a multiple of 5). The first 4
  rows are flat (0) as the start area.

Only the grids and the parsing live here; :mod:`ptinto_opt.terrain.ground` makes them terrains.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import TerrainError
from ptinto_opt.input_limits import (
    MAX_HEIGHT_CM,
    MAX_SEED_DIGITS,
    MAX_TERRAIN_SIDE,
    count_digits,
    quote,
)
from ptinto_opt.terrain.rooms import (
    CLUTTER_SHAPE,
    CORRIDOR_GOAL,
    CORRIDOR_START,
    clutter_heights,
    corridor_heights,
)

FAMILY_SHAPE = (20, 10)  # blocks: 10 m along x, 5 m across
FEATURE_ROW = 6  # the step, bump or trench: x in [3.0, 3.5) m, 2 m ahead of the start
FAMILY_START = (1.0, 2.5)  # [m]
FAMILY_GOAL_X = 7.0  # [m] 3.5 m past the feature: the whole robot is across it
RANDOM_AMP_CM = 20  # the largest height of random:SEED and random:SEED:ROWSxCOLS
AMP_STEP_CM = 5
_DIGITS = re.compile(r"[0-9]+")


def _step_up(h: int) -> np.ndarray:
    grid = np.zeros(FAMILY_SHAPE, dtype=int)
    grid[FEATURE_ROW:] = h
    return grid


def _step_down(h: int) -> np.ndarray:
    return h - _step_up(h)


def _bump(h: int) -> np.ndarray:
    grid = np.zeros(FAMILY_SHAPE, dtype=int)
    grid[FEATURE_ROW] = h
    return grid


def _trench(h: int) -> np.ndarray:
    return h - _bump(h)


FAMILIES = {"step-up": _step_up, "step-down": _step_down, "bump": _bump,
            "trench": _trench}


def _wall_gap(h: int) -> np.ndarray:
    """20 x 16: a wall at row 8 (x 4.0-4.5 m) over columns 0-8 (y 0-4.5 m); the gap
    beside it is y 4.5-8.0 m (3.5 m) inside the grid."""
    grid = np.zeros((20, 16), dtype=int)
    grid[8, :9] = h
    return grid


def _wall_corner(h: int) -> np.ndarray:
    """20 x 16: an L, a wall at row 9 (x 4.5-5.0 m) over columns 0-12 (y 0-6.5 m) and
    its arm along x at column 12 (y 6.0-6.5 m) over rows 4-9 (x 2.0-5.0 m); the gap
    y 6.5-8.0 m lies behind the arm's corner at (2.0 m, 6.5 m)."""
    grid = np.zeros((20, 16), dtype=int)
    grid[9, :13] = h
    grid[4:10, 12] = h
    return grid


def _pillars(h: int) -> np.ndarray:
    """24 x 16: three bands of pillars. Row 5 (x 2.5-3.0 m) and row 20 (x 10.0-10.5 m):
    single blocks at columns 4 and 11 (a 3 m passage y 2.5-5.5 m between them); rows
    12-13 (x 6.0-7.0 m): a 2 x 2 pillar at columns 7-8 (y 3.5-4.5 m) on the straight line
    and single blocks at row 12, columns 0 and 15 (passages of 3 m beside the 2 x 2
    pillar). Blocks of different bands are at least 3.16 m apart."""
    grid = np.zeros((24, 16), dtype=int)
    grid[[5, 5, 20, 20], [4, 11, 4, 11]] = h
    grid[12:14, 7:9] = h
    grid[12, [0, 15]] = h
    return grid


NAV_OBSTACLE_CM = 150  # default height of the navigation terrains' obstacles
# name: (grid of H, start [m], line goal x [m])
NAV_FAMILIES = {"wall-gap": (_wall_gap, (1.0, 3.0), 7.0),
                "wall-corner": (_wall_corner, (1.0, 5.0), 8.0),
                "pillars": (_pillars, (1.0, 4.0), 11.5)}


@dataclass(frozen=True)
class FamilyGrid:
    """A family terrain's grid, name (its canonical spec, e.g. ``step-up:20``), start
    [m], goal x [m] and, for a point goal, goal y [m] (None: the line x >= goal_x)."""

    heights_cm: np.ndarray
    name: str
    start_xy: tuple[float, float] = FAMILY_START
    goal_x: float = FAMILY_GOAL_X
    goal_y: float | None = None


def _height_cm(token: str, spec: str, what: str) -> int:
    """``token`` as a height in cm within the limit, or TerrainError naming ``spec``."""
    if not _DIGITS.fullmatch(token):
        raise TerrainError(f"{quote(spec)}: {what} must be a non-negative integer in cm")
    # Counted before int(), which refuses more than 4300 digits.
    if count_digits(token) > len(str(MAX_HEIGHT_CM)) or int(token) > MAX_HEIGHT_CM:
        raise TerrainError(f"{quote(spec)}: {what} is beyond the limit of "
                           f"{MAX_HEIGHT_CM} cm")
    return int(token)


def parse_family(spec: str) -> FamilyGrid | None:
    """The grid of a family spec ``NAME:H`` (or a navigation terrain ``NAME[:H]``,
    ``clutter:SEED[:ROWSxCOLS]``, ``corridor:W``); None when ``spec`` names no family."""
    name, sep, value = spec.partition(":")
    if name == "clutter":
        return _clutter(spec)
    if name == "corridor":
        return _corridor(spec)
    if name in NAV_FAMILIES:
        make, start, goal_x = NAV_FAMILIES[name]
        h = _height_cm(value, spec, "H") if sep else NAV_OBSTACLE_CM
        return FamilyGrid(make(h), f"{name}:{h}" if sep else name, start, goal_x)
    if not sep or name not in FAMILIES:
        return None
    h = _height_cm(value, spec, "H")
    return FamilyGrid(FAMILIES[name](h), f"{name}:{h}")


@dataclass(frozen=True)
class RandomSpec:
    """A parsed ``random:`` spec; ``amp_cm`` None when the spec gives none (0-20 cm)."""

    seed: int
    rows: int
    cols: int
    amp_cm: int | None


def _seed_and_size(spec: str, parts: list[str], default: tuple[int, int], ok: bool,
                   usage: str) -> tuple[int, int, int]:
    """SEED and ROWSxCOLS (``parts[1]``, ``parts[2]`` or ``default``) of a generated
    terrain's spec, each checked in ASCII digits and counted before int(), which refuses
    more than 4300; ``ok``: the spec has a number of parts its family takes."""
    sizes = parts[2].lower().split("x") if len(parts) >= 3 else [str(v) for v in default]
    if not ok or len(sizes) != 2 or not all(_DIGITS.fullmatch(v) for v in [parts[1], *sizes]):
        raise TerrainError(f"{quote(spec)}: expected {usage} with non-negative integers")
    if count_digits(parts[1]) > MAX_SEED_DIGITS:
        raise TerrainError(f"{quote(spec)}: SEED has more than {MAX_SEED_DIGITS} digits")
    if any(count_digits(v) > len(str(MAX_TERRAIN_SIDE)) for v in sizes):
        raise TerrainError(f"{quote(spec)}: rows and columns must be 1 to "
                           f"{MAX_TERRAIN_SIDE} (100 km)")
    return int(parts[1]), int(sizes[0]), int(sizes[1])


def parse_random(spec: str) -> RandomSpec:
    """``random:SEED[:ROWSxCOLS[:AMP]]`` (the size is checked by the caller)."""
    parts = spec.split(":")
    seed, rows, cols = _seed_and_size(
        spec, parts, (14, 10), len(parts) <= 4,
        "random:SEED, random:SEED:ROWSxCOLS or random:SEED:ROWSxCOLS:AMP")
    amp = _height_cm(parts[3], spec, "AMP") if len(parts) == 4 else None
    if amp is not None and amp % AMP_STEP_CM:
        raise TerrainError(f"{quote(spec)}: AMP must be a multiple of {AMP_STEP_CM} cm "
                           "(heights come in 5 cm steps)")
    return RandomSpec(seed, rows, cols, amp)


def _clutter(spec: str) -> FamilyGrid:
    """``clutter:SEED[:ROWSxCOLS]``: start (1.0 m, COLS / 4), line goal 2 m before the end."""
    parts = spec.split(":")
    seed, rows, cols = _seed_and_size(spec, parts, CLUTTER_SHAPE, len(parts) in (2, 3),
                                      "clutter:SEED or clutter:SEED:ROWSxCOLS")
    if not (12 <= rows <= 400 and 4 <= cols <= 400):
        raise TerrainError(f"{quote(spec)}: a clutter field has 12-400 rows and 4-400 "
                           "columns")
    return FamilyGrid(clutter_heights(seed, rows, cols), spec, (1.0, cols / 4),
                      0.5 * rows - 2.0)


def _corridor(spec: str) -> FamilyGrid:
    """``corridor:W``: W in m, a multiple of 0.5 from 0.5 to 6; the goal a point."""
    value = spec.partition(":")[2]
    try:
        width = float(value) if len(value) <= 8 else math.nan
    except ValueError:
        width = math.nan
    k = width / 0.5 if math.isfinite(width) else math.nan
    if not (math.isfinite(k) and abs(k - round(k)) < 1e-9 and 1 <= round(k) <= 12):
        raise TerrainError(f"{quote(spec)}: W must be a width in m, a multiple of 0.5 from "
                           "0.5 to 6")
    name = f"corridor:{round(k) * 0.5:g}"
    if "." not in name:
        name += ".0"
    return FamilyGrid(corridor_heights(width), name, CORRIDOR_START, *CORRIDOR_GOAL)


def random_heights(seed: int, rows: int, cols: int, amp_cm: int = RANDOM_AMP_CM,
                   start_rows: int = 4) -> np.ndarray:
    """Heights drawn uniformly from {0, 5, ..., amp_cm} cm, the first ``start_rows`` flat.

    For amp_cm = 20 the draws are those random terrains have always had."""
    rng = np.random.default_rng(seed)
    h = AMP_STEP_CM * rng.integers(0, amp_cm // AMP_STEP_CM + 1, size=(rows, cols))
    h[:start_rows] = 0
    return h
