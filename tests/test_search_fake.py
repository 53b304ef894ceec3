"""The search driven by a fake pace planner (no NLP): its expansion order, the swing sets
it chooses, duplicate merging, window commitment, budget and anytime result, in
milliseconds."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.attempt import PLAIN, PaceFailure, PacePlan, PaceRequest
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.expansions import EXPANSIONS, GAITED_EXPANSIONS, Expansion
from ptinto_opt.planners.optimiser.params import PACE_REACH, PlannerParams, Search
from ptinto_opt.planners.optimiser.search import Node, PaceSearch, state_key
from ptinto_opt.robot.geometry import TRIPODS
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.terrain.ground import load_terrain

FLAT = load_terrain("flat")
FEET = np.array([[1.4, 0.6, 0.0], [0.5, 1.3, 0.0], [-0.4, 0.6, 0.0],
                 [-0.4, -0.6, 0.0], [0.5, -1.3, 0.0], [1.4, -0.6, 0.0]]) + [1.0, 2.5, 0.0]


def _row(pace: int, body: np.ndarray, feet: np.ndarray) -> Trajectory:
    return Trajectory.from_states([State(pace, "height", body, np.eye(3),
                                         np.zeros((6, 3)), feet, np.ones(6, dtype=bool))])


def _root() -> Node:
    body = np.array([1.0, 2.5, 1.14])
    return Node(0, Knot(body, 0.0, 0.0, FEET.copy()), _row(1, body, FEET))


class FakePlanner:
    """Plans a pace as ``rule(pace, start x, request)`` says: the body's advance along x
    [m] (or its move (dx, dy) [m]), or None for a failure; each call costs ``cost``
    solves (an Ipopt-alone request counts ``SolverParams.ipopt_solve_cost``). ``calls``:
    (pace, start x, request) of each."""

    def __init__(self, rule, search: Search | None = None, cost: int = 1):
        self.rule, self.cost = rule, cost
        # The gaited list: the fake swings any set.
        self.params = PlannerParams(search=search or Search(expansions=GAITED_EXPANSIONS))
        self.has_fallback = True
        self.any_swing = True
        self.solves = 0
        self.calls: list[tuple[int, float, PaceRequest]] = []

    @property
    def spent(self) -> int:
        return self.solves

    def plan_request(self, pace, start, start_row, request=PLAIN):
        x = float(start.body[0])
        self.calls.append((pace, round(x, 6), request))
        self.solves += self.cost * (self.params.solver.ipopt_solve_cost
                                    if request.fallback else 1)
        advance = self.rule(pace, x, request)
        if advance is None:
            raise NoSolutionFound("the fake's rule says no")
        dx, dy = advance if isinstance(advance, tuple) else (advance, 0.0)
        d = np.array([dx, dy, 0.0])
        advance = dx
        end = replace(start, body=start.body + d, feet=start.feet + d)
        landing = (pace, round(x, 6), request.posture, request.intent.direction)
        return PacePlan(_row(pace, end.body, end.feet), end, advance, landing)



def _named(name: str) -> Expansion:
    return next(e for e in EXPANSIONS if e.name == name)


def _search(planner: FakePlanner, goal_x: float = 100.0, max_paces: int = 40, **kw):
    return PaceSearch(planner, FLAT, _root(), goal_x, max_paces, **kw)


def _kind(request: PaceRequest) -> str:
    if request.swing is not None:
        return "legs " + "".join(str(j + 1) for j in request.swing)
    if request.fallback:
        return "ipopt"
    if request.look_lift is not None:
        return "mild-look"
    if request.exclude:
        return "other"
    if request.posture != 1.0:
        return f"posture {request.posture:g}"
    if request.intent.direction != (1.0, 0.0):
        return "veer"
    return "first"


def test_where_every_first_plan_works_the_search_is_greedy():
    planner = FakePlanner(lambda pace, x, r: 0.5)
    end = _search(planner, goal_x=5.0).run()
    assert end.status == "reached" and end.node.depth == 8  # 1 m + 8 x 0.5 m >= 5 m
    assert [_kind(c[2]) for c in planner.calls] == ["first"] * 8
    assert end.counters["search_backtracks"] == 0


def test_a_state_tries_its_expansions_in_their_declared_order():
    """Every pace after the first fails: the root's one pace is the only node, and its
    expansions come in the list's order, those that do not apply skipped (no Ipopt after
    a first attempt that planned, no other landings where none was taken)."""
    planner = FakePlanner(lambda pace, x, r: 0.5 if pace == 1 and _kind(r) == "first"
                          else None)
    end = _search(planner).run()
    assert end.status == "blocked" and end.node.depth == 1
    kinds = [(p, _kind(r)) for p, _, r in planner.calls]
    widened = next(k for k, (_, kind) in enumerate(kinds) if kind == "posture 10")
    from_root = [kind for p, kind in kinds[:widened] if p == 1]
    from_child = [kind for p, kind in kinds[:widened] if p == 2]
    # The root's first worked: no Ipopt; a milder look-ahead; other landings, as one was
    # taken; postures; the ripple's pairs and the wave's legs, front legs first.
    assert from_root == ["first", "mild-look", "other", "other", "posture 4", "posture 0.2",
                         "legs 14", "legs 36", "legs 25",
                         "legs 1", "legs 6", "legs 2", "legs 5", "legs 3", "legs 4"]
    # The child's first failed: Ipopt alone next; nothing taken, so no other landings;
    # the wave swings only the legs that stood in the pace before ({2, 4, 6}).
    assert from_child == ["first", "ipopt", "mild-look", "posture 4", "posture 0.2",
                          "legs 14", "legs 36", "legs 25", "legs 6", "legs 2", "legs 4"]
    # Widened: the wide expansions of both live states, in their order.
    wide = [kind for _, kind in kinds[widened:]]
    assert wide.count("posture 10") == 2 and wide.count("veer") == 4
    assert len(wide) == 8


def test_the_priority_is_paces_plus_weighted_paces_left_plus_weighted_extra_solves():
    planner = FakePlanner(lambda pace, x, r: 0.5)
    search = _search(planner)
    node = Node(3, replace(_root().end, body=np.array([2.2, 2.5, 1.14])), _root().rows)
    node.score = 2.2
    ipopt = _named("ipopt")
    p = Search()
    f = search.priority(node, ipopt)
    assert f == pytest.approx(3 - p.weight / PACE_REACH * 2.2
                              + p.solve_weight * ipopt.extra_solves)
    # A pace of the path is worth weight / PACE_REACH paces per metre: 10 cm at 9.4.
    further = Node(4, node.end, node.rows, score=2.3)
    assert search.priority(further, _named("first")) == pytest.approx(
        search.priority(node, _named("first")))


def test_a_dead_end_sends_the_search_back_to_the_best_alternative():
    """From x = 2 m on, only a pace with the posture factor 4 gets anywhere: the search
    comes back to the state at 2 m after the cheaper tries fail, and goes on."""
    def rule(pace, x, r):
        if x < 2.0 - 1e-9:
            return 0.5
        return 0.5 if r.posture == 4.0 else None

    planner = FakePlanner(rule)
    end = _search(planner, goal_x=4.0).run()
    assert end.status == "reached"
    assert any(r.posture == 4.0 for _, _, r in planner.calls)


def test_a_state_already_planned_from_is_merged_not_planned_again():
    """Other landings land where the first did: the same state, counted a duplicate."""
    planner = FakePlanner(lambda pace, x, r: 0.5 if pace == 1 and r.swing is None
                          else None, Search(expansions=GAITED_EXPANSIONS, wide_expansions=()))
    end = _search(planner).run()
    assert end.counters["search_duplicates"] >= 2  # the other landings and the postures
    assert end.counters["search_nodes"] == 2  # the root and its one pace


def test_paces_more_than_the_window_behind_are_final_and_never_revisited():
    finals: list[int] = []
    # Every pace works up to x = 4 m; beyond, nothing does: the search goes back only
    # within the window of 2 paces, and what it committed stays committed.
    planner = FakePlanner(lambda pace, x, r: 0.5 if x < 4.0 - 1e-9 else None,
                          Search(expansions=GAITED_EXPANSIONS, window_paces=2, wide_expansions=()))
    search = _search(planner, on_final=lambda n: finals.append(n.depth))
    end = search.run()
    assert end.status == "blocked" and end.node.depth == 6
    assert finals == [1, 2, 3, 4]  # handed on in order, 2 paces behind the tip
    revisited = {p for p, _, r in planner.calls if _kind(r) != "first"}
    assert min(revisited) >= 5  # the alternatives of paces 5 and 6 only
    assert search.window_root.depth == 4


def test_a_search_that_gets_no_further_ends_within_its_budget_with_the_best_state():
    """Anytime: past x = 3 m paces only step sideways (never 10 cm further): the budget
    ends it, blocked, and the plan is the path to the state furthest ahead."""
    planner = FakePlanner(lambda pace, x, r: 0.5 if x < 3.0 - 1e-9 else (0.0, 0.05),
                          Search(expansions=GAITED_EXPANSIONS, budget=20, wide_budget=30,
                                 short_limit=40))
    end = _search(planner).run()
    assert end.status == "blocked" and "budget of 30 solves" in end.reason
    assert end.counters["search_widened"]
    assert 30 < end.counters["search_solves_since_best"] <= 31  # one attempt's overrun
    # The first state at the furthest x (3 m, pace 4), not a later one beside it.
    assert end.node.x == pytest.approx(3.0) and end.node.depth == 4
    assert end.counters["search_nodes"] > 5  # the sideways states were planned from


def test_the_pace_limit_ends_the_search_paces_exhausted():
    planner = FakePlanner(lambda pace, x, r: 0.5)
    end = _search(planner, max_paces=3).run()
    assert end.status == "paces_exhausted" and end.node.depth == 3


def test_an_ipopt_alone_request_waits_behind_the_cheaper_alternatives_of_the_pace_before():
    """The first attempt at pace 3 fails: the alternatives of pace 2 (a milder look-ahead,
    other landings: 0 extra solves) come before pace 3's Ipopt-alone attempt (30 extra
    solves: 10 paces' worth)."""
    planner = FakePlanner(lambda pace, x, r: None if pace == 3 and not r.exclude
                          and r.posture == 1.0 else 0.5,
                          Search(expansions=GAITED_EXPANSIONS, wide_expansions=()))
    _search(planner, goal_x=3.0).run()
    kinds = [(p, _kind(r)) for p, _, r in planner.calls]
    assert kinds[:3] == [(1, "first"), (2, "first"), (3, "first")]
    assert (3, "ipopt") not in kinds[:5] and kinds[3] == (2, "mild-look")


