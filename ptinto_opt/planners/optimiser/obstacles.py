"""Obstacle boxes in the pace NLP: their parameters (which leg each slot keeps out, and
its box) and the sound, smooth clearance of a tibia from its box (docs/optimiser.md)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.legik import LegInverse, pose_local
from ptinto_opt.planners.optimiser.solvers import NLPBuilder
from ptinto_opt.planners.optimiser.variables import Layout, Param, per_leg
from ptinto_opt.verify.solids import FOOT_END

# A box (cx, cy, cz, hx, hy, hz): its centre moves and mirrors as a point.
BOX = Layout((0, 1, 2, None, None, None), (1.0, -1.0, 1.0, 1.0, 1.0, 1.0))
_SOFT_ABS = 1e-3  # [m] smoothing of |.| in the separating-axis gaps (conservative by it)


def obstacle_group(slot: int) -> str:
    """The name of the parameter holding obstacle slot ``slot``'s box."""
    return f"solid/box{slot}"


def obstacle_leg_group(slot: int) -> str:
    """The name of the parameter saying which leg slot ``slot`` keeps out (a weight per
    leg: one 1)."""
    return f"solid/leg{slot}"


def obstacle_parameters(nlp: NLPBuilder, slots: int) -> ca.SX:
    """Every slot's leg weights, then every slot's box, as parameters set from the
    setting (12 per slot)."""
    legs = [nlp.parameter(obstacle_leg_group(k), 6, Param(
        per_leg(tuple(range(6))), lambda s, k=k: s.obstacle_leg(k))) for k in range(slots)]
    boxes = [nlp.parameter(obstacle_group(k), 6, Param(
        BOX, lambda s, k=k: s.obstacle_box(k))) for k in range(slots)]
    return ca.vertcat(*legs, *boxes)


def clearance_function(ik: LegInverse, heading: bool, slots: int, sharpness: float
                       ) -> ca.Function:
    """(body [m] (3), roll-pitch [rad] (2; and yaw (3) with a ``heading``), feet 3x6 world
    [m], the slots' leg weights (6 per slot) then their boxes (cx, cy, cz, hx, hy, hz) [m])
    -> each slot's clearance [m] of its leg's tibia (the weighted tibias: one leg's)."""
    body, rp = ca.SX.sym("body", 3), ca.SX.sym("rp", 2 + heading)
    feet, params = ca.SX.sym("feet", 3, 6), ca.SX.sym("obstacles", 12 * slots)
    rot, local = pose_local(body, rp, feet)
    knees = ca.repmat(body, 1, 6) + ca.mtimes(rot, ca.horzcat(
        *[ik.knee(j, local[:, j]) for j in range(6)]))
    return ca.Function("tibia_clearance", [body, rp, feet, params],
                       [tibia_clearances(feet, knees, ik.k.tibia, params, slots, sharpness)])


def tibia_clearances(feet: ca.SX, knees: ca.SX, tibia: float, params: ca.SX, slots: int,
                     sharpness: float) -> ca.SX:
    """Each slot's clearance [m] of its leg's tibia from its box (``params`` as
    :func:`obstacle_parameters` stacks them), feet and knees 3x6 world [m]."""
    # The tibias without their end at F (F is invariant 4's), as the checker has them.
    ends = feet + FOOT_END / tibia * (knees - feet)
    clear = []
    for k in range(slots):
        weight = params[6 * k:6 * k + 6]
        box = params[6 * slots + 6 * k:6 * slots + 6 * k + 6]
        clear.append(segment_box_clearance(ca.mtimes(ends, weight), ca.mtimes(knees, weight),
                                           box, sharpness))
    return ca.vertcat(*clear)


def segment_box_clearance(a, b, box, sharpness: float, eps: float = _SOFT_ABS):
    """A smooth lower bound of how far [m] the segment a-b (3 each) is separated from the
    box (cx, cy, cz, hx, hy, hz) [m], positive only where they are apart.

    Separating axes (segment against box: complete): the box's three axes and the
    segment's direction crossed with each, each gap scaled by at most 1 (an axis
    crossed with the direction is scaled by its length over the segment's half length).
    Every |.| that adds to a gap is bounded from below, every one that takes from it from
    above (smoothed by ``eps``), and the maximum is the log-sum-exp minus log(6) /
    ``sharpness``, never above the true maximum: the constraint ``>= margin`` is sound.
    """
    c, h = box[:3], box[3:]
    d = (a + b) / 2 - c
    w = (b - a) / 2
    half = ca.norm_2(w)

    def lower(v, e=eps):  # <= |v|
        return ca.sqrt(v * v + e * e) - e

    def upper(v):  # >= |v|
        return ca.sqrt(v * v + eps * eps)

    aw = [upper(w[i]) for i in range(3)]
    gaps = [lower(d[i]) - h[i] - aw[i] for i in range(3)]
    for i in range(3):
        p, q = (i + 1) % 3, (i + 2) % 3  # n = w x e_i has n_p = w_q, n_q = -w_p
        along = w[q] * d[p] - w[p] * d[q]
        gaps.append((lower(along, eps * half) - h[p] * aw[q] - h[q] * aw[p]) / half)
    v = ca.vertcat(*gaps)
    top = ca.mmax(v)
    return (top + ca.log(ca.sum1(ca.exp(sharpness * (v - top)))) / sharpness
            - np.log(6.0) / sharpness)
