"""One pace: choose landings, solve, re-sample at Step/Deg resolution and certify.

The pace's NLP is first solved with free landings (except on flat ground, where the last
pace of the tripod names the block) to find where each swing foot wants to go; the
candidate sets of :mod:`.candidates` are then solved exactly, and the first whose dense
re-sampling passes the invariant checker is the pace. Where every candidate failed, those
whose plain solution put a leg in a block are solved again with the solid variant of
their problem (the blocks near kept out of the tibias). How an attempt solves (which
solver, which landings it may not take) is its :class:`Mode`.
"""

from __future__ import annotations

import inspect
from functools import cached_property
from itertools import chain

import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.attempt import (
    PLAIN,
    Attempt,
    Mode,
    PaceFailure,
    PacePlan,
    PaceRequest,
)
from ptinto_opt.planners.optimiser.candidates import LandingChooser
from ptinto_opt.planners.optimiser.densify import Knot, linear_segment, pace_rows, turn_segment
from ptinto_opt.planners.optimiser.families import ProblemFamilies
from ptinto_opt.planners.optimiser.params import PlannerParams
from ptinto_opt.planners.optimiser.problem import PaceProblem
from ptinto_opt.planners.optimiser.setting import (
    STRAIGHT,
    Intent,
    Landing,
    PaceSetting,
    guessed_landing,
)
from ptinto_opt.planners.optimiser.solvers import (
    InteriorPoint,
    IPMFailure,
    IPMOptions,
    Ipopt,
    Problem,
    Solution,
    Solver,
)
from ptinto_opt.planners.optimiser.swing_sets import check_swing
from ptinto_opt.planners.optimiser.warmstart import WarmStarts
from ptinto_opt.robot.geometry import TRIPODS
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.stream import force_bound_breach
from ptinto_opt.terrain.ground import Terrain
from ptinto_opt.verify.checker import CheckReport, check_trajectory


