"""Starts and goals anywhere within +-100 km (PTINTO.md section 3): plans far from the
grid walk as near it."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.baseline import walk_stepwise
from ptinto_opt.checker import check_trajectory
from ptinto_opt.cli import main
from ptinto_opt.ground import BLOCK, Terrain, flat_top, load_terrain
from ptinto_opt.optimiser import plan

FLAT = load_terrain("flat")


# --- flat tops far from the grid ---------------------------------------------------------

def test_flat_tops_near_the_origin_keep_their_1_km_sides():
    assert flat_top(FLAT, 2, 5) == (-1000.0, 1000.0, -1000.0, 1000.0, 0.0)
    assert flat_top(FLAT, 999, -1000) == (-1000.0, 1000.0, -1000.0, 1000.0, 0.0)


@pytest.mark.parametrize("k", [2000, 4002, -4002, 198_000, 199_999, -200_000, 1000, 999])
def test_a_flat_top_far_away_lies_around_its_block_at_least_500_m_each_side(k):
    x0, x1, y0, y1, top = flat_top(FLAT, k, k)
    lo, hi = k * BLOCK, (k + 1) * BLOCK
    assert top == 0.0
    assert x0 <= lo - 499.5 and x1 >= hi + 499.5 and (x0, x1) == (y0, y1)
    assert x1 - x0 == 2000.0  # one size everywhere: the solver's slacks are alike


# --- plans far away ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def near():
    """A plan on the plane beside the grid (its flat tops are those of the origin)."""
    return plan(FLAT, start_xy=(-50.0, 2.5), goal_x=-45.0)


@pytest.mark.parametrize("x", [998.0, 2000.0, 99_000.0, -99_990.0])
def test_a_plan_far_from_the_origin_reaches_its_goal_as_one_near_it(near, x):
    r = plan(FLAT, start_xy=(x, 2.5), goal_x=x + 5.0)
    assert r.status == "reached", r.reason
    assert check_trajectory(r.trajectory, FLAT).ok
    assert (r.paces, len(r.trajectory)) == (near.paces, len(near.trajectory))
    shift = np.array([x + 50.0, 0.0, 0.0])
    np.testing.assert_allclose(r.trajectory.body_pos, near.trajectory.body_pos + shift,
                               rtol=0, atol=1e-4)


def test_a_baseline_walk_at_99_km_is_the_walk_at_the_start_shifted():
    ref = walk_stepwise(FLAT, start_xy=(1.0, 2.5), goal_x=2.0, lift=0.25)
    r = walk_stepwise(FLAT, start_xy=(99_000.0, 2.5), goal_x=99_001.0, lift=0.25)
    assert r.status == "reached" and check_trajectory(r.trajectory, FLAT).ok
    np.testing.assert_allclose(r.trajectory.body_pos, ref.trajectory.body_pos
                               + [98_999.0, 0.0, 0.0], rtol=0, atol=1e-9)


def test_a_terrain_wider_than_2_km_is_walked_from_its_default_start():
    wide = Terrain(np.zeros((8, 6000), dtype=int), "wide", (1.0, 1500.0), 3.0)
    r = plan(wide, max_paces=2)
    assert r.status != "blocked", r.reason
    assert r.trajectory.body_pos[-1, 0] > 1.3


def test_the_cli_plans_at_99_km_and_check_accepts_it(tmp_path, capsys):
    out = tmp_path / "far"
    assert main(["plan", "--terrain", "flat", "--start-x-m", "99000", "--start-y-m", "2.5",
                 "--goal-x-m", "99005", "--out", str(out), "--quiet"]) == 0
    assert "reached" in capsys.readouterr().out
    assert main(["check", str(out / "trajectory.csv"), "--terrain", "flat"]) == 0
