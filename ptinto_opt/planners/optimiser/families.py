"""Which pace problem a pace solves: the formulation's variant for its start and intent
(the plain walk along +x, the heading or the turning variant), the problem of its swing
set, and that problem's twins: the knots-only one (one sample per stage, for the solve
that only chooses the landing blocks) and the solid one (tibias kept out of obstacle
boxes). The problems themselves are built and cached by :mod:`.formulation`.
"""

from __future__ import annotations

from dataclasses import replace

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.formulation import pace_problem, pace_problems
from ptinto_opt.planners.optimiser.params import Formulation
from ptinto_opt.planners.optimiser.problem import PaceProblem
from ptinto_opt.planners.optimiser.setting import Intent
from ptinto_opt.robot.geometry import TRIPODS

Family = dict[tuple[int, ...], PaceProblem]  # a formulation's problem of each tripod


class ProblemFamilies:
    """The pace problems of one planner: those of its formulation, built (and compiled)
    up front, and their variants and swing sets on request.

    Args:
        form: the planner's formulation (``PlannerParams.problem_formulation``).
        dense_evals: the problems have the interior-point method's evaluations
            (``SolverParams.dense_evals``).
    """

    def __init__(self, form: Formulation, dense_evals: bool):
        self.form = form
        self.dense_evals = dense_evals
        self.problems, self.coarse = self.family(form)

    def family(self, form: Formulation) -> tuple[Family, Family]:
        """The tripods' pace problems of a formulation and their knots-only twins, for the
        free-landing solve that only chooses the landing blocks (same variables, so its
        solution warm-starts the next).

        Args:
            form: the formulation.

        Returns:
            The problems and their twins, each by swing tripod.
        """
        dense = self.dense_evals
        return pace_problems(form, dense), pace_problems(replace(form, samples=1), dense)

    def families_for(self, start: Knot, intent: Intent) -> tuple[Family, Family]:
        """The tripods' problems (and twins) of :meth:`formulation_for`.

        Args:
            start: the pose the pace starts from.
            intent: where the pace goes.

        Returns:
            The problems and their knots-only twins, each by swing tripod.
        """
        if intent.straight and start.yaw == 0.0:
            return self.problems, self.coarse
        return self.family(self.formulation_for(start, intent))

    def formulation_for(self, start: Knot, intent: Intent) -> Formulation:
        """The formulation of a pace from ``start`` with ``intent``.

        Args:
            start: the pose the pace starts from (its yaw [rad]).
            intent: where the pace goes (its direction, the heading it turns to [rad]).

        Returns:
            The plain formulation for a straight pace from a body facing +x, else its
            heading variant, or its turning one where the pace turns more than 1e-3 rad.
        """
        if intent.straight and start.yaw == 0.0:
            return self.form
        turn = intent.turn_to is not None and abs(intent.turn_to - start.yaw) > 1e-3
        return replace(self.form, heading=True, turning=turn)

    def problems_for(self, start: Knot, intent: Intent, swing: tuple[int, ...]
                     ) -> tuple[PaceProblem, PaceProblem]:
        """The pace problem of one swing set, in the formulation of
        :meth:`formulation_for`, and its knots-only twin.

        Args:
            start: the pose the pace starts from.
            intent: where the pace goes.
            swing: the legs that swing (0-based, sorted); a set other than a tripod's
                problem is built on its first request.

        Returns:
            The problem and its knots-only twin.
        """
        if swing in TRIPODS:
            problems, coarse = self.families_for(start, intent)
            return problems[swing], coarse[swing]
        form, dense = self.formulation_for(start, intent), self.dense_evals
        return (pace_problem(form, swing, dense),
                pace_problem(replace(form, samples=1), swing, dense))

    def solid_twin(self, pp: PaceProblem) -> PaceProblem | None:
        """``pp``'s solid variant (the same variables, so solutions start each other).

        Args:
            pp: a pace problem of these families.

        Returns:
            The solid problem of its swing set, or None where its formulation is solid
            already or has no obstacle slots.
        """
        form = pp.form
        if form.solid or not form.obstacle_slots:
            return None
        return pace_problem(replace(form, solid=True), pp.swing, self.dense_evals)
