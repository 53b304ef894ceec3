"""Enclosures: ground closed in by blocks no foot can step onto makes a goal beyond it
impassable by any route; an opening, a diagonal gap or a lower wall proves nothing."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.errors import NoRoute
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.navigation.routes import plan_route
from ptinto_opt.planners.optimiser import plan
from ptinto_opt.terrain.enclosure import enclosure_of
from ptinto_opt.terrain.ground import Terrain, check_start, rest_feet_world

START = (4.0, 4.0)


def _ring(h_cm: int, gap: tuple[int, int] | None = None) -> Terrain:
    h = np.zeros((16, 16), dtype=int)
    h[2:14, 2] = h[2:14, 13] = h[2, 2:14] = h[13, 2:14] = h_cm
    if gap is not None:
        h[gap] = 0
    return Terrain(h, f"ring{h_cm}", START, 15.0)


def _feet(t: Terrain) -> np.ndarray:
    return rest_feet_world(START, check_start(t, START))


def test_a_ring_higher_than_any_foot_reaches_is_impassable_at_once():
    t = _ring(300)
    closed = enclosure_of(t, _feet(t), Goal(15.0))
    assert closed is not None
    assert closed.rows == (3, 12) and closed.columns == (3, 12)
    assert closed.needed > closed.bound
    r = plan(t)
    assert r.status == "impassable" and r.paces == 0
    assert "rows 3-12, columns 3-12" in r.reason and "by any route" in r.reason
    assert "no route" in r.extra["route_note"]


@pytest.mark.parametrize("gap", [(13, 7), (2, 2)])
def test_an_opening_proves_nothing(gap):
    t = _ring(300, gap)  # a gap in a side, or the corner cut (a diagonal way out)
    assert enclosure_of(t, _feet(t), Goal(15.0)) is None


def test_a_ring_a_foot_might_step_onto_proves_nothing():
    t = _ring(150)
    assert enclosure_of(t, _feet(t), Goal(15.0)) is None
    with pytest.raises(NoRoute, match="closed in"):
        plan_route(t, START, Goal(15.0))


def test_a_goal_within_reach_of_the_enclosed_ground_proves_nothing():
    t = _ring(300)
    assert enclosure_of(t, _feet(t), Goal(7.5, 4.0)) is None  # 0.5 m beyond the wall
    assert enclosure_of(t, _feet(t), Goal(12.0, 4.0)) is not None
