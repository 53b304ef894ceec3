"""The numbers one pace solve is set up with: its start, landings, limits and weights."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .densify import Knot
from .params import Limits


@dataclass(frozen=True)
class Landing:
    """A landing candidate of one swing foot: its block and the box its centre may use."""

    block: tuple[int, int]
    box: tuple[float, float, float, float]  # x0, x1, y0, y1 [m]
    top: float  # [m]
    min_lift_z: float  # least world height of the swing foot over the sweep [m]


@dataclass(frozen=True)
class PaceSetting:
    """Everything a pace problem's rules read to set up one solve.

    ``landings`` (one per swing foot), ``look_lift`` (the look-ahead lift of each stance
    foot [m]), ``w_mid`` (the posture weight), ``angle_margin`` [rad] (this try's margin
    from Table I), ``lookahead`` (False: the look-ahead's constraints are dropped),
    ``guess_advance`` [m] (the initial guess's body advance), ``payload`` (its mass [kg]
    and local point [m], for the statics variant).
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

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The landing boxes as (lower, upper) bounds of the landing points, (6,) each."""
        lo = np.array([[ld.box[0], ld.box[2]] for ld in self.landings]).ravel()
        hi = np.array([[ld.box[1], ld.box[3]] for ld in self.landings]).ravel()
        return lo, hi

    def guessed_landing(self) -> np.ndarray:
        return guessed_landing(self.start, self.swing, self.guess_advance)


def guessed_landing(start: Knot, swing: tuple[int, ...], advance: float) -> np.ndarray:
    """Where the swing feet land in the initial guess, (3, 2) [m]: twice the guessed body
    ``advance`` ahead of their lift-off points."""
    return start.feet[list(swing), :2] + [2 * advance, 0.0]
