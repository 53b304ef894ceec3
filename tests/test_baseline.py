"""The baseline: the paper's stepwise method (PTINTO.md section 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ptinto_opt.errors import StartError
from ptinto_opt.planners.baseline import DEFAULT_MAX_PACES, DEG_STEP, STEP, walk_stepwise
from ptinto_opt.planners.baseline.stepwise import Walker
from ptinto_opt.robot.frames import rotation_angle
from ptinto_opt.robot.geometry import PTINTO, admissible, angles_from_feet_local, rest_angles
from ptinto_opt.terrain.ground import Terrain, load_terrain, rest_feet_world
from ptinto_opt.verify.checker import check_trajectory

H = PTINTO.body_height
START = (1.0, 2.5)
SWING_135 = (0, 2, 4)  # legs {1,3,5}, 0-based


def terrain_with(blocks: dict[tuple[int, int], int] | None = None, fill: int = 0,
                 name: str = "hand") -> Terrain:
    """A 14 x 10 grid (cm) with some blocks set; start (1.0, 2.5), goal x >= 6 m."""
    h = np.full((14, 10), fill, dtype=int)
    for (i, j), v in (blocks or {}).items():
        h[i, j] = v
    return Terrain(h, name, START, 6.0)


def walker_at(terrain: Terrain, feet: np.ndarray, body_z: float = H,
              supp: np.ndarray | None = None) -> Walker:
    """A walker whose body is level above START with the given world feet."""
    w = Walker(terrain, PTINTO, START, 0.0)
    w.restart_from(np.array([START[0], START[1], body_z]), np.eye(3), feet,
                   np.ones(6, bool) if supp is None else supp)
    assert admissible(w.angles).all()
    return w


def rows(w: Walker):
    return w.trajectory()


def assert_invariants(traj, terrain: Terrain) -> None:
    """The checker's invariants 1-7 (hand-built cases do not start in the rest pose)."""
    report = check_trajectory(traj, terrain)
    problems = [v for v in report.violations if v.invariant != 0]
    assert not problems, [str(v) for v in problems]


def swing_mask(swing=SWING_135) -> np.ndarray:
    m = np.zeros(6, bool)
    m[list(swing)] = True
    return m


# --- raise -------------------------------------------------------------------------------

def test_raise_stance_leg_out_of_range_stops_the_body_but_not_the_swing_legs():
    # The body starts 15 cm high: the stance legs are nearly stretched and stop first.
    w = walker_at(terrain_with(), rest_feet_world(START, 0.0), body_z=H + 0.15)
    w.raise_feet(SWING_135, lift=None)
    t = rows(w)
    sw = swing_mask()
    dz_body = np.diff(t.body_pos[:, 2])
    dz_swing = np.diff(t.feet_world[:, sw, 2], axis=0)
    assert np.allclose(dz_body[:3], STEP)  # the body rises Step while the stance legs move
    stopped = np.flatnonzero(np.abs(dz_body) < 1e-12)
    assert len(stopped) > 3  # ... then stays put for the rest of the section
    assert np.all(np.abs(dz_body[stopped[0]:]) < 1e-12)
    # the swing legs go on rising Step per step after the body stopped
    assert np.allclose(dz_swing[stopped[0]:stopped[0] + 3], STEP)
    assert np.abs(np.diff(t.feet_world[:, ~sw], axis=0)).max() == 0.0  # stance feet fixed
    assert not t.supp[1:, sw].any() and t.supp[:, ~sw].all()
    assert admissible(t.angles).all()


def test_raise_ends_when_every_goup_is_zero_at_the_ends_of_the_ranges():
    w = walker_at(terrain_with(), rest_feet_world(START, 0.0))
    w.raise_feet(SWING_135, lift=None)
    sw = swing_mask()
    f = w.local()
    z = np.array([0.0, 0.0, 1.0])
    up, down = f + STEP * z, f - STEP * z
    assert not admissible(angles_from_feet_local(np.where(sw[:, None], up, f)))[sw].any()
    # one more body Step up would stretch a stance leg past its range
    assert not admissible(angles_from_feet_local(np.where(sw[:, None], f, down)))[~sw].all()


def test_lift_ends_the_raise_as_soon_as_every_swing_foot_is_lift_higher():
    w = walker_at(terrain_with(), rest_feet_world(START, 0.0))
    w.raise_feet(SWING_135, lift=0.10)
    t = rows(w)
    sw = swing_mask()
    rise = t.feet_world[:, sw, 2] - t.feet_world[0, sw, 2]
    assert np.all(rise[-1] >= 0.10 - 1e-9)
    assert not np.all(rise[-2] >= 0.10 - 1e-9)
    assert len(t) - 1 == 5  # swing feet rise 2 Step per step while the body rises


# --- progress ----------------------------------------------------------------------------

