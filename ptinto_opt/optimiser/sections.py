"""Section stages: the paper's five movement sections as pieces of an NLP.

A stage goes from a start :class:`Pose` to an end pose along a path that the dense
re-sampling (:mod:`ptinto_opt.optimiser.densify`) follows exactly: straight lines for the
body and the feet in raise, progress, lower and height; roll and pitch interpolated
linearly in the angles section. Each builder adds the stage's end-pose variables, imposes
the constraints at ``samples`` points along the path (the end included), and returns the
end pose, so stages chain by construction (the end of one IS the start of the next: the
continuity constraint is exact).

Constraints at every sample: all 18 angles inside Table I shrunk by a margin (bounds set
per solve); the centre of mass inside the support triangle by the stability margin.
Swing feet move as the paper requires: vertically in raise and lower, horizontally above
the highest block they sweep over in progress.

:func:`build_section_problem` wraps a single stage into a stand-alone problem whose start
pose is a parameter: ``build_*`` returns it unsolved, :meth:`Problem.solve` solves it.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..geometry import PTINTO
from .legik import LegInverse
from .nlp import NLPBuilder, Problem
from .params import PlannerParams
from .symbolic import SymbolicKinematics, rot_rpy

SECTION_KINDS = ("raise", "progress", "lower", "angles", "height")


@dataclass(frozen=True)
class Pose:
    """A symbolic robot pose: body centre [m], roll and pitch [rad] (B = Ry Rx), feet (3x6
    world) [m]."""

    body: ca.SX
    roll: ca.SX
    pitch: ca.SX
    feet: ca.SX

    @property
    def rot(self) -> ca.SX:
        return rot_rpy(self.roll, self.pitch, 0.0)


class StageContext:
    """What every stage needs: the NLP being declared, kinematics, sample count.

    Every path sample is constrained through one function of the pose,
    :attr:`sample_function` (its angles and stability margins).
    """

    def __init__(self, nlp: NLPBuilder, kin: SymbolicKinematics, ik: LegInverse,
                 samples: int):
        self.nlp = nlp
        self.kin = kin
        self.ik = ik
        self.samples = samples
        self.angle_groups: list[str] = []
        self.stability_groups: list[str] = []
        # The 18 angles at the latest constrained sample: after a stage, its end angles.
        self.last_angles: ca.SX | None = None
        self.sample_function = _sample_function(kin, ik)

    def constrain_pose(self, name: str, pose: Pose, support: ca.SX) -> ca.SX:
        """Angle-range and stability constraints of one path sample; returns its angles.

        ``support`` is the 3x3 world positions (columns) of the supporting tripod.
        """
        ang, margins = self.sample_function(pose.body, ca.vertcat(pose.roll, pose.pitch),
                                            pose.feet, support[:2, :])
        self.last_angles = ang
        self.nlp.constrain(f"{name}/angles", ang)
        self.angle_groups.append(f"{name}/angles")
        # Their curvature (the CoM's second derivatives through every leg's inverse
        # geometry) is ~85% of the Hessian's code and is left out of the fast solver's:
        # measured on flat, paper and random terrains, the same iteration counts.
        self.nlp.constrain(f"{name}/stability", margins, in_hessian=False)
        self.stability_groups.append(f"{name}/stability")
        return ang


def _sample_function(kin: SymbolicKinematics, ik: LegInverse) -> ca.Function:
    """(body [m] (3), roll-pitch [rad] (2), feet 3x6 world [m], support 2x3 world [m]) ->
    (18 angles [rad], 3 stability margins [m]) of one pose."""
    body, rp = ca.SX.sym("body", 3), ca.SX.sym("rp", 2)
    feet, support = ca.SX.sym("feet", 3, 6), ca.SX.sym("support", 2, 3)
    rot = rot_rpy(rp[0], rp[1], 0.0)
    local = ca.mtimes(rot.T, feet - ca.repmat(body, 1, 6))
    ang = ca.vertcat(*[ik.angles(j, local[:, j]) for j in range(6)])
    com = body + ca.mtimes(rot, kin.com_local(ang))
    return ca.Function("pose_sample", [body, rp, feet, support],
                       [ang, triangle_margins(com[:2], support)])


def mid_range_cost(angles: ca.SX, geo=PTINTO) -> ca.SX:
    """Sum of squared distances of the 18 angles from mid-range, in half-ranges."""
    mid = np.tile(geo.mid_angles, 6)
    half = np.tile(geo.half_range, 6)
    return ca.sumsqr((angles - mid) / half)


def triangle_margins(point: ca.SX, tri: ca.SX) -> ca.SX:
    """Signed distances [m] of ``point`` (2) to the three edges of ``tri`` (2x3), positive
    inside, whatever the triangle's orientation."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    out = []
    for p, q in ((a, b), (b, c), (c, a)):
        e = q - p
        cross = e[0] * (point[1] - p[1]) - e[1] * (point[0] - p[0])
        out.append(ca.sign(area) * cross / ca.norm_2(e))
    return ca.vertcat(*out)


