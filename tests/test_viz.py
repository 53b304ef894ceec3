"""Pictures (ptinto_opt.viz): every function writes a decodable, non-trivial image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ptinto_opt.errors import PtintoError
from ptinto_opt.robot.geometry import TRIPODS, angles_from_feet_local, feet_local, rest_angles
from ptinto_opt.robot.trajectory import State, Trajectory
from ptinto_opt.runs.metrics import pace_advances
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.viz import (
    plot_comparison,
    render_animation,
    render_views,
    row_for_pace,
    stability_margins,
)
from ptinto_opt.viz.animate import frame_rows

START = np.array([1.0, 2.5, 1.1426])


def _walk(paces: int = 2, lift_cm: int = 3, advance_cm: int = 3) -> Trajectory:
    """A short tripod gait from the rest pose: raise, advance, lower (1 cm per row).

    The body moves 1 cm per progress row; stance feet stay put in the world, swing feet
    move 2 cm; angles come from the feet by inverse geometry, so the rows are consistent.
    """
    body, rot = START.copy(), np.eye(3)
    feet = feet_local(rest_angles()) + body
    supp = np.ones(6, dtype=bool)
    states: list[State] = []

    def record(pace: int, section: str) -> None:
        angles = angles_from_feet_local((feet - body) @ rot)
        states.append(State(pace, section, body.copy(), rot.copy(), angles, feet.copy(),
                            supp.copy()))

    record(1, "raise")
    for pace in range(1, paces + 1):
        swing = list(TRIPODS[(pace - 1) % 2])
        supp[:] = True
        supp[swing] = False
        for _ in range(lift_cm):
            feet[swing, 2] += 0.01
            record(pace, "raise")
        for _ in range(advance_cm):
            body[0] += 0.01
            feet[swing, 0] += 0.02
            record(pace, "progress")
        for _ in range(lift_cm):
            feet[swing, 2] -= 0.01
            record(pace, "lower")
        supp[:] = True
        states[-1] = State(pace, "lower", body.copy(), rot.copy(), states[-1].angles,
                           feet.copy(), supp.copy())
    return Trajectory.from_states(states)


@pytest.fixture(scope="module")
def terrain():
    return load_terrain("paper")


@pytest.fixture(scope="module")
def traj():
    return _walk()


def _colours(rgb: np.ndarray) -> int:
    """How many distinct colours an (H, W, 3) uint8 image has (one 24-bit code each)."""
    codes = rgb.reshape(-1, 3).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
    return len(np.unique(codes))


def _check_image(path: Path, min_w: int = 300, min_h: int = 200) -> Image.Image:
    assert path.is_file() and path.stat().st_size > 0
    im = Image.open(path)
    im.load()
    assert im.size[0] >= min_w and im.size[1] >= min_h
    rgb = np.asarray(im.convert("RGB"))
    assert rgb.std() > 5
    assert _colours(rgb) > 20
    return im


def _no_temp_files(directory: Path) -> None:
    assert not [p.name for p in directory.iterdir() if p.name.startswith(".")]


def test_synthetic_trajectory_is_consistent(traj):
    assert len(traj) == 1 + 2 * 9
    assert np.all(np.isfinite(traj.angles))
    np.testing.assert_allclose(
        np.einsum("nij,nkj->nki", traj.body_rot, feet_local(traj.angles))
        + traj.body_pos[:, None, :], traj.feet_world, atol=1e-9)


def test_row_for_pace(traj):
    assert row_for_pace(traj, 1) == 9
    assert row_for_pace(traj, 2) == len(traj) - 1
    with pytest.raises(PtintoError, match="pace 7"):
        row_for_pace(traj, 7)


@pytest.mark.slow
def test_render_views(traj, terrain, tmp_path):
    pictures = []
    for row in (0, 5, row_for_pace(traj, 2)):
        out = tmp_path / f"views_{row}.png"
        assert render_views(traj, terrain, row, out) == out
        pictures.append(np.asarray(_check_image(out, 1000, 800).convert("RGB")))
    assert len({p.shape for p in pictures}) == 1  # one layout for every state
    assert not np.array_equal(pictures[0], pictures[1])  # ... drawing the state it is given
    assert not np.array_equal(pictures[1], pictures[2])
    _no_temp_files(tmp_path)
    with pytest.raises(PtintoError, match="row 999"):
        render_views(traj, terrain, 999, tmp_path / "bad.png")
    assert not (tmp_path / "bad.png").exists()


@pytest.mark.parametrize("view", ["side", "3d"])
def test_render_animation_gif(traj, terrain, tmp_path, view):
    out = tmp_path / f"walk_{view}.gif"
    assert render_animation(traj, terrain, out, fps=5, view=view, max_frames=6,
                            progress=False) == out
    im = _check_image(out)
    assert 1 < im.n_frames <= 6
    first = np.asarray(im.convert("RGB"))
    im.seek(im.n_frames - 1)  # the last frame decodes too, and shows the robot moved
    assert not np.array_equal(first, np.asarray(im.convert("RGB")))
    _no_temp_files(tmp_path)


def test_render_animation_errors(traj, terrain, tmp_path):
    with pytest.raises(PtintoError, match="view"):
        render_animation(traj, terrain, tmp_path / "a.gif", view="front", progress=False)
    with pytest.raises(PtintoError, match="unsupported"):
        render_animation(traj, terrain, tmp_path / "a.avi", progress=False)
    from matplotlib import animation
    if not animation.writers.is_available("ffmpeg"):
        with pytest.raises(PtintoError, match="ffmpeg"):
            render_animation(traj, terrain, tmp_path / "a.mp4", progress=False)
    assert list(tmp_path.iterdir()) == []


def test_frame_rows():
    rows = frame_rows(1000, None, 300)
    assert len(rows) <= 300 and rows[0] == 0 and rows[-1] == 999
    assert np.all(np.diff(rows) > 0)
    np.testing.assert_array_equal(frame_rows(10, 4, 300), [0, 4, 8, 9])
    assert len(frame_rows(1000, 1, 50)) <= 50
    np.testing.assert_array_equal(frame_rows(3, None, 300), [0, 1, 2])


def test_pace_advances_and_margins(traj):
    np.testing.assert_allclose(pace_advances(traj), [0.03, 0.03], atol=1e-12)
    m = stability_margins(traj)
    assert m.shape == (len(traj),)
    # At rest the feet hexagon's nearest edge is the front (or rear) pair at x +-84 cm.
    assert m[0] == pytest.approx(0.84, abs=0.01)
    assert np.all(m > 0.2)


@pytest.mark.slow
def test_plot_comparison(traj, terrain, tmp_path):
    other = _walk(paces=3, lift_cm=2, advance_cm=2)
    paths = plot_comparison({"baseline": traj, "optimised": other}, terrain, tmp_path)
    assert [p.name for p in paths] == ["compare_paths.png", "compare_strides.png",
                                       "compare_margins.png", "compare_angles.png"]
    for p in paths:
        _check_image(p)
    _no_temp_files(tmp_path)
    with pytest.raises(PtintoError):
        plot_comparison({}, terrain, tmp_path)


def _red(path: Path, box: tuple[float, float, float, float] = (0, 0, 1, 1)) -> int:
    """Pixels of the force arrows' colour (within a little) in ``box`` (fractions of the
    picture: left, top, right, bottom)."""
    from matplotlib.colors import to_rgb

    from ptinto_opt.viz.forces import ARROW_COLOUR

    rgb = np.asarray(Image.open(path).convert("RGB")).astype(int)
    h, w, _ = rgb.shape
    rgb = rgb[int(box[1] * h):int(box[3] * h), int(box[0] * w):int(box[2] * w)]
    want = np.array(to_rgb(ARROW_COLOUR)) * 255
    return int((np.abs(rgb - want).sum(axis=2) < 40).sum())


@pytest.mark.slow
def test_views_draw_the_ground_forces_where_the_trajectory_has_them(traj, terrain,
                                                                    tmp_path):
    from ptinto_opt.statics.stream import compute_statics

    st = compute_statics(traj)
    loaded = traj.with_statics(st.foot_force, st.a1_torque, st.hip_force, st.knee_force)
    row = 5
    render_views(traj, terrain, row, tmp_path / "plain.png")
    render_views(loaded, terrain, row, tmp_path / "forces.png")
    _check_image(tmp_path / "forces.png", 1000, 800)
    assert _red(tmp_path / "forces.png") > _red(tmp_path / "plain.png") + 200
    three_d = (0.55, 0.45, 1.0, 0.9)  # the 3-D panel, bottom right
    assert _red(tmp_path / "forces.png", three_d) > _red(tmp_path / "plain.png", three_d) + 50


@pytest.mark.slow
def test_the_forces_plot_and_the_comparisons_loads(traj, terrain, tmp_path):
    from ptinto_opt.statics.stream import compute_statics
    from ptinto_opt.viz import plot_forces
    from ptinto_opt.viz.forces import cumulative_work

    st = compute_statics(traj)
    loaded = traj.with_statics(st.foot_force, st.a1_torque, st.hip_force, st.knee_force)
    assert cumulative_work(loaded)[-1] == pytest.approx(st.work_j, rel=1e-12)
    assert plot_forces(loaded, tmp_path / "forces.png") == tmp_path / "forces.png"
    _check_image(tmp_path / "forces.png", 800, 600)
    written = plot_comparison({"a": loaded, "b": loaded.slice(0, 10)}, terrain, tmp_path)
    assert tmp_path / "compare_forces.png" in written
    _check_image(tmp_path / "compare_forces.png", 800, 600)
    # Without statics the comparison has no loads to draw.
    assert all(p.name != "compare_forces.png" for p in
               plot_comparison({"a": traj}, terrain, tmp_path / "plain"))


def test_the_comparisons_work_legend_names_each_cost_of_transport(traj, terrain, tmp_path,
                                                                   monkeypatch):
    from ptinto_opt.statics.stream import compute_statics
    from ptinto_opt.viz import forces

    st = compute_statics(traj)
    loaded = traj.with_statics(st.foot_force, st.a1_torque, st.hip_force, st.knee_force)
    labels = []

    def keep(fig, out):
        labels.extend(t.get_text() for t in fig.axes[3].get_legend().get_texts())
        return Path(out)

    monkeypatch.setattr(forces, "save_figure", keep)
    forces.plot_compare_forces({"a": loaded, "b": loaded}, {"a": "r", "b": "b"},
                               tmp_path / "f.png", {"a": 0.1234, "b": None})
    assert labels == [f"a: {st.work_j / 1000:.2f} kJ, cost of transport 0.123",
                      f"b: {st.work_j / 1000:.2f} kJ, cost of transport -"]


def test_frames_put_the_runs_payload_in_the_centre_of_mass_as_the_checker_does(traj,
                                                                              terrain):
    from ptinto_opt.statics.loads import Loads
    from ptinto_opt.verify.checker import check_trajectory
    from ptinto_opt.viz.scene import robot_frames
    from ptinto_opt.viz.stability import support_margin

    loads = Loads.of(payload_kg=120.0, payload_at=(0.3, -0.2, 0.0))
    row = len(traj) // 2
    plain, loaded = (robot_frames(traj, [row], loads=lo)[0] for lo in (None, loads))
    assert np.linalg.norm(loaded.com[:2] - plain.com[:2]) > 0.05
    margin = support_margin(loaded.com[:2], loaded.supported_feet[:, :2])
    one = traj.slice(row, row + 1)
    assert margin == pytest.approx(
        check_trajectory(one, terrain, check_start=False, loads=loads).min_margin_m, abs=1e-9)
