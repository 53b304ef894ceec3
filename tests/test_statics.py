"""Statics (PTINTO.md section 8) against Pinocchio, finite differences and closed forms:
the loads' masses and centre of mass, the feet's forces (closed form and QP), the
actuator loads by virtual work, work and cost of transport."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import minimize

from ptinto_opt.errors import StaticsError
from ptinto_opt.robot.frames import to_world
from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO, leg_points_local, rest_angles
from ptinto_opt.robot.model import RobotModel
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.robot.urdf import URDF_PATH
from ptinto_opt.statics.actuators import (
    actuator_loads,
    hip_arm,
    hip_length,
    joint_loads,
    knee_arm,
    knee_length,
)
from ptinto_opt.statics.forces import ForceSolver, closed_form, violation
from ptinto_opt.statics.loads import GRAVITY, Loads
from ptinto_opt.statics.stream import StaticsStream, compute_statics
from ptinto_opt.statics.work import MIN_PATH_M, cost_of_transport
from ptinto_opt.terrain.ground import rest_feet_world

TABLE_I = np.array([PTINTO.angle_min, PTINTO.angle_max])


@pytest.fixture(scope="module")
def robot() -> RobotModel:
    return RobotModel(URDF_PATH)


def _rotation(rng, tilt: float = 0.15) -> np.ndarray:
    """A body rotation: any heading, roll and pitch up to ``tilt`` [rad]."""
    rpy = rng.uniform([-tilt, -tilt, -np.pi], [tilt, tilt, np.pi])
    return pin.rpy.rpyToMatrix(*rpy)


def _angles(rng, n: int | None = None) -> np.ndarray:
    shape = (6, 3) if n is None else (n, 6, 3)
    return rng.uniform(TABLE_I[0], TABLE_I[1], size=shape)


def _state_arrays(rng, n: int):
    """n random poses with their feet from the direct geometry (world)."""
    rot = np.array([_rotation(rng) for _ in range(n)])
    pos = rng.uniform([-1, -1, 0.9], [1, 1, 1.3], size=(n, 3))
    ang = _angles(rng, n)
    feet = to_world(pos, rot, leg_points_local(ang).foot)
    return pos, rot, ang, feet


def _traj(pos, rot, ang, feet, supp) -> Trajectory:
    n = len(pos)
    return Trajectory(np.ones(n, dtype=int), np.array(["raise"] * n, dtype=object), pos,
                      rot, ang, feet, supp)


def _equalities(r: np.ndarray) -> np.ndarray:
    """The 6 x 3k equilibrium matrix of feet at ``r`` (k, 3) from the centre of mass."""
    a = np.zeros((6, 3 * len(r)))
    for j, (x, y, z) in enumerate(r):
        a[:3, 3 * j:3 * j + 3] = np.eye(3)
        a[3:, 3 * j:3 * j + 3] = [[0, -z, y], [z, 0, -x], [-y, x, 0]]
    return a


def _gravity_and_feet(robot: RobotModel, pos, rot, ang):
    """Pinocchio's generalized gravity g(q) (nv,) and the feet's translation Jacobians in
    world axes (6, 3, nv)."""
    m, d = robot.model, robot.data
    q = robot.configuration(pos, rot, ang)
    g = pin.computeGeneralizedGravity(m, d, q).copy()
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    jac = np.array([pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED)[:3]
                    for fid in robot.frame_ids["foot"]])
    return g, jac


def _v_index(robot: RobotModel) -> np.ndarray:
    m = robot.model
    return np.array([[m.joints[m.getJointId(f"a{k}_{leg}")].idx_v for k in (1, 2, 3)]
                     for leg in LEG_NAMES])


# --- loads --------------------------------------------------------------------------

def test_the_loads_masses_and_centre_of_mass_are_the_urdf_models(robot):
    m = robot.model
    assert Loads().robot_mass == pytest.approx(sum(m.inertias[i].mass
                                                   for i in range(m.njoints)))
    assert Loads().total_mass == pytest.approx(234.0)
    assert -m.gravity.linear[2] == pytest.approx(GRAVITY)
    rng = np.random.default_rng(3)
    payload = Loads.of(payload_kg=40.0, payload_at=(0.3, -0.2, 0.1))
    for _ in range(5):
        pos, rot, ang = rng.normal(size=3), _rotation(rng), _angles(rng)
        pts = leg_points_local(ang)
        com = to_world(pos, rot, Loads().com_local(pts))
        np.testing.assert_allclose(com, robot.com_world(robot.configuration(pos, rot, ang)),
                                   atol=1e-12)
        # The payload moves the centre of mass to the weighted mean with its point.
        with_p = to_world(pos, rot, payload.com_local(pts))
        at = to_world(pos, rot, np.array(payload.payload_at))
        np.testing.assert_allclose(with_p, (234.0 * com + 40.0 * at) / 274.0, atol=1e-12)


@pytest.mark.parametrize("kwargs", [{"payload_kg": -1.0}, {"payload_kg": float("nan")},
                                    {"payload_kg": 1e4}, {"payload_at": (3.0, 0.0, 0.0)},
                                    {"payload_at": (0.0, float("inf"), 0.0)}, {"mu": 0.0},
                                    {"mu": -0.5}, {"mu": float("inf")}])
def test_unphysical_loads_are_refused(kwargs):
    from ptinto_opt.errors import LoadError

    with pytest.raises(LoadError):
        Loads.of(**kwargs)


# --- the feet's forces ----------------------------------------------------------------

def _rest_states(payload_kg: float = 0.0, at=(0.0, 0.0, 0.0), mu: float = 0.5):
    feet = rest_feet_world((1.0, 2.5), 0.0)
    body = np.array([1.0, 2.5, PTINTO.body_height])
    state = State(1, "raise", body, np.eye(3), rest_angles(), feet, np.ones(6, dtype=bool))
    return Trajectory.from_states([state]), Loads.of(payload_kg=payload_kg, payload_at=at,
                                                     mu=mu)


def test_at_rest_each_foot_carries_a_sixth_of_the_weight_and_the_knees_nothing():
    # The hexagon of feet is symmetric about the body's x and y axes, and so is the rest
    # pose's centre of mass: the minimum-norm forces are equal and vertical. The tibias
    # are vertical, so the loads pass through the knee (no knee force) and the A1 axis
    # (no torque); the hip actuator holds sum of moments about V1 (closed form below).
    for payload in (0.0, 100.0):
        traj, loads = _rest_states(payload)
        st = compute_statics(traj, loads)
        w = (234.0 + payload) * GRAVITY
        np.testing.assert_allclose(st.foot_force[0], np.tile([0, 0, w / 6], (6, 1)),
                                   atol=1e-9)
        np.testing.assert_allclose(st.a1_torque, 0.0, atol=1e-9)
        np.testing.assert_allclose(st.knee_force, 0.0, atol=1e-9)
        d = PTINTO.v1_z - PTINTO.v2_z
        a2 = np.radians(75.0)
        l_hip = np.sqrt(PTINTO.femur ** 2 + d ** 2 + 2 * PTINTO.femur * d * np.cos(a2))
        net = w / 6 - (PTINTO.femur_mass / 2 + PTINTO.tibia_mass) * GRAVITY
        np.testing.assert_allclose(st.hip_force, -net * l_hip / d, rtol=1e-12)
        assert st.work_j == 0.0 and st.cost_of_transport is None and st.qp_states == 0


def test_the_closed_form_is_the_minimum_norm_equilibrium_of_any_support():
    rng = np.random.default_rng(7)
    pos, rot, ang, feet = _state_arrays(rng, 40)
    supp = rng.random((40, 6)) < 0.7
    supp[:, :3] = True  # at least three feet
    com = to_world(pos, rot, Loads().com_local(leg_points_local(ang)))
    w = Loads().weight
    f, singular = closed_form(feet, supp, com, w)
    assert not singular.any()
    for i in range(40):
        r = feet[i, supp[i]] - com[i]
        want = np.linalg.lstsq(_equalities(r), [0, 0, w, 0, 0, 0], rcond=None)[0]
        np.testing.assert_allclose(f[i, supp[i]].ravel(), want, atol=1e-8)
        assert (f[i, ~supp[i]] == 0).all()


def _qp_by_slsqp(r: np.ndarray, w: float, mu: float) -> np.ndarray:
    """The QP of section 8 by a general solver, for comparison (k feet at r, (k, 3))."""
    k = len(r)
    a = _equalities(r)
    cons = [{"type": "eq", "fun": lambda x: a @ x - [0, 0, 1, 0, 0, 0], "jac": lambda x: a}]
    for j in range(k):
        for c in (0, 1):
            for s in (1, -1):
                row = np.zeros(3 * k)
                row[3 * j + 2], row[3 * j + c] = mu, -s
                cons.append({"type": "ineq", "fun": lambda x, row=row: row @ x,
                             "jac": lambda x, row=row: row})
    x0 = np.tile([0, 0, 1 / k], k)
    res = minimize(lambda x: x @ x, x0, jac=lambda x: 2 * x, constraints=cons,
                   method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
    assert res.success
    return w * res.x.reshape(k, 3)


def test_where_an_inequality_is_active_osqp_gives_the_qp_optimum_state_after_state():
    # A heavy payload far forward: the closed form pulls the rear feet down (f_z < 0),
    # though the centre of mass is still inside the hexagon.
    traj, _ = _rest_states()
    rows = []
    for x in np.linspace(1.0, 1.3, 6):  # one support pattern, solved state after state
        t, loads = _rest_states(300.0, (x, 0.05, 0.0))
        com = to_world(t.body_pos, t.body_rot, loads.com_local(leg_points_local(t.angles)))
        rows.append((t, loads, com))
    solver = ForceSolver(rows[0][1])
    for t, loads, com in rows:
        solver.loads = loads
        closed, _ = closed_form(t.feet_world, t.supp, com, loads.weight)
        assert (violation(closed, loads.mu) > 1.0).any()
        f = solver.solve(t.feet_world, t.supp, com)[0]
        assert violation(f[None], loads.mu).max() <= 1e-6
        r = t.feet_world[0] - com[0]
        residual = _equalities(r) @ f.ravel() - [0, 0, loads.weight, 0, 0, 0]
        assert np.abs(residual).max() < 1e-6
        np.testing.assert_allclose(f, _qp_by_slsqp(r, loads.weight, loads.mu), atol=0.05)
    assert solver.qp_states == len(rows) and len(solver._qps) == 1  # set up once


def test_a_centre_of_mass_outside_the_support_is_a_stated_error():
    traj, loads = _rest_states(1000.0, (2.0, 0.0, 0.0))
    with pytest.raises(StaticsError, match=r"row 0 \(pace 1, section raise\).*outside"):
        compute_statics(traj, loads)
    # Unstrict, the state carries the least-squares forces and the failure is named.
    stream = StaticsStream(loads)
    done = stream.add(traj, strict=False)
    assert stream.failure.startswith("row 0") and stream.summary()["statics_error"]
    assert violation(done.foot_force, loads.mu).max() > 1.0  # the checker will refuse it


def test_friction_can_hold_a_centre_of_mass_just_outside_uneven_feet_and_too_little_cannot():
    # Three feet on two levels: squeezing them (horizontal forces) shifts the supporting
    # moment, so with enough friction the robot stands with its centre of mass a little
    # outside their triangle; with little friction it does not, and that is an error.
    feet = np.zeros((1, 6, 3))
    feet[0, :3] = [[0, 0, 0], [1, 0, 0], [0.5, 1, 0.8]]
    supp = np.array([[True, True, True, False, False, False]])
    com = np.array([[0.5, -0.05, 0.5]])  # 5 cm outside the edge y = 0
    held = ForceSolver(Loads.of(mu=2.0))
    f = held.solve(feet, supp, com, lambda i: f"row {i}")
    assert held.failures == 0 and violation(f, 2.0).max() <= 1e-6
    r = feet[0, :3] - com[0]
    assert np.abs(_equalities(r) @ f[0, :3].ravel()
                  - [0, 0, Loads().weight, 0, 0, 0]).max() < 1e-6
    slips = ForceSolver(Loads.of(mu=0.1))
    slips.solve(feet, supp, com, lambda i: f"row {i}")
    assert slips.failures == 1
    assert "row 0: no static equilibrium" in slips.failure and "outside" in slips.failure
    assert "mu = 0.1" in slips.failure


# --- actuator loads by virtual work -------------------------------------------------

def test_the_actuator_loads_reproduce_pinocchios_joint_torques(robot):
    # Joint torques holding a fixed robot against gravity and the ground forces:
    # tau = g(q) - sum J_j^T f_j; the A1 torque is tau_A1, and each actuator force times
    # its moment arm is the joint's torque.
    rng = np.random.default_rng(5)
    idx = _v_index(robot)
    for _ in range(6):
        pos, rot, ang = rng.normal(size=3), _rotation(rng), _angles(rng)
        forces = rng.normal(size=(6, 3)) * 300
        g, jac = _gravity_and_feet(robot, pos, rot, ang)
        tau = g - np.einsum("jcv,jc->v", jac, forces)
        t1, hip, knee = actuator_loads(ang[None], rot[None], forces[None])
        np.testing.assert_allclose(t1[0], tau[idx[:, 0]], atol=1e-9)
        np.testing.assert_allclose(hip[0] * hip_arm(ang[:, 1]), tau[idx[:, 1]], atol=1e-9)
        np.testing.assert_allclose(knee[0] * knee_arm(ang[:, 2]), tau[idx[:, 2]], atol=1e-9)


def test_equilibrium_forces_leave_the_free_flyer_unloaded(robot):
    # With the solver's forces the floating base needs no force or moment: what
    # Pinocchio's gravity asks of the base is what the feet give.
    rng = np.random.default_rng(8)
    pos, rot, ang, feet = _state_arrays(rng, 5)
    supp = np.ones((5, 6), dtype=bool)
    supp[::2, 1::2] = False  # tripods {1, 3, 5} on some states
    st = compute_statics(_traj(pos, rot, ang, feet, supp), Loads.of(mu=10.0))
    for i in range(5):
        g, jac = _gravity_and_feet(robot, pos[i], rot[i], ang[i])
        base = g[:6] - np.einsum("jcv,jc->v", jac, st.foot_force[i])[:6]
        assert np.abs(base).max() < 1e-8


def test_dp_da_and_the_moment_arms_agree_with_finite_differences():
    # The analytic virtual displacements against central differences of the direct
    # geometry: Q_k = sum of loads . dp/dA_k for the foot and the two middles.
    rng = np.random.default_rng(2)
    ang = _angles(rng)
    foot, femur, tibia = (rng.normal(size=(6, 3)) * 100 for _ in range(3))
    h = 1e-6

    def work(a: np.ndarray) -> np.ndarray:
        p = leg_points_local(a)
        return (np.einsum("jc,jc->j", foot, p.foot)
                + np.einsum("jc,jc->j", femur, 0.5 * (p.v1 + p.knee))
                + np.einsum("jc,jc->j", tibia, 0.5 * (p.knee + p.foot)))

    q = np.empty((6, 3))
    for k in range(3):
        step = np.zeros((6, 3))
        step[:, k] = h
        q[:, k] = (work(ang + step) - work(ang - step)) / (2 * h)
    t1, hip, knee = joint_loads(ang[:, 0], ang[:, 1], ang[:, 2],
                                np.asarray(PTINTO.edge_azimuths), PTINTO.a1_sign,
                                foot.T, femur.T, tibia.T)
    np.testing.assert_allclose(t1, -q[:, 0], atol=1e-5)
    np.testing.assert_allclose(hip * hip_arm(ang[:, 1]), -q[:, 1], atol=1e-5)
    np.testing.assert_allclose(knee * knee_arm(ang[:, 2]), -q[:, 2], atol=1e-5)
    pts = leg_points_local(ang)
    np.testing.assert_allclose(hip_length(ang[:, 1]), pts.hip_actuator, atol=1e-12)
    np.testing.assert_allclose(knee_length(ang[:, 2]), pts.knee_actuator, atol=1e-12)
    for k, (arm, length) in enumerate([(hip_arm, "hip_actuator"),
                                       (knee_arm, "knee_actuator")], start=1):
        step = np.zeros((6, 3))
        step[:, k] = h
        fd = (getattr(leg_points_local(ang + step), length)
              - getattr(leg_points_local(ang - step), length)) / (2 * h)
        np.testing.assert_allclose(arm(ang[:, k]), fd, atol=1e-8)


def test_the_formulas_run_on_casadi_symbols_alike():
    rng = np.random.default_rng(4)
    a = _angles(rng)[0]
    loads = [tuple(rng.normal(size=3) * 100) for _ in range(3)]
    sym = ca.SX.sym("a", 3)
    out = joint_loads(sym[0], sym[1], sym[2], PTINTO.edge_azimuths[0], PTINTO.a1_sign[0],
                      *loads, xp=ca)
    fn = ca.Function("loads", [sym], [ca.vertcat(*out)])
    want = joint_loads(a[0], a[1], a[2], PTINTO.edge_azimuths[0], PTINTO.a1_sign[0], *loads)
    np.testing.assert_allclose(np.asarray(fn(a)).ravel(), want, rtol=1e-12)


# --- work ---------------------------------------------------------------------------

def test_work_and_peaks_streamed_in_parts_are_those_of_the_whole():
    from ptinto_opt.planners.baseline import walk_stepwise
    from ptinto_opt.terrain.ground import load_terrain

    traj = walk_stepwise(load_terrain("flat"), max_paces=2, lift=0.25).trajectory
    whole = compute_statics(traj)
    stream = StaticsStream()
    parts = [stream.add(traj.slice(a, b)) for a, b in [(0, 1), (1, 40), (40, None)]]
    joined = Trajectory.concatenate(parts)
    np.testing.assert_array_equal(joined.foot_force, whole.foot_force)
    assert stream.work_j == pytest.approx(whole.work_j, rel=1e-12)
    assert stream.summary()["peak_hip_force_N"] == round(whole.peak_hip_force_n, 3)
    # The work by its definition, step by step.
    hip_len, knee_len = traj.actuators()
    want = 0.0
    for i in range(1, len(traj)):
        for j in range(6):
            want += abs(0.5 * (whole.a1_torque[i, j] + whole.a1_torque[i - 1, j])
                        * (traj.angles[i, j, 0] - traj.angles[i - 1, j, 0]))
            want += abs(0.5 * (whole.hip_force[i, j] + whole.hip_force[i - 1, j])
                        * (hip_len[i, j] - hip_len[i - 1, j]))
            want += abs(0.5 * (whole.knee_force[i, j] + whole.knee_force[i - 1, j])
                        * (knee_len[i, j] - knee_len[i - 1, j]))
    assert whole.work_j == pytest.approx(want, rel=1e-12) and want > 0
    path = np.hypot(*np.diff(traj.body_pos[:, :2], axis=0).T).sum()
    assert whole.cost_of_transport == pytest.approx(want / (234 * GRAVITY * path))


def test_cost_of_transport_is_undefined_below_a_centimetre():
    assert cost_of_transport(10.0, 234.0, GRAVITY, 0.999 * MIN_PATH_M) is None
    assert cost_of_transport(10.0, 234.0, GRAVITY, 1.0) == pytest.approx(10 / (234 * GRAVITY))


def test_the_statics_load_no_solver_until_a_state_needs_one():
    import subprocess
    import sys

    code = ("import sys, ptinto_opt.runs.export, ptinto_opt.statics.stream, ptinto_opt.cli; "
            "from ptinto_opt import compute_statics, Loads; print('osqp' in sys.modules)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert proc.stdout.strip() == "False"


def test_the_statics_checks_pass_a_standing_robot_and_find_each_kind_of_tampering():
    from dataclasses import replace

    from ptinto_opt.robot.geometry import leg_points_local
    from ptinto_opt.statics.checks import CHECKS, StaticsRows, recorded_work

    feet = rest_feet_world((1.0, 2.5), 0.0)
    body = np.array([1.0, 2.5, PTINTO.body_height])
    state = State(1, "raise", body, np.eye(3), rest_angles(), feet, np.ones(6, dtype=bool))
    bare = Trajectory.from_states([state, state])
    statics = compute_statics(bare)
    traj = bare.with_statics(statics.foot_force, statics.a1_torque, statics.hip_force,
                             statics.knee_force)
    loads = Loads.of(PTINTO)
    rows = StaticsRows(traj, loads, loads.com_local(leg_points_local(traj.angles)),
                       work_j=recorded_work(traj))
    assert {k: list(c.check(rows)) for k, c in CHECKS.items()} == {k: [] for k in CHECKS}

    def found(number, tampered):
        return [f.mask.tolist() for f in CHECKS[number].check(tampered)]

    half = replace(rows, traj=replace(traj, foot_force=0.5 * traj.foot_force))
    assert found(9, half) == [[True, True]]  # half the forces: the weight unbalanced
    supp = traj.supp.copy()
    supp[1, 0] = False  # a foot lifted in the second row, its force kept
    assert found(11, replace(rows, traj=replace(traj, supp=supp))) == [[False, True]]
    assert found(13, replace(rows, work_j=rows.work_j + 1.0)) == [[False, True]]
