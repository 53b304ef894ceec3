"""Input limits and odd input (docs/reliability.md, "Input limits"): every case is one
error line, exit 2 and nothing written, or a correct run; the library raises a PtintoError."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from ptinto_opt import input_limits
from ptinto_opt.cli import main
from ptinto_opt.errors import MovementListError, TerrainError
from ptinto_opt.fileio import read_text_file
from ptinto_opt.movement import Walk, parse_movement_list, run_movement_list
from ptinto_opt.terrain.ground import check_size, load_terrain

ZERO_ROWS = "0,0,0,0,0,0,0,0,0,0\n" * 14  # the flat 14 x 10 grid as a file


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    assert len(lines[0]) < 300, lines[0]  # the user's input is quoted shortened
    return lines[0]


def _cli_refuses(capsys, argv: list[str], out: Path, pattern: str) -> None:
    assert main([*argv, "--out", str(out), "--quiet"]) == 2
    assert re.search(pattern, _one_error_line(capsys))
    assert not out.exists()


# --- numbers beyond Python's int-string limit, a 74 GiB random terrain -------------------

def test_a_terrain_cell_of_5001_digits_is_one_error_line(tmp_path, capsys):
    p = tmp_path / "big.csv"
    p.write_text("0," * 9 + "1" * 5001 + "\n")
    with pytest.raises(TerrainError, match=r"row 1, column 10: height .*5001 characters"
                                           r".* beyond the limit of 10000 cm"):
        load_terrain(str(p))
    _cli_refuses(capsys, ["baseline", "--terrain", str(p)], tmp_path / "out", "10000 cm")


def test_a_long_number_with_leading_zeros_is_the_small_height_it_is(tmp_path):
    p = tmp_path / "zeros.csv"
    p.write_text(ZERO_ROWS + "0," * 9 + "0" * 5000 + "7\n" + "0,0,-" + "0" * 5000 + ",0" * 7 + "\n")
    t = load_terrain(str(p))
    assert t.heights_cm[14, 9] == 7 and t.heights_cm[15, 2] == 0


def test_a_negative_cell_of_5001_digits_is_a_negative_height(tmp_path):
    p = tmp_path / "neg.csv"
    p.write_text("0,-" + "1" * 5001 + "\n")
    with pytest.raises(TerrainError, match=r"row 1, column 2: negative height"):
        load_terrain(str(p))


def test_walk_with_a_5000_digit_count_is_one_error_line(tmp_path, capsys):
    text = "walk " + "1" * 5000 + "\n"
    with pytest.raises(MovementListError, match=r"^m:1: walk: N .* <= 1000000"):
        parse_movement_list(text, "m")
    p = tmp_path / "big.moves"
    p.write_text(text)
    _cli_refuses(capsys, ["run", str(p), "--terrain", "flat"], tmp_path / "out", "big.moves:1")


def test_a_74_gib_random_terrain_is_refused_before_allocating(tmp_path, capsys):
    with pytest.raises(TerrainError, match="more than the limit of 4000000 blocks"):
        load_terrain("random:1:100000x100000")
    _cli_refuses(capsys, ["baseline", "--terrain", "random:1:100000x100000"],
                 tmp_path / "out", "4000000 blocks")


@pytest.mark.parametrize("spec", ["random:" + "1" * 5000, "random:1:" + "1" * 5000 + "x2",
                                  "random:\u0661", "random:1:2x2x2", "random:1:+3x2"])
def test_odd_random_specifications_are_terrain_errors(spec):
    with pytest.raises(TerrainError, match="random:"):
        load_terrain(spec)


# --- bounded file size, grid size, heights ----------------------------------------------

@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_dev_zero_stops_at_once_as_a_terrain_and_as_a_movement_list(tmp_path, capsys):
    with pytest.raises(TerrainError, match="larger than the limit of 16777216 bytes"):
        load_terrain("/dev/zero")
    _cli_refuses(capsys, ["baseline", "--terrain", "/dev/zero"], tmp_path / "a", "/dev/zero")
    _cli_refuses(capsys, ["run", "/dev/zero", "--terrain", "flat"], tmp_path / "b",
                 "movement list larger than the limit of 1048576 bytes")


def test_read_text_file_reads_up_to_the_limit_and_refuses_one_byte_more(tmp_path):
    p = tmp_path / "f.txt"
    p.write_bytes(b"x" * 10)
    assert read_text_file(p, "file", TerrainError, max_bytes=10) == "x" * 10
    with pytest.raises(TerrainError, match="larger than the limit of 9 bytes"):
        read_text_file(p, "file", TerrainError, max_bytes=9)


def test_random_terrain_of_the_largest_size_is_made_and_one_block_more_is_refused():
    assert load_terrain("random:1:2000x2000").heights_cm.shape == (2000, 2000)
    with pytest.raises(TerrainError, match="4000000 blocks"):
        load_terrain("random:1:2000x2001")
    with pytest.raises(TerrainError, match="more than the limit"):
        load_terrain("random:1:20000x20000")  # 9.5 GB once


def test_grid_sides_are_bounded_by_the_100_km_coordinate_limit():
    check_size(200_000, 20, "long strip")  # 100 km long, 10 m wide: allowed
    with pytest.raises(TerrainError, match="1 to 200000"):
        check_size(200_001, 1, "longer")
    with pytest.raises(TerrainError, match="1 to 200000"):
        check_size(1, 0, "empty")


def test_a_terrain_file_too_large_in_blocks_names_the_row(tmp_path):
    p = tmp_path / "wide.csv"
    p.write_text(",".join(["0"] * 200_001) + "\n")
    with pytest.raises(TerrainError, match=r"row 1: 1 x 200001 blocks"):
        load_terrain(str(p))


def test_heights_up_to_the_limit_are_read_and_beyond_it_refused(tmp_path):
    ok, bad = tmp_path / "ok.csv", tmp_path / "bad.csv"
    ok.write_text(ZERO_ROWS + "0,10000,+5\n".replace("\n", ",0,0,0,0,0,0,0\n"))
    assert load_terrain(str(ok)).heights_cm[14, :3].tolist() == [0, 10000, 5]
    bad.write_text("0,10001\n")
    with pytest.raises(TerrainError, match=r"column 2: height '10001' cm is beyond"):
        load_terrain(str(bad))


def test_counts_in_movement_lists_are_bounded():
    assert parse_movement_list("walk 1000000\n") == [Walk("<movements>", 1, 1_000_000)]
    assert parse_movement_list("baseline 0003\n")[0].paces == 3
    for text in ("walk 1000001\n", "baseline 99999999\n"):
        with pytest.raises(MovementListError, match="<= 1000000"):
            parse_movement_list(text)
    with pytest.raises(MovementListError, match=r"within \+-100000 m"):
        parse_movement_list("plan-to 100001\n")


def test_paces_option_is_bounded(tmp_path, capsys):
    _cli_refuses(capsys, ["baseline", "--terrain", "flat", "--paces", "1000001"],
                 tmp_path / "out", "--paces: must be from 1 to 1000000")


def test_the_documented_limits_are_the_code_s():
    doc = (Path(__file__).resolve().parent.parent / "docs" / "reliability.md").read_text()
    section = doc.split("## Input limits", 1)[1].split("\n## ", 1)[0]
    lim = input_limits
    for value in (lim.MAX_TERRAIN_FILE_BYTES, lim.MAX_TERRAIN_BLOCKS, lim.MAX_TERRAIN_SIDE,
                  lim.MAX_HEIGHT_CM, lim.MAX_LIST_BYTES, lim.MAX_PACES, lim.MAX_SEED_DIGITS,
                  int(lim.MAX_COORD_M)):
        assert str(value) in section or f"{value:,}" in section, value


# --- byte-order marks, Unicode digits, negative rows, a tripod left in the air ---------

def test_a_utf8_byte_order_mark_is_accepted_in_terrain_files_and_movement_lists(tmp_path):
    p = tmp_path / "bom.csv"
    p.write_bytes(b"\xef\xbb\xbf" + ZERO_ROWS.encode())
    assert load_terrain(str(p)).heights_cm.shape == (14, 10)
    assert parse_movement_list("\ufeffwalk 2\n") == [Walk("<movements>", 1, 2)]
    m = tmp_path / "bom.moves"
    m.write_bytes(b"\xef\xbb\xbfraise\nlower\n")
    assert read_text_file(m, "movement list", MovementListError) == "raise\nlower\n"


@pytest.mark.parametrize("text", ["walk \u0661\n", "baseline \uff12\n",
                                  "baseline 2 lift=\uff12\uff15\n", "plan-to \u0663\n"])
def test_only_ascii_digits_are_numbers_in_movement_lists(text):
    with pytest.raises(MovementListError, match=r"^<movements>:1: "):
        parse_movement_list(text)


def test_view_refuses_a_negative_row(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["baseline", "--terrain", "flat", "--paces", "1", "--out", str(run),
                 "--quiet"]) == 0
    capsys.readouterr()
    png = tmp_path / "v.png"
    assert main(["view", str(run / "trajectory.csv"), "--terrain", "flat", "--row", "-1",
                 "--out", str(png)]) == 2
    assert "--row: must be from 0 to 49999, got '-1'" in _one_error_line(capsys)
    assert not png.exists()


def test_a_list_ending_with_a_tripod_in_the_air_says_which_legs_are_raised():
    r = run_movement_list(parse_movement_list("raise\nprogress\n"), load_terrain("flat"))
    assert r.status == "completed"
    assert r.reason.endswith("legs 1, 3, 5 are still raised (the list ends before their "
                             "lower)")
    down = run_movement_list(parse_movement_list("raise\nlower\n"), load_terrain("flat"))
    assert "raised" not in down.reason
    assert np.all(down.trajectory.supp[-1])
