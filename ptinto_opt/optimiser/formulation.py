"""One pace as one NLP: the five section stages chained, plus a one-pace look-ahead.

Stages, in order: raise -> progress -> lower -> angles -> height, then the look-ahead:
the next pace's raise (its swing feet, our stance tripod, lifted ``look/lift``: enough to
clear the blocks ahead of each of them, a parameter set from the terrain) and
progress (the body advancing ``look/advance`` along its Lx on the feet that land in this
pace). The objective counts the look-ahead's net advance from this pace's end. The
look-ahead is what keeps a pace from ending where the next one cannot go on.

Parameters per solve: the start pose (body, roll, pitch, the six feet), the landing block
tops of the swing feet, the look-ahead lifts, the posture weight; bounds per solve: the
landing boxes (block top shrunk by the edge margin and the footprint), the least swing
heights (clearance over the swept blocks), the angle and stability margins, the tilt,
height-move and look-ahead bounds. The problem is built once per swing tripod and re-solved
warm-started for every pace and landing candidate.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..geometry import TRIPODS
from .legik import LegInverse
from .nlp import NLPBuilder, Problem
from .params import PlannerParams
from .sections import (
    Pose,
    StageContext,
    angles_stage,
    height_stage,
    linear_stage,
    lower_stage,
    mid_range_cost,
    progress_stage,
    raise_stage,
)
from .symbolic import SymbolicKinematics


@dataclass
class PaceProblem:
    """The built (unsolved) problem of a pace whose swing tripod is ``swing``.

    ``translation`` (nx, 3): how the variables move when the whole pace is moved by a
    vector d [m] (start pose, feet, landing tops and boxes alike): x -> x + translation d.
    Positions move with d; angles, the height move and the look-ahead advance do not.
    """

    swing: tuple[int, ...]
    stance: tuple[int, ...]
    problem: Problem
    ctx: StageContext
    translation: np.ndarray


def translation_map(x_groups: dict[str, slice], nx: int) -> np.ndarray:
    """The ``translation`` of :class:`PaceProblem` from the variables' names: bodies
    move by d, landing points by its x and y, swing heights by its z."""
    t = np.zeros((nx, 3))
    for name, sl in x_groups.items():
        kind = name.split("/")[-1]
        rows = np.arange(nx)[sl]
        if kind == "body":
            t[rows, [0, 1, 2]] = 1.0
        elif kind == "landing_xy":
            t[rows, np.arange(len(rows)) % 2] = 1.0
        elif kind == "lift_z":
            t[rows, 2] = 1.0
    return t


def build_pace_problem(swing: tuple[int, ...], params: PlannerParams,
                       kin: SymbolicKinematics, ik: LegInverse) -> PaceProblem:
    stance = tuple(j for j in range(6) if j not in swing)
    nlp = NLPBuilder()
    ctx = StageContext(nlp, kin, ik, params.samples)
    body0 = nlp.parameter("start/body", 3)
    rp0 = nlp.parameter("start/roll_pitch", 2)
    feet0 = ca.reshape(nlp.parameter("start/feet", 18), 3, 6)
    top = nlp.parameter("land/top", 3)
    w_mid = nlp.parameter("w/mid", 1)  # set per pace from the terrain's roughness
    start = Pose(body0, rp0[0], rp0[1], feet0)
    stance_tri = ca.horzcat(*[feet0[:, j] for j in stance])

    p1, _, lift = raise_stage(ctx, "raise", start, swing, stance_tri)
    p2, _, _ = progress_stage(ctx, "progress", p1, swing, stance_tri)
    p3, _ = lower_stage(ctx, "lower", p2, swing, stance_tri, top)
    landed_tri = ca.horzcat(*[p3.feet[:, j] for j in swing])
    # With six feet down the support hull contains the next stance tripod: keeping the CoM
    # inside that triangle is sufficient, and it is where the next pace starts from.
    p4, _ = angles_stage(ctx, "angles", p3, landed_tri)
    p5, _ = height_stage(ctx, "height", p4, landed_tri)
    end_angles = ctx.last_angles

    # Look-ahead: the next pace lifts our stance feet and advances on the landed ones.
    look_body = nlp.variable("look/body", 3)
    look_lift = nlp.parameter("look/lift", 3)
    cols = []
    for j in range(6):
        f = p5.feet[:, j]
        cols.append(f + ca.vertcat(0, 0, look_lift[stance.index(j)]) if j in stance else f)
    lifted = ca.horzcat(*cols)
    q1 = linear_stage(ctx, "look_raise", p5, look_body, lifted, landed_tri)
    advance = nlp.variable("look/advance", 1)
    body_end = look_body + advance * p5.rot[:, 0]
    moved = ca.horzcat(*[lifted[:, j] + (body_end - look_body) if j in stance
                         else lifted[:, j] for j in range(6)])
    linear_stage(ctx, "look_progress", q1, body_end, moved, landed_tri)

    travel = (ca.sumsqr(p1.body - body0) + ca.sumsqr(p2.body - p1.body)
              + ca.sumsqr(p3.body - p2.body) + ca.sumsqr(lift - feet0[2, list(swing)].T))
    nlp.minimize(-params.w_progress * (p5.body[0] - body0[0])
                 - params.w_lookahead * (body_end[0] - p5.body[0])
                 + w_mid * mid_range_cost(end_angles)
                 + params.w_travel * travel
                 + params.w_lateral * ca.sumsqr(p5.body[1] - body0[1]))
    fast = (f"pace_{''.join(str(j) for j in swing)}_s{params.samples}"
            if params.solver == "ipm" else None)
    problem = nlp.build(max_iter=params.ipopt_max_iter, fast_name=fast)
    return PaceProblem(tuple(swing), stance, problem, ctx,
                       translation_map(problem.x_groups, len(problem.x0)))


def build_pace_problems(params: PlannerParams, kin: SymbolicKinematics | None = None
                        ) -> dict[tuple[int, ...], PaceProblem]:
    """The pace problem of each swing tripod."""
    kin = kin or SymbolicKinematics()
    ik = LegInverse(kin.robot)
    return {tri: build_pace_problem(tri, params, kin, ik) for tri in TRIPODS}
