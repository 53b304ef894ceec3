"""Starts and goals anywhere within +-100 km (PTINTO.md sections 3 and 7): plans far from
the grid walk as near it, a start or goal beyond the limit or a line goal at or behind the
start is a PtintoError in the library and one error line in the CLI."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ptinto_opt.cli import main
from ptinto_opt.errors import GoalError, PtintoError, StartError
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.planners.optimiser import plan
from ptinto_opt.planners.optimiser.candidates import landing_reach
from ptinto_opt.planners.optimiser.params import PaceParams
from ptinto_opt.terrain.ground import BLOCK, Terrain, flat_top, line_goal, load_terrain
from ptinto_opt.verify.checker import check_trajectory

FLAT = load_terrain("flat")
REACH = landing_reach(PaceParams())  # [m]


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1 and lines[0].startswith("ptinto-opt: error: "), err
    return lines[0]


# --- flat tops far from the grid ---------------------------------------------------------

def test_flat_tops_near_the_origin_keep_their_1_km_sides():
    assert flat_top(FLAT, 2, 5, REACH) == (-1000.0, 1000.0, -1000.0, 1000.0, 0.0)
    assert flat_top(FLAT, 999, -1000, REACH) == (-1000.0, 1000.0, -1000.0, 1000.0, 0.0)


@pytest.mark.parametrize("k", [2000, 4002, -4002, 198_000, 199_999, -200_000, 1000, 999])
def test_a_flat_top_far_away_lies_around_its_block_at_least_500_m_each_side(k):
    x0, x1, y0, y1, top = flat_top(FLAT, k, k, REACH)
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


# --- starts and goals beyond the limit ---------------------------------------------------

@pytest.mark.parametrize("start", [(100_000.5, 2.5), (1e9, 2.5), (1e300, 2.5), (1.0, -2e5),
                                   (float("nan"), 2.5), (float("inf"), 0.0)])
def test_a_start_beyond_100_km_is_a_start_error_everywhere(start):
    for run in (lambda: plan(FLAT, start_xy=start, goal_x=6.0),
                lambda: walk_stepwise(FLAT, start_xy=start, goal_x=6.0),
                lambda: run_movement_list(parse_movement_list("walk 1\n"), FLAT, start)):
        with pytest.raises(StartError, match=r"beyond the coordinate limit.*100000 m"):
            run()


@pytest.mark.parametrize("goal", [1e5 + 1, 1e300, float("inf"), float("nan")])
def test_a_goal_beyond_100_km_is_a_goal_error(goal):
    with pytest.raises(GoalError, match="beyond the coordinate limit"):
        line_goal(FLAT, (1.0, 2.5), goal)


@pytest.mark.parametrize("argv,pattern", [
    (["--start-x-m", "1e9", "--start-y-m", "2.5"], r"start \(1e\+09 m, 2\.5 m\) is beyond"),
    (["--start-x-m", "99999", "--start-y-m", "2.5", "--goal-x-m", "100001"],
     r"goal x >= 100001 m is beyond"),
])
@pytest.mark.parametrize("command", ["plan", "baseline", "compare"])
def test_the_cli_refuses_starts_and_goals_beyond_the_limit(tmp_path, capsys, command, argv,
                                                           pattern):
    out = tmp_path / "out"
    assert main([command, "--terrain", "flat", *argv, "--out", str(out), "--quiet"]) == 2
    assert re.search(pattern, _one_error_line(capsys))
    assert not out.exists()


# --- a line goal lies ahead of the start -------------------------------------------------

@pytest.mark.parametrize("goal", [1.0, 0.5, -3.0])
def test_a_goal_at_or_behind_the_start_is_a_goal_error_in_both_planners(goal):
    for run in (plan, walk_stepwise):
        with pytest.raises(GoalError, match=r"not ahead of the start x = 1\.000 m"):
            run(FLAT, start_xy=(1.0, 2.5), goal_x=goal)
    assert issubclass(GoalError, PtintoError)


def test_a_terrain_too_short_for_a_default_goal_says_so():
    short = Terrain(np.zeros((1, 10), dtype=int), "one-row", (1.0, 2.5), -0.5)
    for run in (plan, walk_stepwise):
        with pytest.raises(GoalError, match=r"one-row: the default goal x >= -0\.500 m is "
                                            r"not ahead.*too short: 1 row of 50 cm"):
            run(short)
    assert line_goal(short, (1.0, 2.5), 3.0) == 3.0  # a goal given is walked to


def test_a_default_goal_behind_a_far_start_asks_for_a_goal():
    with pytest.raises(GoalError, match=r"flat: the default goal x >= 6\.000 m is not "
                                        r"ahead of the start x = 2000\.000 m; give a goal"):
        line_goal(FLAT, (2000.0, 2.5))


@pytest.mark.parametrize("command", ["plan", "baseline", "compare"])
def test_the_cli_refuses_a_goal_at_the_start_and_a_too_short_terrain(tmp_path, capsys,
                                                                      command):
    out = tmp_path / "out"
    assert main([command, "--terrain", "flat", "--goal-x-m", "1", "--out", str(out),
                 "--quiet"]) == 2
    assert "is not ahead of the start" in _one_error_line(capsys)
    one_row = tmp_path / "one-row.csv"
    one_row.write_text("0,0,0,0,0,0,0,0,0,0\n")
    assert main([command, "--terrain", str(one_row), "--out", str(out), "--quiet"]) == 2
    assert "too short: 1 row of 50 cm" in _one_error_line(capsys)
    assert not out.exists()
