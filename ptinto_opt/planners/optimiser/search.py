"""Best-first search over pace sequences: every planned pace is a node, and what may still
follow it (the next pace planned, again with Ipopt alone, or with other landings) waits in
one queue ordered by how far ahead it starts (its course's progress: the body x for a line
goal); a dead end sends the search back to the best alternative left, up to
``Search.window_paces`` paces back; where it would end blocked it widens once, to other
postures and directions (docs/optimiser.md, "Search").

Where every first plan works (flat, paper) the search takes exactly the greedy paces:
alternatives wait in the queue and are never tried.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.blockage import blocks_ahead, blocks_along
from ptinto_opt.planners.optimiser.course import LineCourse
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.pace import PacePlan, PacePlanner
from ptinto_opt.planners.optimiser.setting import STRAIGHT, Intent
from ptinto_opt.robot.geometry import STEP
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import Terrain

# The kinds of attempt at the pace after a node, in the order a node tries them.
FIRST, IPOPT, OTHER, POSTURE, VEER = "first", "ipopt", "other", "posture", "veer"


@dataclass(eq=False)
class Node:
    """A pace state: the end of pace ``depth`` (0: the rest pose before the first pace).

    ``rows``: the pace's states (the root's: the rest pose); ``short``: consecutive paces up
    to this one that advanced less than one Step; ``taken``: the landings of the paces
    planned from here so far (an alternative may not take them again); ``time``: what
    planning this pace took [s] (its failed tries included); ``score``: the course's
    progress at the end [m] (the body x for a line goal).
    """

    depth: int
    end: Knot
    rows: Trajectory
    parent: Node | None = None
    short: int = 0
    time: float = 0.0
    taken: set = field(default_factory=set)
    failure: str | None = None  # why the latest attempt from here failed
    score: float | None = None

    def __post_init__(self) -> None:
        if self.score is None:
            self.score = float(self.end.body[0])

    @property
    def x(self) -> float:
        return float(self.end.body[0])

    def last_row(self) -> Trajectory:
        return self.rows.slice(len(self.rows) - 1)

    def path(self) -> list[Node]:
        """The nodes from the root to this one."""
        out, n = [], self
        while n is not None:
            out.append(n)
            n = n.parent
        return out[::-1]

    def descends_from(self, other: Node) -> bool:
        n: Node | None = self
        while n is not None and n.depth > other.depth:
            n = n.parent
        return n is other


@dataclass(frozen=True)
class SearchEnd:
    """How the search ended: ``status`` (reached, blocked or paces_exhausted), ``reason``,
    the node whose path is the plan, and the search's counters."""

    status: str
    reason: str
    node: Node
    counters: dict


def plan_pace(planner: PacePlanner, pace: int, knot: Knot, start_row: Trajectory,
              exclude: frozenset = frozenset(), retry_on_failure: bool = True,
              solvers: tuple | None = None, posture: float = 1.0,
              intent: Intent = STRAIGHT) -> PacePlan:
    """A pace planned with each of ``solvers`` (default: the planner's) in turn until one
    advances at least ``retry_advance`` (the interior-point method, then Ipopt alone: their
    optima differ slightly, and the fast path gives up on candidates sooner); the best plan
    is kept. Without ``retry_on_failure`` a first solver that fails ends it
    (NoSolutionFound). ``exclude``, ``posture`` and ``intent``: as in
    PacePlanner.plan_pace."""
    best: PacePlan | None = None
    failure: NoSolutionFound | None = None
    for k, solver in enumerate(planner.solvers if solvers is None else solvers):
        if k and best is None and not retry_on_failure:
            break
        warm = planner.warm.snapshot()  # what the plans so far left, should they be kept
        try:
            plan = planner.plan_pace(pace, knot, start_row, solver, exclude, posture, intent)
        except NoSolutionFound as exc:
            failure = exc
            if best is not None:
                planner.warm.restore(warm)
            continue
        if best is None or plan.advance > best.advance:
            best = plan
        else:
            planner.warm.restore(warm)
        if best.advance >= planner.params.search.retry_advance:
            break
    if best is None:
        assert failure is not None
        raise failure
    return best


