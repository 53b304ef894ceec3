"""The invariant checker (PTINTO.md section 5) on small hand-made trajectories.

Each trajectory is built from the rest pose with the closed-form geometry and breaks one
invariant on purpose at a known row; a valid control trajectory passes.
"""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.robot.frames import axis_angle_rot
from ptinto_opt.robot.geometry import PTINTO, angles_from_feet_local, feet_local, rest_angles
from ptinto_opt.robot.model import com_local
from ptinto_opt.robot.trajectory import State, Trajectory, read_csv, write_csv
from ptinto_opt.terrain.ground import Terrain, load_terrain
from ptinto_opt.verify.checker import check_trajectory, stability_margins, support_margin

CM = 0.01
START = np.array([1.0, 2.5, PTINTO.body_height])
SWING = (0, 2, 4)  # tripod {1,3,5}
STANCE = (1, 3, 5)
FLAT = load_terrain("flat")
I3 = np.eye(3)


def state(feet_world: np.ndarray, supp, pos=START, rot=I3, angles=None,
          section="raise") -> State:
    """A state whose angles are the inverse geometry of the given world feet."""
    pos, rot = np.asarray(pos, float), np.asarray(rot, float)
    if angles is None:
        angles = angles_from_feet_local((feet_world - pos) @ rot)
    return State(1, section, pos, rot, np.asarray(angles, float), np.asarray(feet_world, float),
                 np.asarray(supp, bool))


def rest_feet(pos=START, rot=I3) -> np.ndarray:
    return np.asarray(pos) + feet_local(rest_angles()) @ np.asarray(rot).T


def supp_of(legs) -> np.ndarray:
    s = np.zeros(6, bool)
    s[list(legs)] = True
    return s


def raised(k: int, legs=SWING) -> np.ndarray:
    """Rest feet with ``legs`` lifted k cm in the world."""
    f = rest_feet()
    f[list(legs), 2] += k * CM
    return f


def valid_raise(n: int = 4) -> list[State]:
    """Rest, then tripod {1,3,5} lifted 1 cm per row: a trajectory that breaks nothing."""
    out = [state(rest_feet(), np.ones(6, bool))]
    out += [state(raised(k), supp_of(STANCE)) for k in range(1, n)]
    return out


def broken(states: list[State], terrain: Terrain = FLAT, check_start: bool = True
           ) -> dict[int, int]:
    """{invariant: first row} of what the checker finds."""
    report = check_trajectory(Trajectory.from_states(states), terrain,
                              check_start=check_start)
    return {v.invariant: v.first_row for v in report.violations}


def test_a_valid_hand_made_trajectory_passes():
    report = check_trajectory(Trajectory.from_states(valid_raise()), FLAT)
    assert report.ok, report.problems
    assert report.rows == 4


def test_first_row_must_be_the_rest_pose():
    states = valid_raise()[1:]  # starts with the tripod already lifted
    assert broken(states) == {0: 0}
    assert broken(states, check_start=False) == {}


# --- invariant 1 -----------------------------------------------------------------------

def test_invariant_1_angle_outside_table_one():
    # Tripod {1,3,5} 3 cm up; leg 1 swings its A1 from 29.8 to 30.2 deg (0.5 cm of foot).
    angles = angles_from_feet_local(raised(3) - START)
    rows = []
    for a1 in (29.8, 29.9, 30.0, 30.2):
        a = angles.copy()
        a[0, 0] = np.radians(a1)
        rows.append(state(START + feet_local(a), supp_of(STANCE), angles=a))
    assert broken(rows, check_start=False) == {1: 3}


def test_invariant_1_tolerance_is_tiny():
    angles = angles_from_feet_local(raised(3) - START)
    a = angles.copy()
    a[0, 0] = np.radians(30.0) + 1e-6  # 5.7e-5 deg beyond the limit
    assert broken([state(START + feet_local(a), supp_of(STANCE), angles=a)],
                  check_start=False) == {1: 0}


# --- invariant 2 -----------------------------------------------------------------------

def test_invariant_2_recorded_foot_disagrees_with_direct_geometry():
    states = valid_raise()
    last = states[-1]
    feet = last.feet_world.copy()
    feet[0, 2] -= 0.5e-3  # 0.5 mm below where its angles put it (swing foot, in the air)
    states[-1] = state(feet, last.supp, angles=last.angles)
    assert broken(states) == {2: 3}


