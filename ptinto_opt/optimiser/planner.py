"""The pace planner: pace after pace from the start to the goal, certified.

For each pace the swing tripod alternates ({1,3,5} first, like the baseline). The pace's
NLP (:mod:`ptinto_opt.optimiser.formulation`) is first solved with free landings (a
flat guess at the lift-off height) to find where each swing foot wants to go; the block
under each such point, then blocks further back, are the landing candidates, each solved
exactly (landing box on the block top, clearance over the exact swept blocks). Where the
ground ahead is flat there is no free-landing solve (every point ahead lies on the same
block top): the previous pace of the tripod, or a guess, names the block, and a steady
pace starts its solve from the last pace's solution moved with the body (that of its own
tripod, or the other tripod's read through the robot's mirror symmetry). The first
candidate whose dense re-sampling passes the invariant checker is taken; a failed check
is retried with larger angle margins. Solves go to the dense interior-point method first
(:mod:`ptinto_opt.optimiser.ipm`); a pace it cannot plan, or that barely advances, is
planned again with Ipopt alone, and a pace with no way on first sends the run one pace
back, to re-plan the previous pace with another landing. A pace that still cannot be
planned or certified ends the run as ``blocked`` with the reason; nothing here raises for
a blocked terrain.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from itertools import chain

import numpy as np

from ..checker import check_trajectory
from ..errors import NoSolutionFound
from ..geometry import PTINTO, STEP, TRIPODS, rest_angles
from ..ground import Terrain, block_index, check_start, flat_top, rest_feet_world
from ..run import RunResult
from ..trajectory import State, Trajectory
from .densify import Knot, linear_segment, pace_rows, turn_segment
from .formulation import PaceProblem, build_pace_problems
from .nlp import Solution
from .params import PlannerParams
from .sections import set_limits

_PROBLEMS: dict[tuple, dict] = {}
# Where rough_ahead looks, relative to the body: 1 m behind to 2 m ahead, +-1.25 m [m].
_AHEAD = np.meshgrid(np.arange(-1.0, 2.01, 0.25), np.arange(-1.25, 1.26, 0.25))
DEFAULT_PARAMS = PlannerParams()


def pace_problems(params: PlannerParams) -> dict[tuple[int, ...], PaceProblem]:
    """The two pace problems (one per swing tripod), built once per process.

    Only the fields that shape the problems (samples, objective weights, iteration cap)
    key the cache; every other number is set per solve."""
    key = (params.samples, params.w_progress, params.w_lookahead, params.w_travel,
           params.w_lateral, params.ipopt_max_iter, params.solver)
    if key not in _PROBLEMS:
        _PROBLEMS[key] = build_pace_problems(params)
    return _PROBLEMS[key]


def prepare(params: PlannerParams = DEFAULT_PARAMS,
            on_compile: Callable[[], None] | None = None) -> bool:
    """Build every pace problem the planner uses and wait for their compiled evaluations
    (the first run on a machine compiles them, ~1 min; later runs load them from the
    cache). Calls ``on_compile`` first when something must be compiled. Returns whether
    the evaluations are compiled."""
    probs = [pp.problem for ps in (pace_problems(params),
                                   pace_problems(replace(params, samples=1)))
             for pp in ps.values()]
    fast = [p.ipm.evals for p in probs if p.ipm is not None]
    if on_compile is not None and any(ev.compiling for ev in fast):
        on_compile()
    return all([ev.wait() for ev in fast]) and bool(fast)


@dataclass(frozen=True)
class Landing:
    """A landing candidate of one swing foot: its block and the box its centre may use."""

    block: tuple[int, int]
    box: tuple[float, float, float, float]  # x0, x1, y0, y1 [m]
    top: float  # [m]
    min_lift_z: float  # least world height of the swing foot over the sweep [m]


@dataclass(frozen=True)
class PacePlan:
    """A certified pace: its dense rows, its end pose and the body's advance [m]."""

    traj: Trajectory
    end: Knot
    advance: float
    landing: tuple = ()  # the landing boxes taken (what a re-plan may exclude)