def veered(intent: Intent, angle: float) -> Intent:
    """``intent`` with its direction turned by ``angle`` [rad] (no direction: unchanged)."""
    d = intent.direction
    if d == (0.0, 0.0):
        return intent
    c, s = math.cos(angle), math.sin(angle)
    return Intent((c * d[0] - s * d[1], s * d[0] + c * d[1]), intent.turn_to,
                  intent.body_box)


def state_key(knot: Knot, depth: int, grid: float = 0.01) -> tuple:
    """Pace states closer than ``grid`` [m] in body position and every foot, with the same
    tripod to swing next, are one state (the search plans from the first only)."""
    q = np.round(np.concatenate([knot.body, knot.feet.ravel()]) / grid).astype(int)
    return (depth % 2, *q.tolist())


class PaceSearch:
    """The search of one run on one terrain (deterministic: the same terrain, start and
    parameters give the same plan on the same machine and BLAS)."""

    def __init__(self, planner: PacePlanner, terrain: Terrain, root: Node,
                 goal_x: float | None, max_paces: int,
                 on_pace: Callable[[int], None] | None = None,
                 on_final: Callable[[Node], None] | None = None, course=None):
        """``course``: the run's :mod:`.course` (default: the line ``goal_x`` along +x)."""
        self.planner, self.terrain = planner, terrain
        self.params = planner.params.search
        self.course = LineCourse(goal_x) if course is None else course
        self.max_paces = max_paces
        root.score = self.course.progress(root.end)
        self.on_pace, self.on_final = on_pace, on_final
        self.queue: list[tuple[float, int, Node, tuple[str, int]]] = []
        p = self.params  # the attempts a node makes, in order (push_next skips some)
        self.postures = p.posture_factors + p.wide_posture_factors
        self.veers = p.veer_angles + p.wide_veer_angles
        self.order = [(FIRST, 0), (IPOPT, 0)] + [(OTHER, k) for k in range(p.alternatives)] \
            + [(POSTURE, k) for k in range(len(p.posture_factors))] \
            + [(VEER, k) for k in range(len(p.veer_angles))]
        # What a node may also try once the search has widened (a sequence of its own).
        self.wide_order = [(POSTURE, k) for k in range(len(p.posture_factors),
                                                       len(self.postures))] \
            + [(VEER, k) for k in range(len(p.veer_angles), len(self.veers))]
        self.widened = False
        self.nodes = [root]  # every node kept (the live ones: the window root and its descendants)
        self.seq = 0  # queue tie-break: first come, first served
        self.window_root = root  # the newest node no re-plan may leave (its rows are final)
        self.best = root  # the node furthest ahead
        self.seen = {state_key(root.end, 0)}
        self.solves_at_best = self.spent()  # when the search last got further
        self.x_at_best = root.score
        self.t0 = time.perf_counter()
        # search_most_stuck: the most solves the search spent before getting further.
        self.counters = {"search_nodes": 1, "search_dead_ends": 0, "search_duplicates": 0,
                         "search_backtracks": 0, "search_most_stuck": 0,
                         "search_widened": False}
        self.push(root, FIRST)

    # -- the queue -----------------------------------------------------------------
    def push(self, node: Node, kind: str, variant: int = 0) -> None:
        """Queue an attempt at the pace after ``node``: the further ahead it starts, the
        sooner it is tried; Ipopt alone waits ``ipopt_delay`` behind, so that a cheaper
        alternative a pace back goes first."""
        p = self.params
        delay = {IPOPT: p.ipopt_delay, VEER: p.veer_delay}.get(kind, 0.0)
        key = node.score - delay - p.pace_cost * node.depth
        heapq.heappush(self.queue, (-key, self.seq, node, (kind, variant)))
        self.seq += 1

    def push_next(self, node: Node, kind: str, variant: int, failed: bool) -> None:
        """Queue the attempt that follows ``kind`` (``variant``) from ``node`` in its
        sequence: Ipopt alone after a first attempt that failed, then the other landings
        (while some were taken), the posture variants and the veering ones; or the next
        wide attempt."""
        order = self.order if (kind, variant) in self.order else self.wide_order
        for nxt in order[order.index((kind, variant)) + 1:]:
            if nxt[0] == IPOPT and not (kind == FIRST and failed
                                        and len(self.planner.solvers) > 1):
                continue
            if nxt[0] == OTHER and not node.taken:
                continue
            self.push(node, *nxt)
            return

    def pop(self) -> tuple[Node, str, int] | None:
        while self.queue:
            _, _, node, (kind, variant) = heapq.heappop(self.queue)
            if node is self.window_root or node.descends_from(self.window_root):
                return node, kind, variant
        return None

    # -- one attempt -----------------------------------------------------------------
    def attempt(self, node: Node, kind: str, variant: int) -> Node | None:
        """Plan the pace after ``node`` as ``kind`` says; the new node, or None (failed,
        a dead end or a state already planned from). Queues what may follow."""
        planner, pace = self.planner, node.depth + 1
        t = time.perf_counter()
        plan = None
        how: dict = {"solvers": planner.solvers[1:]} if kind == IPOPT else {
            "retry_on_failure": False}
        if kind == OTHER:
            how["exclude"] = frozenset(node.taken)
        elif kind == POSTURE:
            how["posture"] = self.postures[variant]
        intent = self.course.intent(node.end)
        if kind == VEER:  # another direction of movement (the paper's future work)
            intent = veered(intent, self.veers[variant])
        how["intent"] = intent
        try:
            plan = plan_pace(planner, pace, node.end, node.last_row(), **how)
        except NoSolutionFound as exc:
            node.failure = str(exc)
        if plan is not None:
            node.taken.add(plan.landing)
        self.push_next(node, kind, variant, plan is None)
        if plan is None:
            return None
        short = node.short + 1 if plan.advance < STEP else 0
        child = Node(pace, plan.end, plan.traj, node, short, time.perf_counter() - t,
                     score=self.course.progress(plan.end))
        if short >= self.params.short_limit:
            self.counters["search_dead_ends"] += 1
            node.failure = (f"{short} paces in a row advanced less than one Step")
            return None
        key = state_key(child.end, pace)
        if key in self.seen:
            self.counters["search_duplicates"] += 1
            return None
        self.seen.add(key)
        self.counters["search_nodes"] += 1
        return child

    # -- the run ---------------------------------------------------------------------
    def run(self) -> SearchEnd:
        if self.course.reached(self.best.end):
            return self.end("reached", self.best)
        tip: Node | None = self.window_root
        while True:
            got = self.pop()
            if got is None and self.widen():
                continue
            if got is None:
                return self.end("blocked", self.best, self.blocked_reason(
                    "every alternative within the window failed"))
            node, kind, variant = got
            if node is not tip:  # not the pace just planned: the search went back
                self.counters["search_backtracks"] += 1
            child = self.attempt(node, kind, variant)
            if child is None:
                if self.stuck_solves() > self.budget() and not self.widen():
                    return self.end("blocked", self.best, self.blocked_reason(
                        f"the search's budget of {self.budget()} solves without "
                        f"getting {100 * self.params.budget_progress:g} cm further ran out"))
                limit = self.params.time_limit_s
                if limit is not None and time.perf_counter() - self.t0 > limit:
                    return self.end("blocked", self.best, self.blocked_reason(
                        f"the wall-clock cap of {limit:g} s ran out"))
                continue
            tip = child
            if self.on_pace is not None:
                self.on_pace(child.depth)
            if child.score > self.best.score:
                self.best = child
            if child.score >= self.x_at_best + self.params.budget_progress:
                self.counters["search_most_stuck"] = max(self.counters["search_most_stuck"],
                                                         self.stuck_solves())
                self.solves_at_best, self.x_at_best = self.spent(), child.score
            if self.course.reached(child.end):
                return self.end("reached", child)
            if child.depth >= self.max_paces:
                return self.end("paces_exhausted", child)
            self.commit_window(child)
            self.nodes.append(child)
            self.push(child, FIRST)
            if self.widened:
                self.push(child, *self.wide_order[0])

    def widen(self) -> bool:
        """Widen the search once (``Search.wide_posture_factors``, ``wide_veer_angles``):
        every live node queues its wide attempts, and the budget starts afresh. False
        when it has widened already or has nothing to widen with."""
        if self.widened or not self.wide_order:
            return False
        self.widened = True
        for n in self.nodes:  # the live ones: commit_window keeps the list so
            self.push(n, *self.wide_order[0])
        self.solves_at_best = self.spent()
        self.counters["search_widened"] = True
        return True

    def budget(self) -> int:
        """The solves the search may spend without getting further: ``solve_budget``,
        ``wide_budget`` once widened."""
        return self.params.wide_budget if self.widened else self.params.solve_budget

    def spent(self) -> int:
        """Solves so far as the budget counts them: an Ipopt solve as
        ``ipopt_solve_cost``."""
        p = self.planner
        return p.solves + (self.params.ipopt_solve_cost - 1) * p.ipopt_solves

    def stuck_solves(self) -> int:
        """Solves since the search last got ``budget_progress`` further ahead."""
        return self.spent() - self.solves_at_best

    def commit_window(self, tip: Node) -> None:
        """Make final the paces more than ``window_paces`` behind ``tip``."""
        depth = tip.depth - self.params.window_paces
        if depth <= self.window_root.depth:
            return
        n = tip
        while n.depth > depth:
            n = n.parent
        final = n.path()[1:]  # the window root went out when it became the root
        for m in final:
            if self.on_final is not None:
                self.on_final(m)
        # The rows before the new window root are out: only its last row stays, for the next
        # pace's continuity, and the queue forgets what lies outside the window.
        n.rows = Trajectory.concatenate([n.last_row()])  # a copy: a slice keeps all
        n.parent = None
        self.window_root = n
        if not (self.best is n or self.best.descends_from(n)):
            self.best = tip
        self.queue = [e for e in self.queue if e[2] is n or e[2].descends_from(n)]
        heapq.heapify(self.queue)
        self.nodes = [m for m in self.nodes if m is n or m.descends_from(n)]

    def end(self, status: str, node: Node, reason: str | None = None) -> SearchEnd:
        if status == "reached":
            reason = self.course.reached_reason(node.end, node.depth or None)
        elif status == "paces_exhausted":
            reason = self.course.exhausted_reason(self.max_paces, node.end)
        counters = dict(self.counters, search_solves_since_best=self.stuck_solves())
        return SearchEnd(status, reason, node, counters)

    def blocked_reason(self, why: str) -> str:
        """Where the search got furthest, what lies there, and why it stopped."""
        n = self.best
        last = f"; last failure there: {n.failure}" if n.failure else ""
        if self.widened:
            why += " (after widening to other postures and directions, with a fresh budget)"
        if isinstance(self.course, LineCourse):
            furthest, there = f"furthest body x = {n.x:.3f} m", blocks_ahead(self.terrain,
                                                                            n.end)
        else:
            furthest = f"furthest along the way at {self.course.where(n.end)}"
            there = blocks_along(self.terrain, n.end, self.course.intent(n.end).direction)
        return (f"{why}: {furthest} (pace {n.depth}); "
                f"{there}; {self.stuck_solves()} solves (an "
                f"Ipopt solve counting {self.params.ipopt_solve_cost}) since the search last "
                f"got further (budget {self.budget()}), "
                f"{self.planner.solves} in all{last}")
