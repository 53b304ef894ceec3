"""The grids of the families whose obstacles the robot's shape decides about (their specs
are parsed in :mod:`ptinto_opt.terrain.families`; docs/terrains.md):

- ``clutter:SEED[:ROWSxCOLS]`` (default 30 x 20 blocks, 15 m x 10 m): single blocks and
  doubles (two blocks side by side along x or y), 60-150 cm high in 10 cm steps, placed at
  random from x = 3 m to 1 m before the far end, each at least 3 m from every other (the
  gap between their squares); start (1.0 m, COLS / 4), line goal x 2 m before the far end.
- ``corridor:W`` (W in m, a multiple of 0.5 m from 0.5 to 6): a room of 400 cm walls,
  inside x 10-17 m and y 0.5-8.5 m, whose front wall (x 4-10 m, y 0-9 m) is 6 m thick;
  its only door is a corridor W m wide cut through it, centred on y = 4.5 m; start
  (2.0 m, 4.5 m) facing it, goal the point (13.5 m, 4.5 m) in the room.
"""

from __future__ import annotations

import math

import numpy as np

CLUTTER_SHAPE = (30, 20)
CLUTTER_GAP = 3.0  # [m] the least distance between two obstacles' squares
CLUTTER_FIRST_ROW = 6  # obstacles from x = 3 m: the start stands 1.16 m clear
CLUTTER_HEIGHTS_CM = tuple(range(60, 151, 10))
CLUTTER_TRIES = 400  # placements drawn; those too near an earlier one are dropped
WALL_CM = 400
CORRIDOR_ROWS = (8, 20)  # x 4.0-10.0 m
ROOM_ROWS = (20, 35)  # inside from row 20, the back wall at row 34
ROOM_COLS = 18  # y 0-9 m, the side walls at columns 0 and 17
CORRIDOR_START = (2.0, 4.5)
CORRIDOR_GOAL = (13.5, 4.5)


def _gap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Distance [m] between the squares of blocks a and b (rows r0..r1, columns c0..c1)."""
    dx = max(0, max(a[0], b[0]) - min(a[1], b[1]) - 1) * 0.5
    dy = max(0, max(a[2], b[2]) - min(a[3], b[3]) - 1) * 0.5
    return math.hypot(dx, dy)


def clutter_heights(seed: int, rows: int, cols: int) -> np.ndarray:
    """The clutter grid [cm] of ``seed`` (see the module docstring)."""
    rng = np.random.default_rng(seed)
    grid = np.zeros((rows, cols), dtype=int)
    placed: list[tuple[int, int, int, int]] = []
    last_row = rows - 3  # 1 m before the far end
    if last_row < CLUTTER_FIRST_ROW:
        return grid
    for _ in range(CLUTTER_TRIES):
        kind = int(rng.integers(0, 3))  # 0 single, 1 double along x, 2 double along y
        r = int(rng.integers(CLUTTER_FIRST_ROW, last_row + 1 - (kind == 1)))
        c = int(rng.integers(0, cols - (kind == 2)))
        h = int(rng.choice(CLUTTER_HEIGHTS_CM))
        box = (r, r + (kind == 1), c, c + (kind == 2))
        if all(_gap(box, q) >= CLUTTER_GAP for q in placed):
            placed.append(box)
            grid[box[0]:box[1] + 1, box[2]:box[3] + 1] = h
    return grid


def corridor_heights(width: float) -> np.ndarray:
    """The corridor terrain [cm] for a corridor ``width`` [m] wide."""
    k = round(width / 0.5)
    grid = np.zeros((ROOM_ROWS[1], ROOM_COLS), dtype=int)
    f0, f1 = CORRIDOR_ROWS
    grid[f0:, 0] = grid[f0:, -1] = grid[-1, :] = WALL_CM
    grid[f0:f1, :] = WALL_CM
    c0 = round(CORRIDOR_START[1] / 0.5 - k / 2)  # the corridor's first column
    grid[f0:f1, c0:c0 + k] = 0
    return grid
