"""The search over pace sequences: a weighted A* over pace states (docs/optimiser.md,
"Search").

- **States**: the end of a planned pace (:class:`Node`); states alike within
  ``Search.merge_grid`` with the same swing set next are one (:func:`state_key`).
- **Successors**: each state's expansions (:mod:`.expansions`), declared as data and
  tried in their order (an expansion with a gait rule: each of its swing sets in turn),
  one queue entry per state at a time; once widened, each state also works through the
  wide expansions.
- **Priority** (paces, lowest first): ``f = paces + weight * paces_left +
  solve_weight * extra_solves``, paces_left the course's way to go over
  :data:`~.params.PACE_REACH`; ties first come, first served.
- **Termination**: ``reached`` at the first state that reaches the goal;
  ``paces_exhausted`` at the pace limit; ``blocked`` when the budget of solves without
  progress is spent (once widened), the queue is empty, or the wall clock runs out. The
  plan is then the path to the state furthest ahead.

Where every first plan works (flat, paper) the search takes exactly the greedy paces:
the other expansions wait in the queue and are never tried.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.attempt import PacePlan, PaceRequest
from ptinto_opt.planners.optimiser.blockage import blocks_ahead, blocks_along
from ptinto_opt.planners.optimiser.course import LineCourse
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.expansions import RESERVED, Expansion
from ptinto_opt.planners.optimiser.pace import PacePlanner
from ptinto_opt.planners.optimiser.params import PACE_REACH
from ptinto_opt.planners.optimiser.setting import Intent
from ptinto_opt.planners.optimiser.swing_sets import gait_sets, next_swing
from ptinto_opt.robot.geometry import STEP, TRIPODS
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import Terrain

BASE, WIDE = 0, 1  # a state's two lists of expansions


@dataclass(eq=False)
class Node:
    """A pace state: the end of pace ``depth`` (0: the rest pose before the first pace).

    ``rows``: the pace's states (the root's: the rest pose); ``short``: consecutive paces up
    to this one that advanced less than one Step; ``taken``: the landings of the paces
    planned from here so far (an alternative may not take them again); ``time``: what
    planning this pace took [s] (its failed tries included); ``score``: the course's
    progress at the end [m] (the body x for a line goal); ``swing``: the legs the pace
    swung (0-based; None at a root); ``next_swing``: the set it swings next unless an
    expansion asks for another (default TRIPODS[depth % 2]); ``reserve``: see RESERVED.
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
    swing: tuple[int, ...] | None = None
    next_swing: tuple[int, ...] | None = None
    reserve: tuple[PacePlan, tuple[int, ...]] | None = None  # a pace and its swing set

    def __post_init__(self) -> None:
        if self.score is None:
            self.score = float(self.end.body[0])
        if self.next_swing is None:
            self.next_swing = TRIPODS[self.depth % 2]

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


def veered(intent: Intent, angle: float) -> Intent:
    """``intent`` with its direction turned by ``angle`` [rad] (no direction: unchanged)."""
    d = intent.direction
    if d == (0.0, 0.0):
        return intent
    c, s = math.cos(angle), math.sin(angle)
    return Intent((c * d[0] - s * d[1], s * d[0] + c * d[1]), intent.turn_to,
                  intent.body_box)


def state_key(knot: Knot, swing: tuple[int, ...], grid: float) -> tuple:
    """Pace states whose body position and every foot round to the same cells of
    ``grid`` [m] (``Search.merge_grid``), with the same set ``swing`` (0-based legs) to
    swing next, are one state (the search plans from the first only)."""
    q = np.round(np.concatenate([knot.body, knot.feet.ravel()]) / grid).astype(int)
    return (tuple(swing), *q.tolist())


