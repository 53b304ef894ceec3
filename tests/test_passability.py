"""The passability bound (docs/passability.md): sound against brute force, tight where it
can be checked, and the verdicts it supports on walls, low steps, gaps and goals."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from ptinto_opt.robot.frames import axis_angle_rot, rot_from_quat, rot_rpy, to_world
from ptinto_opt.robot.geometry import PTINTO, STEP, TRIPODS, feet_local
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.terrain.ground import BLOCK, Terrain, load_terrain, rest_feet_world
from ptinto_opt.terrain.passability import (
    GAP,
    climb_bound,
    foot_radius,
    impassable_ahead,
    leg_height_range,
    max_foot_move,
    span_bound,
    support_sets,
    turn_allowance,
)
from ptinto_opt.verify.checker import check_trajectory

LO, HI = np.asarray(PTINTO.angle_min), np.asarray(PTINTO.angle_max)
# Every leg's angles on a 25^3 grid over Table I, and its local feet, (M, 6, 3).
_AXES = [np.linspace(LO[k], HI[k], 25) for k in range(3)]
GRID = np.stack(np.meshgrid(*_AXES, indexing="ij"), -1).reshape(-1, 3)
GRID_FEET = feet_local(np.repeat(GRID[:, None, :], 6, axis=1))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_states(rng, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Random body orientations (uniform) and angles in Table I: n = B^T e_z (count, 3)
    and the local feet (count, 6, 3)."""
    b = rot_from_quat(rng.normal(size=(count, 4)))
    angles = LO + (HI - LO) * rng.random((count, 6, 3))
    return b[:, 2, :], feet_local(angles)


def _brute_force_best(n: np.ndarray, raised: int, supported: tuple[int, ...]
                      ) -> tuple[float, float]:
    """On the angle grid alone (no closed form): the raised foot at its highest, each
    supported foot at its lowest; (the raised foot's height over the highest supported
    one, the supported feet's spread)."""
    h = GRID_FEET @ n  # (M, 6)
    lows = h[:, list(supported)].min(axis=0)
    return float(h[:, raised].max() - lows.max()), float(np.ptp(lows))