def test_progress_ends_when_a_swing_foot_hits_a_block_front():
    # A 60 cm wall in block row 4 (x >= 2.0 m): leg 1's foot (x = 1.84 m) runs into it.
    terrain = terrain_with({(4, j): 60 for j in range(10)})
    w = walker_at(terrain, rest_feet_world(START, 0.0))
    w.raise_feet(SWING_135, lift=0.25)
    n_before = len(rows(w))
    steps, leg, cause = w.progress(SWING_135)
    t = rows(w)
    assert (cause, leg) == ("block", 0)
    assert 0 < steps < 30 and len(t) - n_before == steps
    front = t.feet_world[-1, 0, 0] + PTINTO.foot_half_width
    assert front < 2.0 <= front + 2 * STEP + 1e-9  # the next step would enter the block
    assert_invariants(t, terrain)


def test_progress_ends_when_a_stance_leg_leaves_its_range():
    w = walker_at(terrain_with(), rest_feet_world(START, 0.0))
    w.raise_feet(SWING_135, lift=None)
    x0 = w.pos[0]
    steps, leg, cause = w.progress(SWING_135)
    assert cause == "stance" and leg in (1, 3, 5)
    assert w.pos[0] - x0 == pytest.approx(steps * STEP)
    assert 1 <= steps <= 5  # the literal raise leaves the stance legs stretched: it creeps


def test_progress_swing_leg_out_of_range_stops_and_keeps_its_local_position():
    # Legs 1, 3, 5 start 30 cm ahead, near A1 = +30 deg: they stop before the stance legs.
    feet = rest_feet_world(START, 0.0)
    feet[list(SWING_135), 0] += 0.30
    w = walker_at(terrain_with(), feet)
    w.raise_feet(SWING_135, lift=0.10)
    n0 = len(rows(w))
    steps, leg, cause = w.progress(SWING_135)
    t = rows(w)
    local = t.feet_local[n0 - 1:]
    dx = np.diff(local[:, :, 0], axis=0)  # local x move per step of each foot
    sw = swing_mask()
    stopped = np.abs(dx[:, sw]) < 1e-12
    assert stopped.any() and cause == "stance"
    for c in range(3):  # once stopped, a swing leg stays stopped (Adv = 0)
        k = np.flatnonzero(stopped[:, c])
        if len(k):
            assert stopped[k[0]:, c].all()
            # ... because one more Step forward was out of its range
            f = local[k[0]].copy()
            f[SWING_135[c], 0] += STEP
            assert not admissible(angles_from_feet_local(f))[SWING_135[c]]
    moving = dx[:, sw][~stopped]
    assert np.allclose(moving, STEP)  # the others go on: Adv = +1
    assert np.allclose(dx[:, ~sw], -STEP)  # stance feet: Adv = -1 all along


# --- lower -------------------------------------------------------------------------------

def test_lower_swing_foot_landing_is_set_to_floor_and_becomes_supported():
    # Block row 4 (x in [2.0, 2.5)), column 6 (y in [3.0, 3.5)) is 5 cm: leg 1 lands on it.
    terrain = terrain_with({(4, 6): 5})
    w = walker_at(terrain, rest_feet_world(START, 0.0))
    w.raise_feet(SWING_135, lift=0.25)
    w.progress(SWING_135)
    n0 = len(rows(w))
    steps, blocked = w.lower()
    t = rows(w)
    assert blocked is None and t.supp[-1].all()
    land = n0 + int(np.flatnonzero(t.supp[n0:, 0])[0])
    assert t.feet_world[land, 0, 2] == 0.05  # set exactly to Floor
    assert not t.supp[land - 1, 0]
    # after landing the foot stays where it landed while the body still comes down
    assert np.abs(t.feet_world[land:, 0] - t.feet_world[land, 0]).max() == 0.0
    assert t.body_pos[-1, 2] < t.body_pos[land, 2] - STEP / 2
    assert np.all(t.feet_world[-1, [2, 4], 2] == 0.0)
    assert_invariants(t, terrain)


def test_lower_swing_leg_exhausting_its_range_without_support_is_blocked():
    # A 60 cm plateau at the start, then a drop to 0 at x = 2.0 m: leg 1 cannot reach.
    terrain = terrain_with({(i, j): 0 for i in range(4, 14) for j in range(10)}, fill=60)
    res = walk_stepwise(terrain, lift=0.25, max_paces=5)
    assert res.status == "blocked"
    assert "section lower" in res.reason and "leg 1" in res.reason
    assert "without reaching the ground" in res.reason
    assert check_trajectory(res.trajectory, terrain).ok


# --- angles and height -------------------------------------------------------------------

