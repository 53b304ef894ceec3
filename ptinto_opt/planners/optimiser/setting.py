"""The numbers one pace solve is set up with: its start, landings, limits and weights."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.params import Limits

TURN_RADIUS = 1.0  # [m/rad] a pace's turn toward its target counts as this much advance


@dataclass(frozen=True)
class Intent:
    """What a pace is for: the world ``direction`` it progresses in (a unit vector, or
    (0, 0) to stay in place), the heading it turns toward (``turn_to`` [rad], continuous
    with the start's yaw; None: it keeps its heading), and ``body_box`` (x0, x1, y0, y1)
    [m], where the body must end (None: anywhere), so that it does not overshoot a point.
    """

    direction: tuple[float, float] = (1.0, 0.0)
    turn_to: float | None = None
    body_box: tuple[float, float, float, float] | None = None

    @property
    def straight(self) -> bool:
        """Along +x, without a turn or a box: the plain pace of a walk along +x."""
        return self.direction == (1.0, 0.0) and self.turn_to is None and self.body_box is None

    def advance(self, start: Knot, end: Knot) -> float:
        """How far a pace from ``start`` to ``end`` went [m]: along the direction, plus
        ``TURN_RADIUS`` times its turn toward ``turn_to``."""
        d = self.direction
        out = d[0] * float(end.body[0] - start.body[0]) + d[1] * float(end.body[1]
                                                                      - start.body[1])
        if self.turn_to is not None:
            out += TURN_RADIUS * (abs(self.turn_to - start.yaw) - abs(self.turn_to - end.yaw))
        return out


STRAIGHT = Intent()


@dataclass(frozen=True)
class Landing:
    """A landing candidate of one swing foot: its block and the box its centre may use."""

    block: tuple[int, int]
    box: tuple[float, float, float, float]  # x0, x1, y0, y1 [m]
    top: float  # [m]
    min_lift_z: float  # least world height of the swing foot over the sweep [m]


@dataclass(frozen=True)
class Obstacle:
    """An obstacle box leg ``leg``'s tibia stays out of: solid ground (a flat top's blocks)
    from ``bottom`` (below anything the leg reaches) up to ``top`` [m]."""

    leg: int
    box: tuple[float, float, float, float]  # x0, x1, y0, y1 [m]
    top: float
    bottom: float

    def centre_half(self) -> np.ndarray:
        """(cx, cy, cz, hx, hy, hz) [m]: how the problem reads it (the mirror negates cy)."""
        x0, x1, y0, y1 = self.box
        return np.array([(x0 + x1) / 2, (y0 + y1) / 2, (self.bottom + self.top) / 2,
                         (x1 - x0) / 2, (y1 - y0) / 2, (self.top - self.bottom) / 2])


# An unused slot: every leg's weight 1/6 (the mirror keeps it), a box 3 m under the start's
# body centre, far below anything (its constraint is switched off; the values need only be
# finite and move with the pace).
_UNUSED_BOX = np.array([0.0, 0.0, -3.0, 0.1, 0.1, 0.5])


@dataclass(frozen=True)
class PaceSetting:
    """Everything a pace problem's rules read to set up one solve.

    ``landings`` (one per swing foot), ``look_lift`` (the look-ahead lift of each foot it
    lifts [m], in the order of ``PaceProblem.look_swing``), ``w_mid`` (the posture
    weight), ``angle_margin`` [rad] (this try's margin from Table I), ``lookahead``
    (False: the look-ahead's constraints are dropped),
    ``guess_advance`` [m] (the initial guess's body advance), ``payload`` (its mass [kg]
    and local point [m], for the statics variant), ``direction`` (the world direction the
    pace progresses in: a unit vector, or 0 to stay in place), ``turn_target`` (the
    turning variant's end heading [rad], continuous with the start's yaw, within
    ``Limits.max_turn`` of it), ``body_box`` (the heading variant's bounds of the body at
    the end of the lower section), ``obstacles`` (the boxes tibias stay out of, one per
    slot; empty: none).
    """

    start: Knot
    swing: tuple[int, ...]
    landings: tuple[Landing, ...]
    look_lift: np.ndarray
    w_mid: float
    angle_margin: float
    limits: Limits
    guess_advance: float
    lookahead: bool = True
    payload: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    direction: tuple[float, float] = (1.0, 0.0)
    turn_target: float | None = None
    body_box: tuple[float, float, float, float] | None = None
    obstacles: tuple[Obstacle, ...] = ()

    def body_bounds(self) -> tuple[list[float], list[float]]:
        """Bounds of an end body position: ``body_box`` in x and y, z free."""
        x0, x1, y0, y1 = self.body_box or (-np.inf, np.inf, -np.inf, np.inf)
        return [x0, y0, -np.inf], [x1, y1, np.inf]

    def yaw_bounds(self) -> tuple[list[float], list[float]]:
        """A turning pace's end yaw between the start's and the turn target [rad] (a
        turn of less than 1e-4 rad still leaves the solver an interval)."""
        a, b = self.start.yaw, self._target()
        lo, hi = min(a, b), max(a, b)
        if hi - lo < 1e-4:
            lo, hi = lo - 5e-5, hi + 5e-5
        return [lo], [hi]

    def yaw_guess(self) -> float:
        """Halfway to the turn target: inside the bounds."""
        return 0.5 * (self.start.yaw + self._target())

    def _target(self) -> float:
        return self.start.yaw if self.turn_target is None else self.turn_target

    @property
    def has_obstacles(self) -> bool:
        return bool(self.obstacles)

    def obstacle_leg(self, slot: int) -> np.ndarray:
        """Which leg slot ``slot`` keeps out: a weight per leg (6,), one 1 where used."""
        if slot >= len(self.obstacles):
            return np.full(6, 1.0 / 6.0)
        return np.eye(6)[self.obstacles[slot].leg]

    def obstacle_box(self, slot: int) -> np.ndarray:
        """Slot ``slot``'s box (cx, cy, cz, hx, hy, hz) [m]."""
        if slot >= len(self.obstacles):
            return _UNUSED_BOX + np.r_[self.start.body, 0.0, 0.0, 0.0]
        return self.obstacles[slot].centre_half()

    def obstacle_active(self, slots: int) -> np.ndarray:
        """Which of ``slots`` slots hold a box, (slots,)."""
        if len(self.obstacles) > slots:
            raise ValueError(f"{len(self.obstacles)} obstacle boxes for {slots} slots")
        return np.arange(slots) < len(self.obstacles)

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The landing boxes as (lower, upper) bounds of the landing points [m], (x, y per
        swing foot,) each."""
        lo = np.array([[ld.box[0], ld.box[2]] for ld in self.landings]).ravel()
        hi = np.array([[ld.box[1], ld.box[3]] for ld in self.landings]).ravel()
        return lo, hi

    def guessed_landing(self) -> np.ndarray:
        return guessed_landing(self.start, self.swing, self.guess_advance, self.direction)


def guessed_landing(start: Knot, swing: tuple[int, ...], advance: float,
                    direction: tuple[float, float] = (1.0, 0.0)) -> np.ndarray:
    """Where the swing feet land in the initial guess, (3, 2) [m]: twice the guessed body
    ``advance`` along ``direction`` from their lift-off points."""
    return start.feet[list(swing), :2] + [2 * advance * direction[0],
                                          2 * advance * direction[1]]