def _legs(request: PaceRequest, pace: int) -> tuple[int, ...]:
    """The swing set a request asks for (none named: the pace number's tripod)."""
    return TRIPODS[(pace - 1) % 2] if request.swing is None else request.swing


def _band(legs: dict[int, float], x1: float = 2.6, beyond: bool = True):
    """A rule: in 2 m <= x < x1 [m] only the single legs of ``legs`` plan (their advance
    [m]), before and (if ``beyond``) after only the tripods (0.5 m)."""
    def rule(pace, x, r):
        swing = _legs(r, pace)
        if 2.0 - 1e-9 <= x < x1 - 1e-9:
            return legs.get(swing[0]) if len(swing) == 1 else None
        return 0.5 if len(swing) == 3 and (beyond or x < 2.0) else None
    return rule


def test_where_no_tripod_gets_on_the_search_swings_one_leg_at_a_time_then_tripods_again():
    """From x = 2 m to 2.6 m no tripod or pair plans, a single leg does: after the tripod
    alternatives, the pairs and the wave in their declared order, the wave pace of the
    front leg 1; then each state swings its next leg (2, 3, 4) after its tripods failed,
    and past 2.6 m the tripods again."""
    planner = FakePlanner(_band({j: 0.15 for j in range(6)}))
    search = _search(planner, goal_x=4.0)
    end = search.run()
    assert end.status == "reached"
    path = end.node.path()
    assert [n.swing for n in path] == [None, (0, 2, 4), (1, 3, 5), (0,), (1,), (2,), (3,),
                                       (0, 2, 4), (1, 3, 5), (0, 2, 4)]
    assert [n.next_swing for n in path[3:7]] == [(1,), (2,), (3,), (4,)]
    from_two = [_kind(r) for p, x, r in planner.calls if p == 3 and x == 2.0]
    assert from_two == ["first", "ipopt", "mild-look", "posture 4", "posture 0.2",
                        "legs 14", "legs 36", "legs 25", "legs 1"]
    # A wave state tries the tripods (equally supported: in their order) before its next
    # leg; the pace number's tripod is not named.
    after_one = [(_legs(r, p), r.swing is None) for p, _, r in planner.calls if p == 4]
    assert after_one == [((0, 2, 4), False), ((1, 3, 5), True), ((1,), False)]