class PacePlanner:
    """Plans one pace at a time on a terrain (keeps warm starts between paces)."""

    def __init__(self, terrain: Terrain, params: PlannerParams = DEFAULT_PARAMS):
        self.terrain = terrain
        self.params = params
        self.problems = pace_problems(params)
        # Knots-only twins of the pace problems, for the free-landing solve that only
        # chooses the landing blocks (same variables, so its solution warm-starts the next).
        self.coarse = pace_problems(replace(params, samples=1))
        self.warm: dict[tuple[int, ...], Solution] = {}  # last solution of each tripod
        self.rough = False  # set per pace by plan_pace
        self.ipopt_only = False  # set while _plan_pace re-plans a pace with Ipopt alone
        self.pace_warm: Solution | None = None  # the current pace's latest solution
        self._tops: dict[tuple[int, int], tuple[float, ...]] = {}  # flat_top per block
        self.solves = 0
        self.ipopt_solves = 0  # solves Ipopt did (taken over, or a pace re-planned by it)
        self.warm_across = 0  # solves that started from the previous pace's solution
        self.excluding = False  # set while plan_pace re-plans a pace without a landing

    # -- candidates ------------------------------------------------------------------
    def landing(self, foot: np.ndarray, block: tuple[int, int]) -> Landing:
        p, hw = self.params, PTINTO.foot_half_width
        if block not in self._tops:
            self._tops[block] = flat_top(self.terrain, *block)
        x0, x1, y0, y1, top = self._tops[block]
        m = p.landing_edge_margin + hw
        box = (x0 + m, x1 - m, y0 + m, y1 - m)
        sweep = self.terrain.max_height_in(min(foot[0], box[0]) - hw, box[1] + hw,
                                           min(foot[1], box[2]) - hw,
                                           max(foot[1], box[3]) + hw)
        return Landing(block, box, top, max(foot[2] + self.min_lift, sweep + p.clearance))

    def reach_box(self, foot: np.ndarray) -> tuple[float, float, float, float]:
        """Where a swing foot may land at all, from its lift-off point [m]."""
        p = self.params
        return (foot[0] - p.max_reach_back, foot[0] + p.max_reach_x, foot[1] - p.max_reach_y,
                foot[1] + p.max_reach_y)

    def free_landing(self, foot: np.ndarray) -> Landing:
        p, hw = self.params, PTINTO.foot_half_width
        box = self.reach_box(foot)
        sweep = self.terrain.max_height_in(box[0] - hw, box[1] + hw, box[2] - hw, box[3] + hw)
        return Landing((-1, -1), box, float(foot[2]),
                       max(foot[2] + self.min_lift, sweep + p.clearance))

    def rough_ahead(self, body: np.ndarray) -> bool:
        """Whether blocks of different heights lie around and up to 2 m ahead of ``body``.

        Rough ground ahead asks for more reserve: a larger weight on mid-range angles
        (the robot keeps the reach it will need there) and a higher least swing lift.
        """
        h = self.terrain.height_at(body[0] + _AHEAD[0], body[1] + _AHEAD[1])
        return bool(np.ptp(h) > 1e-9)

    @property
    def min_lift(self) -> float:
        return self.params.min_lift_rough if self.rough else self.params.min_lift

    def look_lift(self, foot: np.ndarray) -> float:
        """Lift the look-ahead demands of a foot that swings next pace [m]: enough to
        clear the blocks within ``look_reach_x`` ahead of it."""
        p, hw = self.params, PTINTO.foot_half_width
        ahead = self.terrain.max_height_in(foot[0] - hw, foot[0] + p.look_reach_x,
                                           foot[1] - hw, foot[1] + hw)
        # Capped: a block no leg can clear is for the candidates to fail on, not a
        # reason to make every plan before it infeasible.
        return min(max(self.min_lift, ahead + p.clearance - foot[2]), p.max_look_lift)

    def candidates(self, feet: np.ndarray, swing: tuple[int, ...], free: np.ndarray
                   ) -> Iterator[list[Landing]]:
        """Candidate landing sets: the blocks under the free optimum first, then one foot
        moved one block back, sideways or ahead (or two back), then all feet k back.

        Lazy: a pace usually takes the first set, so the others are never looked at."""
        base = []
        for i in range(len(swing)):
            bx, by = (int(v) for v in block_index(free[2 * i:2 * i + 2]))
            base.append((bx, by))
        lift_blocks = [int(block_index(feet[j, 0])) for j in swing]
        sets: list[list[tuple[int, int]]] = [base]
        for di, dj in ((-1, 0), (0, -1), (0, 1), (1, 0), (-2, 0)):
            for i in range(3):
                alt = list(base)
                alt[i] = (base[i][0] + di, base[i][1] + dj)
                sets.append(alt)
        for k in range(1, 4):
            sets.append([(b[0] - k, b[1]) for b in base])
        seen: set = set()
        for s in sets:
            if len(seen) >= self.params.max_candidates:
                return
            s = [(max(b[0], lb), b[1]) for b, lb in zip(s, lift_blocks, strict=True)]
            cand = [self.landing(feet[j], b) for b, j in zip(s, swing, strict=True)]
            key = tuple(ld.box for ld in cand)  # blocks of one flat top: one candidate
            if key not in seen and all(ld.box[0] < ld.box[1] and ld.box[2] < ld.box[3]
                                       for ld in cand):
                seen.add(key)
                yield cand

    # -- one solve -------------------------------------------------------------------
    def solve(self, pp: PaceProblem, start: Knot, landings: list[Landing],
              angle_margin: float, lookahead: bool = True) -> Solution:
        """One solve: the fast solver alone (a candidate it cannot solve is dropped: most
        are infeasible, and Ipopt takes long to prove it), or Ipopt alone while
        :attr:`ipopt_only` is set."""
        prob, p = pp.problem, self.params
        prob.set_param("start/body", start.body)
        prob.set_param("start/roll_pitch", [start.roll, start.pitch])
        prob.set_param("start/feet", start.feet)  # (6, 3) row-major = leg-major columns
        prob.set_param("land/top", [ld.top for ld in landings])
        prob.set_param("look/lift", [self.look_lift(start.feet[j]) for j in pp.stance])
        prob.set_param("w/mid", self.params.w_mid_rough if self.rough else self.params.w_mid)
        lo = np.array([[ld.box[0], ld.box[2]] for ld in landings]).ravel()
        hi = np.array([[ld.box[1], ld.box[3]] for ld in landings]).ravel()
        prob.set_bounds("progress/landing_xy", lo, hi)
        prob.set_bounds("raise/lift_z", [ld.min_lift_z for ld in landings],
                        [ld.min_lift_z + p.max_swing_rise for ld in landings])
        set_limits(prob, pp.ctx, angle_margin, p.stability_margin + p.knot_stability_extra)
        prob.set_bounds("look/advance", 0.0, p.max_look_advance)
        prob.set_bounds("angles/roll_pitch", -p.max_tilt, p.max_tilt)
        prob.set_bounds("height/dz", -p.max_height_move, p.max_height_move)
        if not lookahead:  # last resort: this pace alone (its own constraints all hold)
            for name in prob.g_groups:
                if name.startswith("look_"):
                    prob.bound_constraint(name, -np.inf, np.inf)
        # Warm start from this pace's earlier solve (its free-landing solve, or the try
        # before a retry). Across paces, only on flat ground and with the multipliers: the
        # previous pace of this tripod, moved with the body, is then nearly this one's
        # optimum; a primal start alone (what Ipopt takes) converges slower than a fresh
        # interior guess, whose bounds are all inactive.
        lam0 = None
        if self.pace_warm is not None:
            prob.x0 = self.pace_warm.x.copy()
        elif (across := self._across(pp, start)) is not None:
            prob.x0, lam0 = across
        else:
            self._initial_guess(prob, start, landings, pp.swing)
        prob.set_initial("progress/landing_xy",
                         np.clip(prob.x0[prob.x_slice("progress/landing_xy")], lo, hi))
        self.solves += 1
        self.ipopt_solves += self.ipopt_only or prob.ipm is None
        try:
            sol = prob.solve(fallback=self.ipopt_only, fast=not self.ipopt_only, lam0=lam0)
            self.warm_across += lam0 is not None
        except NoSolutionFound:
            if lam0 is None:
                raise
            self._initial_guess(prob, start, landings, pp.swing)  # cold, once more
            self.solves += 1
            sol = prob.solve(fallback=self.ipopt_only, fast=not self.ipopt_only)
        self.pace_warm = sol
        return sol

    def _across(self, pp: PaceProblem, start: Knot) -> tuple[np.ndarray, np.ndarray] | None:
        """A start for this pace's solve from the last solution of either tripod (this
        one's, or the other's mirrored), moved by the body's displacement since it
        (primal and multipliers), where the ground is flat: a periodic gait repeats it.
        The closer of the two; None where neither applies (rough ground, Ipopt, a re-plan
        that excludes a landing, another posture or other parameters)."""
        prob = pp.problem
        if self.rough or self.ipopt_only or self.excluding or prob.ipm is None:
            return None
        groups, best = prob.p_groups, None
        for x, p, lam in self._warm_sources(pp):
            shift = start.body - p[groups["start/body"]]
            moved = p + pp.p_translation @ shift
            # Only for a pace that starts as that one did (feet, attitude, landing tops
            # and look-ahead lifts alike around the body, the same posture weight): from
            # another start the moved optimum is a worse start than a cold one.
            w = groups["w/mid"]
            dev = float(np.max(np.abs(prob.p - moved)))
            if (moved[w] == prob.p[w]).all() and dev <= self.params.warm_across_tol and (
                    best is None or dev < best[0]):
                best = (dev, x + pp.translation @ shift, lam)
        return None if best is None else best[1:]

    def _warm_sources(self, pp: PaceProblem) -> Iterator[tuple[np.ndarray, ...]]:
        """(x, p, multipliers) of the last solutions of this pace's problem: this tripod's
        own, and the other tripod's read as this one's through the mirror of the robot."""
        prob = pp.problem
        size = len(prob.lbg) + len(prob.x0)

        def fits(sol: Solution | None) -> bool:  # a solution of a problem of this shape
            return sol is not None and sol.lam is not None and len(sol.lam) == size

        own = self.warm.get(pp.swing)
        other = self.warm.get(next(t for t in TRIPODS if t != pp.swing))
        if fits(own):
            yield own.x, own.p, own.lam
        if pp.mirror is not None and fits(other):
            yield pp.mirror.solution(other.x, other.p, other.lam)

    def guessed_landing(self, start: Knot, swing: tuple[int, ...]) -> np.ndarray:
        """Where the swing feet land in the initial guess, (3, 2) [m]: twice the guessed
        body advance ahead of their lift-off points."""
        return start.feet[list(swing), :2] + [2 * self.params.guess_advance, 0.0]

    def _initial_guess(self, prob, start: Knot, landings, swing) -> None:
        b, d = start.body, self.params.guess_advance
        lift = [ld.min_lift_z + 0.02 for ld in landings]  # inside the bound, not on it
        land = np.clip(self.guessed_landing(start, swing),
                       [[ld.box[0], ld.box[2]] for ld in landings],
                       [[ld.box[1], ld.box[3]] for ld in landings])
        prob.set_initial("raise/body", b)
        prob.set_initial("raise/lift_z", lift)
        prob.set_initial("progress/body", b + [d, 0, 0])
        prob.set_initial("progress/landing_xy", land)
        prob.set_initial("lower/body", b + [d, 0, 0])
        prob.set_initial("angles/roll_pitch", [start.roll, start.pitch])
        prob.set_initial("height/dz", 0.0)
        prob.set_initial("look/body", b + [d, 0, 0])
        prob.set_initial("look/advance", d)

    def predicted_landing(self, swing: tuple[int, ...], start: Knot) -> np.ndarray:
        """Landings of the previous pace of this tripod, moved with the body [m], (6,):
        on flat ground the gait repeats, so they say where the feet go now."""
        prev = self.warm[swing]
        shift = start.body[:2] - prev.p[self.problems[swing].problem.p_groups["start/body"]][:2]
        return prev["progress/landing_xy"] + np.tile(shift, 3)

    # -- a pace ----------------------------------------------------------------------
    def plan_pace(self, pace: int, start: Knot, start_row: Trajectory,
                  exclude: frozenset = frozenset()) -> PacePlan:
        """Plan and certify one pace; ``exclude``: landings (as in
        :attr:`PacePlan.landing`) not to take again."""
        swing = TRIPODS[(pace - 1) % 2]
        pp = self.problems[swing]
        failures: list[str] = []
        self.rough = self.rough_ahead(start.body)
        self.excluding = bool(exclude)
        self.pace_warm = None
        guess_xy = self.guessed_landing(start, swing).ravel()
        if self.params.predict_landing and not self.rough:
            # One solve instead of two: on flat ground any point ahead lies on the same
            # block top, and the gait repeats the previous pace of this tripod.
            free_xy = (self.predicted_landing(swing, start) if swing in self.warm
                       else guess_xy)
        else:
            try:
                free = self.solve(self.coarse[swing], start,
                                  [self.free_landing(start.feet[j]) for j in swing],
                                  self.params.angle_margin)
                free_xy = free["progress/landing_xy"]
                self.warm[swing] = free
            except NoSolutionFound as exc:
                failures.append(f"free landing: {exc}")
                free_xy = guess_xy
        tried: list[list[Landing]] = []
        for landings, lookahead in chain(
                ((c, True) for c in self.candidates(start.feet, swing, free_xy)),
                ((c, False) for c in tried)):
            if tuple(ld.box for ld in landings) in exclude:
                continue
            if lookahead:
                tried.append(landings)
            out = self.try_landings(pace, pp, start, start_row, landings, lookahead,
                                    failures)
            if isinstance(out, PacePlan):
                return out
        legs = ", ".join(str(j + 1) for j in swing)
        raise NoSolutionFound(f"no landing for swing legs {legs} could be planned and "
                              f"certified ({len(failures)} attempts; last: "
                              f"{failures[-1] if failures else 'none'})")

    def try_landings(self, pace: int, pp: PaceProblem, start: Knot, start_row: Trajectory,
                     landings: list[Landing], lookahead: bool, failures: list[str]
                     ) -> PacePlan | bool:
        """Plan and certify the pace with one landing candidate: the certified plan, or
        whether it failed in a solver (True) rather than in the dense check (False)."""
        margin = self.params.angle_margin
        # On flat ground a knots-only solve first (its dense check tells whether the
        # path between the knots holds too); then the sampled problem, with growing angle
        # margins. On rough ground the knots-only plans lead into more dead ends.
        first = [] if self.rough else [self.coarse[pp.swing]]
        attempts = first + [pp] * self.params.retries
        for k, problem in enumerate(attempts):
            if k > len(first):
                margin *= 3.0
            try:
                sol = self.solve(problem, start, landings, margin, lookahead)
            except NoSolutionFound as exc:
                failures.append(f"blocks {[ld.block for ld in landings]}: {exc}")
                return True
            rows, end = self.densify(pace, pp, start, sol, landings)
            report = check_trajectory(Trajectory.concatenate([start_row, rows]),
                                      self.terrain, check_start=False)
            if report.ok and report.min_margin_m >= self.params.stability_margin - 1e-9:
                self.warm[pp.swing] = sol
                return PacePlan(rows, end, float(end.body[0] - start.body[0]),
                                tuple(ld.box for ld in landings))
            failures.append(f"blocks {[ld.block for ld in landings]} failed the dense "
                            f"check: {'; '.join(report.problems) or 'margin'}")
        return False

    def densify(self, pace: int, pp: PaceProblem, start: Knot, sol: Solution,
                landings: list[Landing]) -> tuple[Trajectory, Knot]:
        swing = pp.swing
        feet = start.feet.copy()
        lift = sol["raise/lift_z"]
        land = sol["progress/landing_xy"].reshape(3, 2)
        k1f = feet.copy()
        for i, j in enumerate(swing):
            k1f[j, 2] = lift[i]
        k1 = Knot(sol["raise/body"], start.roll, start.pitch, k1f)
        k2f = k1f.copy()
        for i, j in enumerate(swing):
            k2f[j, :2] = land[i]
        k2 = Knot(sol["progress/body"], start.roll, start.pitch, k2f)
        k3f = k2f.copy()
        for i, j in enumerate(swing):
            k3f[j, 2] = landings[i].top
        k3 = Knot(sol["lower/body"], start.roll, start.pitch, k3f)
        rp = sol["angles/roll_pitch"]
        k4 = Knot(k3.body, float(rp[0]), float(rp[1]), k3f)
        k5 = Knot(k3.body + float(sol["height/dz"][0]) * k4.rot[:, 2], k4.roll, k4.pitch, k3f)
        s_swing = np.ones(6, dtype=bool)
        s_swing[list(swing)] = False
        all_down = np.ones(6, dtype=bool)
        rows = pace_rows(pace, [linear_segment("raise", start, k1, s_swing),
                                linear_segment("progress", k1, k2, s_swing),
                                linear_segment("lower", k2, k3, s_swing, all_down),
                                turn_segment(k3, k4),
                                linear_segment("height", k4, k5, all_down)])
        return rows, k5


