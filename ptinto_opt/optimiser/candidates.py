"""Landing candidates: which block tops a swing tripod may land on, and what each demands.

A candidate set names one flat block top per swing foot, with the box its centre may use
(the top shrunk by the edge margin and the footprint) and the least swing height that
clears the blocks its footprint sweeps over. The first set is the blocks under the
free-landing optimum; then one foot moved a block, then all feet back.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from ..geometry import PTINTO
from ..ground import Terrain, block_index, flat_top
from .params import Search
from .setting import Landing

# Where rough_ahead looks, relative to the body: 1 m behind to 2 m ahead, +-1.25 m [m].
_AHEAD = np.meshgrid(np.arange(-1.0, 2.01, 0.25), np.arange(-1.25, 1.26, 0.25))


class LandingChooser:
    """Landing candidates on one terrain (it caches the flat tops it looks up)."""

    def __init__(self, terrain: Terrain, search: Search):
        self.terrain = terrain
        self.search = search
        self._tops: dict[tuple[int, int], tuple[float, ...]] = {}  # flat_top per block

    def rough_ahead(self, body: np.ndarray, feet: np.ndarray) -> bool:
        """Whether blocks of different heights lie around and up to 2 m ahead of ``body``,
        or the ``feet`` (world, (6, 3)) stand at different heights (after a step: the
        ground ahead may look flat while the posture still has to recover).

        Rough ground ahead asks for more reserve: a larger weight on mid-range angles
        (the robot keeps the reach it will need there) and a higher least swing lift.
        """
        if np.ptp(feet[:, 2]) > 1e-9:
            return True
        h = self.terrain.height_at(body[0] + _AHEAD[0], body[1] + _AHEAD[1])
        return bool(np.ptp(h) > 1e-9)

    def min_lift(self, rough: bool) -> float:
        return self.search.min_lift_rough if rough else self.search.min_lift

    def w_mid(self, rough: bool) -> float:
        return self.search.w_mid_rough if rough else self.search.w_mid

    def landing(self, foot: np.ndarray, block: tuple[int, int], rough: bool) -> Landing:
        p, hw = self.search, PTINTO.foot_half_width
        if block not in self._tops:
            self._tops[block] = flat_top(self.terrain, *block)
        x0, x1, y0, y1, top = self._tops[block]
        m = p.landing_edge_margin + hw
        box = (x0 + m, x1 - m, y0 + m, y1 - m)
        sweep = self.terrain.max_height_in(min(foot[0], box[0]) - hw, box[1] + hw,
                                           min(foot[1], box[2]) - hw,
                                           max(foot[1], box[3]) + hw)
        return Landing(block, box, top, max(foot[2] + self.min_lift(rough),
                                            sweep + p.clearance))

    def reach_box(self, foot: np.ndarray) -> tuple[float, float, float, float]:
        """Where a swing foot may land at all, from its lift-off point [m]."""
        p = self.search
        return (foot[0] - p.max_reach_back, foot[0] + p.max_reach_x, foot[1] - p.max_reach_y,
                foot[1] + p.max_reach_y)

    def free_landing(self, foot: np.ndarray, rough: bool) -> Landing:
        """The free-landing solve's "candidate": anywhere in reach, at the lift-off height."""
        hw = PTINTO.foot_half_width
        box = self.reach_box(foot)
        sweep = self.terrain.max_height_in(box[0] - hw, box[1] + hw, box[2] - hw, box[3] + hw)
        return Landing((-1, -1), box, float(foot[2]),
                       max(foot[2] + self.min_lift(rough), sweep + self.search.clearance))

    def look_lift(self, foot: np.ndarray, rough: bool) -> float:
        """Lift the look-ahead demands of a foot that swings next pace [m]: enough to
        clear the blocks within ``look_reach_x`` ahead of it."""
        p, hw = self.search, PTINTO.foot_half_width
        ahead = self.terrain.max_height_in(foot[0] - hw, foot[0] + p.look_reach_x,
                                           foot[1] - hw, foot[1] + hw)
        # Capped: a block no leg can clear is for the candidates to fail on, not a
        # reason to make every plan before it infeasible.
        return min(max(self.min_lift(rough), ahead + p.clearance - foot[2]), p.max_look_lift)

    def candidates(self, feet: np.ndarray, swing: tuple[int, ...], free: np.ndarray,
                   rough: bool) -> Iterator[list[Landing]]:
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
            if len(seen) >= self.search.max_candidates:
                return
            s = [(max(b[0], lb), b[1]) for b, lb in zip(s, lift_blocks, strict=True)]
            cand = [self.landing(feet[j], b, rough) for b, j in zip(s, swing, strict=True)]
            key = tuple(ld.box for ld in cand)  # blocks of one flat top: one candidate
            if key not in seen and all(ld.box[0] < ld.box[1] and ld.box[2] < ld.box[3]
                                       for ld in cand):
                seen.add(key)
                yield cand
