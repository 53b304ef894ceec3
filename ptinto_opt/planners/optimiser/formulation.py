"""One pace as one NLP: the five section stages chained, plus a one-pace look-ahead (the
next pace's raise and progress, so a pace never ends where the next cannot go on), in a
solid variant keeping tibias out of obstacle boxes; its translation and mirror maps come
from the declared rules, and a solve sets and reads it as a :class:`.problem.PaceProblem`.

A pace swings a tripod, one leg or two (:mod:`.swing_sets`). The tripods' problems are
built together, compiled, with their mirror maps (:func:`pace_problems`); any other swing
set's on first request, interpreted (:func:`pace_problem`): 21 sets would take an hour to
compile, and a planner asks for few of them.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.params import Formulation, Limits
from ptinto_opt.planners.optimiser.problem import MirrorMap, PaceProblem, variant_name
from ptinto_opt.planners.optimiser.sections import (
    StageContext,
    ahead,
    angles_stage,
    height_stage,
    linear_stage,
    lower_stage,
    mid_range_cost,
    progress_stage,
    raise_stage,
)
from ptinto_opt.planners.optimiser.setting import Landing, Obstacle, PaceSetting
from ptinto_opt.planners.optimiser.solvers import NLPBuilder
from ptinto_opt.planners.optimiser.swing_sets import check_swing, next_swing, standing
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.planners.optimiser.variables import (
    DIRECTION,
    POINT,
    SCALAR,
    YAW,
    Param,
    Var,
    mirror_matrix,
    missing_rules,
    per_leg,
    translation_matrix,
)
from ptinto_opt.robot.geometry import PTINTO, TRIPODS, feet_local, rest_angles


def _rest_pace(pp: PaceProblem, geo=PTINTO) -> tuple[np.ndarray, np.ndarray]:
    """A point (x, p) of ``pp`` where its constraints are defined, from its rules: the
    initial guess of a pace from the rest pose at the origin (slightly tilted), landing on
    boxes 30 cm ahead of the swing feet at three heights; in a solid problem, obstacle
    boxes for legs 1-3 (a slot left unused)."""
    body = np.array([0.0, 0.0, geo.body_height])
    feet = feet_local(rest_angles(geo), geo) + body
    tops = (0.0, 0.05, 0.1)[:len(pp.swing)]
    landings = tuple(Landing((0, 0), (f[0] + 0.2, f[0] + 0.4, f[1] - 0.1, f[1] + 0.1), top,
                             0.1 + top) for f, top in zip(feet[list(pp.swing)], tops,
                                                           strict=True))
    # 30 cm blocks ahead of legs 1 and 2 and beside leg 3, while other slots stay unused.
    obstacles = tuple(Obstacle(j, (f[0] + dx, f[0] + dx + 0.5, f[1] + dy, f[1] + dy + 0.5),
                               0.3, -1.0) for j, f, dx, dy in
                      ((0, feet[0], 0.1, -0.25), (1, feet[1], 0.1, -0.25),
                       (2, feet[2], -0.25, 0.1)))[:max(0, min(3, pp.obstacle_slots - 1))]
    s = PaceSetting(Knot(body, 0.01, -0.02, feet, 0.03), pp.swing, landings,
                    np.full(len(pp.look_swing), 0.1),
                    0.01, 0.0, Limits(), 0.2, direction=(0.8, 0.6), turn_target=0.2,
                    obstacles=obstacles)
    pp.configure(s)
    pp.initial_guess(s)
    return pp.problem.x0.copy(), pp.problem.p.copy()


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
    mx = mirror_matrix(a.x_groups, a.x_rules, b.x_rules, len(a.x0), mirror_leg)
    mp = mirror_matrix(a.p_groups, a.p_rules, b.p_rules, len(a.p), mirror_leg)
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


def build_pace_problem(swing: tuple[int, ...], form: Formulation, kin: SymbolicKinematics,
                       ik: LegInverse, dense_evals: bool = True) -> PaceProblem:
    """The pace problem of one swing set, with evaluations for Ipopt (compiled for a
    tripod's plain problem); ``dense_evals``: and with those the interior-point method
    needs.

    Stability, at every path sample: raise, progress and lower keep the CoM inside the
    polygon of the standing feet; angles, height and the look-ahead inside that of the
    feet the next pace stands on, the legs not in :func:`.swing_sets.next_swing` (for a
    tripod, the landed tripod). Polygons take their corners in the legs' order around
    the body (:func:`.swing_sets.standing`).

    Args:
        swing: the legs that swing (0-based): one, two, or a tripod.
        form: the formulation (samples, variant, weights).
        kin: the symbolic kinematics.
        ik: the legs' inverse geometry.
        dense_evals: give it the interior-point method's evaluations too.

    Returns:
        The built, unsolved pace problem.
    """
    swing = check_swing(swing)
    stance = tuple(j for j in range(6) if j not in swing)
    look_swing = next_swing(swing)
    # The next pace's support; for a tripod the landed tripod, ``swing`` itself.
    look_stand = standing(look_swing)
    nlp = NLPBuilder()
    slots = form.obstacle_slots if form.solid else 0
    ctx = StageContext(nlp, kin, ik, form.samples, statics=form.statics,
                       heading=form.heading, turning=form.turning, obstacle_slots=slots,
                       sharpness=form.solid_sharpness)
    start = ctx.start_pose()
    ctx.log_start(start)
    body0, feet0 = start.body, start.feet
    top = ctx.landing_tops(swing)
    # Set per pace from the terrain's roughness.
    w_mid = nlp.parameter("w/mid", 1, Param(SCALAR, lambda s: s.w_mid, exact=True))
    # The pace's direction of travel in the world (a unit vector, or 0 to stay put); +x
    # without a heading (the expressions are then those of a walk along +x, exactly).
    d = (nlp.parameter("dir/world", 2, Param(DIRECTION, lambda s: s.direction))
         if ctx.heading else None)
    stance_poly = ca.horzcat(*[feet0[:, j] for j in standing(swing)])

    p1, _, lift = raise_stage(ctx, "raise", start, swing, stance_poly)
    p2, _, _ = progress_stage(ctx, "progress", p1, swing, stance_poly)
    p3, _ = lower_stage(ctx, "lower", p2, swing, stance_poly, top)
    next_poly = ca.horzcat(*[p3.feet[:, j] for j in look_stand])
    # With six feet down the support hull contains the next pace's support polygon:
    # keeping the CoM inside that is sufficient, and it is where the next pace starts from.
    p4, _ = angles_stage(ctx, "angles", p3, next_poly)
    p5, _ = height_stage(ctx, "height", p4, next_poly)
    end_angles = ctx.last_angles

    # Look-ahead: the next pace lifts its swing feet and advances on the others (after a
    # tripod: lifts our stance feet and advances on the landed ones).
    look_body = nlp.variable("look/body", 3, Var(POINT, ahead))
    look_lift = nlp.parameter("look/lift", len(look_swing),
                              Param(per_leg(look_swing), lambda s: s.look_lift))
    cols = []
    for j in range(6):
        f = p5.feet[:, j]
        cols.append(f + ca.vertcat(0, 0, look_lift[look_swing.index(j)])
                    if j in look_swing else f)
    lifted = ca.horzcat(*cols)
    q1 = linear_stage(ctx, "look_raise", p5, look_body, lifted, next_poly, look_stand,
                      look=True)
    advance = nlp.variable("look/advance", 1, Var(
        SCALAR, lambda s: s.guess_advance, lambda s: (0.0, s.limits.max_look_advance)))
    if d is None:
        body_end = look_body + advance * p5.rot[:, 0]
    else:  # along the pace's direction as the body frame sees it at the end
        cy, sy = ca.cos(p5.yaw), ca.sin(p5.yaw)
        d_local = ca.vertcat(cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1], 0)
        body_end = look_body + advance * ca.mtimes(p5.rot, d_local)
    moved = ca.horzcat(*[lifted[:, j] + (body_end - look_body) if j in look_swing
                         else lifted[:, j] for j in range(6)])
    linear_stage(ctx, "look_progress", q1, body_end, moved, next_poly, look_stand, look=True)

    travel = (ca.sumsqr(p1.body - body0) + ca.sumsqr(p2.body - p1.body)
              + ca.sumsqr(p3.body - p2.body) + ca.sumsqr(lift - feet0[2, list(swing)].T))

    def along(end: ca.SX, begin: ca.SX) -> ca.SX:  # the move's part along the direction
        if d is None:
            return end[0] - begin[0]
        return d[0] * (end[0] - begin[0]) + d[1] * (end[1] - begin[1])

    def across(end: ca.SX, begin: ca.SX) -> ca.SX:
        if d is None:
            return end[1] - begin[1]
        return -d[1] * (end[0] - begin[0]) + d[0] * (end[1] - begin[1])

    cost = (-form.w_progress * along(p5.body, body0)
            - form.w_lookahead * along(body_end, p5.body)
            + w_mid * mid_range_cost(end_angles)
            + form.w_travel * travel
            + form.w_lateral * ca.sumsqr(across(p5.body, body0)))
    if form.turning:
        target = nlp.parameter("turn/target", 1, Param(YAW, lambda s: s.turn_target))
        cost += form.w_turn * ca.sumsqr(p5.yaw - target)
    if form.objective == "work":
        cost += form.w_work * ctx.statics.work()
    nlp.minimize(cost)
    variant = variant_name(form)
    name = f"pace_{''.join(str(j) for j in swing)}_s{form.samples}{variant}"
    missing = missing_rules(nlp.x.rules, nlp.p.rules)
    if missing:  # before the build, which may start a compilation
        raise ValueError(f"pace problem groups without a guess or value: {missing}")
    # Ipopt's evaluations whatever the solver sequence: Ipopt plans or gives second
    # opinions in each. A solid problem only repairs a candidate that put a leg in a
    # block (a few solves per run), so it is never compiled: its four libraries take
    # ~10 min to compile. Nor is a problem of a swing set other than a tripod: there are
    # 21, each minutes to compile.
    problem = nlp.build(fast_name=name if dense_evals else None, ipopt_name=f"{name}_ipopt",
                        variant=bool(variant),
                        interpreted=bool(slots) or swing not in TRIPODS)
    return PaceProblem(swing, stance, problem, ctx,
                       translation_matrix(problem.x_groups, problem.x_rules, len(problem.x0)),
                       translation_matrix(problem.p_groups, problem.p_rules, len(problem.p)),
                       form=form, look_swing=look_swing)


_BUILT: dict[tuple[Formulation, bool], dict[tuple[int, ...], PaceProblem]] = {}
# The problems of the other swing sets, by formulation, dense evaluations and set.
_BUILT_SETS: dict[tuple[Formulation, bool, tuple[int, ...]], PaceProblem] = {}


def pace_problems(form: Formulation, dense_evals: bool = True
                  ) -> dict[tuple[int, ...], PaceProblem]:
    """The pace problem of each swing tripod, built once per process, formulation and
    whether they have compiled evaluations."""
    key = (form, dense_evals)
    if key not in _BUILT:
        _BUILT[key] = build_pace_problems(form, dense_evals=dense_evals)
    return _BUILT[key]


def pace_problem(form: Formulation, swing: tuple[int, ...], dense_evals: bool = True
                 ) -> PaceProblem:
    """The pace problem of one swing set, built once per process, formulation and whether
    it has the interior-point method's evaluations: a tripod's from :func:`pace_problems`,
    any other set's built on this first request, with interpreted evaluations.

    Args:
        form: the formulation.
        swing: the legs that swing (0-based, any order): one, two, or a tripod.
        dense_evals: with the interior-point method's evaluations.

    Returns:
        The built problem (shared: its parameters and bounds are set per solve).
    """
    swing = check_swing(swing)
    if swing in TRIPODS:
        return pace_problems(form, dense_evals)[swing]
    key = (form, dense_evals, swing)
    if key not in _BUILT_SETS:
        kin = SymbolicKinematics()
        _BUILT_SETS[key] = build_pace_problem(swing, form, kin, LegInverse(kin.robot),
                                              dense_evals)
    return _BUILT_SETS[key]


def built_problems(dense_evals: bool = True) -> list[PaceProblem]:
    """Every pace problem built so far in this process (any formulation and swing set)
    with or without the interior-point method's evaluations."""
    return [pp for (_, d), probs in _BUILT.items() if d == dense_evals
            for pp in probs.values()] + [pp for (_, d, _), pp in _BUILT_SETS.items()
                                         if d == dense_evals]


def build_pace_problems(form: Formulation, kin: SymbolicKinematics | None = None,
                        dense_evals: bool = True) -> dict[tuple[int, ...], PaceProblem]:
    """The pace problem of each swing tripod, with their mirror maps."""
    kin = kin or SymbolicKinematics()
    ik = LegInverse(kin.robot)
    problems = {tri: build_pace_problem(tri, form, kin, ik, dense_evals) for tri in TRIPODS}
    legs = mirror_legs(PTINTO.edge_azimuths)
    for tri, pp in problems.items():
        other = next(t for t in TRIPODS if t != tri)
        pp.mirror = mirror_map(problems[other], pp, legs)
    return problems