def test_the_same_pose_with_another_set_to_swing_next_is_another_state():
    """From x = 2 m legs 1 and 5 plan but nothing after them: the fake moves every foot
    alike, so both wave paces end in the same pose, yet they swing 2 or 6 next: two
    states, each planned from, not one and a duplicate."""
    planner = FakePlanner(_band({0: 0.15, 4: 0.15}, 2.1, beyond=False),
                          Search(expansions=GAITED_EXPANSIONS, wide_expansions=()))
    search = _search(planner, goal_x=4.0)
    end = search.run()
    assert end.status == "blocked" and end.node.x == pytest.approx(2.15)
    waved = [n for n in search.nodes if n.swing is not None and len(n.swing) == 1]
    assert sorted(n.next_swing for n in waved) == [(1,), (5,)]
    np.testing.assert_array_equal(waved[0].end.feet, waved[1].end.feet)
    grid = search.params.merge_grid
    assert len({state_key(n.end, n.next_swing, grid) for n in waved}) == 2
    assert state_key(waved[0].end, waved[0].next_swing, grid) in search.seen
    assert {_kind(r) for p, x, r in planner.calls if p == 4} >= {"legs 2", "legs 6"}


def test_a_planner_of_tripods_alone_gets_no_other_swing_set():
    planner = FakePlanner(_band({j: 0.15 for j in range(6)}),
                          Search(expansions=GAITED_EXPANSIONS, wide_expansions=()))
    planner.any_swing = False
    end = _search(planner, goal_x=4.0).run()
    assert end.status == "blocked" and end.node.x == pytest.approx(2.0)
    assert all(r.swing is None for _, _, r in planner.calls)


