"""Flat block tops (the landing boxes of the optimiser): the level rectangle holding a
block, grown along x and then along y, where only the block's reach rows decide how far
it grows along y (ground far ahead in the strip never cuts it)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.planners.optimiser.candidates import LandingChooser, landing_reach
from ptinto_opt.planners.optimiser.params import PaceParams
from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import BLOCK, Terrain, flat_top, load_terrain, random_terrain

REACH = landing_reach(PaceParams())  # [m]
N = math.ceil(REACH / BLOCK)  # the reach rows' cell side [blocks]
FAR = 1e3  # [m] a top that leaves the grid ends this far out (near the origin)


def grid(cells: dict[tuple[int, int], int], shape=(4, 4), **kw) -> Terrain:
    h = np.zeros(shape, dtype=int)
    for (i, j), v in cells.items():
        h[i, j] = v
    return Terrain(h, "hand", (1.0, 1.0), 1.5, **kw)


def reach_rows(i: int, n: int = N) -> tuple[int, int]:
    """The first and last reach rows of block row i: its cell of n rows with 2n more on
    either side."""
    return (i // n - 2) * n, (i // n + 3) * n - 1


def by_walking(terrain: Terrain, i: int, j: int, n: int | None = N):
    """Reference, block by block near the origin: grow the run along x in column j, then
    along y while the run's blocks are level. With ``n``, only its blocks in the reach
    rows count along y where the others would end the y-run sooner, and then the x-run is
    cut to the reach rows; with None, every block of the run counts (the unwindowed
    rule). A run that leaves the grid, level with the floor, ends ``FAR`` out."""
    rows, cols = terrain.heights_cm.shape
    i_in = i
    i, j = min(max(i, -1), rows), min(max(j, -1), cols)  # the ring stands for the outside
    top = terrain.block_bounds(i, j)[4]
    own = terrain.holds_foot(i, j)

    def ok(a: int, b: int) -> bool:
        return (-1 <= a <= rows and -1 <= b <= cols and terrain.block_bounds(a, b)[4] == top
                and (terrain.holds_foot(a, b) or not own))

    lo_i = hi_i = i
    while ok(lo_i - 1, j):
        lo_i -= 1
    while ok(hi_i + 1, j):
        hi_i += 1

    def y_run(a0: int, a1: int) -> tuple[int, int]:
        lo_j = hi_j = j
        while all(ok(a, lo_j - 1) for a in range(a0, a1 + 1)):
            lo_j -= 1
        while all(ok(a, hi_j + 1) for a in range(a0, a1 + 1)):
            hi_j += 1
        return lo_j, hi_j

    lo_j, hi_j = y_run(lo_i, hi_i)
    if n is not None:
        r0, r1 = reach_rows(i_in, n)
        r0, r1 = min(max(r0, -1), rows), min(max(r1, -1), rows)
        near = max(lo_i, r0), min(hi_i, r1)
        if y_run(*near) != (lo_j, hi_j):
            lo_i, hi_i = near
            lo_j, hi_j = y_run(*near)
    return (-FAR if lo_i < 0 else lo_i * BLOCK, FAR if hi_i >= rows else (hi_i + 1) * BLOCK,
            -FAR if lo_j < 0 else lo_j * BLOCK, FAR if hi_j >= cols else (hi_j + 1) * BLOCK,
            top)


def test_the_chooser_grows_its_tops_with_the_swing_reach_and_the_leg():
    assert REACH == pytest.approx(PaceParams().max_reach_x + PTINTO.femur + PTINTO.tibia)
    assert 3.0 < REACH < 4.0 and N == 8
    chooser = LandingChooser(load_terrain("flat"), PaceParams())
    assert chooser.flat_reach == REACH


@pytest.mark.parametrize("name", ["paper", "step-up:30", "bump:30"]
                         + [f"random:{s}" for s in range(1, 21)])
def test_on_the_hand_made_grids_every_box_is_the_unwindowed_rule_s(name):
    # Their 14 or 20 rows lie within every block's reach rows (5 x 8 = 40 rows).
    t = load_terrain(name)
    rows, cols = t.heights_cm.shape
    for i in range(-2, rows + 2):
        for j in range(-2, cols + 2):
            assert flat_top(t, i, j, REACH) == by_walking(t, i, j, None), (i, j)


def test_a_far_block_at_the_side_does_not_cut_the_box_of_a_block_near_the_start():
    # Level 40 x 12 (20 m x 6 m), one 1 m block 17.5 m ahead at y in [5.0, 5.5) m.
    t = grid({(35, 10): 100}, shape=(40, 12))
    i, j = 2, 6
    x0, x1, y0, y1, top = flat_top(t, i, j, REACH)
    assert top == 0.0
    # It holds every point within the reach of the block, beyond y = 5 m too ...
    assert x0 <= i * BLOCK - REACH and x1 >= (i + 1) * BLOCK + REACH
    assert y0 <= j * BLOCK - REACH and y1 >= (j + 1) * BLOCK + REACH
    assert y1 > 5.5
    # ... is level, and ends along x at the last reach row (the far block's row beyond).
    assert t.max_height_in(x0, x1 - 1e-9, y0, y1 - 1e-9) == 0.0
    assert (x0, x1) == (-FAR, (reach_rows(i)[1] + 1) * BLOCK)
    # Without the far block the box is the same along x as every top on level ground.
    assert flat_top(grid({}, shape=(40, 12)), i, j, REACH) == (-FAR, FAR, -FAR, FAR, 0.0)


def test_a_far_block_within_the_reach_rows_cuts_the_box_as_the_strip_does():
    t = grid({(35, 10): 100}, shape=(40, 12))
    assert flat_top(t, 30, 6, REACH) == (-FAR, FAR, -FAR, 5.0, 0.0)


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


def test_the_run_grows_along_x_first():
    h = np.zeros((10, 10), dtype=int)
    h[:, 5] = 10  # a long column ...
    h[4:7, 2:9] = 10  # ... crossing a wider band
    t = Terrain(h, "cross", (0.0, 0.0), 1.0)
    # x first: the column, 10 blocks (the band's 3 x 7 = 21 is not looked for).
    assert flat_top(t, 5, 5, REACH) == (0.0, 5.0, 2.5, 3.0, pytest.approx(0.10))
    assert flat_top(t, 0, 5, REACH) == (0.0, 5.0, 2.5, 3.0, pytest.approx(0.10))
    assert flat_top(t, 5, 2, REACH) == (2.0, 3.5, 1.0, 4.5, pytest.approx(0.10))  # the band


def test_blocks_of_one_cell_in_one_column_share_one_box_past_a_far_block():
    t = grid({(60, 10): 100}, shape=(64, 12))
    boxes = {flat_top(t, i, 6, REACH) for i in range(N)}
    assert boxes == {(-FAR, 3 * N * BLOCK, -FAR, FAR, 0.0)}
    assert flat_top(t, N, 6, REACH) == (-FAR, 4 * N * BLOCK, -FAR, FAR, 0.0)  # next cell


@pytest.mark.parametrize("seed", range(6))
def test_ground_beyond_the_reach_rows_never_changes_the_box_within_them(seed):
    rng = np.random.default_rng(seed)
    base = random_terrain(seed, 60, 20)
    base = Terrain(np.where(rng.random(base.heights_cm.shape) < 0.7, 0, base.heights_cm),
                   "sparse", None, float("nan"))
    for i, j in rng.integers(0, (60, 20), size=(25, 2)):
        r0, r1 = reach_rows(int(i))
        h = rng.choice([0, 5, 10, 100], size=base.heights_cm.shape)
        h[max(r0, 0):r1 + 1] = base.heights_cm[max(r0, 0):r1 + 1]
        other = Terrain(h, "other", None, float("nan"))
        got, want = flat_top(other, int(i), int(j), REACH), flat_top(base, int(i), int(j),
                                                                     REACH)
        assert got[2:] == want[2:]  # along y, and the top
        lo, hi = r0 * BLOCK, (r1 + 1) * BLOCK
        assert (max(got[0], lo), min(got[1], hi)) == (max(want[0], lo), min(want[1], hi))


def test_flat_top_equals_growing_the_rectangle_block_by_block_inside_and_outside_the_grid():
    terrains = [load_terrain("paper")] + [random_terrain(s, 6, 5) for s in range(8)]
    terrains.append(random_terrain(3, 30, 24))
    terrains.append(grid({(35, 10): 100, (3, 2): 5, (20, 4): 100}, shape=(40, 12)))
    for t in terrains:
        rows, cols = t.heights_cm.shape
        for i in range(-3, rows + 3):
            for j in range(-3, cols + 3):
                assert flat_top(t, i, j, REACH) == pytest.approx(by_walking(t, i, j)), (i, j)
        for n in (1, 2, 3):  # fewer reach rows: the grid's rows cut into several
            for i in range(-2, rows + 2):
                for j in range(-2, cols + 2):
                    got = flat_top(t, i, j, n * BLOCK)
                    assert got == pytest.approx(by_walking(t, i, j, n)), (n, i, j)


def test_the_box_is_level_and_holds_its_block():
    t = random_terrain(5, 30, 24)
    for n in (1, 2, N):
        for i in range(0, 30, 3):
            for j in range(0, 24, 2):
                x0, x1, y0, y1, top = flat_top(t, i, j, n * BLOCK)
                a0, a1 = (min(max(round(v / BLOCK), -1), 31) for v in (x0, x1))
                b0, b1 = (min(max(round(v / BLOCK), -1), 25) for v in (y0, y1))
                assert a0 <= i < a1 and b0 <= j < b1
                assert all(t.block_bounds(a, b)[4] == top
                           for a in range(a0, a1) for b in range(b0, b1))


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