def test_invariant_2_recorded_actuator_length_disagrees():
    traj = Trajectory.from_states(valid_raise())
    hip, knee = traj.actuators()
    hip = hip.copy()
    hip[2, 4] += 1e-3
    traj.hip_act, traj.knee_act = hip, knee
    report = check_trajectory(traj, FLAT)
    assert {v.invariant: v.first_row for v in report.violations} == {2: 2}


# --- invariant 3 -----------------------------------------------------------------------

def test_invariant_3_supported_foot_slides():
    states = valid_raise()
    for k in (2, 3):  # stance foot 2 slid 0.5 mm outward (in its leg plane) from row 2 on
        feet = states[k].feet_world.copy()
        feet[1, 1] += 0.5e-3
        states[k] = state(feet, states[k].supp)
    assert broken(states) == {3: 2}


# --- invariant 4 -----------------------------------------------------------------------

def test_invariant_4_swing_foot_below_floor():
    states = [state(rest_feet(), np.ones(6, bool)),
              state(raised(1), supp_of(STANCE)),
              state(raised(0), supp_of(STANCE))]
    feet = raised(0)
    feet[0, 2] -= 0.5 * CM
    states.append(state(feet, supp_of(STANCE)))
    assert broken(states) == {4: 3}


def test_invariant_4_supported_foot_off_floor():
    states = [state(rest_feet(), np.ones(6, bool)),
              state(raised(1), supp_of(STANCE)),
              state(raised(1), supp_of((0, 1, 3, 5)))]  # foot 1 "supported" 1 cm up
    assert broken(states) == {4: 2}


def test_invariant_4_uses_the_terrain_floor():
    # On a 10 cm plateau the same feet (at z = 0) are below Floor from row 0.
    terrain = Terrain(np.full((14, 10), 10, dtype=int), "plateau", (1.0, 2.5), 6.0)
    assert broken(valid_raise(), terrain) == {4: 0, 8: 0}  # and the tibias sink in it
    lifted = [state(s.feet_world + [0, 0, 0.1], s.supp, pos=START + [0, 0, 0.1])
              for s in valid_raise()]
    assert broken(lifted, terrain) == {}


# --- invariant 5 -----------------------------------------------------------------------

def test_invariant_5_three_feet_that_are_not_a_tripod():
    left = (0, 1, 2)
    states = [state(rest_feet(), np.ones(6, bool)),
              state(raised(1, left), supp_of((3, 4, 5)))]
    assert broken(states) == {5: 1}


def test_invariant_5_fewer_than_three_feet():
    legs = (0, 1, 2, 4)
    states = [state(rest_feet(), np.ones(6, bool)),
              state(raised(1, legs), supp_of((3, 5)))]
    assert broken(states) == {5: 1}


# --- invariant 6 -----------------------------------------------------------------------

def test_invariant_6_body_moves_more_than_one_step():
    feet = rest_feet()
    states = [state(feet, np.ones(6, bool)),
              state(feet, np.ones(6, bool), pos=START + [0, 0, 0.6 * CM]),
              state(feet, np.ones(6, bool), pos=START + [0, 0, 2.1 * CM])]  # +1.5 cm
    assert broken(states) == {6: 2}
    # The feet stay put, so they move 1.5 cm locally too; the body's own check must fire.
    report = check_trajectory(Trajectory.from_states(states), FLAT)
    assert any("body moved" in v.detail and v.first_row == 2 for v in report.violations), \
        report.problems


def test_invariant_6_body_turns_more_than_one_degree():
    feet = rest_feet()
    turn = axis_angle_rot(np.array([0.0, 0.0, 1.0]), np.radians(1.5))
    states = [state(feet, np.ones(6, bool)),
              state(feet, np.ones(6, bool), rot=turn, section="turn")]
    assert broken(states) == {6: 1}
    ok = axis_angle_rot(np.array([0.0, 0.0, 1.0]), np.radians(1.0))
    assert broken([states[0], state(feet, np.ones(6, bool), rot=ok, section="turn")]) == {}


def test_invariant_6_foot_moves_more_than_one_step_in_the_local_frame():
    states = [state(rest_feet(), np.ones(6, bool)),
              state(raised(1), supp_of(STANCE))]
    feet = raised(1)
    feet[2, 2] += 1.2 * CM  # foot 3 jumps 1.2 cm
    states.append(state(feet, supp_of(STANCE)))
    assert broken(states) == {6: 2}


# --- invariant 7 -----------------------------------------------------------------------

