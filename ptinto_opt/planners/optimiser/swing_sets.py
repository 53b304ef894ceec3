"""Which legs a pace may swing (PTINTO.md section 10), and which the look-ahead swings next.

A pace swings one leg (a wave pace), two legs (a ripple pace) or a tripod; the other legs
stand. The pace problem's look-ahead needs the next pace's swing set before the planner
has chosen it: :func:`next_swing` fixes it as this set turned one leg around the body,
counter-clockwise. That is the other tripod after a tripod, the next leg of the wave
1, 2, 3, 4, 5, 6 after one leg, and for the opposite pairs {1,4}, {2,5}, {3,6} the next
pair of that ripple, so each rule repeats a gait that swings every leg once per cycle.

The search may choose another set than that (:func:`gait_sets`: the gait rules its
expansions ask for).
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


# The gait rules an expansion may ask for (expansions.Expansion.gait).
TRIPOD, RIPPLE, WAVE = "tripod", "ripple", "wave"
GAITS = (TRIPOD, RIPPLE, WAVE)
# The ripple's pairs: legs three apart around the body ({1,4}, {2,5}, {3,6}), which leave
# four feet standing on both sides. Neighbouring pairs leave a diagonal through the body
# centre: no margin at rest.
OPPOSITE_PAIRS = ((0, 3), (1, 4), (2, 5))


def gait_sets(gait: str, last: tuple[int, ...] | None, upcoming: tuple[int, ...],
              feet: np.ndarray, body_xy: np.ndarray, direction: float,
              geo: RobotGeometry = PTINTO) -> tuple[tuple[int, ...], ...]:
    """The swing sets a gait rule gives a pace state, in the order to try them.

    Args:
        gait: ``tripod``: the two tripods, where the state's own next set is not one,
            the one whose standing triangle holds the body centre further inside first;
            ``ripple``: the opposite pairs other than ``last``; ``wave``: each single leg
            not in ``last``. Ripple and wave sets come front legs first, along the
            direction of movement (the feet that meet what lies ahead first), ties in
            the order of the legs.
        last: the set the state's pace swung (None at a root: no pace yet).
        upcoming: the state's own next set, never given (the expansions without a gait
            rule try it).
        feet: the six feet in the world [m], (6, 3).
        body_xy: the body centre in the world [m], (2,).
        direction: the direction of movement in the body frame [rad] (0: the body's +x).
        geo: the robot (its legs' edge azimuths).

    Returns:
        The sets, each sorted; those whose standing feet do not surround the body centre
        left out (their pace could not lift its feet).
    """
    if gait not in GAITS:
        raise ValueError(f"a gait rule must be one of {GAITS}, got {gait!r}")
    # Here, not at the top: the search's parameters import this module, and the CLI's
    # commands that plan nothing stay without the robot model (Pinocchio) it loads.
    from ptinto_opt.statics.margins import support_margin

    last = () if last is None else last
    if gait == TRIPOD:
        sets = () if upcoming in TRIPODS else tuple(TRIPODS)
    elif gait == RIPPLE:
        sets = tuple(p for p in OPPOSITE_PAIRS if p != last)
    else:
        sets = tuple((j,) for j in ALL_LEGS if j not in last)
    xy = np.asarray(feet, dtype=float)[:, :2]
    held = {s: round(support_margin(body_xy, xy[list(standing(s, geo))]), 9) for s in sets}
    out = [s for s in sets if s != upcoming and held[s] > 0.0]
    if gait == TRIPOD:
        return tuple(sorted(out, key=lambda s: -held[s]))
    ahead = np.round(np.cos(np.asarray(geo.edge_azimuths) - direction), 9)
    return tuple(sorted(out, key=lambda s: -max(ahead[j] for j in s)))