def test_an_expansion_is_declared_with_when_it_applies():
    with pytest.raises(ValueError, match="when"):
        Expansion("x", when="sometimes")
    fallback = Expansion("ipopt", "after_failure", "fallback")
    assert fallback.applies(True, False, True, True)
    assert not fallback.applies(False, False, True, True)
    assert not fallback.applies(True, False, False, True)  # no solver to fall back on
    other = Expansion("other", "after_a_pace", exclude_taken=True)
    assert other.applies(False, True, True, True) and not other.applies(False, False, True,
                                                                        True)
    with pytest.raises(ValueError, match="gait"):
        Expansion("x", gait="gallop")
    wave = Expansion("wave", gait="wave")
    assert wave.applies(False, False, True, True)
    assert not wave.applies(False, False, True, False)  # the planner swings tripods only


def test_an_expansion_asks_for_its_look_ahead_lift_cap_and_its_direction():
    planner = FakePlanner(lambda pace, x, r: 0.5)
    search = _search(planner)
    root = search.window_root
    ask = search.request(root, Expansion("foresight", look_lift=0.5, veer=0.5))
    assert ask.look_lift == 0.5 and ask.intent.direction[1] > 0.4  # turned left
    assert search.request(root, _named("first")).look_lift is None  # the planner's own cap


