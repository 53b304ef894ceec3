"""The committed URDF: generated from the geometry record, loadable, Table I limits, masses."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO
from ptinto_opt.robot.urdf import BODY_MESH, URDF_PATH, build_body_obj, build_urdf

# Table I of the paper (PTINTO.md section 1), degrees: (min, max) of A1, A2, A3.
TABLE_I_DEG = {"a1": (-30.0, 30.0), "a2": (60.0, 90.0), "a3": (60.0, 90.0)}


@pytest.fixture(scope="module")
def model() -> pin.Model:
    return pin.buildModelFromUrdf(str(URDF_PATH), pin.JointModelFreeFlyer())


@pytest.fixture(scope="module")
def urdf_tree() -> ET.Element:
    return ET.fromstring(URDF_PATH.read_text())


def test_committed_urdf_is_what_the_generator_writes():
    assert URDF_PATH.exists(), f"{URDF_PATH} is missing: run `python -m ptinto_opt.robot.urdf`"
    committed = URDF_PATH.read_text()
    generated = build_urdf()
    if committed != generated:
        old, new = committed.splitlines(), generated.splitlines()
        first = next((k for k, (a, b) in enumerate(zip(old, new, strict=False)) if a != b),
                     min(len(old), len(new)))
        pytest.fail(
            f"{URDF_PATH} differs from ptinto_opt.robot.urdf.build_urdf() (first at line "
            f"{first + 1}): the geometry record changed without regenerating the model; "
            "run `python -m ptinto_opt.robot.urdf` and commit models/ptinto.urdf")


def test_urdf_generator_writes_the_file_it_is_given(tmp_path):
    from ptinto_opt.robot.urdf import main

    out = tmp_path / "sub" / "robot.urdf"
    assert main([str(out)]) == 0
    assert out.read_text() == build_urdf()


def test_pinocchio_loads_the_urdf_with_a_free_flyer(model):
    assert model.nq == 25  # 7 (position + quaternion) + 18 angles
    assert model.nv == 24
    assert model.njoints == 1 + 1 + 18  # universe, free flyer, 18 revolute joints
    assert model.joints[1].shortname() == "JointModelFreeFlyer"


def test_urdf_has_exactly_eighteen_revolute_joints_three_per_leg(urdf_tree):
    revolute = sorted(j.get("name") for j in urdf_tree.iter("joint")
                      if j.get("type") == "revolute")
    assert revolute == sorted(f"a{k}_{leg}" for leg in LEG_NAMES for k in (1, 2, 3))
    movable = [j for j in urdf_tree.iter("joint") if j.get("type") not in ("fixed",)]
    assert len(movable) == 18


@pytest.mark.parametrize("leg", LEG_NAMES)
@pytest.mark.parametrize("kind", ["a1", "a2", "a3"])
def test_joint_limits_are_table_one_in_radians(model, urdf_tree, leg, kind):
    # The URDF prints 12 significant digits; 1e-11 rad is below the checker's angle
    # tolerance (1e-9 deg = 1.7e-11 rad), so the model's limits are Table I's for it.
    tol = 1e-11
    lo, hi = np.radians(TABLE_I_DEG[kind])
    jid = model.getJointId(f"{kind}_{leg}")
    assert jid < model.njoints, f"joint {kind}_{leg} missing"
    iq = model.joints[jid].idx_q
    assert model.lowerPositionLimit[iq] == pytest.approx(lo, abs=tol)
    assert model.upperPositionLimit[iq] == pytest.approx(hi, abs=tol)
    (joint,) = [j for j in urdf_tree.iter("joint") if j.get("name") == f"{kind}_{leg}"]
    limit = joint.find("limit")
    assert float(limit.get("lower")) == pytest.approx(lo, abs=tol)
    assert float(limit.get("upper")) == pytest.approx(hi, abs=tol)


def test_every_named_frame_exists(model):
    for leg in LEG_NAMES:
        for kind in ("v2", "knee", "s", "t", "foot"):
            assert model.existFrame(f"{kind}_{leg}"), f"frame {kind}_{leg} missing"


def _link_mass(tree: ET.Element, name: str) -> float:
    (link,) = [lk for lk in tree.iter("link") if lk.get("name") == name]
    inertial = link.find("inertial")
    return 0.0 if inertial is None else float(inertial.find("mass").get("value"))


def test_link_masses_are_those_of_the_geometry_record(urdf_tree):
    assert _link_mass(urdf_tree, "body") == pytest.approx(PTINTO.body_mass)
    for leg in LEG_NAMES:
        assert _link_mass(urdf_tree, f"femur_{leg}") == pytest.approx(PTINTO.femur_mass)
        assert _link_mass(urdf_tree, f"tibia_{leg}") == pytest.approx(PTINTO.tibia_mass)
        assert _link_mass(urdf_tree, f"coxa_{leg}") == 0.0


def test_spec_masses_and_total_mass_in_pinocchio(model):
    # PTINTO.md section 1: body 150 kg, femur 8 kg, tibia 6 kg.
    assert (PTINTO.body_mass, PTINTO.femur_mass, PTINTO.tibia_mass) == (150.0, 8.0, 6.0)
    assert pin.computeTotalMass(model) == pytest.approx(150.0 + 6 * (8.0 + 6.0))
    assert pin.computeTotalMass(model) == pytest.approx(PTINTO.total_mass)


def test_leg_links_are_uniform_rods_centred_on_their_segment(urdf_tree):
    for leg in LEG_NAMES:
        for link, length in ((f"femur_{leg}", PTINTO.femur), (f"tibia_{leg}", PTINTO.tibia)):
            (lk,) = [x for x in urdf_tree.iter("link") if x.get("name") == link]
            com = np.array([float(v) for v in lk.find("inertial/origin").get("xyz").split()])
            assert np.linalg.norm(com) == pytest.approx(length / 2, abs=1e-12)


def test_changing_a_mass_in_the_record_changes_the_generated_urdf():
    heavier = dataclasses.replace(PTINTO, body_mass=175.0, tibia_mass=7.5)
    tree = ET.fromstring(build_urdf(heavier))
    assert _link_mass(tree, "body") == pytest.approx(175.0)
    assert _link_mass(tree, "tibia_3") == pytest.approx(7.5)
    model = pin.buildModelFromXML(build_urdf(heavier), pin.JointModelFreeFlyer())
    assert pin.computeTotalMass(model) == pytest.approx(heavier.total_mass)


# --- visual geometry (drawn by ``ptinto-opt show``) --------------------------------------

def test_committed_body_mesh_is_what_the_generator_writes():
    mesh = URDF_PATH.parent / BODY_MESH
    assert mesh.exists(), f"{mesh} is missing: run `python -m ptinto_opt.robot.urdf`"
    assert mesh.read_text() == build_body_obj()


def test_urdf_generator_writes_the_body_mesh_next_to_the_urdf(tmp_path):
    from ptinto_opt.robot.urdf import main

    assert main([str(tmp_path / "robot.urdf")]) == 0
    assert (tmp_path / BODY_MESH).read_text() == build_body_obj()


def _visual_geometry(link: ET.Element) -> list[str]:
    return [v.find("geometry")[0].tag for v in link.findall("visual")]


def test_body_femurs_tibias_and_feet_have_visuals_and_nothing_else(urdf_tree):
    links = {lk.get("name"): lk for lk in urdf_tree.iter("link")}
    drawn = {name for name, lk in links.items() if lk.findall("visual")}
    assert drawn == {"body"} | {f"{kind}_{leg}" for leg in LEG_NAMES
                                for kind in ("femur", "tibia", "foot")}
    assert _visual_geometry(links["body"]) == ["mesh"]
    for leg in LEG_NAMES:
        assert _visual_geometry(links[f"femur_{leg}"]) == ["cylinder"]
        assert _visual_geometry(links[f"tibia_{leg}"]) == ["cylinder"]
        assert _visual_geometry(links[f"foot_{leg}"]) == ["box"]


def test_pinocchio_places_the_visuals_on_the_links_at_rest(model):
    visual = pin.buildGeomFromUrdf(model, str(URDF_PATH), pin.GeometryType.VISUAL,
                                   package_dirs=[str(URDF_PATH.parent)])
    assert len(visual.geometryObjects) == 1 + 3 * 6
    data, vdata = model.createData(), visual.createData()
    q = pin.neutral(model)
    q[2] = PTINTO.body_height
    for leg in LEG_NAMES:
        for k, angle in zip((1, 2, 3), PTINTO.rest_angles, strict=True):
            q[model.joints[model.getJointId(f"a{k}_{leg}")].idx_q] = angle
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, visual, vdata)

    def at(name: str) -> np.ndarray:
        return vdata.oMg[visual.getGeometryId(name)].translation

    def frame(name: str) -> np.ndarray:
        return data.oMf[model.getFrameId(name)].translation

    for leg in LEG_NAMES:
        knee, foot = frame(f"knee_{leg}"), frame(f"foot_{leg}")
        v1 = data.oMi[model.getJointId(f"a2_{leg}")].translation
        np.testing.assert_allclose(at(f"femur_{leg}_0"), 0.5 * (v1 + knee), atol=1e-12)
        np.testing.assert_allclose(at(f"tibia_{leg}_0"), 0.5 * (knee + foot), atol=1e-12)
        np.testing.assert_allclose(at(f"foot_{leg}_0"), foot + [0, 0, PTINTO.foot_half_width],
                                   atol=1e-12)  # at rest the tibia is vertical
        assert foot[2] == pytest.approx(0.0, abs=1e-9)


def test_the_body_mesh_is_the_closed_hexagonal_prism_of_the_leg_edges():
    lines = build_body_obj().splitlines()
    verts = np.array([[float(v) for v in ln.split()[1:]] for ln in lines if ln[:2] == "v "])
    faces = np.array([[int(v) - 1 for v in ln.split()[1:]] for ln in lines if ln[:2] == "f "])
    ring = PTINTO.v1_local[:, :2]
    h = PTINTO.body_half_height
    np.testing.assert_allclose(verts, np.vstack([np.column_stack([ring, np.full(6, z)])
                                                 for z in (h, -h)]), atol=1e-11)
    edges = {}
    for f in faces:
        for a, b in zip(f, np.roll(f, -1), strict=True):
            edges[(a, b)] = edges.get((a, b), 0) + 1
    assert all(edges.get((b, a)) == 1 for (a, b) in edges)  # closed, consistently wound
    p = verts[faces]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6
    area = 0.5 * abs(np.dot(ring[:, 0], np.roll(ring[:, 1], -1))
                     - np.dot(ring[:, 1], np.roll(ring[:, 0], -1)))
    assert volume == pytest.approx(area * 2 * h)  # positive: the normals point outwards
