"""The rules an optimiser variable or parameter is declared with.

A :class:`Layout` says how a vector moves when the whole pace is translated and when it is
mirrored left to right (PTinto is symmetric about its Lx axis); a :class:`Var` adds its
bounds and initial guess, a :class:`Param` its value, each a function of the
:class:`~ptinto_opt.planners.optimiser.setting.PaceSetting` of a solve. The translation and mirror
maps, the bounds, the guess and the parameter vector are all generated from them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ptinto_opt.planners.optimiser.setting import PaceSetting


@dataclass(frozen=True)
class Layout:
    """A vector made of chunks of ``len(moves)`` entries, one per leg of ``legs`` (None:
    not per leg). Under a translation d, entry e of every chunk moves by d[moves[e]]
    (None: it does not move); under the mirror in the body's x-z plane, the chunk of leg
    j takes the chunk of the mirror leg of j, entry e times ``signs[e]``."""

    moves: tuple[int | None, ...]
    signs: tuple[float, ...]
    legs: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        if len(self.moves) != len(self.signs):
            raise ValueError("a layout needs one sign per moving entry")

    def chunks(self, n: int) -> int:
        k = len(self.moves)
        if n % k or (self.legs is not None and n // k != len(self.legs)):
            raise ValueError(f"a vector of {n} does not fit the layout {self}")
        return n // k


POINT = Layout((0, 1, 2), (1.0, -1.0, 1.0))  # a position in the world
ATTITUDE = Layout((None, None), (-1.0, 1.0))  # roll, pitch: the mirror flips roll
SCALAR = Layout((None,), (1.0,))  # unchanged by both
PAYLOAD = Layout((None,) * 4, (1.0, 1.0, -1.0, 1.0))  # mass, local point: the mirror flips y
YAW = Layout((None,), (-1.0,))  # a heading: the mirror flips it
DIRECTION = Layout((None, None), (1.0, -1.0))  # a horizontal world direction (unit or 0)


def points(legs: tuple[int, ...]) -> Layout:
    return Layout((0, 1, 2), (1.0, -1.0, 1.0), tuple(legs))


def ground_points(legs: tuple[int, ...]) -> Layout:
    """x, y per leg."""
    return Layout((0, 1), (1.0, -1.0), tuple(legs))


def heights(legs: tuple[int, ...]) -> Layout:
    """A world height per leg."""
    return Layout((2,), (1.0,), tuple(legs))


def per_leg(legs: tuple[int, ...]) -> Layout:
    """A number per leg that no translation moves."""
    return Layout((None,), (1.0,), tuple(legs))


Bounds = Callable[[PaceSetting], tuple]


@dataclass(frozen=True)
class Var:
    """A variable's rules: its layout, bounds (None: free) and initial guess."""

    layout: Layout
    guess: Callable[[PaceSetting], object] | None = None
    bounds: Bounds | None = None


@dataclass(frozen=True)
class Param:
    """A parameter's rules: its layout and its value; ``exact``: a solve under other
    parameters is a warm start for this one only where this one is equal (not near)."""

    layout: Layout
    value: Callable[[PaceSetting], object] | None = None
    exact: bool = False


def missing_rules(x_rules: dict, p_rules: dict) -> list[str]:
    """The variables without a guess and the parameters without a value."""
    return ([n for n, r in x_rules.items() if r.guess is None]
            + [n for n, r in p_rules.items() if r.value is None])


def translation_matrix(groups: dict[str, slice], rules: dict, n: int) -> np.ndarray:
    """(n, 3): how the vector of ``groups`` moves under a translation d: v -> v + T d."""
    t = np.zeros((n, 3))
    for name, sl in groups.items():
        lay: Layout = rules[name].layout
        rows = np.arange(n)[sl]
        k = len(lay.moves)
        lay.chunks(len(rows))
        for e, axis in enumerate(lay.moves):
            if axis is not None:
                t[rows[e::k], axis] = 1.0
    return t


def mirror_matrix(groups: dict[str, slice], src_rules: dict, dst_rules: dict, n: int,
                  mirror_leg: tuple[int, ...]) -> np.ndarray:
    """(n, n) signed permutation taking a vector of the src problem to the dst one's,
    mirrored (``mirror_leg[j]``: the leg mirroring leg j)."""
    out = np.zeros((n, n))
    for name, sl in groups.items():
        src, dst = src_rules[name].layout, dst_rules[name].layout
        rows = np.arange(n)[sl]
        k = len(dst.moves)
        count = dst.chunks(len(rows))
        for i in range(count):
            j = i if dst.legs is None else src.legs.index(mirror_leg[dst.legs[i]])
            for e in range(k):
                out[rows[k * i + e], rows[k * j + e]] = dst.signs[e]
    return out