def test_angles_turn_the_body_parallel_to_the_tripod_plane_in_equal_turns_of_at_most_deg():
    # Leg 1 stands on a 10 cm block: the plane of legs 1, 3, 5 is tilted.
    terrain = terrain_with({(3, 6): 10})
    feet = rest_feet_world(START, 0.0)
    feet[0, 2] = 0.10
    w = walker_at(terrain, feet)
    n = w.adapt_angles(SWING_135)
    t = rows(w)
    normal = np.cross(feet[2] - feet[0], feet[4] - feet[0])
    normal /= np.linalg.norm(normal)
    lz = t.body_rot[-1][:, 2]
    assert abs(lz @ normal) == pytest.approx(1.0, abs=1e-12)
    assert t.body_rot[-1][1, 0] == pytest.approx(0.0, abs=1e-12)  # Lx in the global XZ plane
    turns = rotation_angle(np.einsum("nji,njk->nik", t.body_rot[:-1], t.body_rot[1:]))
    theta = rotation_angle(t.body_rot[-1])
    assert n == len(turns) == math.ceil(theta / DEG_STEP) >= 2
    assert np.allclose(turns, theta / n, atol=1e-9) and turns.max() <= DEG_STEP + 1e-12
    assert np.abs(t.feet_world - feet).max() == 0.0  # feet fixed in the world
    assert np.abs(t.body_pos - t.body_pos[0]).max() == 0.0  # about the body centre
    assert set(t.section[1:]) == {"angles"}
    assert_invariants(t, terrain)


def test_height_brings_the_mean_local_foot_z_to_minus_h_in_equal_moves():
    w = walker_at(terrain_with(), rest_feet_world(START, 0.0), body_z=H + 0.053)
    n = w.relocate_height()
    t = rows(w)
    assert n == 6 == len(t) - 1
    assert t.feet_local[-1, :, 2].mean() == pytest.approx(-H, abs=1e-12)
    moves = np.linalg.norm(np.diff(t.body_pos, axis=0), axis=1)
    assert np.allclose(moves, 0.053 / 6) and moves.max() <= STEP
    assert set(t.section[1:]) == {"height"}


# --- whole runs --------------------------------------------------------------------------

def test_run_starts_in_the_rest_pose_and_alternates_the_swing_tripod():
    res = walk_stepwise(load_terrain("flat"), max_paces=2)
    t = res.trajectory
    assert (t.pace[0], t.section[0]) == (1, "raise")
    assert np.array_equal(t.body_rot[0], np.eye(3)) and t.supp[0].all()
    assert np.allclose(t.body_pos[0], [1.0, 2.5, H])
    assert np.allclose(t.angles[0], rest_angles())
    for pace, swing in ((1, [0, 2, 4]), (2, [1, 3, 5])):
        r = t.supp[(t.pace == pace) & (t.section == "raise")]
        r = r[1:] if pace == 1 else r
        assert np.array_equal(np.flatnonzero(~r[0]), swing)
    # one row per step in which something moved
    moved = (np.abs(np.diff(t.feet_world, axis=0)).max(axis=(1, 2)) > 0) | \
        (np.abs(np.diff(t.body_pos, axis=0)).max(axis=1) > 0) | \
        (np.abs(np.diff(t.body_rot, axis=0)).max(axis=(1, 2)) > 0)
    assert moved.all()
    assert res.status == "paces_exhausted" and res.paces == 2 and "2 paces" in res.reason


def test_run_result_names_method_times_and_reports_progress():
    seen: list[int] = []
    res = walk_stepwise(load_terrain("flat"), max_paces=3, lift=0.25, progress=seen.append)
    assert res.method == "baseline_lift25" and res.extra == {"lift_cm": 25.0}
    assert seen == [1, 2, 3] and len(res.pace_times_s) == 3 and res.wall_time_s > 0
    lit = walk_stepwise(load_terrain("flat"), max_paces=1)
    assert lit.method == "baseline" and lit.extra == {"lift_cm": None}
    assert DEFAULT_MAX_PACES >= 200


@pytest.mark.parametrize("name", ["flat", "paper", "random:1", "random:2", "random:3",
                                  "random:4", "random:5"])
@pytest.mark.parametrize("lift", [None, 0.25])
def test_runs_pass_the_checker(name, lift):
    terrain = load_terrain(name)
    res = walk_stepwise(terrain, lift=lift)
    report = check_trajectory(res.trajectory, terrain)
    assert report.ok, report.problems
    assert res.reason
    reached = res.trajectory.body_pos[-1, 0] >= terrain.goal_x
    assert (res.status == "reached") == reached, res.reason
    assert (res.status == "paces_exhausted") == (not reached
                                                 and res.paces == DEFAULT_MAX_PACES)
    if name == "flat":
        assert res.status == "reached" and res.distance_m >= 5.0
        assert res.trajectory.body_pos[-1, 0] >= terrain.goal_x


def test_a_60cm_wall_across_the_path_ends_blocked_with_a_clear_reason():
    terrain = terrain_with({(5, j): 60 for j in range(10)}, name="wall60")
    res = walk_stepwise(terrain, lift=0.25)
    assert res.status == "blocked"
    for word in ("impasse", "pace", "section progress", "leg", "body x =", "block"):
        assert word in res.reason
    assert res.trajectory.body_pos[-1, 0] < 2.5
    assert check_trajectory(res.trajectory, terrain).ok


def test_non_flat_start_raises_start_error():
    terrain = terrain_with({(3, 6): 5})  # under leg 1's rest footprint
    with pytest.raises(StartError):
        walk_stepwise(terrain)