def _equal_heights(n: np.ndarray, raised: int, supported: tuple[int, ...]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """A configuration for the normal n: the raised foot at its grid highest, every
    supported foot at one height (the highest of their grid lowest), found by bisection
    between each one's lowest and highest grid angles; angles (6, 3), heights n . p (6,)."""
    h = GRID_FEET @ n
    angles = np.tile(PTINTO.rest_angles, (6, 1))
    angles[raised] = GRID[np.argmax(h[:, raised])]
    level = max(h[:, j].min() for j in supported)
    for j in supported:
        a, b = GRID[np.argmin(h[:, j])], GRID[np.argmax(h[:, j])]
        lo, hi = 0.0, 1.0
        for _ in range(60):  # n . p is continuous along the straight line a -> b
            mid = 0.5 * (lo + hi)
            ang = np.tile(a + mid * (b - a), (6, 1))
            if feet_local(ang)[j] @ n < level:
                lo = mid
            else:
                hi = mid
        angles[j] = a + hi * (b - a)
    return angles, feet_local(angles) @ n


def test_leg_height_range_holds_every_admissible_foot_and_is_reached():
    rng = np.random.default_rng(1)
    n, feet = _random_states(rng, 4000)
    lo, hi = leg_height_range(n)
    height = np.einsum("nk,njk->nj", n, feet)
    assert (height >= lo - 1e-12).all() and (height <= hi + 1e-12).all()
    # The closed form's extremes are met by the grid to within its resolution.
    probe = _unit(rng.normal(size=(200, 3)))
    lo, hi = leg_height_range(probe)
    h = np.einsum("nk,mjk->nmj", probe, GRID_FEET)
    assert np.abs(h.max(axis=1) - hi).max() < 2e-3 and (h.max(axis=1) <= hi + 1e-12).all()
    assert np.abs(h.min(axis=1) - lo).max() < 2e-3 and (h.min(axis=1) >= lo - 1e-12).all()


def test_support_sets_cover_every_support_invariant_5_allows():
    sets = support_sets()
    for size in range(3, 6):
        for support in itertools.combinations(range(6), size):
            if size == 3 and support not in TRIPODS:
                continue  # invariant 5: three supported feet form a tripod
            for raised in set(range(6)) - set(support):
                assert any(i == raised and set(s) <= set(support) for i, s in sets), (
                    raised, support)


def test_random_admissible_states_never_beat_the_bound_for_their_spread():
    rng = np.random.default_rng(2)
    n, feet = _random_states(rng, 20000)
    z = np.einsum("nk,njk->nj", n, feet)  # each foot's height over the body centre
    bounds = {s: span_bound(s).upper for s in (0.05, 0.2, math.inf)}
    checked = 0
    for raised, supported in support_sets():
        over = z[:, raised] - z[:, list(supported)].max(axis=1)
        spread = np.ptp(z[:, list(supported)], axis=1)
        for s, bound in bounds.items():
            within = spread <= s
            checked += int(within.sum())
            assert (over[within] <= bound).all(), (raised, supported, s)
    assert checked > 20000


@pytest.mark.parametrize("max_tilt", [None, math.radians(20), math.radians(5), 0.0])
def test_the_worst_states_reach_the_bound_but_never_beat_it(max_tilt):
    """Near the bound's own worst orientation the grid's best configurations come within a
    few mm of it and stay below it; a configuration built there has its supported feet
    level and its raised foot within a few mm of the bound."""
    found = span_bound(0.0, max_tilt)
    assert found.attained <= found.upper <= found.attained + GAP
    rng = np.random.default_rng(3)
    best = -np.inf
    cos_cap = -1.0 if max_tilt is None else math.cos(max_tilt)
    for _ in range(200):
        n = _unit(np.asarray(found.normal) + rng.normal(scale=0.01, size=3))
        if n[2] < cos_cap:
            continue
        over, spread = _brute_force_best(n, found.raised, found.supported)
        bucket = next(s for s in (0.001, 0.01, 0.05, 0.2, math.inf) if spread <= s)
        assert over <= span_bound(bucket, max_tilt).upper
        best = max(best, over)
    if max_tilt != 0.0:
        assert best >= found.upper - 0.02
    n = np.asarray(found.normal)
    angles, height = _equal_heights(n, found.raised, found.supported)
    supported = height[list(found.supported)]
    assert np.ptp(supported) < 1e-9
    assert found.upper - 5e-3 < height[found.raised] - supported.max() <= found.upper


def test_the_level_body_bound_is_the_vertical_leg_span():
    level = span_bound(0.0, max_tilt=0.0)
    # With the body level a foot's height over V1 is w = 70 cos A2 - 143 cos(A3 - A2):
    # highest at A2 = 60, A3 = 90 deg, lowest at A2 = A3 = 90 deg.
    top = feet_local(np.tile(np.radians([0.0, 60.0, 90.0]), (6, 1)))[0, 2]
    bottom = feet_local(np.tile(np.radians([0.0, 90.0, 90.0]), (6, 1)))[0, 2]
    assert top - bottom == pytest.approx(0.5416, abs=1e-4)
    assert level.attained == pytest.approx(top - bottom, abs=1e-12)
    assert top - bottom <= level.upper <= top - bottom + GAP
    assert level.upper >= 0.54


def test_pitch_and_roll_raise_the_bound():
    tilts = [0.0, math.radians(1), math.radians(5), math.radians(20), None]
    bounds = [span_bound(0.0, t).upper for t in tilts]
    assert bounds == sorted(bounds) and len(set(bounds)) == len(bounds)
    assert bounds[1] > 0.57  # one degree adds about 4 cm: the feet reach 1.8 m sideways
    assert bounds[-1] > 2.4  # any tilt: the body on its side


def test_the_bound_is_cached_and_fast():
    t0 = time.perf_counter()
    first = span_bound(0.0, math.radians(7))
    assert time.perf_counter() - t0 < 5.0
    t0 = time.perf_counter()
    for _ in range(100):
        assert span_bound(0.0, math.radians(7)) is first
    terrain = load_terrain("step-up:20")
    impassable_ahead(terrain, terrain.start_xy)
    t0 = time.perf_counter()
    assert impassable_ahead(terrain, terrain.start_xy) is None
    assert time.perf_counter() - t0 < 0.1


def test_foot_radius_and_one_state_moves_bound_what_the_proof_uses():
    rng = np.random.default_rng(4)
    _, feet = _random_states(rng, 20000)
    r = foot_radius()
    far = np.linalg.norm(GRID_FEET, axis=-1).max()
    assert np.linalg.norm(feet, axis=-1).max() <= r and r - far < 2e-3
    # A turn by at most Deg changes a foot's height over the body centre by at most the
    # allowance less the body's Step.
    n0 = _unit(rng.normal(size=(2000, 3)))
    turns = np.stack([axis_angle_rot(_unit(rng.normal(size=3)), math.radians(1.0))
                      for _ in range(2000)])
    n1 = np.einsum("nij,nj->ni", turns, n0)
    change = np.abs(np.einsum("nk,njk->nj", n1 - n0, feet[:2000]))
    assert change.max() <= turn_allowance() - STEP
    assert max_foot_move() < BLOCK  # no foot steps over a whole row between two states


def test_a_climbable_step_is_not_declared_impassable():
    for spec in ("step-up:20", "bump:20", "paper", "flat", "random:3"):
        terrain = load_terrain(spec)
        assert impassable_ahead(terrain, terrain.start_xy) is None, spec


def test_a_wall_above_the_bound_is_impassable_and_the_reason_names_it():
    terrain = load_terrain("step-up:300")
    proof = impassable_ahead(terrain, terrain.start_xy, 7.0)
    assert proof is not None
    assert proof.rows == (6, 19) and proof.x_range == (3.0, 10.0) and proof.columns == 10
    assert (proof.t_band, proof.g_min, proof.g_max, proof.needed) == (3.0, 0.0, 0.0, 3.0)
    assert proof.bound == climb_bound(0.0) and 2.5 < proof.bound < proof.needed
    assert proof.max_tilt is None
    assert "rows 6-19" in proof.reason and "all 10 columns" in proof.reason
    assert "300 cm" in proof.reason and f"{100 * proof.bound:.1f} cm" in proof.reason
    bump = load_terrain("bump:300")
    proof = impassable_ahead(bump, bump.start_xy)
    assert proof is not None and proof.rows == (6, 6) and "row 6 (x 3.00-3.50 m" in proof.reason


def test_sixty_cm_walls_are_not_proven_impassable_without_a_tilt_premise():
    for spec in ("bump:60", "step-up:60", "step-up:250"):
        terrain = load_terrain(spec)
        assert impassable_ahead(terrain, terrain.start_xy) is None, spec
    # Only with the body kept within 0.3 deg of level would the bound prove it.
    terrain = load_terrain("step-up:60")
    proof = impassable_ahead(terrain, terrain.start_xy, max_tilt=math.radians(0.3))
    assert proof is not None and "at most 0.3 deg (assumed)" in proof.reason
    assert impassable_ahead(terrain, terrain.start_xy, max_tilt=math.radians(1)) is None


def test_a_checked_stable_state_has_a_foot_on_top_of_a_sixty_cm_wall():
    """Why no bound on the state in which a foot reaches the wall can prove bump:60
    impassable: this state passes invariants 1-8 with leg 1 on the wall's top and legs 2-6
    on the ground before it, its centre of mass 71 cm inside their support polygon."""
    angles = np.radians([[24.152371, 60.135545, 89.794111], [19.927721, 89.885408, 85.603007],
                         [-11.117816, 78.95603, 84.881149], [-16.706597, 64.336526, 60.114592],
                         [28.36608, 66.452259, 75.676156], [9.811778, 74.739119, 77.45379]])
    rot = rot_rpy(math.radians(7.668009830), math.radians(-4.590916020), 0.0)
    body = np.array([1.657384579822642, 2.5, 1.1470203042376763])
    feet = to_world(body, rot, feet_local(angles))
    supp = np.array([False, True, True, True, True, True])
    traj = Trajectory(np.array([1]), np.array(["lower"], dtype=object), body[None], rot[None],
                      angles[None], feet[None], supp[None])
    report = check_trajectory(traj, load_terrain("bump:60"), check_start=False)
    assert report.ok, report.problems
    assert 3.0 < feet[0, 0] < 3.5 and feet[0, 2] == pytest.approx(0.6, abs=1e-6)
    assert (feet[1:, 0] + PTINTO.foot_half_width < 3.0).all()
    assert report.min_margin_m > 0.5


def test_a_band_that_does_not_span_the_whole_width_is_never_impassable():
    for gap in (0, 4, 9):
        heights = np.zeros((20, 10), dtype=int)
        heights[6:] = 400
        heights[6:, gap] = 0  # a lane through the wall
        terrain = Terrain(heights, f"lane:{gap}", (1.0, 2.5), 7.0)
        assert impassable_ahead(terrain, terrain.start_xy) is None, gap
        heights[6, gap] = 20  # a step up into the lane: still passable there
        assert impassable_ahead(terrain, terrain.start_xy) is None, gap


def test_a_band_beyond_the_goal_does_not_count():
    terrain = load_terrain("step-up:300")
    reach = foot_radius()
    assert impassable_ahead(terrain, terrain.start_xy, 2.9) is None  # the wall is beyond
    # The goal within a foot's reach of the wall: the body may get there, every foot before.
    assert impassable_ahead(terrain, terrain.start_xy, 3.0 + reach - 0.01) is None
    assert impassable_ahead(terrain, terrain.start_xy, 3.0 + reach + 0.01) is not None


def test_a_band_a_foot_may_already_touch_is_not_ahead():
    terrain = load_terrain("step-up:300")
    body = (1.1, 2.5)  # some foot within reach of this body could touch x = 3.0
    assert impassable_ahead(terrain, body) is None
    feet = rest_feet_world(body, 0.0)  # the rest pose's feet end 0.84 m ahead of it
    proof = impassable_ahead(terrain, body, feet=feet)
    assert proof is not None and proof.rows == (6, 19)
    feet[0, 0] = 2.99  # a footprint over x = 3.0
    assert impassable_ahead(terrain, body, feet=feet) is None


def test_the_ground_before_the_band_sets_the_height_needed():
    heights = np.zeros((20, 10), dtype=int)
    heights[2, 0] = 50  # a block behind the start: a supported foot could stand on it
    heights[6:] = 300
    terrain = Terrain(heights, "block", (1.0, 2.5), 7.0)
    assert impassable_ahead(terrain, terrain.start_xy) is None  # needs 2.5 m < the bound
    heights[6:] = 310
    proof = impassable_ahead(Terrain(heights, "block", (1.0, 2.5), 7.0), (1.0, 2.5))
    assert proof is not None
    assert (proof.g_min, proof.g_max) == (0.0, 0.5) and proof.needed == pytest.approx(2.6)
    assert proof.bound == climb_bound(0.5) and "(0-50 cm)" in proof.reason


def test_the_first_impassable_band_is_reported():
    heights = np.zeros((30, 10), dtype=int)
    heights[8] = 100  # climbable as far as the bound knows
    heights[12:14] = 400
    heights[20:] = 900
    terrain = Terrain(heights, "walls", (1.0, 2.5), 14.0)
    proof = impassable_ahead(terrain, terrain.start_xy)
    assert proof is not None and proof.rows == (12, 13) and proof.needed == pytest.approx(3.0)
