"""The pace planner: reaches the goal, exports only certified plans, ends blocked honestly."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ptinto_opt.errors import NoSolutionFound, StartError
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import Limits, PaceParams, PlannerParams, Routing, Search
from ptinto_opt.planners.optimiser.planner import DEFAULT_PARAMS, plan
from ptinto_opt.planners.optimiser.setting import STRAIGHT
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import Terrain, load_terrain, random_terrain
from ptinto_opt.verify.checker import check_trajectory

MARGIN = PlannerParams().limits.stability_margin


def _certified(result, terrain):
    report = check_trajectory(result.trajectory, terrain)
    assert report.ok, report.problems
    assert report.min_margin_m >= MARGIN - 1e-9
    return report


def test_flat_is_reached_with_long_strides(plans):
    terrain = load_terrain("flat")
    result = plans("flat")
    assert result.status == "reached"
    assert result.trajectory.body_pos[-1, 0] >= terrain.goal_x
    _certified(result, terrain)
    steady = result.pace_advances()[1:-1]
    assert steady.min() > 0.8  # the paper's method creeps a few cm per pace


def test_flat_is_reached_in_fewer_paces_than_by_the_baseline_with_lift(plans):
    # Both reach the goal on flat ground (the optimiser in 7 paces, the lift-25 baseline
    # in 18), so the pace counts compare.
    from ptinto_opt.planners.baseline import walk_stepwise

    terrain = load_terrain("flat")
    result = plans("flat")
    base = walk_stepwise(terrain, lift=0.25)
    assert result.status == "reached", result.reason
    assert base.status == "reached", base.reason
    assert result.paces < base.paces
    _certified(result, terrain)


def test_paper_is_reached_where_the_baseline_with_lift_is_blocked(plans):
    from ptinto_opt.planners.baseline import walk_stepwise

    terrain = load_terrain("paper")
    result = plans("paper")
    assert result.status == "reached", result.reason
    _certified(result, terrain)
    base = walk_stepwise(terrain, lift=0.25)
    assert base.status == "blocked", base.reason
    assert result.distance_m > base.distance_m


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000))
def test_every_plan_on_random_terrain_passes_the_checker(seed):
    terrain = random_terrain(seed)
    result = plan(terrain, max_paces=3)
    # Three paces do not reach a goal 5 m ahead: they are done, or the search is blocked.
    assert result.trajectory.body_pos[-1, 0] < terrain.goal_x
    assert (result.status == "paces_exhausted") == (result.paces == 3), result.reason
    assert result.status == "paces_exhausted" or result.status == "blocked"
    _certified(result, terrain)


@pytest.mark.slow
def test_a_wall_too_high_to_climb_ends_blocked_not_in_an_exception():
    h = np.zeros((14, 10), dtype=int)
    h[5, :] = 60
    terrain = Terrain(h, "wall", (1.0, 2.5), 6.0)
    # Straight at it (with routes the planner walks round the grid's end instead).
    # Short budgets: the same verdict, a minute sooner.
    search = Search(budget=20, wide_budget=10)
    result = plan(terrain, max_paces=12,
                  params=PlannerParams(search=search, routing=Routing(routes=False)))
    assert result.status == "blocked"
    assert "pace" in result.reason and "body x" in result.reason
    assert result.trajectory.body_pos[:, 0].max() < 2.5  # never beyond the wall's face
    # Its legs stay out of the wall too (invariant 8, certified pace by pace).
    _certified(result, terrain)


def test_a_start_that_is_not_flat_is_rejected():
    h = np.zeros((14, 10), dtype=int)
    h[0, 6] = 10  # under the rest footprint of leg 3 (x 0.16 m, y 3.31 m)
    with pytest.raises(StartError):
        plan(Terrain(h, "bumpy", (1.0, 2.5), 6.0))


class FailPaceThreeUntilPaceTwoIsReplanned(PacePlanner):
    """Pace 3 fails until pace 2 has been planned with a landing excluded; ``calls``: the
    (pace, excluded?, Ipopt?) of each call, ``redone``: the re-planned paces 2."""

    def __init__(self, terrain, params=None):
        super().__init__(terrain, params)
        self.calls, self.redone = [], []

    def plan_pace(self, pace, start, start_row, solver, exclude=frozenset(), posture=1.0,
                  intent=STRAIGHT, look_lift=None):
        self.calls.append((pace, bool(exclude), solver.name == "ipopt"))
        if pace == 3 and not self.redone:
            raise NoSolutionFound("made to fail")
        out = super().plan_pace(pace, start, start_row, solver, exclude, posture, intent,
                                look_lift)
        if pace == 2 and exclude:
            self.redone.append(out)
        return out


def test_a_dead_end_is_left_by_replanning_the_previous_pace_with_another_landing():
    """On `paper`, pace 3 is made to fail until pace 2 has been re-planned without the
    landing it first took: the run goes back one pace, keeps the re-planned pace 2 (its
    states replace the first ones) and goes on to the goal."""
    terrain = load_terrain("paper")
    planner = FailPaceThreeUntilPaceTwoIsReplanned(terrain)
    result = plan(terrain, pace_planner=planner)
    calls, redone = planner.calls, planner.redone
    assert result.status == "reached"
    assert redone and calls.index((2, True, False)) > calls.index((3, False, False))
    # No Ipopt-alone re-plan was needed: the way on came from going back.
    assert not any(ipopt for _, _, ipopt in calls)
    rows = result.trajectory.pace == 2
    np.testing.assert_allclose(result.trajectory.body_pos[rows],
                               redone[0].traj.body_pos)
    _certified(result, terrain)


class StallPaceTwo(PacePlanner):
    """Pace 2 planned by the fast solver pretends to have stalled (no advance); ``seen``:
    the (pace, Ipopt?) of each pace planned."""

    def __init__(self, terrain, params=None):
        super().__init__(terrain, params)
        self.seen = []

    def plan_pace(self, pace, start, start_row, solver, exclude=frozenset(), posture=1.0,
                  intent=STRAIGHT, look_lift=None):
        out = super().plan_pace(pace, start, start_row, solver, exclude, posture, intent,
                                look_lift)
        self.seen.append((pace, solver.name == "ipopt"))
        if pace == 2 and solver.name != "ipopt":
            return replace(out, advance=0.0)
        return out


def test_a_pace_that_barely_advances_is_planned_again_with_ipopt_alone():
    terrain = load_terrain("flat")
    planner = StallPaceTwo(terrain)
    result = plan(terrain, max_paces=3, pace_planner=planner)
    assert (2, True) in planner.seen and (3, False) in planner.seen
    _certified(result, terrain)


def test_prepare_loads_compiled_evaluations_for_every_pace_problem(monkeypatch):
    from ptinto_opt.planners.optimiser.formulation import pace_problems
    from ptinto_opt.planners.optimiser.planner import prepare
    from ptinto_opt.planners.optimiser.solvers import evals as evals_module
    from ptinto_opt.planners.optimiser.solvers.ipopt_evals import IpoptEvals

    assert prepare() is (evals_module.compiler() is not None)
    problems = pace_problems(DEFAULT_PARAMS.formulation)
    assert problems  # the loop below checks something
    for pp in problems.values():
        assert pp.problem.evals is not None and pp.problem.evals.wait() is prepare()
        # Ipopt's too: after prepare() no Ipopt solve runs interpreted for want of waiting.
        ipopt = pp.problem.ipopt_evals
        assert ipopt is not None and not ipopt.compiling and ipopt.wait() is prepare()
    # The caller hears about a compilation still running (as the CLI then says).
    for kind in (evals_module.DenseEvals, IpoptEvals):
        with monkeypatch.context() as patch:
            patch.setattr(kind, "compiling", property(lambda self: True))
            notes = []
            prepare(on_compile=lambda notes=notes: notes.append(1))
            assert notes == [1]


def test_steady_paces_on_flat_ground_start_from_the_previous_pace_moved(plans):
    t = load_terrain("flat")
    warm = plans("flat")
    cold = plan(t, params=PlannerParams(pace=PaceParams(warm_across_tol=-1.0)))
    # From pace 3 on every pace starts warm: from its own tripod's last pace or the
    # other tripod's, mirrored; and each such start succeeds (a failure would not count).
    assert warm.extra["warm_across"] == warm.paces - 2 and cold.extra["warm_across"] == 0
    # The same problems solved from another start: the same plan, to the solver's tolerance.
    assert warm.status == cold.status == "reached" and warm.paces == cold.paces
    np.testing.assert_allclose(warm.trajectory.body_pos[-1], cold.trajectory.body_pos[-1],
                               atol=2e-3)


def test_the_fast_solver_plans_paces_whose_stability_margin_is_active():
    # Its Hessian leaves out the margins' curvature: with a 14 cm margin, which the paces
    # then touch, every pace must still be one fast solve, none handed to Ipopt.
    t = load_terrain("flat")
    params = PlannerParams(limits=Limits(stability_margin=0.14))
    r = plan(t, params=params, max_paces=4)
    report = check_trajectory(r.trajectory, t)
    assert r.paces == 4 and r.extra["solves"] == 4 and r.extra["ipopt_solves"] == 0
    assert report.ok and 0.14 <= report.min_margin_m < 0.15
    assert r.trajectory.body_pos[-1, 0] - r.trajectory.body_pos[0, 0] > 1.5


@pytest.mark.parametrize("window", [2, 10])
def test_a_run_with_a_sink_streams_the_same_rows_in_order_keeping_only_its_window(window,
                                                                                  plans):
    terrain = load_terrain("paper")
    whole = plans("paper")
    parts, arrived, done = [], [], [0]
    params = PlannerParams(search=Search(window_paces=window))

    def sink(part):
        parts.append(part)
        arrived.append(done[0])

    def progress(pace):
        done[0] = pace

    streamed = plan(terrain, params=params, sink=sink, progress=progress)
    rows = Trajectory.concatenate(parts)
    assert streamed.status == whole.status and streamed.paces == whole.paces
    assert len(rows) == len(whole.trajectory) and len(streamed.trajectory) == 1
    np.testing.assert_array_equal(rows.body_pos, whole.trajectory.body_pos)
    np.testing.assert_array_equal(rows.angles, whole.trajectory.angles)
    np.testing.assert_array_equal(rows.pace, whole.trajectory.pace)
    # Rows reach the sink once they are final: the rest pose's before the first pace,
    # those of pace k once pace k + window is planned, the last `window` paces' at the end.
    n = whole.paces
    assert arrived == [0] + [min(k + window, n) for k in range(1, n + 1)]