class PaceSearch:
    """The search of one run on one terrain (deterministic: the same terrain, start and
    parameters give the same plan on the same machine and BLAS).

    The planner is anything with :class:`~.pace.PacePlanner`'s ``plan_request``,
    ``spent``, ``has_fallback``, ``any_swing``, ``solves`` and ``params`` (the tests drive
    the search with a fake one)."""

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
        self.queue: list[tuple[float, int, Node, int, int, int]] = []
        self.lists = (self.params.expansions, self.params.wide_expansions)
        self.per_metre = self.params.weight / PACE_REACH  # priority per metre to go
        self.widened = False
        self.nodes = [root]  # every node kept (the live ones: the window root and its descendants)
        self.seq = 0  # queue tie-break: first come, first served
        self.window_root = root  # the newest node no re-plan may leave (its rows are final)
        self.best = root  # the node furthest ahead
        self.seen = {state_key(root.end, root.next_swing, self.params.merge_grid)}
        self.solves_at_best = self.spent()  # when the search last got further
        self.x_at_best = root.score
        self.t0 = time.perf_counter()
        # search_most_stuck: the most solves the search spent before getting further.
        self.counters = {"search_nodes": 1, "search_dead_ends": 0, "search_duplicates": 0,
                         "search_backtracks": 0, "search_most_stuck": 0,
                         "search_widened": False}
        self.push_from(root, BASE, -1, failed=False)

    # -- the queue -----------------------------------------------------------------
    def priority(self, node: Node, expansion: Expansion) -> float:
        """f = paces + weight * paces_left + solve_weight * extra_solves [paces], the
        paces left being the way to go over PACE_REACH (the course's progress counts up
        to the goal, so the way to go is its negation, up to a constant)."""
        return (node.depth - self.per_metre * node.score
                + self.params.solve_weight * expansion.extra_solves)

    def push_from(self, node: Node, which: int, index: int, failed: bool,
                  member: int = 0) -> None:
        """Queue ``node``'s next attempt after set ``member`` of its expansion ``index`` in
        its list ``which``: the expansion's next swing set, else the first set of the
        first expansion after it that applies (``failed``: whether that attempt planned no
        pace)."""
        expansions = self.lists[which]
        if index >= 0 and member + 1 < len(self.swing_sets(node, expansions[index])):
            self.push(node, which, index, member + 1)
            return
        for k in range(index + 1, len(expansions)):
            if expansions[k].applies(failed, bool(node.taken), self.planner.has_fallback,
                                     self.planner.any_swing, node.reserve is not None) \
                    and self.swing_sets(node, expansions[k]):
                self.push(node, which, k, 0)
                return

    def push(self, node: Node, which: int, k: int, member: int) -> None:
        """Queue ``node``'s attempt with swing set ``member`` of its expansion ``k``."""
        heapq.heappush(self.queue, (self.priority(node, self.lists[which][k]), self.seq,
                                    node, which, k, member))
        self.seq += 1

    def pop(self) -> tuple[Node, int, int, int] | None:
        while self.queue:
            _, _, node, which, k, member = heapq.heappop(self.queue)
            if node is self.window_root or node.descends_from(self.window_root):
                return node, which, k, member
        return None

    def swing_sets(self, node: Node, expansion: Expansion) -> tuple[tuple[int, ...], ...]:
        """The swing sets an expansion tries from a node.

        Args:
            node: the pace state.
            expansion: its expansion.

        Returns:
            The sets (0-based legs), one attempt each, in turn: the node's next set, or
            those of the expansion's gait rule (:func:`~.swing_sets.gait_sets`, front
            legs first along the course's direction); empty where the rule gives none.
        """
        if expansion.gait is None:
            return (node.next_swing,)
        d = self.course.intent(node.end).direction
        ahead = 0.0 if d == (0.0, 0.0) else math.atan2(d[1], d[0]) - node.end.yaw
        return gait_sets(expansion.gait, node.swing, node.next_swing, node.end.feet,
                         node.end.body[:2], ahead)

    # -- one attempt -----------------------------------------------------------------
    def request(self, node: Node, expansion: Expansion,
                swing: tuple[int, ...] | None = None) -> PaceRequest:
        """The pace request ``expansion`` makes from ``node`` swinging ``swing`` (None: the
        node's next set); the pace number's tripod is not named (the planner's own)."""
        swing = node.next_swing if swing is None else swing
        named = None if swing == TRIPODS[node.depth % 2] else swing
        intent = self.course.intent(node.end)
        if expansion.veer:  # another direction of movement (the paper's future work)
            intent = veered(intent, expansion.veer)
        return PaceRequest(fallback=expansion.solvers == "fallback",
                           exclude=frozenset(node.taken) if expansion.exclude_taken
                           else frozenset(), posture=expansion.posture, intent=intent,
                           look_lift=expansion.look_lift, swing=named)

    def attempt(self, node: Node, which: int, k: int, member: int = 0) -> Node | None:
        """Plan the pace after ``node`` as its expansion ``k`` of list ``which`` asks, with
        that expansion's swing set ``member``; the new node, or None (failed, a dead end
        or a state already planned from). Queues the node's next attempt."""
        pace = node.depth + 1
        t = time.perf_counter()
        plan = None
        expansion = self.lists[which][k]
        swing = self.swing_sets(node, expansion)[member]
        try:
            if expansion.when != RESERVED:
                plan = self.planner.plan_request(pace, node.end, node.last_row(),
                                                 self.request(node, expansion, swing))
            else:  # taken as it is, unsolved
                (plan, swing), node.reserve = node.reserve, None
        except NoSolutionFound as exc:
            node.failure = str(exc)
            if node.reserve is None and (kept := getattr(exc, "reserve", None)) is not None:
                node.reserve = (kept, swing)
        if plan is not None:
            node.taken.add(plan.landing)
        self.push_from(node, which, k, plan is None, member)
        if plan is None:
            return None
        short = node.short + 1 if plan.advance < STEP else 0
        child = Node(pace, plan.end, plan.traj, node, short, time.perf_counter() - t,
                     score=self.course.progress(plan.end), swing=swing,
                     next_swing=next_swing(swing))
        if short >= self.params.short_limit:
            self.counters["search_dead_ends"] += 1
            node.failure = (f"{short} paces in a row advanced less than one Step")
            return None
        key = state_key(child.end, child.next_swing, self.params.merge_grid)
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
            node, which, k, member = got
            if node is not tip:  # not the pace just planned: the search went back
                self.counters["search_backtracks"] += 1
            child = self.attempt(node, which, k, member)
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
            self.push_from(child, BASE, -1, failed=False)
            if self.widened:
                self.push_from(child, WIDE, -1, failed=False)

    def widen(self) -> bool:
        """Widen the search once (``Search.wide_expansions``): every live node queues its
        wide expansions, and the budget starts afresh. False when it has widened already
        or has nothing to widen with."""
        if self.widened or not self.lists[WIDE]:
            return False
        self.widened = True
        for n in self.nodes:  # the live ones: commit_window keeps the list so
            self.push_from(n, WIDE, -1, failed=False)
        self.solves_at_best = self.spent()
        self.counters["search_widened"] = True
        return True

    def budget(self) -> int:
        """The solves the search may spend without getting further: ``Search.budget``,
        ``wide_budget`` once widened."""
        return self.params.wide_budget if self.widened else self.params.budget

    def spent(self) -> int:
        """Solves so far as the budget counts them (the planner's ``spent``)."""
        return self.planner.spent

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
        cost = self.planner.params.solver.ipopt_solve_cost
        return (f"{why}: {furthest} (pace {n.depth}); "
                f"{there}; {self.stuck_solves()} solves (an "
                f"Ipopt solve counting {cost}) since the search last "
                f"got further (budget {self.budget()}), "
                f"{self.planner.solves} in all{last}")