def _lerp(a, b, t: float):
    return a + t * (b - a)


def linear_stage(ctx: StageContext, name: str, start: Pose, body_end: ca.SX,
                 feet_end: ca.SX, support: ca.SX) -> Pose:
    """Straight-line body and feet from ``start`` to the end; orientation kept."""
    end = Pose(body_end, start.roll, start.pitch, feet_end)
    for k in range(1, ctx.samples + 1):
        t = k / ctx.samples
        sample = Pose(_lerp(start.body, body_end, t), start.roll, start.pitch,
                      _lerp(start.feet, feet_end, t))
        ctx.constrain_pose(f"{name}/{k}", sample, support)
    return end


def _with_swing(feet: ca.SX, swing: tuple[int, ...], columns: list[ca.SX]) -> ca.SX:
    cols = [feet[:, j] for j in range(6)]
    for j, c in zip(swing, columns, strict=True):
        cols[j] = c
    return ca.horzcat(*cols)


def raise_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                support: ca.SX) -> tuple[Pose, ca.SX, ca.SX]:
    """Raise: the swing feet go straight up to heights ``lift_z`` while the body moves.

    Variables: ``{name}/body`` (3) [m], ``{name}/lift_z`` (3) world heights [m].
    """
    body = ctx.nlp.variable(f"{name}/body", 3)
    lift = ctx.nlp.variable(f"{name}/lift_z", 3)
    cols = [ca.vertcat(start.feet[0, j], start.feet[1, j], lift[i])
            for i, j in enumerate(swing)]
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support)
    return end, body, lift


def progress_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                   support: ca.SX) -> tuple[Pose, ca.SX, ca.SX]:
    """Progress: the body moves, the swing feet travel level to above their landing.

    Variables: ``{name}/body`` (3) [m], ``{name}/landing_xy`` (2 per swing foot) [m].
    """
    body = ctx.nlp.variable(f"{name}/body", 3)
    land = ctx.nlp.variable(f"{name}/landing_xy", 2 * len(swing))
    cols = [ca.vertcat(land[2 * i], land[2 * i + 1], start.feet[2, j])
            for i, j in enumerate(swing)]
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support)
    return end, body, land


def lower_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                support: ca.SX, top: ca.SX) -> tuple[Pose, ca.SX]:
    """Lower: the swing feet go straight down onto their block tops ``top`` (a parameter).

    Variables: ``{name}/body`` (3) [m].
    """
    body = ctx.nlp.variable(f"{name}/body", 3)
    cols = [ca.vertcat(start.feet[0, j], start.feet[1, j], top[i]) for i, j in enumerate(swing)]
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support)
    return end, body


