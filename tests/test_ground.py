"""The block ground of PTINTO.md section 3: Floor, built-in terrains, files, start rule."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ptinto_opt.errors import StartError, TerrainError
from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import (
    BLOCK,
    Terrain,
    block_index,
    check_start,
    load_terrain,
    read_terrain_csv,
    rest_feet_world,
)

HW = 0.02  # [m] half side of the 4 cm footprint (PTINTO.md section 1)

# PTINTO.md section 3, the rows published in the paper (cm), first row nearest the start.
PUBLISHED_ROWS = [
    [5, 5, 0, 0, 0, 0, 0, 0, 0, 0],
    [5, 10, 5, 0, 0, 0, 5, 5, 5, 5],
    [10, 10, 10, 5, 5, 5, 5, 5, 5, 5],
    [20, 20, 10, 10, 10, 10, 10, 10, 5, 5],
    [10, 20, 20, 20, 10, 10, 10, 20, 10, 5],
    [10, 10, 10, 10, 10, 20, 20, 20, 10, 5],
]


def grid(cells: dict[tuple[int, int], int], shape=(4, 4), name="hand") -> Terrain:
    h = np.zeros(shape, dtype=int)
    for (i, j), v in cells.items():
        h[i, j] = v
    return Terrain(h, name, (1.0, 1.0), 1.5)


def write(tmp_path, name: str, text: str):
    p = tmp_path / name
    p.write_text(text)
    return p


# --- Floor -----------------------------------------------------------------------------

def test_block_covers_its_lower_edges_but_not_its_upper_edges():
    t = grid({(1, 1): 10})
    # x in [0.5, 1.0), y in [0.5, 1.0) is block (1, 1).
    assert t.height_at(0.5, 0.5) == pytest.approx(0.10)
    assert t.height_at(0.75, 0.75) == pytest.approx(0.10)
    assert t.height_at(0.5 - 1e-6, 0.75) == 0.0  # block (0, 1)
    assert t.height_at(0.75, 0.5 - 1e-6) == 0.0  # block (1, 0)
    assert t.height_at(1.0, 0.75) == 0.0  # x = 1.0 is block (2, 1)
    assert t.height_at(0.75, 1.0) == 0.0


def test_footprint_corner_exactly_on_a_block_edge_belongs_to_the_block_beyond():
    t = grid({(1, 0): 10, (1, 1): 10, (1, 2): 10})
    # Foot centred 2 cm before x = 0.5 m: its front corners are exactly on x = 0.5,
    # which belongs to block i = 1.
    assert 0.48 + HW == 0.5
    assert t.floor(np.array([0.48, 0.75])) == pytest.approx(0.10)
    # A micrometre further back the footprint lies entirely on block i = 0.
    assert t.floor(np.array([0.48 - 1e-6, 0.75])) == 0.0
    # A rear corner exactly on x = 0.5 from the other side: the whole footprint is on i = 1.
    assert t.floor(np.array([0.52, 0.75])) == pytest.approx(0.10)


def test_floor_of_a_footprint_straddling_blocks_is_the_highest_of_its_four_corners():
    t = grid({(0, 0): 5, (0, 1): 15, (1, 0): 10, (1, 1): 0})
    # Centre on the shared corner (0.5, 0.5): one footprint corner in each block.
    assert t.floor(np.array([0.5, 0.5])) == pytest.approx(0.15)
    # Only the two corners with y < 0.5 in blocks (0,0) and (1,0).
    assert t.floor(np.array([0.5, 0.3])) == pytest.approx(0.10)
    # A footprint wholly in block (1, 1).
    assert t.floor(np.array([0.75, 0.75])) == 0.0


@pytest.mark.parametrize("block", [(0, 0), (0, 1), (1, 0), (1, 1)])
def test_each_footprint_corner_counts(block):
    # Centre on the shared corner (0.5, 0.5): each footprint corner is in another block.
    t = grid({block: 20})
    assert t.floor(np.array([0.5, 0.5])) == pytest.approx(0.20)
    # Moved 3 cm away from that block, the footprint no longer touches it.
    away = np.array([0.5, 0.5]) + 0.03 * (1 - 2 * np.array(block))
    assert t.floor(away) == 0.0


def test_floor_ignores_the_foot_height_and_is_vectorised():
    t = grid({(2, 3): 20})
    feet = np.array([[[1.25, 1.75, 3.0], [0.25, 0.25, -1.0]],
                     [[1.25, 1.47, 0.0], [1.52, 1.75, 0.2]]])
    np.testing.assert_allclose(t.floor(feet), [[0.20, 0.0], [0.0, 0.0]])
    assert t.floor(feet).shape == (2, 2)


def test_floor_outside_the_grid_is_zero():
    t = Terrain(np.full((3, 3), 20, dtype=int), "high", (0.75, 0.75), 1.0)
    assert t.floor(np.array([0.75, 0.75])) == pytest.approx(0.20)
    for xy in ([-1.0, 0.75], [0.75, -1.0], [2.0, 0.75], [0.75, 2.0], [10.0, 10.0]):
        assert t.floor(np.array(xy)) == 0.0, xy
    # Straddling the grid's edge: the inside corners count.
    assert t.floor(np.array([1.5, 0.75])) == pytest.approx(0.20)
    assert t.floor(np.array([1.52, 0.75])) == 0.0


# --- built-in terrains -----------------------------------------------------------------

def test_paper_terrain_is_four_zero_rows_the_published_rows_and_four_zero_rows():
    t = load_terrain("paper")
    assert t.heights_cm.shape == (14, 10)
    expected = [[0] * 10] * 4 + PUBLISHED_ROWS + [[0] * 10] * 4
    np.testing.assert_array_equal(t.heights_cm, np.array(expected))
    assert t.start_xy == (1.0, 2.5)
    assert t.goal_x == 6.0
    np.testing.assert_allclose(t.heights, np.array(expected) / 100.0)


def test_paper_start_is_flat_and_on_zero():
    t = load_terrain("paper")
    assert check_start(t, t.start_xy) == 0.0


def test_flat_terrain_is_the_paper_grid_without_blocks():
    t = load_terrain("flat")
    assert t.heights_cm.shape == (14, 10)
    assert not t.heights_cm.any()
    assert (t.start_xy, t.goal_x) == (load_terrain("paper").start_xy, 6.0)


def test_random_terrain_is_reproducible_from_its_seed():
    a, b, c = load_terrain("random:7"), load_terrain("random:7"), load_terrain("random:8")
    np.testing.assert_array_equal(a.heights_cm, b.heights_cm)
    assert not np.array_equal(a.heights_cm, c.heights_cm)
    assert a.name == "random:7"


def test_random_terrain_heights_are_multiples_of_five_up_to_twenty_with_a_flat_start():
    seen = set()
    for seed in range(20):
        t = load_terrain(f"random:{seed}")
        assert t.heights_cm.shape == (14, 10)
        assert set(np.unique(t.heights_cm)) <= {0, 5, 10, 15, 20}
        assert not t.heights_cm[:4].any(), "the start area (first 4 rows) must be flat"
        assert check_start(t, t.start_xy) == 0.0
        seen |= set(np.unique(t.heights_cm[4:]).tolist())
    assert seen == {0, 5, 10, 15, 20}


def test_random_terrain_with_a_size():
    t = load_terrain("random:3:20x12")
    assert t.heights_cm.shape == (20, 12)
    assert t.start_xy == (1.0, 3.0)  # x = 1 m, middle of the 6 m width
    assert t.goal_x == pytest.approx(9.0)  # 1 m before the far end
    assert check_start(t, t.start_xy) == 0.0


@pytest.mark.parametrize("spec", ["random:", "random:x", "random:-1", "random:1:0x5",
                                  "random:1:5", "random:1:2x2:3"])
def test_malformed_random_specification_is_a_terrain_error(spec):
    with pytest.raises(TerrainError, match=re.escape(spec)):
        load_terrain(spec)


# --- the start rule --------------------------------------------------------------------

def test_rest_footprints_stand_where_the_rest_pose_puts_them():
    feet = rest_feet_world((1.0, 2.5), 0.1)
    np.testing.assert_allclose(feet[:, 2], 0.1, atol=1e-12)
    np.testing.assert_allclose(feet[1, :2], [1.0, 2.5 + 1.165], atol=1e-6)


def test_check_start_returns_the_common_height():
    t = Terrain(np.full((14, 10), 10, dtype=int), "raised", (1.0, 2.5), 6.0)
    assert check_start(t, t.start_xy) == pytest.approx(0.10)


def test_check_start_rejects_a_start_whose_footprints_differ_naming_start_and_heights():
    h = np.zeros((14, 10), dtype=int)
    feet = rest_feet_world((1.0, 2.5), 0.0)
    i, j = (int(v) for v in np.floor(feet[0, :2] / 0.5))  # the block under foot 1
    h[i, j] = 5
    t = Terrain(h, "bumpy", (1.0, 2.5), 6.0)
    with pytest.raises(StartError) as exc:
        check_start(t, t.start_xy)
    msg = str(exc.value)
    assert "bumpy" in msg
    assert re.search(r"\b1(\.0)?\b.*\b2\.5\b", msg), msg  # the start (1 m, 2.5 m)
    assert re.search(r"\b5\b\D+\b0\b\D+\b0\b\D+\b0\b\D+\b0\b\D+\b0\b", msg), msg


def test_check_start_accepts_a_start_moved_onto_flat_ground():
    t = load_terrain("paper")
    with pytest.raises(StartError):
        check_start(t, (2.5, 2.5))  # over the published rows
    assert check_start(t, (1.0, 4.0)) == 0.0


# --- terrain files ---------------------------------------------------------------------

def test_a_well_formed_file_is_read_with_its_default_start(tmp_path):
    p = write(tmp_path, "ok.csv", "0,0,0,0\n0,0,0,0\n0,0,0,0\n0,0,0,0\n0,5,10,0\n 20 ,0,0,0\n")
    t = load_terrain(str(p))
    np.testing.assert_array_equal(t.heights_cm[4:], [[0, 5, 10, 0], [20, 0, 0, 0]])
    assert t.name == str(p)
    assert t.start_xy == (1.0, 1.0)
    assert t.goal_x == pytest.approx(2.0)


def test_missing_file_names_the_file(tmp_path):
    p = tmp_path / "nope.csv"
    with pytest.raises(TerrainError, match=re.escape(str(p))):
        load_terrain(str(p))


def test_directory_is_not_a_terrain_file(tmp_path):
    with pytest.raises(TerrainError, match=re.escape(str(tmp_path))):
        read_terrain_csv(tmp_path)


def test_empty_file_names_the_file(tmp_path):
    p = write(tmp_path, "empty.csv", "")
    with pytest.raises(TerrainError, match=re.escape(str(p)) + ".*empty"):
        load_terrain(str(p))


def test_blank_first_row_names_the_row(tmp_path):
    p = write(tmp_path, "blank.csv", "\n0,0\n")
    with pytest.raises(TerrainError, match=re.escape(str(p)) + r".*row 1\b"):
        load_terrain(str(p))


def test_ragged_rows_name_the_file_and_the_row(tmp_path):
    p = write(tmp_path, "ragged.csv", "0,0,0\n0,0,0\n0,0\n")
    with pytest.raises(TerrainError, match=re.escape(str(p)) + r".*row 3\b"):
        load_terrain(str(p))


@pytest.mark.parametrize("cell,word", [("1.5", "non-integer"), ("abc", "non-integer"),
                                       ("", "non-integer"), ("nan", "NaN"), ("NaN", "NaN"),
                                       ("-5", "negative")])
def test_bad_heights_name_the_file_row_and_column(tmp_path, cell, word):
    p = write(tmp_path, "bad.csv", f"0,0,0\n0,0,{cell}\n0,0,0\n")
    with pytest.raises(TerrainError) as exc:
        load_terrain(str(p))
    msg = str(exc.value)
    assert str(p) in msg
    assert re.search(r"row 2\b", msg) and re.search(r"column 3\b", msg), msg
    assert word in msg


def test_a_file_whose_start_is_not_flat_is_rejected_naming_the_file(tmp_path):
    rows = np.zeros((14, 10), dtype=int)
    rows[0, 3] = 10  # under foot 4 (rear right) of the default start (1.0 m, 2.5 m)
    text = "\n".join(",".join(str(v) for v in r) for r in rows) + "\n"
    p = write(tmp_path, "notflat.csv", text)
    t = load_terrain(str(p))
    with pytest.raises(StartError) as exc:
        check_start(t, t.start_xy, PTINTO)
    msg = str(exc.value)
    assert str(p) in msg and "10" in msg and "2.5" in msg


def test_float_noise_at_an_edge_reads_as_the_edge_like_the_csv_does():
    """A corner within float noise of an edge belongs to the block that starts there, so
    the floor in memory equals the floor of the same foot written to a CSV (10 decimals)
    and read back."""
    t = grid({(4, 1): 15}, shape=(6, 4))
    x_noise = 1.9799999999999311  # a foot x seen in a baseline run
    x_csv = float(f"{x_noise:.10f}")
    assert t.floor(np.array([x_noise, 0.75])) == t.floor(np.array([x_csv, 0.75])) == 0.15


def test_trailing_blank_lines_are_accepted_but_a_blank_row_inside_is_not(tmp_path):
    rows = "\n".join(",".join(["0"] * 10) for _ in range(6))
    ok = read_terrain_csv(write(tmp_path, "trailing.csv", rows + "\n\n\n"))
    assert ok.heights_cm.shape == (6, 10)
    lines = rows.split("\n")
    bad = "\n".join(lines[:3] + [""] + lines[3:])
    with pytest.raises(TerrainError, match="row 4: empty row"):
        read_terrain_csv(write(tmp_path, "gap.csv", bad))


def test_floor_equals_a_point_by_point_reading_of_the_spec():
    import math

    rng = np.random.default_rng(0)
    for name in ("paper", "random:3", "random:7:5x3"):
        terrain = load_terrain(name)
        rows, cols = terrain.heights_cm.shape
        pts = rng.uniform(-1.0, 8.0, size=(3000, 2))
        pts[:1000, 0] = np.round(pts[:1000, 0] * 2) / 2 + rng.choice([-0.02, 0.0, 0.02], 1000)

        def ground(x, y, h=terrain.heights_cm, rows=rows, cols=cols):
            # edges resolved at 1e-9 block (see ground.block_index)
            i, j = math.floor(round(x / 0.5, 9)), math.floor(round(y / 0.5, 9))
            return h[i, j] / 100 if (0 <= i < rows and 0 <= j < cols) else 0.0

        expected = [max(ground(x + sx * 0.02, y + sy * 0.02) for sx in (-1, 1)
                        for sy in (-1, 1)) for x, y in pts]
        np.testing.assert_allclose(terrain.floor(pts), expected, atol=1e-15)


def test_block_index_of_one_number_equals_that_of_an_array():
    rng = np.random.default_rng(11)
    edges = [k * BLOCK + e for k in range(-6, 20)
             for e in (0.0, 1e-12, -1e-12, 4e-10, -4e-10, 6e-10, -6e-10, 1e-6)]
    values = [float(v) for v in rng.uniform(-5.0, 15.0, 2000)] + edges
    as_array = block_index(np.array(values))
    assert [block_index(v) for v in values] == as_array.tolist()
