"""The suite runs the optimiser's problem variants (heading, turning, statics) on
interpreted evaluations: the same functions, without compiling each for minutes on a
machine (CI) that has none cached. The plain problems stay compiled.

Hypothesis runs derandomised (the same examples on every run and machine), and the plans
several tests only read are made once per session (``plans``)."""

import os

import pytest
from hypothesis import settings

os.environ.setdefault("PTINTO_OPT_COMPILE_VARIANTS", "0")

settings.register_profile("ptinto", derandomize=True, deadline=None, print_blob=True)
settings.load_profile("ptinto")


class Plans:
    """The optimiser's default plan of each named terrain, made on first request."""

    def __init__(self):
        self._made = {}

    def __call__(self, name: str):
        """The :func:`~ptinto_opt.planners.optimiser.planner.plan` of ``load_terrain(name)``
        with default options (a test must not change it: the next reads the same one).

        Args:
            name: a terrain name or spec, as ``load_terrain`` takes it.

        Returns:
            The run's result.
        """
        if name not in self._made:
            from ptinto_opt.planners.optimiser.planner import plan
            from ptinto_opt.terrain.ground import load_terrain

            self._made[name] = plan(load_terrain(name))
        return self._made[name]


@pytest.fixture(scope="session")
def plans() -> Plans:
    """The default plans of named terrains, each made once per session."""
    return Plans()
