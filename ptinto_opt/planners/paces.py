"""The pace loop of the baseline and the movement lists: pace after pace until the goal, a
blocked pace, two consecutive short paces, or the pace limit (PTINTO.md section 4's goal
and impasse rules). The optimiser's run is a search instead (optimiser/search.py)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class PaceEnd:
    """How one pace ended: the body centre's x [m]; ``short``: it advanced less than one
    Step; ``blocked``: why no pace can follow (the run ends)."""

    body_x: float
    short: bool = False
    blocked: str | None = None


@dataclass(frozen=True)
class StopRules:
    """``goal_x``: reached when the body centre's x is at least this at the end of a pace
    (None: no goal); ``max_paces``: paces to begin at most; ``short_limit``: consecutive
    short paces that block the run (None: the method has its own impasse rule);
    ``where``: appended to the reasons (e.g. a movement list's line)."""

    goal_x: float | None
    max_paces: int
    short_limit: int | None = 2
    where: str = ""


@dataclass(frozen=True)
class LoopEnd:
    """``status`` (reached, blocked or paces_exhausted), ``reason``, ``paces`` begun, the
    compute time of each, and the count of consecutive short paces at the end."""

    status: str
    reason: str
    paces: int
    pace_times: tuple[float, ...]
    short: int = 0


def _paces(n: int) -> str:
    return f"{n} pace" if n == 1 else f"{n} paces"


def run_paces(pace: Callable[[int], PaceEnd], rules: StopRules, first: int = 1,
              short: int = 0, progress: Callable[[int], None] | None = None,
              start_x: float | None = None) -> LoopEnd:
    """Call ``pace(n)`` for n = first, first + 1, ... until a stop rule holds.

    After each pace, in order: a blocked pace ends the run; the goal reached ends it (even
    when that pace was short); then the short-pace rule; the pace limit last. ``short``:
    consecutive short paces before the first (the count goes on in :attr:`LoopEnd.short`);
    ``progress``: called with each pace's number once it is done; ``start_x``: the body's
    x before the first pace: a goal already reached there takes no pace.
    """
    times: list[float] = []
    x = start_x
    n = first - 1
    if rules.goal_x is not None and x is not None and x >= rules.goal_x:
        return LoopEnd("reached", _reached(x, rules, None), n, (), short)
    for n in range(first, first + rules.max_paces):
        t = time.perf_counter()
        end = pace(n)
        times.append(time.perf_counter() - t)
        if progress is not None:
            progress(n)
        if end.blocked is not None:
            return LoopEnd("blocked", end.blocked, n, tuple(times), short)
        x = end.body_x
        short = short + 1 if end.short else 0
        if rules.goal_x is not None and x >= rules.goal_x:
            return LoopEnd("reached", _reached(x, rules, n), n, tuple(times), short)
        if rules.short_limit is not None and short >= rules.short_limit:
            return LoopEnd("blocked", f"pace {n} at body x = {x:.3f} m{rules.where}: "
                           f"{_paces(rules.short_limit)} in a row advanced less than one "
                           "Step", n, tuple(times), short)
    return LoopEnd("paces_exhausted", exhausted_reason(rules.max_paces, x, rules.goal_x)
                   + rules.where, n, tuple(times), short)


def _reached(x: float, rules: StopRules, pace: int | None) -> str:
    return reached_reason(x, rules.goal_x, pace) + rules.where


def reached_reason(x: float, goal_x: float, pace: int | None) -> str:
    """Why a run reached its goal: the body centre's x [m] at the end of ``pace`` (None:
    before the first)."""
    when = "before the first pace" if pace is None else f"at the end of pace {pace}"
    return f"the body centre reached x = {x:.3f} m >= goal {goal_x:.3f} m {when}"


def exhausted_reason(max_paces: int, x: float | None, goal_x: float | None) -> str:
    """Why a run ended after its pace limit: where the body centre is (None: unknown)."""
    where = "" if x is None else f": the body centre is at x = {x:.3f} m"
    goal = "" if goal_x is None else f", goal {goal_x:.3f} m"
    return f"{_paces(max_paces)} done without reaching the goal{where}{goal}"
