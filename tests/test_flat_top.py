"""Flat block tops (the landing boxes of the optimiser): the level rectangle holding a
block, grown within a window a leg's reach around it, never cut by ground beyond it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.planners.optimiser.candidates import LandingChooser, landing_reach
from ptinto_opt.planners.optimiser.params import PaceParams
from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import BLOCK, Terrain, flat_top, load_terrain, random_terrain

REACH = landing_reach(PaceParams())  # [m]
N = math.ceil(REACH / BLOCK)  # the window's cell side and margin [blocks]


def grid(cells: dict[tuple[int, int], int], shape=(4, 4), **kw) -> Terrain:
    h = np.zeros(shape, dtype=int)
    for (i, j), v in cells.items():
        h[i, j] = v
    return Terrain(h, "hand", (1.0, 1.0), 1.5, **kw)


def window(i: int, j: int, n: int = N) -> tuple[int, int, int, int]:
    """The first and last blocks (i0, i1, j0, j1) of block (i, j)'s window: its cell of
    n x n blocks with n more on every side."""
    i0, j0 = (i // n - 1) * n, (j // n - 1) * n
    return i0, i0 + 3 * n - 1, j0, j0 + 3 * n - 1


def by_walking(terrain: Terrain, i: int, j: int, n: int = N):
    """Reference: grow the rectangle block by block inside the window, x first and y
    first, and keep the larger (x first on a tie), as flat_top's docstring defines it."""
    w0, w1, v0, v1 = window(i, j, n)
    top = terrain.block_bounds(i, j)[4]
    own = terrain.holds_foot(i, j)

    def ok(a: int, b: int) -> bool:
        return (w0 <= a <= w1 and v0 <= b <= v1 and terrain.block_bounds(a, b)[4] == top
                and (terrain.holds_foot(a, b) or not own))

    def grow(first: int) -> tuple[int, int, int, int]:
        lo, hi = [i, j], [i, j]
        other = 1 - first
        while ok(*_at(first, lo[first] - 1, lo[other])):
            lo[first] -= 1
        while ok(*_at(first, hi[first] + 1, hi[other])):
            hi[first] += 1
        cross = range(lo[first], hi[first] + 1)
        while all(ok(*_at(first, c, lo[other] - 1)) for c in cross):
            lo[other] -= 1
        while all(ok(*_at(first, c, hi[other] + 1)) for c in cross):
            hi[other] += 1
        return lo[0], hi[0], lo[1], hi[1]

    xs, ys = grow(0), grow(1)
    best = ys if (ys[1] - ys[0] + 1) * (ys[3] - ys[2] + 1) > (
        (xs[1] - xs[0] + 1) * (xs[3] - xs[2] + 1)) else xs
    return (best[0] * BLOCK, (best[1] + 1) * BLOCK, best[2] * BLOCK, (best[3] + 1) * BLOCK,
            top)


def _at(first: int, along: int, across: int) -> tuple[int, int]:
    """Block (i, j) from its index along the axis ``first`` and across it."""
    return (along, across) if first == 0 else (across, along)


def test_the_chooser_grows_its_tops_within_the_swing_reach_and_the_leg():
    assert REACH == pytest.approx(PaceParams().max_reach_x + PTINTO.femur + PTINTO.tibia)
    assert 3.0 < REACH < 4.0 and N == 8
    chooser = LandingChooser(load_terrain("flat"), PaceParams())
    assert chooser.flat_reach == REACH


def test_a_far_block_at_the_side_does_not_cut_the_box_of_a_block_near_the_start():
    # Level 40 x 12 (20 m x 6 m), one 1 m block 16 m ahead at y in [5.0, 5.5) m.
    t = grid({(35, 10): 100}, shape=(40, 12))
    i, j = 2, 6
    x0, x1, y0, y1, top = flat_top(t, i, j, REACH)
    assert top == 0.0
    # It holds every point within the reach of the block, beyond y = 5 m too ...
    assert x0 <= i * BLOCK - REACH and x1 >= (i + 1) * BLOCK + REACH
    assert y0 <= j * BLOCK - REACH and y1 >= (j + 1) * BLOCK + REACH
    assert y1 > 5.5
    # ... is level, and stays within its window (12 m a side).
    assert t.max_height_in(x0, x1 - 1e-9, y0, y1 - 1e-9) == 0.0
    assert x1 - x0 <= 3 * N * BLOCK and y1 - y0 <= 3 * N * BLOCK


def test_the_landing_box_near_the_start_reaches_past_the_far_block_s_side():
    t = grid({(35, 10): 100}, shape=(40, 12))
    chooser = LandingChooser(t, PaceParams())
    foot = np.array([1.3, 4.2, 0.0])  # a left foot, 0.8 m below the far block's side
    box = chooser.landing(foot, (3, 8), rough=False).box
    assert box[0] < foot[0] < box[1] and box[2] < foot[1] < box[3]
    assert box[3] > 6.0  # not cut at y = 5 m by the block 16 m ahead


def test_near_a_tall_block_the_box_stops_at_it():
    t = grid({(10, 10): 100}, shape=(40, 12))
    x0, x1, y0, y1, top = flat_top(t, 9, 10, REACH)  # the block just before it
    assert top == 0.0 and x1 == 5.0  # stops at the tall block's side along x
    assert t.max_height_in(x0, x1 - 1e-9, y0, y1 - 1e-9) == 0.0


