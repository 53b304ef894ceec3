"""Which legs a pace may swing (PTINTO.md section 10), and which the look-ahead swings next.

A pace swings one leg (a wave pace), two legs (a ripple pace) or a tripod; the other legs
stand. The pace problem's look-ahead needs the next pace's swing set before the planner
has chosen it: :func:`next_swing` fixes it as this set turned one leg around the body,
counter-clockwise. That is the other tripod after a tripod, the next leg of the wave
1, 2, 3, 4, 5, 6 after one leg, and for the opposite pairs {1,4}, {2,5}, {3,6} the next
pair of that ripple, so each rule repeats a gait that swings every leg once per cycle.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from ptinto_opt.robot.geometry import PTINTO, TRIPODS, RobotGeometry

ALL_LEGS = tuple(range(6))


def around_body(legs, geo: RobotGeometry = PTINTO) -> tuple[int, ...]:
    """``legs`` in counter-clockwise order of their edge azimuths seen from above, from +x
    (PTinto: 1, 2, 3 on the left, front to rear, then 4, 5, 6 on the right, rear to front).

    Args:
        legs: 0-based leg indices.
        geo: the robot (``edge_azimuths`` [rad]).

    Returns:
        The same legs, sorted around the body.
    """
    az = np.mod(np.asarray(geo.edge_azimuths), 2 * np.pi)
    return tuple(sorted((int(j) for j in legs), key=lambda j: float(az[j])))


def check_swing(swing) -> tuple[int, ...]:
    """A swing set as the pace problems name it: its 0-based legs, sorted.

    Args:
        swing: the legs that swing (0-based).

    Returns:
        The sorted tuple of legs. Raises ValueError unless it is one or two distinct legs
        or a tripod (three feet standing must be a tripod, invariant 5).
    """
    legs = tuple(sorted(int(j) for j in swing))
    if len(set(legs)) != len(legs) or not all(0 <= j < 6 for j in legs):
        raise ValueError(f"swing set {swing!r}: legs must be distinct, 0 to 5")
    if not (1 <= len(legs) <= 2 or legs in TRIPODS):
        raise ValueError(f"swing set {swing!r}: one leg, two legs or a tripod")
    return legs


def swing_sets() -> tuple[tuple[int, ...], ...]:
    """Every swing set a pace may have: the 6 legs, the 15 pairs and the 2 tripods."""
    return (tuple((j,) for j in ALL_LEGS) + tuple(combinations(ALL_LEGS, 2))
            + tuple(TRIPODS))


def standing(swing: tuple[int, ...], geo: RobotGeometry = PTINTO) -> tuple[int, ...]:
    """The legs that stand while ``swing`` swings, in their order around the body (the
    corners of their support polygon, in turn).

    Args:
        swing: the swing set (0-based legs).
        geo: the robot (its legs' edge azimuths order them).

    Returns:
        The other legs, counter-clockwise around the body.
    """
    return around_body((j for j in ALL_LEGS if j not in swing), geo)


def next_swing(swing: tuple[int, ...], geo: RobotGeometry = PTINTO) -> tuple[int, ...]:
    """The swing set the look-ahead of a pace swinging ``swing`` gives the next pace: each
    leg replaced by the next one counter-clockwise around the body.

    Args:
        swing: this pace's swing set (0-based legs).
        geo: the robot (its legs' edge azimuths order them).

    Returns:
        The next pace's swing set, sorted; as many legs as ``swing``, so that at least
        three stand (a tripod's is the other tripod).
    """
    ring = around_body(ALL_LEGS, geo)
    return check_swing(ring[(ring.index(j) + 1) % len(ring)] for j in swing)