def angles_stage(ctx: StageContext, name: str, start: Pose, support: ca.SX
                 ) -> tuple[Pose, ca.SX]:
    """Adapt angles: the body turns about its centre to a new roll and pitch, feet fixed.

    Variables: ``{name}/roll_pitch`` (2) [rad].
    """
    rp = ctx.nlp.variable(f"{name}/roll_pitch", 2)
    n = max(1, ctx.samples // 2)
    for k in range(1, n + 1):
        t = k / n
        sample = Pose(start.body, _lerp(start.roll, rp[0], t), _lerp(start.pitch, rp[1], t),
                      start.feet)
        ctx.constrain_pose(f"{name}/{k}", sample, support)
    return Pose(start.body, rp[0], rp[1], start.feet), rp


def height_stage(ctx: StageContext, name: str, start: Pose, support: ca.SX
                 ) -> tuple[Pose, ca.SX]:
    """Relocate height: the body moves along its own z axis (Lz), feet fixed.

    Variables: ``{name}/dz`` (1) [m].
    """
    dz = ctx.nlp.variable(f"{name}/dz", 1)
    body_end = start.body + dz * start.rot[:, 2]
    n = max(1, ctx.samples // 2)
    for k in range(1, n + 1):
        t = k / n
        sample = Pose(_lerp(start.body, body_end, t), start.roll, start.pitch, start.feet)
        ctx.constrain_pose(f"{name}/{k}", sample, support)
    return Pose(body_end, start.roll, start.pitch, start.feet), dz


def set_limits(problem: Problem, ctx: StageContext, angle_margin: float,
               stability_margin: float, geo=PTINTO) -> None:
    """Per-solve bounds of every angle and stability group of ``ctx``."""
    lo = np.tile(np.asarray(geo.angle_min) + angle_margin, 6)
    hi = np.tile(np.asarray(geo.angle_max) - angle_margin, 6)
    for g in ctx.angle_groups:
        problem.bound_constraint(g, lo, hi)
    for g in ctx.stability_groups:
        problem.bound_constraint(g, stability_margin, np.inf)


@dataclass
class SectionProblem:
    """A stand-alone section: its built problem and the context that declared it."""

    kind: str
    problem: Problem
    ctx: StageContext
    swing: tuple[int, ...]


def build_section_problem(kind: str, swing: tuple[int, ...], samples: int = 4,
                          kin: SymbolicKinematics | None = None,
                          ik: LegInverse | None = None) -> SectionProblem:
    """One section as its own problem, unsolved.

    Parameters (set with ``problem.set_param``): ``start/body`` (3), ``start/roll_pitch``
    (2), ``start/feet`` (18, world, leg-major), and for lower ``land/top`` (3). The
    objective maximises the body's advance along x for raise (none), progress and lower,
    and keeps the angles near mid-range for angles and height.
    """
    if kind not in SECTION_KINDS:
        raise ValueError(f"unknown section {kind!r}")
    kin = kin or SymbolicKinematics()
    ik = ik or LegInverse(kin.robot)
    nlp = NLPBuilder()
    ctx = StageContext(nlp, kin, ik, samples)
    body0 = nlp.parameter("start/body", 3)
    rp0 = nlp.parameter("start/roll_pitch", 2)
    feet0 = ca.reshape(nlp.parameter("start/feet", 18), 3, 6)
    start = Pose(body0, rp0[0], rp0[1], feet0)
    stance = tuple(j for j in range(6) if j not in swing)
    support = ca.horzcat(*[feet0[:, j] for j in (stance if kind != "angles" and
                                                   kind != "height" else swing)])
    if kind == "raise":
        end, body, lift = raise_stage(ctx, "raise", start, swing, support)
        nlp.minimize(ca.sumsqr(body - body0) - 0.01 * ca.sum1(lift))
    elif kind == "progress":
        end, body, _ = progress_stage(ctx, "progress", start, swing, support)
        nlp.minimize(-(body[0] - body0[0]) + ca.sumsqr(body[1:] - body0[1:]))
    elif kind == "lower":
        top = nlp.parameter("land/top", len(swing))
        end, body = lower_stage(ctx, "lower", start, swing, support, top)
        nlp.minimize(ca.sumsqr(body - body0))
    else:
        if kind == "angles":
            end, _ = angles_stage(ctx, "angles", start, support)
        else:
            end, _ = height_stage(ctx, "height", start, support)
        nlp.minimize(mid_range_cost(ctx.last_angles))
    problem = nlp.build()
    set_limits(problem, ctx, 0.0, PlannerParams().stability_margin)
    return SectionProblem(kind, problem, ctx, tuple(swing))
