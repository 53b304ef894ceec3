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

from ..geometry import PTINTO, TRIPODS, feet_local, rest_angles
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


@dataclass(frozen=True)
class MirrorMap:
    """How a solution of one tripod's pace problem reads as one of the other tripod's,
    the world mirrored in the plane y = 0 (PTinto is symmetric about its Lx axis):
    x' = ``x`` @ x, p' = ``p`` @ p, g' = g[``g``] (the multipliers of g alike, those of x
    as x: a lower bound of a mirrored coordinate becomes an upper one)."""

    x: np.ndarray  # (nx, nx) signed permutation
    p: np.ndarray  # (np, np) signed permutation
    g: np.ndarray  # (ng,) indices

    def solution(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ng = len(self.g)
        return self.x @ x, self.p @ p, np.concatenate([lam[:ng][self.g], self.x @ lam[ng:]])


@dataclass
class PaceProblem:
    """The built (unsolved) problem of a pace whose swing tripod is ``swing``.

    ``translation`` (nx, 3) and ``p_translation`` (np, 3): how the variables and the
    parameters move when the whole pace is moved by a vector d [m] (start pose, feet,
    landing tops and boxes alike): x -> x + translation d, p -> p + p_translation d.
    Positions move with d; angles, the height move, the look-ahead advance and lifts do not.
    ``mirror``: set by :func:`build_pace_problems`.
    """

    swing: tuple[int, ...]
    stance: tuple[int, ...]
    problem: Problem
    ctx: StageContext
    translation: np.ndarray
    p_translation: np.ndarray
    mirror: MirrorMap | None = None  # the other tripod's solutions read as this one's


def translation_map(groups: dict[str, slice], n: int) -> np.ndarray:
    """The ``translation`` (or ``p_translation``) of :class:`PaceProblem` from the
    groups' names: bodies and feet move by d, landing points by its x and y, swing heights
    and block tops by its z."""
    t = np.zeros((n, 3))
    for name, sl in groups.items():
        kind = name.split("/")[-1]
        rows = np.arange(n)[sl]
        if kind in ("body", "feet"):  # xyz triples
            t[rows, np.arange(len(rows)) % 3] = 1.0
        elif kind == "landing_xy":
            t[rows, np.arange(len(rows)) % 2] = 1.0
        elif kind in ("lift_z", "top"):
            t[rows, 2] = 1.0
    return t


def _signed_permutation(groups: dict[str, slice], n: int, src: PaceProblem,
                        dst: PaceProblem, mirror_leg: tuple[int, ...]) -> np.ndarray:
    """The matrix taking src's vector of ``groups`` to dst's, mirrored in y = 0."""
    def order(src_legs, dst_legs):  # for each dst entry, the src entry of its mirror leg
        return [src_legs.index(mirror_leg[j]) for j in dst_legs]

    flip3 = np.diag([1.0, -1.0, 1.0])
    out = np.zeros((n, n))
    for name, sl in groups.items():
        rows = np.arange(n)[sl]
        kind = name.split("/")[-1]
        if kind in ("body", "landing_xy", "feet"):  # 3-vectors or xy pairs, per leg
            k = 3 if kind != "landing_xy" else 2
            legs = (order(tuple(range(6)), tuple(range(6))) if kind == "feet"
                    else order(src.swing, dst.swing) if kind == "landing_xy" else [0])
            for i, j in enumerate(legs):
                out[np.ix_(rows[k * i:k * i + k], rows[k * j:k * j + k])] = flip3[:k, :k]
        elif kind in ("lift_z", "top"):
            for i, j in enumerate(order(src.swing, dst.swing)):
                out[rows[i], rows[j]] = 1.0
        elif kind == "lift":  # the look-ahead lifts of the stance feet
            for i, j in enumerate(order(src.stance, dst.stance)):
                out[rows[i], rows[j]] = 1.0
        elif kind == "roll_pitch":
            out[rows[0], rows[0]], out[rows[1], rows[1]] = -1.0, 1.0
        else:  # height move, look-ahead advance, posture weight
            out[rows, rows] = 1.0
    return out


def _rest_pace(pp: PaceProblem, geo=PTINTO) -> tuple[np.ndarray, np.ndarray]:
    """A point (x, p) of ``pp`` where its constraints are defined: a pace from the rest
    pose at the origin, the swing feet 30 cm ahead, the body 20-30 cm on."""
    prob, body = pp.problem, np.array([0.0, 0.0, geo.body_height])
    feet = feet_local(rest_angles(geo), geo) + body
    values = {"start/body": body, "start/roll_pitch": [0.01, -0.02], "start/feet": feet,
              "land/top": [0.0, 0.05, 0.1], "look/lift": [0.1] * 3, "w/mid": 0.01,
              "raise/body": body, "raise/lift_z": [0.1] * 3,
              "progress/body": body + [0.2, 0, 0], "lower/body": body + [0.3, 0, 0],
              "progress/landing_xy": feet[list(pp.swing), :2] + [0.3, 0.0],
              "angles/roll_pitch": [0.01, 0.02], "height/dz": 0.0,
              "look/body": body + [0.3, 0, 0], "look/advance": 0.2}
    x, p = np.zeros(len(prob.x0)), np.zeros(len(prob.p))
    for vec, groups in ((x, prob.x_groups), (p, prob.p_groups)):
        for name, sl in groups.items():
            vec[sl] = np.ravel(values[name])
    return x, p


def mirror_legs(azimuths) -> tuple[int, ...]:
    """For each leg, the leg that mirrors it in the body's x-z plane (edge azimuth -a)."""
    az = np.asarray(azimuths)
    gap = np.abs(np.angle(np.exp(1j * (az[None, :] + az[:, None]))))
    return tuple(int(j) for j in gap.argmin(axis=1))


def mirror_map(src: PaceProblem, dst: PaceProblem, mirror_leg: tuple[int, ...]
               ) -> MirrorMap | None:
    """The :class:`MirrorMap` from ``src`` to ``dst`` (``mirror_leg[j]``: the leg that
    mirrors leg j), checked numerically around a pace from the rest pose: None unless
    dst's objective and constraints at the mirrored points are src's, the constraints
    permuted (to 1e-9)."""
    a, b = src.problem, dst.problem
    if a.x_groups.keys() != b.x_groups.keys() or len(a.lbg) != len(b.lbg):
        return None
    mx = _signed_permutation(a.x_groups, len(a.x0), src, dst, mirror_leg)
    mp = _signed_permutation(a.p_groups, len(a.p), src, dst, mirror_leg)
    fg_src, fg_dst = (ca.Function("fg", [q.nlp["x"], q.nlp["p"]], [q.nlp["f"], q.nlp["g"]])
                      for q in (a, b))
    x, p = _rest_pace(src)
    rng = np.random.default_rng(0)
    match = np.ones((len(a.lbg), len(a.lbg)), dtype=bool)
    for k in range(4):  # perturbed points tell apart the values a symmetric pose repeats
        xk = x + (k > 0) * rng.normal(0.0, 1e-3, x.size)
        pk = p + (k > 0) * rng.normal(0.0, 1e-3, p.size)
        f_a, g_a = (np.array(v).ravel() for v in fg_src(xk, pk))
        f_b, g_b = (np.array(v).ravel() for v in fg_dst(mx @ xk, mp @ pk))
        f_a, f_b = float(f_a[0]), float(f_b[0])
        if not (np.isfinite(g_a).all() and abs(f_a - f_b) <= 1e-9 * (1.0 + abs(f_a))):
            return None
        match &= np.abs(g_b[:, None] - g_a[None, :]) <= 1e-9 * (1.0 + np.abs(g_a[None, :]))
    # Constraints equal at every point (a pose constrained in two stages) may pair
    # either way: any one-to-one pairing of the matches will do.
    perm, used = np.empty(len(match), dtype=int), set()
    for i, row in enumerate(match):
        free = [j for j in np.flatnonzero(row).tolist() if j not in used]
        if not free:
            return None
        perm[i] = free[0]
        used.add(free[0])
    return MirrorMap(mx, mp, perm)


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
                       translation_map(problem.x_groups, len(problem.x0)),
                       translation_map(problem.p_groups, len(problem.p)))


def build_pace_problems(params: PlannerParams, kin: SymbolicKinematics | None = None
                        ) -> dict[tuple[int, ...], PaceProblem]:
    """The pace problem of each swing tripod."""
    kin = kin or SymbolicKinematics()
    ik = LegInverse(kin.robot)
    problems = {tri: build_pace_problem(tri, params, kin, ik) for tri in TRIPODS}
    legs = mirror_legs(PTINTO.edge_azimuths)
    for tri, pp in problems.items():
        other = next(t for t in TRIPODS if t != tri)
        pp.mirror = mirror_map(problems[other], pp, legs)
    return problems
