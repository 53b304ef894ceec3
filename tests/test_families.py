"""The generated terrains: the four obstacle families and random terrains with an AMP."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import TerrainError
from ptinto_opt.terrain.ground import check_start, load_terrain

FAMILY_SPECS = ["step-up", "step-down", "bump", "trench"]


def _column(h: int, *, before: int, at: int, after: int) -> list[int]:
    """A family's rows (the same in every column): rows 0-5, row 6, rows 7-19."""
    return [before * h] * 6 + [at * h] + [after * h] * 13


@pytest.mark.parametrize("family,levels", [("step-up", (0, 1, 1)), ("step-down", (1, 0, 0)),
                                           ("bump", (0, 1, 0)), ("trench", (1, 0, 1))])
@pytest.mark.parametrize("h", [5, 20, 50])
def test_family_grid_start_and_goal(family, levels, h):
    t = load_terrain(f"{family}:{h}")
    before, at, after = levels
    assert t.name == f"{family}:{h}"
    assert t.heights_cm.shape == (20, 10)
    expected = np.array(_column(h, before=before, at=at, after=after))
    np.testing.assert_array_equal(t.heights_cm, np.repeat(expected[:, None], 10, axis=1))
    assert (t.start_xy, t.goal_x) == ((1.0, 2.5), 7.0)
    # The start rule: all six rest footprints on the start level (H on a plateau).
    assert check_start(t, t.start_xy) == pytest.approx(before * h / 100, abs=1e-12)


@pytest.mark.parametrize("spec", ["step-up:", "step-up:x", "bump:-5", "trench:1.5",
                                  "step-down:10001", "bump:" + "9" * 5000, "step-up:١٠"])
def test_malformed_family_spec_is_a_terrain_error(spec):
    with pytest.raises(TerrainError, match=re.escape(spec[:20])):
        load_terrain(spec)


def test_a_bad_family_spec_is_one_line_and_exit_2(tmp_path, capsys):
    code = main(["baseline", "--terrain", "step-up:tall", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "'step-up:tall'" in err[0], err


def test_random_amp_draws_up_to_amp_in_5_cm_steps_with_a_flat_start():
    t = load_terrain("random:3:20x10:40")
    assert t.name == "random:3:20x10:40"
    assert (t.heights_cm[:4] == 0).all() and (t.heights_cm % 5 == 0).all()
    assert t.heights_cm.max() == 40 and set(np.unique(t.heights_cm)) <= set(range(0, 45, 5))
    assert check_start(t, t.start_xy) == 0.0


@pytest.mark.parametrize("seed", [1, 7, 20])
def test_random_amp_20_draws_what_random_seed_draws(seed):
    np.testing.assert_array_equal(load_terrain(f"random:{seed}:14x10:20").heights_cm,
                                  load_terrain(f"random:{seed}").heights_cm)
    assert load_terrain(f"random:{seed}").name == f"random:{seed}"  # names kept


def test_random_terrains_draw_what_they_always_did():
    # random:7's first rows past the start area, as drawn before AMP existed.
    assert load_terrain("random:7").heights_cm[4:6, :4].tolist() == [[10, 5, 20, 0],
                                                                      [0, 10, 20, 10]]


@pytest.mark.parametrize("spec", ["random:1:14x10:7", "random:1:14x10:x",
                                  "random:1:14x10:20:5", "random:1:14x10:10005"])
def test_malformed_random_amp_is_a_terrain_error(spec):
    with pytest.raises(TerrainError, match=re.escape(spec)):
        load_terrain(spec)


def test_a_family_spec_makes_its_feature_at_the_feature_row_and_other_names_are_none():
    from ptinto_opt.terrain.families import FAMILY_SHAPE, FEATURE_ROW, parse_family

    grid = parse_family("step-up:35")
    assert grid.name == "step-up:35" and grid.heights_cm.shape == FAMILY_SHAPE
    assert not grid.heights_cm[:FEATURE_ROW].any()
    assert (grid.heights_cm[FEATURE_ROW:] == 35).all()
    bump = parse_family("bump:10").heights_cm
    assert (bump[FEATURE_ROW] == 10).all() and not np.delete(bump, FEATURE_ROW, axis=0).any()
    assert parse_family("paper") is None and parse_family("nosuch:10") is None
    with pytest.raises(TerrainError, match="non-negative integer"):
        parse_family("trench:-5")


def test_random_heights_come_in_steps_within_the_amplitude_with_a_flat_start():
    from ptinto_opt.terrain.families import AMP_STEP_CM, parse_random, random_heights

    spec = parse_random("random:3:30x12:15")
    assert (spec.seed, spec.rows, spec.cols, spec.amp_cm) == (3, 30, 12, 15)
    assert parse_random("random:3").amp_cm is None
    h = random_heights(spec.seed, spec.rows, spec.cols, spec.amp_cm, start_rows=5)
    assert h.shape == (30, 12) and not h[:5].any()
    assert (h % AMP_STEP_CM == 0).all() and h.min() >= 0 and h.max() <= 15
    assert set(np.unique(h[5:])) == {0, 5, 10, 15}  # every step drawn somewhere
    np.testing.assert_array_equal(h, random_heights(3, 30, 12, 15, start_rows=5))