def _plan_pace(planner: PacePlanner, pace: int, knot: Knot, start_row: Trajectory,
               exclude: frozenset = frozenset(), ipopt_on_failure: bool = True) -> PacePlan:
    """A pace from the fast solver; re-planned with Ipopt alone where that barely advances
    or (``ipopt_on_failure``) fails: the two solvers' optima differ slightly, and the fast
    path gives up on candidates sooner. A dead end costs the run, the second try only that
    pace's time (seconds, though, where Ipopt has many infeasible candidates to refute)."""
    if planner.params.solver != "ipm":
        return planner.plan_pace(pace, knot, start_row, exclude)
    try:
        first = planner.plan_pace(pace, knot, start_row, exclude)
        if first.advance >= planner.params.retry_advance:
            return first
    except NoSolutionFound:
        if not ipopt_on_failure:
            raise
        first = None
    warm = dict(planner.warm)  # what the first plan left, should it be kept
    planner.ipopt_only = True
    try:
        second = planner.plan_pace(pace, knot, start_row, exclude)
    except NoSolutionFound:
        if first is None:
            raise
        second = None
    finally:
        planner.ipopt_only = False
    if second is None or (first is not None and second.advance <= first.advance):
        planner.warm = warm
        return first
    return second


def _way_on(planner: PacePlanner, pace: int, knot: Knot, parts: list[Trajectory],
            done: list) -> PacePlan:
    """A pace after the fast solver found no way on from ``knot``.

    First one pace back: the previous pace without the landing it took may leave this one
    a way (the look-ahead only approximates the next pace); if both plan, the previous
    pace's rows are replaced in ``parts`` and ``done``. Otherwise Ipopt alone on this
    pace from where it starts. Raises NoSolutionFound when neither works.
    """
    if done:
        start, i, old = done[-1]
        warm = dict(planner.warm)
        try:
            redo = _plan_pace(planner, pace - 1, start, _last(parts[:i]),
                              frozenset({old.landing}), ipopt_on_failure=False)
            nxt = _plan_pace(planner, pace, redo.end, _last([redo.traj]),
                             ipopt_on_failure=False)
        except NoSolutionFound:
            planner.warm = warm  # the failed tries' solutions are no hints
        else:
            parts[i:] = [redo.traj]
            done[-1] = (start, i, redo)
            return nxt
    return _plan_pace(planner, pace, knot, _last(parts))


