"""The paper's method turning in place (PTINTO.md section 7): ``rotate A`` is rotating
paces of raise, turn, lower, adapt angles and relocate height; the turn section yaws the
body Deg at a time about its Lz while the swing feet turn with it and the stance feet stay.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ptinto_opt.input_limits import shown
from ptinto_opt.planners.baseline.stepwise import GROUND_TOL, Walker
from ptinto_opt.planners.baseline.walk import lower_blocked_reason
from ptinto_opt.robot.frames import rot_z, to_local, to_world
from ptinto_opt.robot.geometry import DEG_STEP, TRIPODS, admissible, angles_from_feet_local

DONE_DEG = 0.5  # a rotate ends when less than this is left to turn [deg]
SHORT_DEG = 1.0  # a rotating pace turning less than one Deg counts toward the impasse


@dataclass(frozen=True)
class TurnEnd:
    """How a turn section ended: accepted ``steps``, the body's signed ``turned`` angle
    [rad], and ``cause``: ``done`` (the angle used up), ``stance`` (a leaned leg out of
    range: ``leg``) or ``block`` (swing foot ``leg`` would go below Floor)."""

    steps: int
    turned: float
    cause: str
    leg: int | None = None


def turn(walker: Walker, swing: tuple[int, ...], remaining: float) -> TurnEnd:
    """The turn section on the lifted tripod ``swing``, toward ``remaining`` [rad].

    Turn(j) = +s on swing legs and -s on stance legs (s the sign of ``remaining``): each
    step turns every foot with Turn != 0 by Turn * Deg about the local z axis through the
    body centre and yaws the body by s * Deg about its Lz, so stance feet stay put in the
    world; the last step is what is left, less than Deg.
    """
    s = 1.0 if remaining >= 0 else -1.0
    is_swing = np.zeros(6, dtype=bool)
    is_swing[list(swing)] = True
    turning = is_swing.copy()  # swing legs with Turn != 0
    supp = walker.supp.copy()
    left, steps = abs(remaining), 0
    while left > 1e-12:
        d = s * min(DEG_STEP, left)
        rot = walker.rot @ rot_z(d)  # the body yaws about its own Lz
        f = walker.local()
        f[turning] = f[turning] @ rot_z(d).T  # swing feet turn by d in the local frame
        f[supp] = to_local(walker.pos, rot, walker.feet[supp])  # stance feet stay put
        ang = angles_from_feet_local(f, walker.geo)
        ok = admissible(ang, walker.geo)
        if not ok[supp].all():
            # A leaned leg cannot take its angles: return all feet and stop the turn.
            return TurnEnd(steps, s * (abs(remaining) - left), "stance",
                           int(np.flatnonzero(~ok & supp)[0]))
        if not ok[turning].all():
            # A raised leg cannot take its angles: return it, Turn(j) = 0; its foot keeps
            # its local position and turns with the body. Redo the step.
            turning &= ok
            continue
        feet = to_world(walker.pos, rot, f)
        feet[supp] = walker.feet[supp]
        under = feet[is_swing, 2] < walker.floor(feet[is_swing]) - GROUND_TOL
        if under.any():
            # A raised foot would be under the ground: discard the step, stop.
            return TurnEnd(steps, s * (abs(remaining) - left), "block",
                           int(np.flatnonzero(is_swing)[np.flatnonzero(under)[0]]))
        walker.record("turn", walker.pos[None], rot, feet[None], ang[None], supp)
        walker.heading += d
        left -= abs(d)
        steps += 1
    return TurnEnd(steps, remaining, "done")


def rotating_pace(walker: Walker, swing: tuple[int, ...], lift: float | None,
                  remaining: float) -> tuple[float, str | None]:
    """One rotating pace of ``walker.pace``: the body's signed turn [rad] and the blocked
    reason (None: it can go on)."""
    walker.raise_feet(swing, lift)
    turned = turn(walker, swing, remaining).turned
    _, blocked = walker.lower()
    if blocked is not None:
        return turned, lower_blocked_reason(walker, blocked)
    walker.adapt_angles(swing)  # the tripod that just swung leans in the next pace
    walker.relocate_height()
    return turned, None


@dataclass(frozen=True)
class RotateEnd:
    """How ``rotate A`` ended: ``status`` (completed, blocked or paces_exhausted),
    ``reason``, the last pace begun and the angle turned [rad]."""

    status: str
    reason: str
    last_pace: int
    turned: float


def rotate(walker_at: Callable[[int], Walker], angle: float, lift: float | None,
           first: int, max_paces: int, after: Callable[[int], None] | None = None
           ) -> RotateEnd:
    """Turn the robot by ``angle`` [rad] in rotating paces ``first``, ``first`` + 1, ...

    ``walker_at(n)`` gives the walker that records pace n (the swing tripod alternates with
    the pace number, {1,3,5} in pace 1); ``after(n)`` is called once pace n is done. Ends
    when less than 0.5 deg is left (completed; before any pace when ``angle`` is less), after
    two consecutive paces that each turned less than one Deg while 1 deg or more is left
    (blocked), on a blocked lower, or after ``max_paces`` paces (paces_exhausted).
    """
    turned, short, n = 0.0, 0, first - 1
    if abs(math.degrees(angle)) < DONE_DEG:  # already within the end rule: no pace
        return RotateEnd("completed", f"{shown(math.degrees(angle))} deg is less than "
                         f"{DONE_DEG:g} deg: no rotating pace", n, 0.0)
    for n in range(first, first + max_paces):
        walker = walker_at(n)
        step, blocked = rotating_pace(walker, TRIPODS[(n - 1) % 2], lift, angle - turned)
        turned += step
        if after is not None:
            after(n)
        left = math.degrees(angle - turned)
        if blocked is not None:
            return RotateEnd("blocked", blocked, n, turned)
        if abs(left) < DONE_DEG:
            return RotateEnd("completed", f"turned {math.degrees(turned):.2f} deg of "
                             f"{math.degrees(angle):g} deg by the end of pace {n}", n, turned)
        short = short + 1 if abs(math.degrees(step)) < SHORT_DEG else 0
        if short >= 2 and abs(left) >= SHORT_DEG:
            return RotateEnd("blocked", f"rotate blocked at pace {n}: 2 rotating paces in "
                             f"a row turned less than one Deg (1 deg), {left:.2f} deg left "
                             f"of {math.degrees(angle):g} deg", n, turned)
    return RotateEnd("paces_exhausted", f"{max_paces} rotating paces done with "
                     f"{math.degrees(angle - turned):.2f} deg left of "
                     f"{math.degrees(angle):g} deg", n, turned)