def test_the_look_ahead_lift_clears_a_step_ahead_up_to_its_cap():
    from ptinto_opt.planners.optimiser.candidates import LandingChooser
    from ptinto_opt.planners.optimiser.params import PaceParams

    pace = PaceParams()
    foot = np.array([2.8, 2.5, 0.0])  # 20 cm before the step's face at x = 3 m
    chooser = LandingChooser(load_terrain("step-up:45"), pace)
    assert chooser.look_lift(foot, True) == pytest.approx(0.45 + pace.clearance)
    assert chooser.look_lift(foot, True, cap=0.3) == pytest.approx(0.3)
    higher = LandingChooser(load_terrain("step-up:60"), pace)
    assert higher.look_lift(foot, True) == pytest.approx(pace.max_look_lift)


def test_the_foresight_benchmarks_variants_set_the_cap_or_add_the_expansion():
    from benchmarks import foresight

    assert foresight.params_of("cap=0.5").pace.max_look_lift == 0.5
    added = foresight.params_of("alt=0.45").search.expansions
    names = [e.name for e in added]
    k = names.index("ipopt")
    assert names[k - 1:k + 2] == ["first", "ipopt", "foresight"]
    assert added[k + 1].look_lift == 0.45
    assert foresight.params_of("default").search.expansions == EXPANSIONS
    both = foresight.params_of("cap=0.5,alt=0.3")
    assert both.pace.max_look_lift == 0.5 and both.search.expansions[k + 1].look_lift == 0.3
    with pytest.raises(SystemExit, match="unknown variant"):
        foresight.params_of("cap=high")


class ReservingPlanner(FakePlanner):
    """A fake whose attempts at pace 2 fail, the first one holding a reserved pace of
    ``RESERVE_ADVANCE`` (a pace certified from a solve stopped short of optimality);
    ``ipopt_advance``: what the Ipopt-alone attempt at pace 2 gets (None: fails too)."""

    RESERVE_ADVANCE = 0.2

    def __init__(self, ipopt_advance):
        super().__init__(lambda pace, x, r: 0.5 if pace != 2 else None,
                         Search(expansions=EXPANSIONS, wide_expansions=()))
        self.ipopt_advance = ipopt_advance

    def plan_request(self, pace, start, start_row, request=PLAIN):
        if pace == 2 and request.fallback and self.ipopt_advance is not None:
            self.rule = lambda p, x, r: self.ipopt_advance
            try:
                return super().plan_request(pace, start, start_row, request)
            finally:
                self.rule = lambda p, x, r: 0.5 if p != 2 else None
        try:
            return super().plan_request(pace, start, start_row, request)
        except NoSolutionFound as exc:
            if _kind(request) != "first":
                raise
            d = np.array([self.RESERVE_ADVANCE, 0.0, 0.0])
            end = replace(start, body=start.body + d, feet=start.feet + d)
            raise PaceFailure(str(exc), PacePlan(_row(pace, end.body, end.feet), end,
                                                 self.RESERVE_ADVANCE, ("reserve",))) from None


def test_a_reserved_pace_is_taken_only_once_every_other_expansion_failed():
    planner = ReservingPlanner(ipopt_advance=None)
    end = _search(planner, goal_x=2.0).run()
    assert end.status == "reached", end.reason
    kinds = [_kind(r) for p, _, r in planner.calls if p == 2]
    # Every expansion of the state was tried before its reserve (which calls no planner).
    assert kinds == ["first", "ipopt", "mild-look", "posture 4", "posture 0.2"]
    assert [round(n.end.body[0] - n.parent.end.body[0], 6)
            for n in end.node.path()[2:3]] == [ReservingPlanner.RESERVE_ADVANCE]


def test_a_reserved_pace_waits_behind_an_expansion_that_plans():
    planner = ReservingPlanner(ipopt_advance=0.4)
    end = _search(planner, goal_x=2.0).run()
    assert end.status == "reached", end.reason
    second = end.node.path()[2]
    assert round(second.end.body[0] - second.parent.end.body[0], 6) == 0.4
