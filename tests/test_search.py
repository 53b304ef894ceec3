"""The search over pace sequences: greedy where that works, back to any pace within the
window where it does not, duplicates merged, a budget in solves, verdicts that say where."""

import math
from dataclasses import replace

import numpy as np
import pytest

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.expansions import EXPANSIONS, Expansion
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import (
    Formulation,
    PaceParams,
    PlannerParams,
    Routing,
    Search,
    SolverParams,
)
from ptinto_opt.planners.optimiser.planner import plan
from ptinto_opt.planners.optimiser.search import state_key
from ptinto_opt.planners.optimiser.setting import STRAIGHT
from ptinto_opt.robot.geometry import TRIPODS
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.verify.checker import check_trajectory

MARGIN = PlannerParams().limits.stability_margin


def _certified(result, terrain):
    report = check_trajectory(result.trajectory, terrain)
    assert report.ok, report.problems
    assert report.min_margin_m >= MARGIN - 1e-9


@pytest.mark.parametrize("spec", ["flat", "paper"])
def test_where_every_first_plan_works_the_search_never_goes_back(spec, plans):
    result = plans(spec)
    assert result.status == "reached"
    assert result.extra["search_backtracks"] == 0
    assert result.extra["search_nodes"] == result.paces + 1  # the rest pose and each pace


class FailUnlessReplanned(PacePlanner):
    """Fails ``fail_pace`` on every path whose pace ``replan_pace`` is a first plan (one
    planned without excluded landings); ``calls``: the (pace, excluded?) of each call."""

    def __init__(self, terrain, params=None, *, fail_pace, replan_pace):
        super().__init__(terrain, params)
        self.fail_pace, self.replan_pace = fail_pace, replan_pace
        self.calls, self.tainted = [], set()

    def plan_pace(self, pace, start, start_row, solver, exclude=frozenset(), posture=1.0,
                  intent=STRAIGHT, look_lift=None):
        self.calls.append((pace, bool(exclude)))
        after_first = _end(start_row) in self.tainted
        if pace == self.fail_pace and after_first:
            raise NoSolutionFound("made to fail")
        out = super().plan_pace(pace, start, start_row, solver, exclude, posture, intent,
                                look_lift)
        if (pace == self.replan_pace and not exclude) or \
                self.replan_pace < pace < self.fail_pace and after_first:
            self.tainted.add(_end(out.traj))
        return out


def _end(traj):
    return tuple(np.round(traj.body_pos[-1], 9))


class FailAlongX(PacePlanner):
    """Fails every pace from pace 3 on that goes along +x."""

    def plan_pace(self, pace, start, start_row, solver, exclude=frozenset(), posture=1.0,
                  intent=STRAIGHT, look_lift=None):
        if pace >= 3 and intent.direction == (1.0, 0.0):
            raise NoSolutionFound("made to fail along +x")
        return super().plan_pace(pace, start, start_row, solver, exclude, posture, intent,
                                 look_lift)


def test_a_dead_end_is_left_by_going_back_several_paces():
    """Pace 6 fails after any path whose pace 3 is the first plan of pace 3: the search
    tries the alternatives of paces 5 and 4 in vain, then re-plans pace 3 with another
    landing and goes on to the goal, the plan certified."""
    terrain = load_terrain("paper")
    planner = FailUnlessReplanned(terrain, fail_pace=6, replan_pace=3)
    result = plan(terrain, pace_planner=planner)
    calls = planner.calls
    assert result.status == "reached", result.reason
    assert (3, True) in calls and result.extra["search_backtracks"] >= 1
    later = calls.index((3, True))
    assert (5, True) in calls[:later] and (4, True) in calls[:later]
    _certified(result, terrain)


@pytest.mark.slow
def test_the_search_does_not_go_back_beyond_its_window():
    """The same dead end with a window of 2 paces: pace 3 is final once pace 5 is
    planned, so the run ends blocked with the search's report."""
    terrain = load_terrain("paper")
    params = PlannerParams(search=Search(window_paces=2))
    planner = FailUnlessReplanned(terrain, params, fail_pace=6, replan_pace=3)
    result = plan(terrain, params=params, pace_planner=planner)
    assert result.status == "blocked"
    assert "every alternative within the window failed" in result.reason
    assert result.paces == 5
    _certified(result, terrain)


def test_the_same_terrain_and_options_give_the_same_plan(plans):
    terrain = load_terrain("step-down:20")
    a, b = plans("step-down:20"), plan(terrain)  # the first planned earlier in the session
    assert a.status == b.status == "reached" and a.paces == b.paces
    np.testing.assert_array_equal(a.trajectory.body_pos, b.trajectory.body_pos)
    np.testing.assert_array_equal(a.trajectory.angles, b.trajectory.angles)


