"""The search's successors, declared as data: each :class:`Expansion` says when it applies
to a pace state, the pace request it makes, and what it costs in solves beyond a first
attempt (docs/optimiser.md, "Search").

A pace state tries its expansions in the order of a list (:data:`EXPANSIONS`; once the
search has widened, :data:`WIDE_EXPANSIONS` too), one at a time: each queued entry is the
state's next expansion that applies.
"""

from __future__ import annotations

from dataclasses import dataclass

from ptinto_opt.planners.optimiser.swing_sets import GAITS, RIPPLE, TRIPOD, WAVE

ALWAYS = "always"
AFTER_FAILURE = "after_failure"  # the state's previous expansion planned no pace
AFTER_A_PACE = "after_a_pace"  # some pace was planned from the state already
# The state holds a reserved pace (certified from a solve that stopped on a feasible
# iterate short of optimality: attempt.PaceFailure): the expansion takes it, unsolved.
RESERVED = "reserved"
WHEN = (ALWAYS, AFTER_FAILURE, AFTER_A_PACE, RESERVED)
SOLVERS = ("all", "fallback")


@dataclass(frozen=True)
class Expansion:
    """One kind of successor of a pace state.

    Attributes:
        name: what the search's counters and docs call it.
        when: ``always``; ``after_failure``: only when the state's previous expansion in
            its list planned no pace; ``after_a_pace``: only when a pace was planned from
            the state already (its landings are then excluded, if ``exclude_taken``);
            ``reserved``: only when the state holds a reserved pace, which it takes.
        solvers: ``all``: the planner's solvers in turn, the first one's failure ending
            the attempt; ``fallback``: the solvers after the first alone (Ipopt), where the
            planner has more than one (else the expansion never applies).
        exclude_taken: the landings of the paces already planned from the state may not
            be taken again.
        posture: the factor of the posture weight (1: the planner's own).
        veer: the course's direction turned by this angle [rad] (0: along the course).
        look_lift: the cap of the look-ahead's lift [m] (None: ``PaceParams.max_look_lift``).
        gait: the swing sets it tries, one attempt each in turn: None, the state's own
            next set (after a pace swinging S, the set ``swing_sets.next_swing`` gives);
            else a rule of ``swing_sets.gait_sets`` (``tripod``, ``ripple``, ``wave``),
            which applies only where the planner plans any swing set and the rule gives
            the state a set.
        extra_solves: what the expansion costs beyond a first attempt, in solves as the
            budget counts them; the search's priority adds ``Search.solve_weight`` paces
            per solve of it.
    """

    name: str
    when: str = ALWAYS
    solvers: str = "all"
    exclude_taken: bool = False
    posture: float = 1.0
    veer: float = 0.0
    look_lift: float | None = None
    gait: str | None = None
    extra_solves: float = 0.0

    def __post_init__(self) -> None:
        if self.when not in WHEN:
            raise ValueError(f"an expansion's when must be one of {WHEN}, got {self.when!r}")
        if self.solvers not in SOLVERS:
            raise ValueError(f"an expansion's solvers must be one of {SOLVERS}, got "
                             f"{self.solvers!r}")
        if self.gait is not None and self.gait not in GAITS:
            raise ValueError(f"an expansion's gait must be None or one of {GAITS}, got "
                             f"{self.gait!r}")
        if self.posture <= 0.0 or self.extra_solves < 0.0:
            raise ValueError("an expansion's posture must be positive and its extra_solves "
                             "at least 0")

    def applies(self, previous_failed: bool, planned_from: bool, fallback: bool,
                any_swing: bool, reserved: bool = False) -> bool:
        """Whether it applies to a state (a gait rule's also needs a set for it).

        Args:
            previous_failed: the state's previous expansion in the list planned no pace.
            planned_from: a pace was planned from the state already.
            fallback: the planner has solvers after its first.
            any_swing: the planner plans any swing set (else only the pace number's
                tripod).
            reserved: the state holds a reserved pace.
        """
        if self.when == RESERVED:
            return reserved
        if self.solvers == "fallback" and not fallback:
            return False
        if self.gait is not None and not any_swing:
            return False
        if self.when == AFTER_FAILURE:
            return previous_failed
        if self.when == AFTER_A_PACE:
            return planned_from
        return True


# An Ipopt-alone attempt: about ten Ipopt solves, each counted as three interior-point
# solves; at Search.solve_weight = 1/3 pace per solve it waits ten paces' worth behind, so
# that the cheaper alternatives of the paces before go first.
IPOPT_EXTRA_SOLVES = 30.0

# A ripple or wave pace gets a third to two thirds as far as a tripod pace: it waits one
# solve (a third of a pace at Search.solve_weight = 1/3) behind, so that the tripod
# alternatives of the states about as far on the path go first (the pace before's where
# that pace crept less than 13 cm, the paces after's where they advance more than 7 cm).
# A whole pace or more, and on hard ground the search spends its budget on creeping
# tripod paces before it tries another set.
GAIT_EXTRA_SOLVES = 1.0

EXPANSIONS: tuple[Expansion, ...] = (
    Expansion("first"),
    Expansion("ipopt", AFTER_FAILURE, "fallback", extra_solves=IPOPT_EXTRA_SOLVES),
    # Where the look-ahead's full lift (up to PaceParams.max_look_lift) makes the pace
    # infeasible, a milder one: the next pace may still climb in two lifts.
    Expansion("mild-look", look_lift=0.3),
    Expansion("other", AFTER_A_PACE, exclude_taken=True),
    Expansion("other", AFTER_A_PACE, exclude_taken=True),
    # More reserve in the angles, or a longer stride: on the 30 cm step-up the planner's
    # own weight leads only into dead ends.
    Expansion("posture", posture=4.0),
    Expansion("posture", posture=0.2),
    # Last: a pace from a solve stopped short of optimality, where every optimum failed.
    Expansion("reserve", RESERVED),
)


def with_gaits(expansions: tuple[Expansion, ...]) -> tuple[Expansion, ...]:
    """``expansions`` with the gaits beyond the tripod (docs/optimiser.md, "Gaits"): the
    tripods first after a wave or ripple pace (the fastest gait; it never applies where
    a tripod swings next), and where no tripod pace gets on, two legs, then one (the more
    legs swing, the further a pace gets).

    Args:
        expansions: a base list of tripod expansions.

    Returns:
        The list with the tripod rule first and the ripple and wave rules last.
    """
    return ((Expansion("tripod", gait=TRIPOD),) + tuple(expansions)
            + (Expansion("ripple", gait=RIPPLE, extra_solves=GAIT_EXTRA_SOLVES),
               Expansion("wave", gait=WAVE, extra_solves=GAIT_EXTRA_SOLVES)))


# Opt-in (Search(expansions=GAITED_EXPANSIONS)) until the frontier shows they lose no run
# that the tripods reach: on three such runs they spent the budget first.
GAITED_EXPANSIONS = with_gaits(EXPANSIONS)

WIDE_EXPANSIONS: tuple[Expansion, ...] = (
    Expansion("posture", posture=10.0),
    Expansion("posture", posture=0.05),
    Expansion("veer", veer=0.5),
    Expansion("veer", veer=-0.5),
)
