"""Warm starts across paces: the last solution of each swing set, moved with the body.

On flat ground a periodic gait repeats its paces, so the last solution of this pace's
swing set (or, for a tripod, of the other tripod, read through the robot's mirror
symmetry), translated by the body's displacement, is nearly this pace's optimum: primal
point and multipliers.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ptinto_opt.planners.optimiser.problem import PaceProblem
from ptinto_opt.planners.optimiser.solvers import Solution
from ptinto_opt.robot.geometry import TRIPODS


class WarmStarts:
    """The last accepted solution of each swing set, per problem family."""

    def __init__(self) -> None:
        self.last: dict[tuple[tuple[int, ...], str], Solution] = {}

    def remember(self, pp: PaceProblem, sol: Solution) -> None:
        self.last[pp.swing, pp.family] = sol

    def snapshot(self) -> dict[tuple[tuple[int, ...], str], Solution]:
        return dict(self.last)

    def restore(self, snap: dict[tuple[tuple[int, ...], str], Solution]) -> None:
        """Back to a :meth:`snapshot` (a failed try's solutions are no hints)."""
        self.last = dict(snap)

    def across(self, pp: PaceProblem, start_body: np.ndarray, tol: float
               ) -> tuple[np.ndarray, np.ndarray] | None:
        """(x0, multipliers) for this pace's solve from the closer of its swing set's and
        (a tripod's) the other tripod's last solutions, moved by the body's displacement
        since it; None unless every
        start parameter (feet, attitude, landing tops and look-ahead lifts around the
        body, the same posture weight) lies within ``tol`` of that pace's, moved: from
        another start the moved optimum is a worse start than a cold one."""
        prob, best, exact = pp.problem, None, pp.p_exact
        for x, p, lam in self._sources(pp):
            shift = start_body - pp.start_body(p)
            moved = p + pp.p_translation @ shift
            dev = float(np.max(np.abs(prob.p - moved)))
            if (moved[exact] == prob.p[exact]).all() and dev <= tol and (
                    best is None or dev < best[0]):
                best = (dev, x + pp.translation @ shift, lam)
        return None if best is None else best[1:]

    def _sources(self, pp: PaceProblem) -> Iterator[tuple[np.ndarray, ...]]:
        """(x, p, multipliers) of this swing set's last solution and, where it has a
        mirror map (a tripod), of the other tripod's, read as this one's through it."""
        size = len(pp.problem.lbg) + len(pp.problem.x0)

        def fits(sol: Solution | None) -> bool:  # a solution of a problem of this shape
            return sol is not None and sol.lam is not None and len(sol.lam) == size

        own = self.last.get((pp.swing, pp.family))
        if fits(own):
            yield own.x, own.p, own.lam
        if pp.mirror is None:
            return
        other = self.last.get((next(t for t in TRIPODS if t != pp.swing), pp.family))
        if fits(other):
            yield pp.mirror.solution(other.x, other.p, other.lam)

    def predicted_landing(self, pp: PaceProblem, start_body: np.ndarray) -> np.ndarray | None:
        """Landings of the previous pace of this swing set, moved with the body [m], (2 per
        swing foot,), or None before its first pace: on flat ground the gait repeats."""
        prev = self.last.get((pp.swing, pp.family))
        if prev is None:
            return None
        shift = start_body[:2] - pp.start_body(prev.p)[:2]
        return pp.landing_xy(prev.x) + np.tile(shift, len(pp.swing))
