"""One built pace problem as a solve uses it (:class:`PaceProblem`): its parameters and
bounds set from a :class:`.setting.PaceSetting`, its initial guess, its solution decoded
into the stages' end knots, and the maps that move a solution (the translation) or read a
tripod's as the other tripod's (:class:`MirrorMap`). :mod:`.formulation` builds them.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.params import Formulation
from ptinto_opt.planners.optimiser.sections import (
    START_BODY,
    StageContext,
    landing_group,
    set_limits,
)
from ptinto_opt.planners.optimiser.setting import PaceSetting
from ptinto_opt.planners.optimiser.solvers import Problem, Solution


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
    """The built (unsolved) problem of a pace whose swing set is ``swing``.

    ``stance``: the legs that stand while it swings; ``look_swing``: the legs the
    look-ahead's next pace swings (:func:`.swing_sets.next_swing`: a tripod's stance).
    ``translation`` (nx, 3) and ``p_translation`` (np, 3): how the variables and the
    parameters move when the whole pace is moved by a vector d [m] (from their layouts):
    x -> x + translation d, p -> p + p_translation d. ``mirror``: set by
    :func:`.formulation.build_pace_problems`.
    """

    swing: tuple[int, ...]
    stance: tuple[int, ...]
    problem: Problem
    ctx: StageContext
    translation: np.ndarray
    p_translation: np.ndarray
    mirror: MirrorMap | None = None  # the other tripod's solutions read as this one's
    form: Formulation = Formulation()  # the record it was built from
    look_swing: tuple[int, ...] = ()

    @property
    def family(self) -> str:
        """Problems of one family have the same variables and parameters."""
        return variant_name(self.form)

    def start_body(self, p: np.ndarray) -> np.ndarray:
        """The start's body centre in a parameter vector [m]."""
        return p[self.problem.p_groups[START_BODY]]

    def landing_xy(self, x: np.ndarray) -> np.ndarray:
        """The swing feet's landing points (x, y per foot) in a solution vector [m]."""
        return x[self.problem.x_groups[landing_group("progress")]]

    @cached_property
    def p_exact(self) -> np.ndarray:
        """Which parameters a warm start needs equal, not near (their rules say)."""
        mask = np.zeros(len(self.problem.p), dtype=bool)
        for name, rule in self.problem.p_rules.items():
            mask[self.problem.p_groups[name]] = rule.exact
        return mask

    @property
    def obstacle_slots(self) -> int:
        """Obstacle slots, each a box one leg's tibia stays out of (0: a plain problem)."""
        return self.ctx.obstacle_slots

    def configure(self, s: PaceSetting) -> None:
        """Parameters and bounds of one solve, from every group's rules."""
        prob = self.problem
        for name, rule in prob.p_rules.items():
            prob.set_param(name, rule.value(s))
        for name, rule in prob.x_rules.items():
            if rule.bounds is not None:
                prob.set_bounds(name, *rule.bounds(s))
        lim, slots = s.limits, self.obstacle_slots
        if s.has_obstacles and not slots:
            raise ValueError("obstacle boxes set for a pace problem without them")
        set_limits(prob, s.angle_margin, lim.stability_margin + lim.knot_stability_extra,
                   s.lookahead, lim.max_actuator_force, obstacle_margin=lim.obstacle_margin,
                   obstacles=s.obstacle_active(slots) if slots else None)

    def initial_guess(self, s: PaceSetting) -> None:
        """``x0`` from every variable's guess rule."""
        for name, rule in self.problem.x_rules.items():
            self.problem.set_initial(name, rule.guess(s))

    def decode(self, sol: Solution, s: PaceSetting) -> list[tuple[str, Knot]]:
        """The solved pace as (section, end knot) per stage, from the start knot on."""
        knot, out = s.start, []
        for stage in self.ctx.stages:
            knot = stage.decode(knot, sol, s)
            out.append((stage.section, knot))
        return out


def variant_name(form: Formulation) -> str:
    """The variant a formulation builds, as its problems' names end ("": the plain walk
    along +x; the number of samples apart)."""
    slots = form.obstacle_slots if form.solid else 0
    return ("" if not form.statics else f"_statics_{form.objective}") + (
        "_turning" if form.turning else "_heading" if form.heading else "") + (
        f"_solid{slots}" if slots else "")