def test_invariant_7_body_matrix_not_orthonormal():
    shear = np.eye(3)
    shear[0, 1] = 5e-5  # moves the feet < 0.1 mm, far from orthonormal at 1e-6
    feet = START + feet_local(rest_angles()) @ shear.T
    states = [state(rest_feet(), np.ones(6, bool)),
              state(feet, np.ones(6, bool), rot=shear, angles=rest_angles())]
    assert broken(states) == {7: 1}


def test_invariant_7_body_matrix_is_a_reflection():
    mirror = np.diag([1.0, -1.0, 1.0])
    feet = START + feet_local(rest_angles()) @ mirror.T
    assert broken([state(feet, np.ones(6, bool), rot=mirror, angles=rest_angles())],
                  check_start=False) == {7: 0}


def test_invariant_7_foot_off_its_leg_plane():
    states = valid_raise()
    last = states[-1]
    feet = last.feet_world.copy()
    feet[0, :2] += 1e-3 * np.array([-np.sin(PTINTO.edge_azimuths[0]),
                                    np.cos(PTINTO.edge_azimuths[0])])  # 1 mm sideways
    states.append(state(feet, last.supp, angles=last.angles))  # held, but off the plane
    found = broken(states)
    assert found.get(7) == 4
    assert set(found) <= {2, 7}  # off the plane is also off the direct geometry


# --- stability margin ------------------------------------------------------------------

def _distance_to_hexagon_edges(centre: np.ndarray, corners: np.ndarray) -> float:
    """Smallest distance from centre to the lines through consecutive corners."""
    order = np.argsort(np.arctan2(corners[:, 1] - centre[1], corners[:, 0] - centre[0]))
    c = corners[order]
    dists = []
    for a, b in zip(c, np.roll(c, -1, axis=0), strict=True):
        e = b - a
        dists.append(abs(e[0] * (centre[1] - a[1]) - e[1] * (centre[0] - a[0]))
                     / np.hypot(*e))
    return min(dists)


def test_rest_stability_margin_is_the_distance_to_the_nearest_hexagon_edge():
    feet = rest_feet()
    np.testing.assert_allclose(com_local(rest_angles())[:2], 0.0, atol=1e-12)
    expected = _distance_to_hexagon_edges(START[:2], feet[:, :2])
    # The front and rear feet are 168 cm apart (PTINTO.md section 1): the nearest edges.
    assert expected == pytest.approx(0.84, abs=0.5e-3)
    traj = Trajectory.from_states([state(feet, np.ones(6, bool))])
    assert stability_margins(traj)[0] == pytest.approx(expected, abs=1e-9)
    assert check_trajectory(traj, FLAT).min_margin_m == pytest.approx(expected, abs=1e-9)
    assert support_margin(START[:2], feet[:, :2]) == pytest.approx(expected, abs=1e-9)


def test_tripod_margin_is_smaller_and_outside_is_negative():
    feet = rest_feet()
    tri = feet[list(STANCE), :2]
    assert 0 < support_margin(START[:2], tri) < support_margin(START[:2], feet[:, :2])
    outside = tri.mean(axis=0) + np.array([3.0, 0.0])
    assert support_margin(outside, tri) < 0
    assert support_margin(START[:2], feet[:2, :2]) == -np.inf  # two feet: no polygon


def test_margin_of_every_row_is_that_of_its_own_support_polygon():
    # Runs of hexagon, triangle, two feet (no polygon) and hexagon again, the body moving.
    rows = [(rest_feet(), np.ones(6, bool), START)]
    rows += [(raised(k), supp_of(STANCE), START + [0.002 * k, 0, 0]) for k in (1, 2)]
    rows += [(raised(k, (0, 1, 2, 4)), supp_of((3, 5)), START) for k in (3, 4)]
    rows += [(rest_feet(), np.ones(6, bool), START + [0, 0.003, 0])]
    traj = Trajectory.from_states([state(f, s, pos=p) for f, s, p in rows])
    margins = stability_margins(traj)
    com_xy = (traj.body_pos + com_local(traj.angles) @ I3)[:, :2]
    for k, (feet, supp, _) in enumerate(rows):
        assert margins[k] == pytest.approx(support_margin(com_xy[k], feet[supp, :2]),
                                           abs=1e-12)
    assert np.isinf(margins[3:5]).all() and (margins[3:5] < 0).all()
    assert np.isfinite(margins[[0, 1, 2, 5]]).all()
    assert 0 < margins[1] < margins[0]  # a tripod stands on less than all six feet