def _last(parts: list[Trajectory]) -> Trajectory:
    """The last row of the last non-empty part (where the next pace starts)."""
    traj = next(p for p in reversed(parts) if len(p))
    return traj.slice(len(traj) - 1)


def plan(terrain: Terrain, start_xy: tuple[float, float] | None = None,
         goal_x: float | None = None, max_paces: int | None = None,
         params: PlannerParams = DEFAULT_PARAMS,
         progress: Callable[[int], None] | None = None) -> RunResult:
    """Plan from the start to the goal; never raises for a blocked terrain.

    Returns a :class:`RunResult` with ``method: optimised`` whose trajectory is certified
    pace by pace by the invariant checker.
    """
    t0 = time.perf_counter()
    start_xy = terrain.start_xy if start_xy is None else start_xy
    goal_x = terrain.goal_x if goal_x is None else goal_x
    max_paces = params.max_paces if max_paces is None else max_paces
    floor_z = check_start(terrain, start_xy)
    feet = rest_feet_world(start_xy, floor_z)
    body = np.array([start_xy[0], start_xy[1], floor_z + PTINTO.body_height])
    first = State(1, "raise", body, np.eye(3), rest_angles(), feet, np.ones(6, dtype=bool))
    parts = [Trajectory.from_states([first])]  # the rest pose, then one part per pace
    knot = Knot(body, 0.0, 0.0, feet)
    planner = PacePlanner(terrain, params)
    build_time = time.perf_counter() - t0
    status, reason = "paces_exhausted", f"the goal x >= {goal_x:g} m was not reached in " \
        f"{max_paces} paces"
    pace_times: list[float] = []
    short = 0
    paces = 0
    done: list[tuple[Knot, int, PacePlan]] = []  # per pace: start knot, its part, plan
    for pace in range(1, max_paces + 1):
        paces = pace
        if progress:
            progress(pace)
        tp = time.perf_counter()
        try:
            try:
                result = _plan_pace(planner, pace, knot, _last(parts),
                                    ipopt_on_failure=False)
            except NoSolutionFound:
                result = _way_on(planner, pace, knot, parts, done)
        except NoSolutionFound as exc:
            pace_times.append(time.perf_counter() - tp)
            status = "blocked"
            reason = (f"pace {pace} at body x = {knot.body[0]:.3f} m: {exc}")
            break
        pace_times.append(time.perf_counter() - tp)
        if done and done[-1][2].end is not knot:  # _way_on re-planned the previous pace
            knot = done[-1][2].end
            short = 1 if done[-1][2].advance < STEP else 0
        done.append((knot, len(parts), result))
        parts.append(result.traj)
        knot = result.end
        if knot.body[0] >= goal_x:
            status, reason = "reached", f"body centre x = {knot.body[0]:.3f} m >= goal " \
                f"{goal_x:g} m after {pace} paces"
            break
        short = short + 1 if result.advance < STEP else 0
        if short >= 2:
            status = "blocked"
            reason = (f"pace {pace} at body x = {knot.body[0]:.3f} m: two consecutive paces "
                      "advanced less than one Step")
            break
    traj = Trajectory.concatenate(parts)
    return RunResult("optimised", terrain.name, status, reason, paces, traj,
                     time.perf_counter() - t0, tuple(pace_times),
                     {"solves": planner.solves, "ipopt_solves": planner.ipopt_solves,
                      "warm_across": planner.warm_across,
                      "build_time_s": round(build_time, 3),
                      "median_pace_time_s": float(np.median(pace_times)) if pace_times
                      else 0.0})