@pytest.mark.slow
def test_a_run_that_gets_no_further_ends_blocked_within_its_budget_saying_where():
    terrain = load_terrain("step-up:60")
    params = PlannerParams(search=Search(budget=20, wide_budget=20),
                           routing=Routing(routes=False))  # straight at it
    result = plan(terrain, params=params)
    assert result.status == "blocked"
    # It widened once, then spent its second budget.
    assert result.extra["search_widened"] and "after widening" in result.reason
    # One attempt (its landing candidates, retries and Ipopt's second opinions) may
    # overrun it.
    assert 20 < result.extra["search_solves_since_best"] <= 20 + 250
    x = result.trajectory.body_pos[:, 0].max()
    assert f"furthest body x = {x:.3f} m" in result.reason
    assert "row 6" in result.reason and "60 cm" in result.reason
    assert "solves" in result.reason
    _certified(result, terrain)


def test_pace_states_in_the_same_cells_with_the_same_next_swing_set_are_one_state():
    grid = Search().merge_grid
    feet = np.arange(18, dtype=float).reshape(6, 3) / 10
    a = Knot(np.array([1.0, 2.0, 1.14]), 0.0, 0.0, feet)
    b = Knot(np.array([1.0 + grid / 5, 2.0, 1.14]), 0.0, 0.0, feet + grid / 5)
    c = Knot(np.array([1.0 + grid, 2.0, 1.14]), 0.0, 0.0, feet)
    first, other = TRIPODS
    assert state_key(a, first, grid) == state_key(b, first, grid)
    assert state_key(a, first, grid) != state_key(a, other, grid)  # the other tripod next
    assert state_key(a, first, grid) != state_key(a, (2,), grid)  # one leg swings next
    assert state_key(a, first, grid) != state_key(c, first, grid)
    assert state_key(a, first, grid / 10) != state_key(b, first, grid / 10)


def test_a_twenty_centimetre_step_down_is_descended_without_a_posture_dead_end(plans):
    """The issue's case: after the descent the body sank to 1.03 m with knees near 90 deg
    and no pace could follow; the posture weight of rough ground now holds while the
    feet stand at different heights."""
    terrain = load_terrain("step-down:20")
    result = plans("step-down:20")
    assert result.status == "reached", result.reason
    _certified(result, terrain)
    end = result.trajectory.body_pos[-1]
    assert end[2] - terrain.height_at(end[:1], end[1:2])[0] > 1.05


def test_a_wall_the_bound_proves_uncrossable_ends_impassable_at_once_with_its_proof(
        tmp_path):
    import json

    from ptinto_opt.cli.main import main

    terrain = load_terrain("step-up:300")
    # Straight at it: with routes the way round the grid's end is open.
    result = plan(terrain, params=PlannerParams(routing=Routing(routes=False)))
    assert result.status == "impassable" and result.paces == 0
    assert "rows 6-19" in result.reason and "251.6 cm" in result.reason
    assert result.extra["impassable_rows"] == [6, 19]
    assert result.extra["impassable_bound_m"] < result.extra["impassable_needed_m"]
    _certified(result, terrain)  # the rest pose, nothing else
    assert main(["plan", "--terrain", "step-up:300", "--out", str(tmp_path / "o"),
                 "--quiet", "--no-routes"]) == 0
    record = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert record["status"] == "impassable" and record["reason"] == result.reason


@pytest.mark.slow
def test_a_sixty_cm_wall_is_not_called_impassable_the_bound_does_not_prove_it():
    """docs/passability.md: a checked state stands a foot on top of it, so no bound of
    the kind proves it; the search reports how far it got instead."""
    terrain = load_terrain("bump:60")  # straight at it (routes would walk round the grid)
    result = plan(terrain, params=PlannerParams(search=Search(budget=30, wide_budget=30),
                                                routing=Routing(routes=False)))
    assert result.status == "blocked" and "furthest body x" in result.reason


@pytest.mark.slow
def test_a_wall_clock_cap_ends_the_search_and_says_so():
    terrain = load_terrain("bump:60")
    result = plan(terrain, params=PlannerParams(search=Search(time_limit_s=0.0),
                                                routing=Routing(routes=False)))
    assert result.status == "blocked" and "the wall-clock cap of 0 s ran out" in result.reason