def test_the_larger_of_growing_x_first_and_y_first_is_taken():
    h = np.zeros((10, 10), dtype=int)
    h[:, 5] = 10  # a long column ...
    h[4:7, 2:9] = 10  # ... crossing a wider band
    t = Terrain(h, "cross", (0.0, 0.0), 1.0)
    # x first: the column, 10 blocks; y first: the band, 3 x 7 = 21 blocks.
    assert flat_top(t, 5, 5, REACH) == (2.0, 3.5, 1.0, 4.5, pytest.approx(0.10))
    # From a block of the column outside the band, x first is all there is.
    assert flat_top(t, 0, 5, REACH) == (0.0, 5.0, 2.5, 3.0, pytest.approx(0.10))


def test_blocks_of_one_cell_on_level_ground_share_one_box():
    flat = load_terrain("flat")
    boxes = {flat_top(flat, i, j, REACH) for i in range(N) for j in range(N)}
    assert boxes == {(-N * BLOCK, 2 * N * BLOCK, -N * BLOCK, 2 * N * BLOCK, 0.0)}
    assert flat_top(flat, N, 0, REACH) != flat_top(flat, N - 1, 0, REACH)  # the next cell


@pytest.mark.parametrize("seed", range(6))
def test_ground_beyond_the_window_never_changes_the_box(seed):
    rng = np.random.default_rng(seed)
    base = random_terrain(seed, 40, 30)
    for i, j in rng.integers(0, (40, 30), size=(25, 2)):
        i0, i1, j0, j1 = window(int(i), int(j))
        h = rng.choice([0, 5, 10, 100], size=base.heights_cm.shape)
        inside = np.zeros(h.shape, dtype=bool)
        inside[max(i0, 0):i1 + 1, max(j0, 0):j1 + 1] = True
        h[inside] = base.heights_cm[inside]
        other = Terrain(h, "other", None, float("nan"))
        assert flat_top(other, int(i), int(j), REACH) == flat_top(base, int(i), int(j), REACH)


def test_flat_top_equals_growing_the_rectangle_block_by_block_inside_and_outside_the_grid():
    terrains = [load_terrain("paper")] + [random_terrain(s, 6, 5) for s in range(8)]
    terrains.append(random_terrain(3, 30, 24))
    for t in terrains:
        rows, cols = t.heights_cm.shape
        for i in range(-3, rows + 3):
            for j in range(-3, cols + 3):
                assert flat_top(t, i, j, REACH) == pytest.approx(by_walking(t, i, j)), (i, j)
        for n in (1, 2, 3):  # smaller windows: the grid's heights cut into several
            for i in range(-2, rows + 2):
                for j in range(-2, cols + 2):
                    got = flat_top(t, i, j, n * BLOCK)
                    assert got == pytest.approx(by_walking(t, i, j, n)), (n, i, j)


def test_the_box_is_level_holds_its_block_and_no_side_can_move_out_within_the_window():
    t = random_terrain(5, 30, 24)
    for i in range(0, 30, 3):
        for j in range(0, 24, 2):
            x0, x1, y0, y1, top = flat_top(t, i, j, REACH)
            a0, a1, b0, b1 = (round(v / BLOCK) for v in (x0, x1, y0, y1))
            assert a0 <= i < a1 and b0 <= j < b1
            hx = np.array([[t.block_bounds(a, b)[4] for b in range(b0 - 1, b1 + 1)]
                           for a in range(a0 - 1, a1 + 1)])
            assert np.all(hx[1:-1, 1:-1] == top)
            w0, w1, v0, v1 = window(i, j)
            assert w0 <= a0 and a1 - 1 <= w1 and v0 <= b0 and b1 - 1 <= v1
            for side, edge in ((hx[0, 1:-1], a0 > w0), (hx[-1, 1:-1], a1 - 1 < w1),
                               (hx[1:-1, 0], b0 > v0), (hx[1:-1, -1], b1 - 1 < v1)):
                assert not (edge and np.all(side == top))  # maximal within the window


def test_flat_top_merges_equal_height_neighbours():
    h = np.zeros((6, 6), dtype=int)
    h[1:3, 2:5] = 10  # a 2 x 3 plateau
    h[3, 2] = 15  # a higher block touching it
    t = Terrain(h, "plateau", (0.0, 0.0), 1.0)
    expected = (0.5, 1.5, 1.0, 2.5, pytest.approx(0.10))
    for i in (1, 2):
        for j in (2, 3, 4):
            assert flat_top(t, i, j, REACH) == expected, (i, j)
    assert flat_top(t, 3, 2, REACH) == (1.5, 2.0, 1.0, 1.5, pytest.approx(0.15))


def test_flat_top_does_not_merge_different_heights_diagonally():
    t = grid({(1, 1): 10, (2, 2): 10})
    assert flat_top(t, 1, 1, REACH) == (0.5, 1.0, 0.5, 1.0, pytest.approx(0.10))


def test_flat_top_of_a_grid_block_level_with_the_outside_floor_extends_beyond_the_grid():
    t = grid({(1, 1): 5}, shape=(3, 3))
    x0, x1, y0, y1, top = flat_top(t, 0, 0, REACH)
    assert top == 0.0
    assert x0 < 0.0 and y0 < 0.0  # merges with the floor Z = 0 outside the grid


def test_on_a_survey_a_top_ends_at_the_grid_and_at_a_block_without_a_foothold():
    bad = np.zeros((6, 6), dtype=bool)
    bad[4, :] = True
    t = grid({}, shape=(6, 6), no_foothold=bad, outside_is_ground=False)
    assert flat_top(t, 0, 0, REACH) == (0.0, 2.0, 0.0, 3.0, 0.0)
    assert flat_top(t, 5, 3, REACH) == (2.5, 3.0, 0.0, 3.0, 0.0)
