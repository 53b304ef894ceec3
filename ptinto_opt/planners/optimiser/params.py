"""The optimiser's parameters, by concern: what shapes the NLP, the per-solve limits, how
one pace is planned, the search over paces, the routes and the solvers;
:class:`PlannerParams` holds one of each."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from ptinto_opt.planners.optimiser.expansions import EXPANSIONS, WIDE_EXPANSIONS, Expansion
from ptinto_opt.statics.loads import Loads

OBJECTIVES = ("progress", "work")
# [m] The kinematic stride limit (0.9314 m: docs/optimiser.md, results/kinematic_limit.json)
# rounded up: no pace of the level body advances further, so the way to go over it never
# overestimates the paces left.
PACE_REACH = 0.94


@dataclass(frozen=True)
class Formulation:
    """What shapes a pace NLP (so it keys the cache of built problems).

    samples: path samples per linear segment (raise, progress, lower, look-ahead) at
        which the constraints are imposed (the knot at the end included).
    w_progress: weight of the body's advance over the pace [1/m] (minimised: -progress).
    w_lookahead: weight of the next pace's possible advance [1/m].
    w_travel: weight of the squared body and swing-foot travel [1/m^2].
    w_lateral: weight of the body's squared drift from its start y [1/m^2].
    statics: the variant with PTINTO.md section 8 at every path sample: the payload in
        the centre of mass, the hip and knee actuator forces bounded (by
        ``Limits.max_actuator_force``), their work available to the objective.
    objective: ``progress`` (the body's advance, as above) or ``work`` (the same, less
        ``w_work`` times the pace's actuator work; needs ``statics``).
    w_work: weight of the pace's actuator work in the ``work`` objective [1/J].
    heading: the variant for any heading and direction of travel: the start's yaw and
        the pace's direction are parameters (without it, the body faces +x and walks
        along it).
    turning: the heading variant whose progress section also turns the body about its
        Lz, to the pace's turn target.
    w_turn: weight of the squared distance of the end heading from the turn target
        [1/rad^2].
    solid: whether the problems keep tibias out of obstacle boxes at every path sample
        (docs/optimiser.md); the planner solves the variant with ``solid=True`` again for
        a candidate whose plain solution put a leg in a block, the record as given
        elsewhere.
    obstacle_slots: obstacle boxes (each for one leg) of a solid problem (0: the planner
        chooses none).
    solid_sharpness: sharpness of the smooth maximum over the separating axes [1/m]: the
        constraint is conservative by at most log(6) / this (~6 mm).
    """

    samples: int = 2
    w_progress: float = 1.0
    w_lookahead: float = 1.0
    w_travel: float = 0.01
    w_lateral: float = 1.0
    statics: bool = False
    objective: str = "progress"
    w_work: float = 0.002
    heading: bool = False
    turning: bool = False
    w_turn: float = 10.0
    solid: bool = False
    obstacle_slots: int = 4
    solid_sharpness: float = 300.0

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise ValueError(f"samples must be at least 1, got {self.samples}")
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.objective == "work" and not self.statics:
            raise ValueError("the work objective needs the statics variant")
        if self.obstacle_slots < 0 or self.solid_sharpness <= 0:
            raise ValueError("obstacle_slots must be at least 0 and solid_sharpness positive")


@dataclass(frozen=True)
class Limits:
    """Bounds set per solve.

    angle_margin: margin kept from every Table I limit at the knots [rad] (a retry
        triples it).
    stability_margin: static stability margin the CoM keeps inside the support polygon
        through every section [m] (PTINTO: 5 cm).
    knot_stability_extra: extra margin demanded at the knots, so that the dense path
        between knots keeps ``stability_margin`` [m].
    max_swing_rise: the most a swing foot may rise above its least height [m].
    max_tilt: bound of the body's roll and pitch after the angles section [rad].
    max_height_move: bound of the height section's move along Lz [m].
    max_look_advance: bound of the look-ahead's advance [m].
    max_actuator_force: bound of |F| of every hip and knee actuator [N] (None: none; a
        bound plans with the statics variant, :attr:`Formulation.statics`).
    max_turn: the most a turning pace may turn the body about its Lz [rad].
    obstacle_margin: clearance a tibia keeps from its obstacle boxes [m] (on top of the
        smooth maximum's conservatism).
    obstacle_rise: a block is an obstacle box of a leg only where its top lies more than
        this above the leg's lowest foot height of the pace [m]; lower blocks are left to
        the dense check (docs/optimiser.md: few tibias enter them), so that the problems
        there (paper's, whose highest rise is 20 cm) stay the plain ones.
    """

    angle_margin: float = 0.001  # ~0.06 deg
    stability_margin: float = 0.05
    knot_stability_extra: float = 0.005
    max_swing_rise: float = 0.6
    max_tilt: float = 0.35
    max_height_move: float = 0.5
    max_look_advance: float = 1.5
    max_actuator_force: float | None = None
    max_turn: float = 0.35
    obstacle_margin: float = 0.005
    obstacle_rise: float = 0.2


@dataclass(frozen=True)
class PaceParams:
    """How one pace is planned: its landing candidates, lifts, posture weight, retries and
    warm starts.

    landing_edge_margin: distance kept between a landing footprint and its block's
        edges [m].
    clearance: height the swing foot keeps above the highest block its footprint sweeps
        over [m].
    min_lift: least lift of a swing foot above its lift-off block, also demanded of the
        next pace's swing feet in the look-ahead, on flat ground [m].
    min_lift_rough: the same where blocks of different heights lie ahead [m].
    look_reach_x: how far ahead of each next-pace swing foot the look-ahead lift clears
        the blocks [m].
    max_look_lift: cap of that lift (beyond PTinto's reach anyway) [m].
    max_clear_height: blocks more than this above a swing foot [m] are beyond any swing:
        the free-landing solve does not demand to clear them (the landing candidates
        fail on them instead), so a foot beside a wall still finds where it wants to go.
    max_reach_x: farthest a swing foot may land ahead of its lift-off point [m].
    max_reach_y: sideways reach of the first, free-landing solve [m] (the candidate solves
        then let the foot use its whole flat block top).
    max_reach_back: how far behind its lift-off point a swing foot may land [m].
    guess_advance: body advance of the initial guess of a pace [m] (the swing feet's guess
        lands twice as far ahead).
    w_mid: weight of the squared distance of the end angles from mid-range, normalised by
        the half-range, where the ground ahead is flat.
    w_mid_rough: the same where blocks of different heights lie ahead (within 2 m).
    retries: attempts to certify a pace, each with a larger angle margin.
    max_candidates: landing candidate sets tried per pace.
    warm_across_tol: a pace on flat ground whose start parameters each lie within this
        [m, rad] of those of the last pace of either tripod (the other tripod's mirrored),
        moved with the body, starts its solve from that pace's solution and multipliers,
        moved likewise (negative: never).
    predict_landing: on flat ground, take the landing blocks from the previous pace of the
        same tripod (on its first pace, a guess ahead of each foot) instead of a first
        free-landing solve.
    """

    landing_edge_margin: float = 0.03
    clearance: float = 0.01
    min_lift: float = 0.01
    min_lift_rough: float = 0.02
    look_reach_x: float = 0.8
    max_look_lift: float = 0.5
    max_clear_height: float = 1.0
    max_reach_x: float = 1.5
    max_reach_y: float = 0.1
    max_reach_back: float = 0.1
    guess_advance: float = 0.15
    w_mid: float = 0.002
    w_mid_rough: float = 0.05
    retries: int = 3
    max_candidates: int = 12
    warm_across_tol: float = 0.15
    predict_landing: bool = True


@dataclass(frozen=True)
class Search:
    """The weighted A* over pace states (docs/optimiser.md, "Search"): its priority, its
    successors, its window and when it ends.

    weight: w of the priority f = paces + w * paces_left + solve_weight * extra_solves,
        where paces_left is the way to go over :data:`PACE_REACH` (the most one pace
        advances the body): 1 is A* (fewest paces), larger is greedier. At 9.4 a pace
        of the path is worth 10 cm of progress, so that a path that creeps (paces of a
        few cm) waits behind the alternatives of the paces before it.
    solve_weight: paces of priority per solve of an expansion's ``extra_solves``.
    expansions: the successors a pace state tries, in order (:mod:`.expansions`).
    wide_expansions: what every pace state within the window may also try once the
        search has widened (where it would end ``blocked``: its budget spent, or nothing
        left to try; once per run); empty: it never widens.
    budget: solves (an Ipopt solve counting ``SolverParams.ipopt_solve_cost``) the search
        may spend without getting ``budget_progress`` further than it ever was; then it
        widens, or ends ``blocked``.
    wide_budget: the same budget, afresh, once widened.
    budget_progress: the advance of the furthest progress that renews the budget [m].
    short_limit: consecutive paces advancing less than one Step that make a dead end.
    merge_grid: pace states whose body and every foot round to the same cells of this
        grid [m], with the same swing set next, are one state (the search plans from the
        first only): the resolution of its closed list.
    window_paces: the recent paces a run keeps in memory, which a re-plan may still
        revisit; older rows are final (streamed out when the run has a sink). At least 2.
    max_paces: paces before the run ends as ``paces_exhausted``.
    time_limit_s: optional wall-clock cap of the search [s] (None: none; when it ends a
        run, the reason says so; the plan then depends on the machine's speed).
    """

    weight: float = 9.4
    solve_weight: float = 1.0 / 3.0
    expansions: tuple[Expansion, ...] = EXPANSIONS
    wide_expansions: tuple[Expansion, ...] = WIDE_EXPANSIONS
    budget: int = 600
    wide_budget: int = 1800
    budget_progress: float = 0.1
    short_limit: int = 2
    merge_grid: float = 0.01
    window_paces: int = 10
    max_paces: int = 40
    time_limit_s: float | None = None

    def __post_init__(self) -> None:
        if self.weight < 1.0 or self.solve_weight < 0.0:
            raise ValueError(f"weight must be at least 1 and solve_weight at least 0, got "
                             f"{self.weight} and {self.solve_weight}")
        if not self.expansions:
            raise ValueError("the search needs at least one expansion")
        if self.short_limit < 1 or self.budget < 0 or self.wide_budget < 0:
            raise ValueError("budget and wide_budget must be at least 0, short_limit at "
                             "least 1")
        if not self.merge_grid > 0.0:
            raise ValueError(f"merge_grid must be positive, got {self.merge_grid}")
        if self.window_paces < 2:
            raise ValueError(f"window_paces must be at least 2, got {self.window_paces}")


@dataclass(frozen=True)
class Routing:
    """routes: steer by a route over the grid (:mod:`ptinto_opt.navigation.routes`),
        around what the robot neither climbs nor fits past; a line goal whose route is the
        straight way along +x is walked as without routes. False: straight to the goal
        (the obstacle families measure crossing, not going around).
    reroutes: how often a blocked run routes again from where it got furthest, without
        the stretch ahead of it at the heading that failed (at every heading where it
        failed again).
    """

    routes: bool = True
    reroutes: int = 2


SOLVER_NAMES = ("ipm", "ipopt")


@dataclass(frozen=True)
class SolverParams:
    """sequence: the solvers a pace is planned with, in turn (``"ipm"``: the dense
        interior-point method on compiled evaluations; ``"ipopt"``): the next one plans
        the pace again where the one before could not, or advanced less than
        ``retry_advance``, and the better plan is kept.
    ipopt_max_iter: iteration cap of one Ipopt solve.
    ipm_max_iter: iteration cap of one interior-point solve (a solve that reaches it on a
        feasible iterate keeps that iterate where Ipopt gives nothing better).
    retry_advance: a pace planned by the first solver that advances less than this [m] is
        planned again with the next (the better is kept).
    second_opinions: Ipopt solves, per attempt at a pace with the interior-point method,
        of problems the method failed on (every failure but empty bounds, which prove
        infeasibility: :attr:`~.solvers.ipm.IPMResult.infeasible`), from the same start.
        The budget bounds the Ipopt time of an attempt on rough ground, where most
        candidates fail (an Ipopt solve costs several interior-point solves). 0: none.
    ipopt_solve_cost: what one Ipopt solve counts in the search's budget (it takes several
        times an interior-point solve's time), so that the budget bounds the time too.
    """

    sequence: tuple[str, ...] = ("ipm", "ipopt")
    ipopt_max_iter: int = 100
    ipm_max_iter: int = 60
    retry_advance: float = 0.01
    second_opinions: int = 2
    ipopt_solve_cost: int = 3

    def __post_init__(self) -> None:
        if self.second_opinions < 0 or self.ipopt_solve_cost < 1 or self.ipm_max_iter < 1:
            raise ValueError("second_opinions must be at least 0, ipopt_solve_cost and "
                             "ipm_max_iter at least 1")
        bad = [s for s in self.sequence if s not in SOLVER_NAMES]
        if bad or not self.sequence:
            raise ValueError(f"solvers must be a non-empty sequence of {SOLVER_NAMES}, got "
                             f"{self.sequence!r}")

    @property
    def dense_evals(self) -> bool:
        """Whether the problems need the interior-point method's compiled evaluations."""
        return "ipm" in self.sequence


@dataclass(frozen=True)
class PlannerParams:
    """Every tunable number of the optimising planner (SI units), by concern, and the
    loads it plans for (PTINTO.md section 8: the payload counts in its stability margin)."""

    formulation: Formulation = field(default_factory=Formulation)
    limits: Limits = field(default_factory=Limits)
    pace: PaceParams = field(default_factory=PaceParams)
    search: Search = field(default_factory=Search)
    routing: Routing = field(default_factory=Routing)
    solver: SolverParams = field(default_factory=SolverParams)
    loads: Loads = field(default_factory=Loads)

    @property
    def problem_formulation(self) -> Formulation:
        """The formulation the pace problems are built with: the statics variant where a
        payload, a force bound or the work objective asks for it."""
        wanted = (self.formulation.statics or self.loads.payload_kg > 0
                  or self.limits.max_actuator_force is not None)
        return replace(self.formulation, statics=True) if wanted else self.formulation
