"""The optimiser planning with PTINTO.md section 8: the NLP's statics against the
export's (a numerical twin), force bounds kept by every exported state, the work
objective, and a payload counted in the planner's stability margin."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ptinto_opt import load_terrain, walk_stepwise
from ptinto_opt.cli import main
from ptinto_opt.planners.optimiser import PlannerParams, plan
from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.params import Formulation, Limits
from ptinto_opt.planners.optimiser.statics_terms import pose_loads_function
from ptinto_opt.planners.optimiser.support import triangle_margins
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.robot.frames import rpy_from_rot
from ptinto_opt.statics.loads import Loads
from ptinto_opt.statics.stream import compute_statics
from ptinto_opt.verify.checker import check_trajectory

PAPER = load_terrain("paper")
FLAT = load_terrain("flat")


@pytest.fixture
def interpreted(monkeypatch):
    """The statics variant's problems without compiling them (a few minutes): the same
    functions, interpreted."""
    monkeypatch.setenv("PTINTO_OPT_COMPILE", "0")


def test_the_nlps_statics_are_the_exports_statics():
    kin = SymbolicKinematics()
    ik = LegInverse(kin.robot)
    traj = walk_stepwise(PAPER, lift=0.25, max_paces=4).trajectory
    loads = Loads.of(payload_kg=40.0, payload_at=(0.2, -0.1, 0.05))
    st = compute_statics(traj, loads)
    assert st.qp_states == 0  # the closed form is the QP's optimum in every state here
    functions = {}
    checked = 0
    for i in range(0, len(traj), 5):
        supported = tuple(int(j) for j in np.flatnonzero(traj.supp[i]))
        if supported not in functions:
            functions[supported] = pose_loads_function(kin, ik, supported, triangle_margins)
        roll, pitch, yaw = rpy_from_rot(traj.body_rot[i])
        assert abs(yaw) < 1e-6  # the NLP's bodies have roll and pitch only
        feet = traj.feet_world[i].T
        out = functions[supported](traj.body_pos[i], [roll, pitch], feet, feet[:2, :3],
                                   [40.0, 0.2, -0.1, 0.05])
        ang, _, tau, hip, knee = (np.array(v).ravel() for v in out)
        np.testing.assert_allclose(ang, traj.angles[i].ravel(), atol=1e-9)
        np.testing.assert_allclose(tau, st.a1_torque[i], atol=1e-6)
        np.testing.assert_allclose(hip, st.hip_force[i], atol=1e-6)
        np.testing.assert_allclose(knee, st.knee_force[i], atol=1e-6)
        checked += 1
    assert len(functions) >= 3 and checked > 40  # both tripods alone, five and six feet


@pytest.mark.slow
def test_the_statics_variant_without_bound_or_payload_plans_the_same_paces(interpreted):
    plain = plan(FLAT, max_paces=3)
    variant = plan(FLAT, max_paces=3,
                   params=replace(PlannerParams(), formulation=Formulation(statics=True)))
    np.testing.assert_allclose(variant.trajectory.body_pos, plain.trajectory.body_pos,
                               atol=1e-6)
    np.testing.assert_allclose(variant.trajectory.angles, plain.trajectory.angles, atol=1e-6)


@pytest.mark.slow
def test_a_force_bound_ten_percent_below_the_peak_is_kept_and_paper_still_reached(
        interpreted, plans):
    free = plans("paper")
    peak = max(compute_statics(free.trajectory).peak_hip_force_n,
               compute_statics(free.trajectory).peak_knee_force_n)
    bound = 0.9 * peak
    bounded = plan(PAPER, params=replace(PlannerParams(),
                                         limits=Limits(max_actuator_force=bound)))
    assert bounded.status == "reached", bounded.reason
    st = compute_statics(bounded.trajectory)
    assert max(st.peak_hip_force_n, st.peak_knee_force_n) <= bound
    assert check_trajectory(bounded.trajectory, PAPER).ok


@pytest.mark.slow
def test_the_work_objective_lowers_the_work_per_metre(interpreted):
    def per_metre(params):  # over the first two paces on flat ground
        run = plan(FLAT, params=params, max_paces=2)
        assert run.paces == 2 and run.path_length_m > 0.5, run.reason
        return compute_statics(run.trajectory).work_j / run.path_length_m

    work = replace(PlannerParams(), formulation=Formulation(statics=True, objective="work"))
    assert per_metre(work) < 0.8 * per_metre(PlannerParams())


@pytest.mark.slow
def test_a_payload_ahead_of_the_centre_is_in_the_planners_margin(interpreted):
    loads = Loads.of(payload_kg=200.0, payload_at=(0.5, 0.0, 0.0))
    run = plan(PAPER, params=replace(PlannerParams(), loads=loads))
    assert run.status == "reached", run.reason
    report = check_trajectory(run.trajectory, PAPER, loads=loads)
    assert report.ok and report.min_margin_m >= 0.05 - 1e-9
    # Without the payload in the CoM the margin it leaves with the payload is smaller.
    assert check_trajectory(run.trajectory, PAPER).min_margin_m != report.min_margin_m


@pytest.mark.parametrize("args, message", [
    (["--max-actuator-force-n", "0"], "--max-actuator-force-n must be positive"),
    (["--max-actuator-force-n", "nan"], "not a finite number"),
    (["--objective", "speed"], "invalid choice"),
])
def test_bad_force_options_are_one_error_line(tmp_path, capsys, args, message):
    out = tmp_path / "run"
    code = main(["plan", "--terrain", "flat", "--out", str(out), "--quiet", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_plan_with_a_bound_writes_states_within_it(tmp_path, interpreted):
    import json

    out = tmp_path / "run"
    assert main(["plan", "--terrain", "flat", "--paces", "2", "--out", str(out), "--quiet",
                 "--max-actuator-force-n", "3000"]) == 0
    record = json.loads((out / "summary.json").read_text())
    assert record["checker_ok"]
    assert max(record["peak_hip_force_N"], record["peak_knee_force_N"]) <= 3000


def test_a_movement_lists_optimiser_paces_keep_their_margin_with_the_payload(
        tmp_path, interpreted):
    import json

    moves = tmp_path / "walk.moves"
    moves.write_text("walk 2\n")
    out = tmp_path / "run"
    assert main(["run", str(moves), "--terrain", "paper", "--out", str(out), "--quiet",
                 "--payload-kg", "150", "--payload-at-m", "0.4,0,0"]) == 0
    record = json.loads((out / "summary.json").read_text())
    assert record["checker_ok"] and record["payload_kg"] == 150.0
    assert record["min_stability_margin_m"] >= 0.05 - 1e-9