@pytest.mark.slow
def test_the_look_ahead_lift_climbs_the_thirty_cm_step_greedily():
    """docs/optimiser.md, "Foresight": the pace before the step ends where the next can
    lift its feet over it, so the 30 cm step-up is climbed without going back, even with
    the posture variants and the solid repairs left out; with the look-ahead lift capped
    below the step, the same search ends blocked before it."""
    terrain = load_terrain("step-up:30")
    bare = PlannerParams(
        formulation=Formulation(obstacle_slots=0), solver=SolverParams(second_opinions=0),
        search=Search(expansions=tuple(e for e in EXPANSIONS if e.name != "posture"),
                      wide_expansions=(), budget=40))
    result = plan(terrain, params=bare)
    assert result.status == "reached", result.reason
    assert result.extra["search_backtracks"] == 0 and result.extra["solid_successes"] == 0
    _certified(result, terrain)
    short = plan(terrain, params=replace(bare, pace=PaceParams(max_look_lift=0.25),
                                         search=replace(bare.search, budget=10)))
    assert short.status == "blocked" and short.trajectory.body_pos[:, 0].max() < 3.0


def test_veered_turns_the_direction_and_leaves_no_direction_alone():
    from ptinto_opt.planners.optimiser.search import veered
    from ptinto_opt.planners.optimiser.setting import Intent

    d = veered(Intent((1.0, 0.0)), math.pi / 2).direction
    assert d == pytest.approx((0.0, 1.0), abs=1e-12)
    still = Intent((0.0, 0.0), 1.0)
    assert veered(still, 0.5) is still


def test_the_search_veers_where_no_pace_along_the_course_can_be_planned():
    """Paces along +x are made to fail from pace 3 on: with veer angles the search goes on
    in another direction (the body keeping its heading); without, it ends blocked."""
    flat = load_terrain("flat")
    search = Search(expansions=EXPANSIONS + (Expansion("veer", veer=0.5),), budget=60)
    params = PlannerParams(search=search, routing=Routing(routes=False))
    veering = plan(flat, max_paces=4, params=params, pace_planner=FailAlongX(flat, params))
    assert veering.paces == 4, veering.reason
    pace = veering.trajectory.pace
    body = veering.trajectory.body_pos
    moved = body[pace == 4][-1] - body[pace == 3][0]
    assert moved[1] > 0.05  # along +x turned by +0.5 rad: to the left
    assert check_trajectory(veering.trajectory, flat).ok
    narrow = PlannerParams(search=Search(wide_expansions=()), routing=Routing(routes=False))
    straight = plan(flat, max_paces=4, params=narrow, pace_planner=FailAlongX(flat, narrow))
    assert straight.status == "blocked" and not straight.extra["search_widened"]


def test_widening_leaves_a_run_that_reaches_without_it_unchanged(plans):
    # It only begins where the search would end blocked.
    terrain = load_terrain("step-down:20")
    narrow = Search(wide_expansions=())
    a, b = plans("step-down:20"), plan(terrain, params=PlannerParams(search=narrow))
    assert a.status == b.status == "reached" and not a.extra["search_widened"]
    np.testing.assert_array_equal(a.trajectory.body_pos, b.trajectory.body_pos)


def test_a_widened_run_may_turn_away_from_its_course_where_the_course_is_blocked():
    # Paces along +x fail from pace 3: only the widened search's other directions go on.
    flat = load_terrain("flat")
    params = PlannerParams(routing=Routing(routes=False))
    result = plan(flat, max_paces=4, params=params, pace_planner=FailAlongX(flat, params))
    assert result.paces == 4 and result.extra["search_widened"], result.reason
    assert check_trajectory(result.trajectory, flat).ok


def test_solves_stopped_short_of_optimal_on_feasible_iterates_still_plan_certified_paces():
    """No feasible candidate dropped: with the interior-point method cut at 3 iterations
    and no Ipopt, every candidate stalls; its feasible iterates, certified, are the paces
    (the reserve expansion); without that expansion the same search plans none."""
    terrain = load_terrain("flat")
    cut = SolverParams(sequence=("ipm",), ipm_max_iter=3, second_opinions=0)
    result = plan(terrain, params=PlannerParams(solver=cut), max_paces=2)
    assert result.status == "paces_exhausted" and result.paces == 2, result.reason
    assert result.extra["stalled_kept"] >= 2
    _certified(result, terrain)
    without = Search(expansions=tuple(e for e in EXPANSIONS if e.name != "reserve"),
                     wide_expansions=())
    bare = plan(terrain, params=PlannerParams(solver=cut, search=without), max_paces=2)
    assert bare.status == "blocked" and bare.paces == 0
