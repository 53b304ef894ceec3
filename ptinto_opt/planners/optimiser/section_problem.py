"""One section of the paper's method as a problem alone (tests and examples): the same
stage builders as the pace NLP, with an objective of its own."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.params import Limits
from ptinto_opt.planners.optimiser.sections import (
    SECTION_KINDS,
    StageContext,
    angles_stage,
    height_stage,
    lower_stage,
    mid_range_cost,
    progress_stage,
    raise_stage,
    set_limits,
)
from ptinto_opt.planners.optimiser.solvers import NLPBuilder, Problem
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics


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
    start = ctx.start_pose()
    body0, feet0 = start.body, start.feet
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
        end, body = lower_stage(ctx, "lower", start, swing, support, ctx.landing_tops(swing))
        nlp.minimize(ca.sumsqr(body - body0))
    else:
        if kind == "angles":
            end, _ = angles_stage(ctx, "angles", start, support)
        else:
            end, _ = height_stage(ctx, "height", start, support)
        nlp.minimize(mid_range_cost(ctx.last_angles))
    problem = nlp.build()
    set_limits(problem, 0.0, Limits().stability_margin)
    return SectionProblem(kind, problem, ctx, tuple(swing))