def test_floor_is_the_highest_ground_under_the_four_footprint_corners():
    terrain = load_terrain("paper")
    rng = np.random.default_rng(7)
    w = PTINTO.foot_half_width
    # Random points, points whose corners lie on block edges, and points off the grid.
    xy = np.concatenate([rng.uniform(-1, 8, (300, 2)),
                         np.round(rng.uniform(0, 7, (300, 2)) * 2) / 2 + w,
                         np.round(rng.uniform(0, 7, (300, 2)) * 2) / 2 - w])
    corners = [terrain.height_at(xy[:, 0] + sx * w, xy[:, 1] + sy * w)
               for sx in (-1, 1) for sy in (-1, 1)]
    expected = np.max(corners, axis=0)
    np.testing.assert_array_equal(terrain.floor(xy), expected)
    feet = np.concatenate([xy, np.zeros((len(xy), 1))], axis=1).reshape(150, 6, 3)
    np.testing.assert_array_equal(terrain.floor(feet), expected.reshape(150, 6))
    assert terrain.floor(xy[5]) == expected[5]


def test_non_finite_numbers_are_reported_at_their_row():
    for name in ("angles", "feet_world", "body_pos", "body_rot"):
        traj = Trajectory.from_states(valid_raise(5))
        getattr(traj, name)[2].flat[0] = np.nan
        with np.errstate(invalid="ignore"):
            report = check_trajectory(traj, FLAT)
        found = [(v.first_row, v.count) for v in report.violations if v.invariant == 2
                 and v.detail.startswith("non-finite")]
        assert found == [(2, 1)], (name, report.problems)


def test_a_violation_counts_the_rows_that_break_it():
    states = valid_raise(6)
    for k in (2, 4):  # leg 3's A1 past its limit on rows 2 and 4 (and back in between)
        a = states[k].angles.copy()
        a[2, 0] = np.radians(31.0)
        states[k] = state(START + feet_local(a), states[k].supp, angles=a)
    angle = [v for v in check_trajectory(Trajectory.from_states(states), FLAT).violations
             if v.invariant == 1]
    assert [(v.first_row, v.count) for v in angle] == [(2, 2)]
    assert angle[0].detail.startswith("leg 3 A1 = 31.000000 deg at row 2")


# --- CSV round trip --------------------------------------------------------------------

def test_csv_round_trip_preserves_the_states(tmp_path):
    rng = np.random.default_rng(4)
    states = []
    for k in range(6):
        axis = rng.normal(size=3)
        rot = axis_angle_rot(axis / np.linalg.norm(axis), rng.uniform(0, 0.3))
        pos = START + rng.uniform(-0.05, 0.05, size=3)
        f = pos + (feet_local(rest_angles()) + rng.uniform(-0.03, 0.03, (6, 3))) @ rot.T
        sections = ("raise", "progress", "lower", "angles", "height", "turn")
        states.append(state(f, rng.uniform(size=6) < 0.7, pos=pos, rot=rot,
                            section=sections[k]))
    traj = Trajectory.from_states(states)
    p = tmp_path / "t.csv"
    write_csv(p, traj)
    back = read_csv(p)
    assert len(back) == len(traj)
    np.testing.assert_array_equal(back.pace, traj.pace)
    assert list(back.section) == list(traj.section)
    np.testing.assert_array_equal(back.supp, traj.supp)
    for name in ("body_pos", "body_rot", "angles", "feet_world"):
        np.testing.assert_allclose(getattr(back, name), getattr(traj, name), atol=1e-9,
                                   err_msg=name)
    hip, knee = traj.actuators()
    np.testing.assert_allclose(back.hip_act, hip, atol=1e-9)
    np.testing.assert_allclose(back.knee_act, knee, atol=1e-9)


def test_the_support_margin_is_the_distance_to_the_nearest_edge_of_the_feet_hull():
    from ptinto_opt.statics.margins import convex_hull
    from ptinto_opt.statics.margins import support_margin as margin

    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [1.0, 0.5]])
    hull = convex_hull(square)
    assert len(hull) == 4 and {tuple(p) for p in hull} == {tuple(p) for p in square[:4]}
    x, y = hull[:, 0], hull[:, 1]  # counter-clockwise: a positive shoelace area
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(2.0)
    assert margin(np.array([1.0, 0.5]), square) == pytest.approx(0.5)
    assert margin(np.array([1.8, 0.5]), square) == pytest.approx(0.2)
    assert margin(np.array([3.0, 0.5]), square) == pytest.approx(-1.0)
    assert margin(np.array([1.0, 0.0]), square[:2]) == -np.inf  # two feet: no polygon