class PacePlanner:
    """Plans one pace at a time on a terrain; keeps the warm starts between paces."""

    def __init__(self, terrain: Terrain, params: PlannerParams | None = None):
        self.terrain = terrain
        self.params = params = params or PlannerParams()
        self.families = ProblemFamilies(params.problem_formulation,
                                        params.solver.dense_evals)
        loads = params.loads
        self.payload = (loads.payload_kg, *loads.payload_at)
        self.chooser = LandingChooser(terrain, params.pace, params.limits,
                                      params.formulation.obstacle_slots)
        self.warm = WarmStarts()
        self.ipopt = Ipopt(max_iter=params.solver.ipopt_max_iter)
        made = {"ipm": InteriorPoint(IPMOptions(max_iter=params.solver.ipm_max_iter)),
                "ipopt": self.ipopt}
        self.solvers: tuple[Solver, ...] = tuple(made[s] for s in params.solver.sequence)
        self.solves = 0
        self.ipopt_solves = 0  # solves Ipopt did (second opinions included)
        self.second_opinions = 0  # of those, on the interior-point method's failures
        self.second_successes = 0
        self.stalled_kept = 0  # reserved paces (certified from stalled feasible iterates)
        self.warm_across = 0  # solves that started from the previous pace's solution
        self.solid_solves = 0  # solves keeping tibias out of obstacle boxes
        self.solid_successes = 0  # of those, certified paces

    @property
    def first_solver(self) -> Solver:
        """The solver a pace is first planned with."""
        return self.solvers[0]

    @property
    def has_fallback(self) -> bool:
        """Whether solvers follow the first (a :class:`PaceRequest` may ask for them)."""
        return len(self.solvers) > 1

    @cached_property
    def any_swing(self) -> bool:
        """Whether :meth:`plan_pace` takes a swing set (a subclass may plan the pace
        number's tripods only): a :class:`PaceRequest` may then name one."""
        params = inspect.signature(self.plan_pace).parameters
        return "swing" in params or any(p.kind is p.VAR_KEYWORD for p in params.values())

    @property
    def spent(self) -> int:
        """The solves so far as a search's budget counts them: an Ipopt solve as
        ``SolverParams.ipopt_solve_cost``."""
        return self.solves + (self.params.solver.ipopt_solve_cost - 1) * self.ipopt_solves

    def plan_request(self, pace: int, start: Knot, start_row: Trajectory,
                     request: PaceRequest = PLAIN) -> PacePlan:
        """One attempt at a pace: planned with each of the request's solvers in turn (the
        interior-point method, then Ipopt alone: their optima differ slightly) until one
        advances at least ``SolverParams.retry_advance``; the best plan is kept.

        Args:
            pace: the pace's number, from 1 (its tripod: TRIPODS[(pace - 1) % 2], unless
                the request names a swing set).
            start: the pose it starts from.
            start_row: the last state before it (the checker's continuity).
            request: which solvers, landings excluded, posture, intent, swing set.

        Returns:
            The certified pace. Raises NoSolutionFound (a PaceFailure, with any reserve)
            where no solver planned one (with all, the first one's failure ends it).
        """
        solvers = self.solvers[1:] if request.fallback else self.solvers
        best: PacePlan | None = None
        failure: NoSolutionFound | None = None
        for k, solver in enumerate(solvers):
            if k and best is None and not request.fallback:
                break
            warm = self.warm.snapshot()  # what the plans so far left, should they be kept
            # The swing set passed only when named: subclasses may plan tripods only.
            extra = {} if request.swing is None else {"swing": request.swing}
            try:
                plan = self.plan_pace(pace, start, start_row, solver, request.exclude,
                                      request.posture, request.intent, request.look_lift,
                                      **extra)
            except NoSolutionFound as exc:
                failure = exc
                if best is not None:
                    self.warm.restore(warm)
                continue
            if best is None or plan.advance > best.advance:
                best = plan
            else:
                self.warm.restore(warm)
            if best.advance >= self.params.solver.retry_advance:
                break
        if best is None:
            raise failure or NoSolutionFound("no solver to plan the pace with")
        return best

    # -- one solve -------------------------------------------------------------------
    def setting(self, pp: PaceProblem, start: Knot, landings: list[Landing],
                angle_margin: float, att: Attempt, lookahead: bool = True,
                obstacles: tuple = ()) -> PaceSetting:
        it = att.intent
        return PaceSetting(start, pp.swing, tuple(landings), att.look_lift,
                           att.mode.posture * self.chooser.w_mid(att.mode.rough), angle_margin,
                           self.params.limits, self.params.pace.guess_advance, lookahead,
                           self.payload, it.direction, self._turn_target(start, it),
                           it.body_box, obstacles)

    def _turn_target(self, start: Knot, it: Intent) -> float | None:
        """The pace's turn target: toward ``turn_to``, at most ``Limits.max_turn``."""
        if it.turn_to is None:
            return None
        m = self.params.limits.max_turn
        return start.yaw + min(m, max(-m, it.turn_to - start.yaw))

    def solve(self, pp: PaceProblem, s: PaceSetting, att: Attempt) -> Solution:
        """One solve with the attempt's solver, from the attempt's latest solution (its
        free-landing solve, or the try before a retry), else from the last paces' moved
        (flat ground), else from the rules' initial guess; a warm start that fails is
        solved once more cold. A failure of the interior-point method without proof of
        infeasibility gets Ipopt's second opinion, within the attempt's budget."""
        prob = pp.problem
        pp.configure(s)
        lam0 = None
        if att.latest is not None:
            prob.x0 = att.latest.x.copy()
        elif att.mode.warm_across and (
                across := self.warm.across(pp, s.start.body,
                                           self.params.pace.warm_across_tol)) is not None:
            prob.x0, lam0 = across
        else:
            pp.initial_guess(s)
        solver = att.mode.solver
        self.solves += 1
        self.ipopt_solves += solver.name == "ipopt"
        try:
            sol = solver.solve(prob, lam0)
            self.warm_across += lam0 is not None
        except NoSolutionFound as exc:
            if lam0 is None:
                sol = self.second_opinion(prob, exc, att)
            else:
                pp.initial_guess(s)
                self.solves += 1
                try:
                    sol = solver.solve(prob)
                except NoSolutionFound as again:
                    sol = self.second_opinion(prob, again, att)
        att.latest = sol
        return sol

    def second_opinion(self, prob: Problem, exc: NoSolutionFound, att: Attempt
                       ) -> Solution:
        """Ipopt from the failed solve's start, where ``exc`` is an interior-point failure
        not showing infeasibility and the budget allows; else ``exc`` (its feasible stall kept)."""
        if not (isinstance(exc, IPMFailure) and not exc.infeasible
                and att.second_opinions < self.params.solver.second_opinions):
            raise exc
        att.second_opinions += 1
        self.second_opinions += 1
        self.solves += 1
        self.ipopt_solves += 1
        try:
            sol = self.ipopt.solve(prob)
        except NoSolutionFound as other:
            raise IPMFailure(f"{exc}; Ipopt's second opinion: {other}", False,
                             exc.feasible) from None
        self.second_successes += 1
        return sol

    # -- a pace ----------------------------------------------------------------------
    def plan_pace(self, pace: int, start: Knot, start_row: Trajectory, solver: Solver,
                  exclude: frozenset = frozenset(), posture: float = 1.0,
                  intent: Intent = STRAIGHT, look_lift: float | None = None,
                  swing: tuple[int, ...] | None = None) -> PacePlan:
        """Plan and certify one pace with ``solver``.

        Args:
            pace: the pace's number, from 1 (its rows are labelled with it).
            start: the pose it starts from (six feet down).
            start_row: the last state before it (the checker's continuity).
            solver: the solver of every solve.
            exclude: landings (as in :attr:`PacePlan.landing`) not to take again.
            posture: the posture weight's factor.
            intent: where the pace goes.
            look_lift: the look-ahead lift's cap [m] (None: ``PaceParams.max_look_lift``).
            swing: the legs that swing (0-based): one, two or a tripod (PTINTO.md section
                10); None: the tripod TRIPODS[(pace - 1) % 2].

        Returns:
            The certified pace. Raises NoSolutionFound where no candidate certifies.
        """
        swing = TRIPODS[(pace - 1) % 2] if swing is None else check_swing(swing)
        pp, coarse = self.families.problems_for(start, intent, swing)
        d = intent.direction
        rough = self.chooser.rough_ahead(start.body, start.feet, d)
        # The look-ahead lifts the feet the next pace swings (after a tripod, this pace's
        # stance feet): with the rough least lift where that pace may see rough ground,
        # though this one does not.
        look_rough = rough or self.chooser.rough_next(start.body, start.feet, d)
        lifts = [self.chooser.look_lift(start.feet[j], look_rough, d, look_lift)
                 for j in pp.look_swing]
        att = Attempt(Mode(solver, frozenset(exclude), rough, posture), np.array(lifts), intent)
        pace_params = self.params.pace
        guess_xy = guessed_landing(start, swing, pace_params.guess_advance, d).ravel()
        if pace_params.predict_landing and not rough:
            # One solve instead of two: on flat ground any point ahead lies on the same
            # block top, and the gait repeats the previous pace of this swing set.
            predicted = self.warm.predicted_landing(pp, start.body)
            free_xy = guess_xy if predicted is None else predicted
        else:
            free = [self.chooser.free_landing(start.feet[j], rough, d) for j in swing]
            try:
                sol = self.solve(coarse, self.setting(
                    pp, start, free, self.params.limits.angle_margin, att), att)
                free_xy = pp.landing_xy(sol.x)
                self.warm.remember(coarse, sol)
            except NoSolutionFound as exc:
                att.failures.append(f"free landing: {exc}")
                free_xy = guess_xy
        tried: list[list[Landing]] = []
        for landings, lookahead in chain(
                ((c, True) for c in self.chooser.candidates(start.feet, swing, free_xy,
                                                            rough, d)),
                ((c, False) for c in tried)):
            if tuple(ld.box for ld in landings) in exclude:
                continue
            if lookahead:
                tried.append(landings)
            out = self.try_landings(pace, pp, coarse, start, start_row, landings,
                                    lookahead, att)
            if out is not None:
                return out
        for landings, margin, lookahead, sol in att.leg_in_block:
            att.latest = sol
            out = self.keep_out(pace, pp, start, start_row, landings, margin, att, lookahead)
            if out is not None:
                return out
        legs = ", ".join(str(j + 1) for j in swing)
        last = att.failures[-1] if att.failures else "none"
        raise PaceFailure(f"no landing for swing legs {legs} could be planned and certified "
                          f"({len(att.failures)} attempts; last: {last})",
                          self.reserve(pace, start_row, att))

    def reserve(self, pace: int, start_row: Trajectory, att: Attempt) -> PacePlan | None:
        """The first feasible stall of ``att`` that certifies (the warm starts untouched)."""
        warm = self.warm.snapshot()
        for pp, s, landings, sol in att.stalled:
            plan, _ = self.certify(pace, pp, sol, s, start_row, landings, att)
            if plan is not None:
                self.stalled_kept += 1
                self.warm.restore(warm)
                return plan
        return None

    def try_landings(self, pace: int, pp: PaceProblem, coarse: PaceProblem, start: Knot,
                     start_row: Trajectory, landings: list[Landing], lookahead: bool,
                     att: Attempt) -> PacePlan | None:
        """The pace certified with one landing candidate, or None."""
        margin = self.params.limits.angle_margin
        # On flat ground a knots-only solve first (its dense check tells whether the
        # path between the knots holds too); then the sampled problem, with growing angle
        # margins. On rough ground the knots-only plans lead into more dead ends.
        first = [] if att.mode.rough else [coarse]
        attempts = first + [pp] * self.params.pace.retries
        kept_out = False
        for k, problem in enumerate(attempts):
            if k > len(first):
                margin *= 3.0
            s = self.setting(pp, start, landings, margin, att, lookahead)
            try:
                sol = self.solve(problem, s, att)
            except NoSolutionFound as exc:
                att.failures.append(f"blocks {[ld.block for ld in landings]}: {exc}")
                if (feasible := getattr(exc, "feasible", None)) is not None:
                    att.stalled.append((pp, s, landings, feasible))  # certified as below
                return None
            plan, report = self.certify(pace, pp, sol, s, start_row, landings, att)
            if plan is not None:
                return plan
            if not kept_out and 8 in {v.invariant for v in report.violations}:
                # A leg in a block: once every candidate failed, this landing again with
                # the blocks near kept out of the tibias (from this solution).
                kept_out = True
                att.leg_in_block.append((landings, margin, lookahead, sol))
        return None

    def keep_out(self, pace: int, pp: PaceProblem, start: Knot, start_row: Trajectory,
                 landings: list[Landing], margin: float, att: Attempt, lookahead: bool
                 ) -> PacePlan | None:
        """The pace solved with ``pp``'s solid variant, the obstacle boxes near its legs
        kept out of their tibias at every path sample, and certified; or None."""
        twin = self.families.solid_twin(pp)
        obstacles = self.chooser.obstacles(start.feet, pp.swing, landings)
        if twin is None or not obstacles:
            return None
        s = self.setting(twin, start, landings, margin, att, lookahead, obstacles)
        self.solid_solves += 1
        try:
            sol = self.solve(twin, s, att)
        except NoSolutionFound as exc:
            att.failures.append(f"blocks {[ld.block for ld in landings]}, tibias kept out "
                                f"of {len(obstacles)} boxes: {exc}")
            return None
        plan, _ = self.certify(pace, twin, sol, s, start_row, landings, att)
        self.solid_successes += plan is not None
        return plan

    def certify(self, pace: int, pp: PaceProblem, sol: Solution, s: PaceSetting,
                start_row: Trajectory, landings: list[Landing], att: Attempt
                ) -> tuple[PacePlan | None, CheckReport]:
        """The solved pace's dense rows checked: the pace if they pass every invariant,
        the force bound and the stability margin (else None, the failure noted), and the
        checker's report."""
        rows, end = self.densify(pace, pp, sol, s)
        report = check_trajectory(Trajectory.concatenate([start_row, rows]),
                                  self.terrain, check_start=False, loads=self.params.loads)
        over = force_bound_breach(rows, self.params.loads,
                                  self.params.limits.max_actuator_force)
        if report.ok and over is None and report.min_margin_m >= (
                self.params.limits.stability_margin - 1e-9):
            self.warm.remember(pp, sol)
            return PacePlan(rows, end, att.intent.advance(s.start, end),
                            tuple(ld.box for ld in landings)), report
        why = "; ".join(report.problems) or over or "margin"
        att.failures.append(f"blocks {[ld.block for ld in landings]} failed the dense "
                            f"check: {why}")
        return None, report

    def densify(self, pace: int, pp: PaceProblem, sol: Solution, s: PaceSetting
                ) -> tuple[Trajectory, Knot]:
        """The solved pace's rows at Step/Deg resolution, and its end knot."""
        knots = dict(pp.decode(sol, s))
        lifted = np.ones(6, dtype=bool)
        lifted[list(pp.swing)] = False
        down = np.ones(6, dtype=bool)
        k1, k2, k3 = knots["raise"], knots["progress"], knots["lower"]
        k4, k5 = knots["angles"], knots["height"]
        rows = pace_rows(pace, [linear_segment("raise", s.start, k1, lifted),
                                linear_segment("progress", k1, k2, lifted),
                                linear_segment("lower", k2, k3, lifted, down),
                                turn_segment(k3, k4),
                                linear_segment("height", k4, k5, down)])
        return rows, k5
