"""The records of one attempt at a pace: what it asks (:class:`PaceRequest`), how its
solves run (:class:`Mode`), what its solves leave for the next (:class:`Attempt`) and what
it returns (:class:`PacePlan`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ptinto_opt.errors import NoSolutionFound
from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.setting import STRAIGHT, Intent
from ptinto_opt.planners.optimiser.solvers import Solution, Solver
from ptinto_opt.robot.trajectory import Trajectory


@dataclass(frozen=True)
class Mode:
    """How one attempt at a pace solves: ``solver`` for every solve, ``exclude``: the
    landings (as in :attr:`PacePlan.landing`) it may not take; ``rough``: blocks of
    different heights lie ahead (set from the terrain); ``posture``: the factor of the
    posture weight (the search's posture variants)."""

    solver: Solver
    exclude: frozenset = frozenset()
    rough: bool = False
    posture: float = 1.0

    @property
    def warm_across(self) -> bool:
        """Whether solves may start from the last paces' solutions: on flat ground, with
        the interior-point method (a primal start alone, what Ipopt takes, converges
        slower than a fresh interior guess), and not while a landing is excluded."""
        return not self.rough and self.solver.takes_multipliers and not self.exclude


@dataclass(frozen=True)
class PaceRequest:
    """What an attempt at a pace asks of :meth:`.pace.PacePlanner.plan_request`.

    Attributes:
        fallback: plan with the solvers after the first alone (else with all of them in
            turn, the first one's failure ending the attempt).
        exclude: landings (as in :attr:`PacePlan.landing`) it may not take.
        posture: the factor of the posture weight.
        intent: where the pace goes.
        look_lift: the cap of the look-ahead's lift [m] (None: ``PaceParams.max_look_lift``).
        swing: the legs that swing (0-based; one, two or a tripod), None: the pace
            number's tripod.
    """

    fallback: bool = False
    exclude: frozenset = frozenset()
    posture: float = 1.0
    intent: Intent = STRAIGHT
    look_lift: float | None = None
    swing: tuple[int, ...] | None = None


@dataclass(frozen=True)
class PacePlan:
    """A certified pace: its dense rows, its end pose and the body's advance [m]."""

    traj: Trajectory
    end: Knot
    advance: float
    landing: tuple = ()  # the landing boxes taken (what a re-plan may exclude)


PLAIN = PaceRequest()  # the planner's solvers in turn, nothing excluded, along its intent


class PaceFailure(NoSolutionFound):
    """No optimal candidate certified; ``reserve``: a pace certified from a solve that
    stopped on a feasible iterate short of optimality (None: none), which the search keeps
    for when the state's other expansions fail, so that no feasible candidate is
    dropped."""

    def __init__(self, message: str, reserve: PacePlan | None = None):
        super().__init__(message)
        self.reserve = reserve


@dataclass
class Attempt:
    """One attempt's mode and the latest solution of its pace (the next solve's start)."""

    mode: Mode
    look_lift: np.ndarray  # the look-ahead lift of each foot it lifts [m]: one per pace
    intent: Intent = STRAIGHT
    latest: Solution | None = None
    failures: list[str] = field(default_factory=list)
    second_opinions: int = 0  # Ipopt solves of the method's failures (SolverParams' budget)
    # Candidates whose plain solution put a leg in a block: (landings, angle margin,
    # look-ahead, that solution), solved again with the tibias kept out if all fail.
    leg_in_block: list = field(default_factory=list)
    # Solves that stalled on a feasible iterate (not optimal): (pace problem, setting,
    # landings, that iterate), certified after every other candidate failed, so none is
    # dropped.
    stalled: list = field(default_factory=list)
