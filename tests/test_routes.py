"""Routes around what the robot cannot climb and the benchmark's reference."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.errors import NoRoute, PtintoError
from ptinto_opt.navigation.goals import Goal
from ptinto_opt.navigation.routes import Route, RouteParams, plan_route, shortest_clear_length
from ptinto_opt.robot.footprint import route_footprint
from ptinto_opt.terrain.ground import Terrain, check_start, load_terrain

NAV = ["wall-gap", "wall-corner", "pillars"]


def _samples(route: Route, step: float = 0.02) -> np.ndarray:
    """Points every ``step`` along the route."""
    return np.array([route.point_at(s) for s in np.arange(0.0, route.length + step, step)])


def _rect_distance(pts: np.ndarray, x0, x1, y0, y1) -> np.ndarray:
    """Distance of points from the closed rectangle (0 inside)."""
    return np.hypot(np.maximum(np.maximum(x0 - pts[:, 0], 0), pts[:, 0] - x1),
                    np.maximum(np.maximum(y0 - pts[:, 1], 0), pts[:, 1] - y1))


def _tall_distance(terrain: Terrain, pts: np.ndarray, cm: int = 150) -> np.ndarray:
    """Distance of points from the nearest block at least ``cm`` tall."""
    ti, tj = np.nonzero(terrain.heights_cm >= cm)
    return np.min([_rect_distance(pts, 0.5 * i, 0.5 * i + 0.5, 0.5 * j, 0.5 * j + 0.5)
                   for i, j in zip(ti, tj, strict=True)], axis=0)


def _fits(terrain: Terrain, route, margin: float = 0.07, cm: int = 150) -> bool:
    """Whether the rest footprint grown by ``margin`` [m], turned to the route's heading,
    holds no point of a block at least ``cm`` tall (sampled every 5 cm) all along it."""
    ti, tj = np.nonzero(terrain.heights_cm >= cm)
    g = np.linspace(0.0, 0.5, 11)
    blocks = np.concatenate([np.stack(np.meshgrid(0.5 * i + g, 0.5 * j + g), -1).reshape(-1, 2)
                             for i, j in zip(ti, tj, strict=True)])
    poly = route_footprint(margin)
    reach = float(np.max(np.hypot(*poly.T)))  # no block nearer: nothing to test
    lo, hi = blocks.min(axis=0) - reach, blocks.max(axis=0) + reach
    for s in np.arange(0.0, route.length + 0.1, 0.1):
        p = route.point_at(s)
        if np.any(p < lo) or np.any(p > hi):
            continue
        psi = route.heading_at(s) or 0.0
        c, si = np.cos(psi), np.sin(psi)
        loc = (blocks - p) @ np.array([[c, -si], [si, c]])
        inside = np.ones(len(loc), dtype=bool)
        for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            inside &= (b[0] - a[0]) * (loc[:, 1] - a[1]) - (b[1] - a[1]) * (loc[:, 0] - a[0]) >= 0
        if inside.any():
            return False
    return True


def _ring(inner: int = 6) -> Terrain:
    """A closed ring of 150 cm blocks, rows and columns 4 .. 5 + inner (so the inside is
    inner / 2 m wide), in a 20 x 20 grid."""
    h = np.zeros((20, 20), dtype=int)
    k = 5 + inner
    h[4:k + 1, 4] = h[4:k + 1, k] = h[4, 4:k + 1] = h[k, 4:k + 1] = 150
    return Terrain(h, "ring", (1.0, 1.0), 9.0)


def test_a_line_goal_on_flat_is_the_straight_walk_along_x():
    t = load_terrain("flat")
    r = plan_route(t, t.start_xy, Goal(t.goal_x))
    assert r.is_straight_x()
    np.testing.assert_allclose(r.points, [t.start_xy, (t.goal_x, t.start_xy[1])])
    assert r.length == pytest.approx(t.goal_x - t.start_xy[0])


def test_a_climbable_step_keeps_the_straight_walk():
    t = load_terrain("step-up:30")
    assert plan_route(t, t.start_xy, Goal(t.goal_x)).is_straight_x()


def test_a_plateau_too_high_is_walked_around_outside_the_grid_with_clearance():
    t = load_terrain("step-up:60")  # rows 6-19 at 60 cm: x 3-10 m, y 0-5 m
    r = plan_route(t, t.start_xy, Goal(t.goal_x))
    pts = _samples(r)
    assert pts[:, 1].max() > 5.0 + 1.2 - 1e-6 or pts[:, 1].min() < -1.2 + 1e-6
    assert _rect_distance(pts, 3.0, 10.0, 0.0, 5.0).min() >= 1.2 - 0.01
    assert r.points[-1][0] == pytest.approx(t.goal_x)
    np.testing.assert_allclose(r.points[0], t.start_xy)


def test_the_wall_gap_route_passes_the_gap_near_the_shortest_clear_length():
    t = load_terrain("wall-gap")  # wall x 4.0-4.5 m over y 0-4.5 m, start y = 3 m
    g = Goal(t.goal_x)
    r = plan_route(t, t.start_xy, g)
    pts = _samples(r)
    at_wall = pts[(pts[:, 0] >= 4.0) & (pts[:, 0] <= 4.5)]
    assert at_wall.size and (at_wall[:, 1] >= 4.5 + 1.2 - 0.01).all()
    assert (at_wall[:, 1] <= 8.0).all()  # through the gap inside the grid
    ref = shortest_clear_length(t, t.start_xy, g)
    assert ref * (1 - 0.01) <= r.length <= 1.15 * ref
    assert _tall_distance(t, pts).min() >= 1.2 - 0.01


def test_avoiding_the_gap_takes_the_other_way():
    t = load_terrain("wall-gap")
    gap = (3.5, 5.0, 4.5, 9.0)
    r = plan_route(t, t.start_xy, Goal(t.goal_x), avoid=(gap,))
    pts = _samples(r)
    at_wall = pts[(pts[:, 0] >= 4.0) & (pts[:, 0] <= 4.5)]
    assert at_wall.size and (at_wall[:, 1] <= -1.2 + 0.01).all()  # around the wall's end
    assert _rect_distance(pts, *gap).min() >= 1.2 - 0.01


@pytest.mark.parametrize("spec", NAV)
def test_navigation_terrains_start_flat_and_clear_and_need_a_detour(spec):
    t = load_terrain(spec)
    assert t.name == spec and t.heights_cm.max() == 150
    assert t.heights_cm.shape[0] <= 24 and t.heights_cm.shape[1] <= 16
    assert check_start(t, t.start_xy) == 0.0
    assert _tall_distance(t, np.array([t.start_xy]))[0] >= 1.2
    g = Goal(t.goal_x)
    r = plan_route(t, t.start_xy, g)
    straight = t.goal_x - t.start_xy[0]
    ref = shortest_clear_length(t, t.start_xy, g)
    assert not r.is_straight_x() and ref > straight * 1.01
    assert r.length <= 1.15 * ref
    assert _fits(t, r)


def test_the_corner_detour_first_goes_sideways_behind_the_arm():
    t = load_terrain("wall-corner")  # the arm at y 6.0-6.5 m from x = 2.0 m
    pts = _samples(plan_route(t, t.start_xy, Goal(t.goal_x)))
    first_past_arm = np.argmax(pts[:, 1] >= 6.5 + 1.2 - 0.01)
    assert first_past_arm > 0 and pts[first_past_arm, 0] < 2.0  # sideways before forward


def test_navigation_terrains_take_a_height():
    t = load_terrain("pillars:60")
    assert t.name == "pillars:60" and t.heights_cm.max() == 60
    assert (load_terrain("pillars").heights_cm == 150 * (t.heights_cm > 0)).all()
    with pytest.raises(PtintoError, match="wall-gap:x"):
        load_terrain("wall-gap:x")


def test_a_point_goal_route_ends_on_the_point():
    t = load_terrain("wall-gap")
    r = plan_route(t, t.start_xy, Goal(6.0, 2.0))
    np.testing.assert_allclose(r.points[-1], (6.0, 2.0))
    assert _fits(t, r)


def test_a_goal_point_beside_a_wall_is_no_route_saying_so():
    t = load_terrain("wall-gap")
    with pytest.raises(NoRoute, match=r"goal point is within 1\.2 m .* x 4\.00-4\.50 m"):
        plan_route(t, t.start_xy, Goal(5.0, 2.0))


def test_a_start_beside_a_wall_leads_away_from_it():
    t = load_terrain("wall-gap")
    start = (3.2, 2.0)  # 0.8 m before the wall
    r = plan_route(t, start, Goal(t.goal_x))
    d = _tall_distance(t, _samples(r))
    assert d.min() >= 0.8 - 0.1 and d[-1] >= 1.2 - 0.01  # poses near the start are free


def test_an_enclosed_start_is_no_route_naming_the_ring():
    t = _ring()  # blocks rows and columns 4-11 (x, y 2.0-6.0 m)
    with pytest.raises(NoRoute, match=r"start is closed in .*x 2\.50-5\.50 m.* rows 4-11, "
                                      r"columns 4-11, 150 cm high.* 30 cm .* 1\.2 m") as info:
        plan_route(t, (4.0, 4.0), Goal(9.0))
    assert isinstance(info.value, PtintoError)
    with pytest.raises(NoRoute, match=r"goal is closed in .*rows 4-11, columns 4-11"):
        plan_route(t, (1.0, 1.0), Goal(4.0, 4.0))
    with pytest.raises(NoRoute, match="closed in"):
        shortest_clear_length(t, (4.0, 4.0), Goal(9.0))


def test_a_start_too_tight_to_escape_is_no_route():
    with pytest.raises(NoRoute, match=r"start is closed in .*rows 4-7, columns 4-7, 150 cm"):
        plan_route(_ring(inner=2), (3.0, 3.0), Goal(9.0))


def test_a_slot_narrower_than_the_robot_is_wide_is_passed_turned_across_it():
    h = np.zeros((16, 40), dtype=int)
    h[8, :16] = h[8, 20:] = 150  # a 2 m gap at y 8-10 m in a 20 m wall
    t = Terrain(h, "slot", (1.0, 9.0), 7.0)
    r = plan_route(t, (1.0, 9.0), Goal(7.0))
    assert 8.0 < r.points[:, 1].min() and r.points[:, 1].max() < 10.0  # through the slot
    s = r.progress((4.25, 9.0))
    assert abs(np.degrees(r.heading_at(s)) - 90) < 1e-9 and _fits(t, r)
    wide = plan_route(t, (1.0, 9.0), Goal(7.0), params=RouteParams(footprint_margin=0.3))
    assert wide.points[:, 1].max() > 20.0 or wide.points[:, 1].min() < 0.0


def test_progress_remaining_and_direction_follow_a_hand_made_polyline():
    r = Route(np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]]))
    assert r.length == pytest.approx(7.0)
    assert r.progress((2.0, 1.0)) == pytest.approx(2.0)
    assert r.remaining((2.0, 1.0)) == pytest.approx(5.0)
    assert r.progress((5.0, 2.0)) == pytest.approx(6.0)
    np.testing.assert_allclose(r.direction((0.0, 0.0), 1.0), (1.0, 0.0))
    np.testing.assert_allclose(r.direction((3.5, 0.0), 1.0), np.array([0.5, 0.5]) / math.sqrt(0.5))
    np.testing.assert_allclose(r.direction((4.0, 2.5)), (0.0, 1.0))  # toward the end
    np.testing.assert_allclose(r.direction((4.0, 3.0)), (0.0, 0.0))  # at the end
    np.testing.assert_allclose(r.point_at(5.0), (4.0, 1.0))
    assert not r.is_straight_x()
    assert r.to_list() == [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]]
    assert Route(np.array([[0.0, 0.0], [2.0, 0.001]])).is_straight_x(0.01)
    assert not Route(np.array([[0.0, 0.0], [-2.0, 0.0]])).is_straight_x(0.01)


def test_the_shortest_clear_length_on_flat_is_the_straight_distance():
    t = load_terrain("flat")
    assert shortest_clear_length(t, (1.0, 2.5), Goal(5.0, 5.5)) == pytest.approx(5.0, rel=0.01)
    assert shortest_clear_length(t, (1.0, 2.5), Goal(6.0)) == pytest.approx(5.0, rel=0.01)


def test_the_shortest_clear_length_round_a_pillar_is_tangent_arc_tangent():
    h = np.zeros((20, 10), dtype=int)
    h[8, 4] = 150  # x 4.0-4.5 m, y 2.0-2.5 m
    t = Terrain(h, "pillar", (1.0, 2.25), 8.0)
    c, a, corner = 1.2, np.array([1.0, 2.25]), np.array([4.0, 2.5])
    dist = float(np.hypot(*(corner - a)))
    turn = math.atan2(*(corner - a)[::-1]) + math.asin(c / dist)
    analytic = 2 * (math.sqrt(dist ** 2 - c ** 2) + c * turn) + 0.5  # symmetric about x 4.25
    length = shortest_clear_length(t, tuple(a), Goal(7.5, 2.25))
    assert length > 6.5 * 1.05
    assert length == pytest.approx(analytic, rel=0.01)


def test_a_flat_detour_of_similar_length_beats_a_climb():
    h = np.zeros((20, 16), dtype=int)
    h[8, 5:11] = 150  # a wall at x 4.0-4.5 m over y 2.5-5.5 m
    h[6:11, 11:16] = 25  # a climbable pad on the shorter way round (y > 5.5 m)
    t = Terrain(h, "pad", (1.0, 4.2), 7.0)
    flat = plan_route(t, (1.0, 4.2), Goal(7.0))
    climbing = plan_route(t, (1.0, 4.2), Goal(7.0), params=RouteParams(w_climb=0.0))
    assert flat.points[:, 1].max() <= 4.2 + 0.125 and climbing.points[:, 1].min() >= 4.2 - 0.125
    assert climbing.length < flat.length < 1.1 * climbing.length


def test_a_far_start_and_goal_are_reached_from_the_window_round_the_grid():
    t = load_terrain("wall-gap")
    far = (-5000.0, 3.0)  # the wall on the straight way, 5 km ahead
    r = plan_route(t, far, Goal(6.0, 2.0))
    np.testing.assert_allclose([r.points[0], r.points[-1]], [far, (6.0, 2.0)])
    assert _fits(t, r)
    ref = shortest_clear_length(t, far, Goal(6.0, 2.0))
    assert ref - 0.5 <= r.length <= ref + 1.0  # entered from the window's nearest node


def _poses_along(route, step: float = 0.05):
    """(x, y, heading) every ``step`` [m] of the route and at each of its points."""
    out = [(*route.point_at(s), route.heading_at(s))
           for s in np.arange(0.0, route.length + step, step)]
    return out + [(*q, h) for q, h in zip(route.points, route.headings, strict=True)]


def test_a_pose_kept_out_at_one_heading_is_passed_at_no_heading_near_it():
    """Where a run got blocked at a heading, the re-route keeps the body centre out of
    the stretch at that heading and its lattice neighbours only."""
    t = load_terrain("wall-gap")
    start, goal = t.start_xy, Goal(9.0, 2.0)
    free = plan_route(t, start, goal)
    keep = (4.0, 5.0, 5.0, 7.0, 0.0)  # in the gap, where the free route passes
    assert any(keep[0] <= x <= keep[1] and keep[2] <= y <= keep[3]
               for x, y, _ in _poses_along(free))
    r = plan_route(t, start, goal, avoid_poses=(keep,))
    step = math.pi / RouteParams().headings
    for x, y, h in _poses_along(r):
        if keep[0] + 0.01 <= x <= keep[1] - 0.01 and keep[2] + 0.01 <= y <= keep[3] - 0.01:
            off = (h - keep[4] + math.pi / 2) % math.pi - math.pi / 2
            assert abs(off) > step + 1e-6, (x, y, h)
