"""Pictures of a robot that turns and follows a route: heading arrows and routes on the
comparison's path plot and the top view, and the top animation that follows the body."""

from __future__ import annotations

import json
import math
import shutil

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.lines import Line2D
from matplotlib.quiver import Quiver
from PIL import Image

from ptinto_opt.cli import main
from ptinto_opt.errors import PtintoError
from ptinto_opt.movement import parse_movement_list, run_movement_list
from ptinto_opt.planners.baseline import walk_stepwise
from ptinto_opt.robot.frames import heading
from ptinto_opt.robot.geometry import PTINTO
from ptinto_opt.terrain.ground import BLOCK, load_terrain
from ptinto_opt.viz import plot_comparison, render_animation
from ptinto_opt.viz.animate import TOP_HALF_WINDOW, animation_scene
from ptinto_opt.viz.compare import _colours, paths_figure
from ptinto_opt.viz.paths import heading_rows
from ptinto_opt.viz.scene import robot_frames
from ptinto_opt.viz.views import views_figure

# Leaves the 7 m x 5 m grid of 'flat' across its top edge and behind its start.
ROUTE = np.array([[1.0, 2.5], [1.0, 4.0], [3.0, 6.5], [-1.0, 6.8]])


@pytest.fixture(scope="module")
def flat():
    return load_terrain("flat")


@pytest.fixture(scope="module")
def rotated(flat):
    """The baseline's rotate by 90 deg in place, then two paces along the new heading."""
    commands = parse_movement_list("rotate 90 lift=25\nbaseline 2 lift=25\n")
    return run_movement_list(commands, flat).trajectory


@pytest.fixture(scope="module")
def north(flat):
    """Six baseline paces from a start heading of 90 deg, out across the grid's edge."""
    return walk_stepwise(flat, start_xy=(2.0, 4.7), max_paces=6, lift=0.25,
                         start_heading=math.pi / 2).trajectory


def _route_lines(ax) -> list[Line2D]:
    return [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"
            and "route" in ln.get_label()]


def _quivers(ax) -> list[Quiver]:
    return [c for c in ax.collections if isinstance(c, Quiver)]


def test_the_rotate_run_turns_by_90_deg(rotated):
    psi = np.degrees(heading(rotated.body_rot))
    assert psi[0] == pytest.approx(0.0, abs=1e-9)
    assert psi[-1] == pytest.approx(90.0, abs=0.5)


def test_heading_arrows_point_along_the_heading(north, rotated, flat):
    fig = paths_figure({"north": north, "turn": rotated}, flat,
                       _colours(["north", "turn"]))
    try:
        ax_y = fig.axes[1]
        q_north, q_turn = _quivers(ax_y)
        u, v = np.asarray(q_north.U), np.asarray(q_north.V)
        assert len(u) >= 3  # 1.65 m of path: an arrow about every 0.5 m
        np.testing.assert_allclose(u, 0.0, atol=1e-9)  # start heading 90 deg: along +y
        assert np.all(v > 0.1)
        np.testing.assert_allclose(q_north.get_offsets(), north.body_pos[heading_rows(north),
                                                                          :2])
        # The turning run: each arrow along the heading at its row, some on the way round.
        rows = heading_rows(rotated)
        angles = np.arctan2(np.asarray(q_turn.V), np.asarray(q_turn.U))
        np.testing.assert_allclose(angles, heading(rotated.body_rot[rows]), atol=1e-9)
        between = (np.degrees(angles) > 5) & (np.degrees(angles) < 85)
        assert between.any()
        colours = _colours(["north", "turn"])
        assert np.allclose(q_turn.get_facecolor()[0], colours["turn"])
    finally:
        plt.close(fig)


def test_heading_marks_are_half_a_metre_of_path_or_a_turn_apart(north, rotated):
    for traj in (north, rotated):
        rows = heading_rows(traj)
        assert rows[0] == 0 and rows[-1] == len(traj) - 1
        steps = np.linalg.norm(np.diff(traj.body_pos[:, :2], axis=0), axis=1)
        length = np.concatenate([[0.0], np.cumsum(steps)])
        psi = heading(traj.body_rot)
        for a, b in zip(rows[:-2], rows[1:-1], strict=True):  # the last row is always kept
            turned = abs(math.remainder(psi[b] - psi[a], math.tau))
            assert length[b] - length[a] >= 0.5 - 1e-9 or turned >= math.radians(20)


def test_the_path_plot_draws_each_route_dashed_and_covers_it_off_the_grid(rotated, north,
                                                                          flat):
    colours = _colours(["turn", "north"])
    fig = paths_figure({"turn": rotated, "north": north}, flat, colours,
                       routes={"turn": ROUTE})
    try:
        ax_z, ax_y = fig.axes[:2]
        (line,) = _route_lines(ax_y)  # none for the run without a route
        assert line.get_label() == "turn: route"
        np.testing.assert_allclose(np.column_stack(line.get_data()), ROUTE)
        assert np.allclose(plt.matplotlib.colors.to_rgba(line.get_color()), colours["turn"])
        (x0, x1), (y0, y1) = ax_y.get_xlim(), ax_y.get_ylim()
        length, width = BLOCK * np.array(flat.heights_cm.shape)
        assert x0 < ROUTE[:, 0].min() and x1 >= length  # the whole grid and the route
        assert y0 == 0.0 and width < ROUTE[:, 1].max() < y1
        assert ax_z.get_xlim() == ax_y.get_xlim()
    finally:
        plt.close(fig)


def test_without_routes_the_path_plot_keeps_the_grids_extent(rotated, flat, tmp_path):
    fig = paths_figure({"turn": rotated}, flat, _colours(["turn"]))
    try:
        ax_y = fig.axes[1]
        assert _route_lines(ax_y) == []
        assert ax_y.get_ylim() == (0.0, BLOCK * flat.heights_cm.shape[1])
        assert ax_y.get_xlim() == (0.0, BLOCK * flat.heights_cm.shape[0])
    finally:
        plt.close(fig)
    written = plot_comparison({"turn": rotated}, flat, tmp_path, routes={"turn": ROUTE})
    assert written[0].name == "compare_paths.png" and written[0].is_file()
    with pytest.raises(PtintoError, match="not compared: other"):
        plot_comparison({"turn": rotated}, flat, tmp_path / "no", routes={"other": ROUTE})
    with pytest.raises(PtintoError, match="route"):
        plot_comparison({"turn": rotated}, flat, tmp_path / "no",
                        routes={"turn": [[0.0, float("nan")]]})
    assert not (tmp_path / "no").exists()


def test_the_top_view_draws_the_route_and_follows_the_body_off_the_grid(north, flat):
    row = len(north) - 1
    assert north.body_pos[row, 1] > 5.0 + 1.0  # over the plane beyond the grid
    fig = views_figure(north, flat, row, route=ROUTE)
    try:
        ax_top = fig.axes[2]
        (line,) = _route_lines(ax_top)
        np.testing.assert_allclose(np.column_stack(line.get_data()), ROUTE)
        cx, cy = north.body_pos[row, :2]
        assert np.mean(ax_top.get_xlim()) == pytest.approx(cx)
        assert np.mean(ax_top.get_ylim()) == pytest.approx(cy)
    finally:
        plt.close(fig)


@pytest.fixture()
def run_with_route(tmp_path):
    """A movements run's directory whose summary.json has a route (as the planner writes)."""
    out = tmp_path / "run"
    assert main(["run", str(_moves(tmp_path)), "--terrain", "flat", "--out", str(out),
                 "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    summary["route"] = ROUTE.tolist()
    (out / "summary.json").write_text(json.dumps(summary))
    return out


def _moves(tmp_path):
    path = tmp_path / "turn.moves"
    path.write_text("rotate 90 lift=25\nbaseline 2 lift=25\n")
    return path


def test_view_picks_up_the_route_of_the_summary_beside_the_file(run_with_route, tmp_path,
                                                                monkeypatch, capsys):
    from ptinto_opt import viz

    seen = []
    real = viz.render_views

    def spy(*args, **kwargs):
        seen.append(kwargs.get("route"))
        return real(*args, **kwargs)

    monkeypatch.setattr(viz, "render_views", spy)
    with_route = tmp_path / "with.png"
    assert main(["view", str(run_with_route / "trajectory.csv"), "--terrain", "flat",
                 "--out", str(with_route)]) == 0
    np.testing.assert_allclose(seen[0], ROUTE)
    # The same run without the summary: no route, and the picture shows the difference.
    bare = tmp_path / "bare"
    bare.mkdir()
    shutil.copy(run_with_route / "trajectory.csv", bare)
    without = tmp_path / "without.png"
    assert main(["view", str(bare / "trajectory.csv"), "--terrain", "flat", "--out",
                 str(without)]) == 0
    assert seen[1] is None
    a, b = (np.asarray(Image.open(p).convert("RGB")) for p in (with_route, without))
    assert a.shape == b.shape and not np.array_equal(a, b)
    # A bad route is one error line, and nothing is written.
    summary = json.loads((run_with_route / "summary.json").read_text())
    summary["route"] = [[1.0, 2.0, 3.0]]
    (run_with_route / "summary.json").write_text(json.dumps(summary))
    capsys.readouterr()
    bad = tmp_path / "bad.png"
    assert main(["view", str(run_with_route / "trajectory.csv"), "--terrain", "flat",
                 "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ptinto-opt: error:") and "route" in err and err.count("\n") == 1
    assert not bad.exists()


def _hexagon(psi: float, centre: np.ndarray) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    local = PTINTO.v1_local[:, :2]
    return local @ np.array([[c, s], [-s, c]]) + centre


def test_the_top_animation_follows_the_body_and_turns_its_outline(rotated, flat):
    rows = np.unique(np.linspace(0, len(rotated) - 1, 9).astype(int))
    frames = robot_frames(rotated, rows)
    scene = animation_scene(rotated, flat, frames, "top", route=ROUTE)
    try:
        assert not scene.blit
        (line,) = _route_lines(scene.ax)
        np.testing.assert_allclose(np.column_stack(line.get_data()), ROUTE)
        outlines = []
        for frame, row in zip(frames, rows, strict=True):
            scene.draw(frame)
            cx, cy = rotated.body_pos[row, :2]
            (x0, x1), (y0, y1) = scene.ax.get_xlim(), scene.ax.get_ylim()
            assert (x0 + x1) / 2 == pytest.approx(cx) and (y0 + y1) / 2 == pytest.approx(cy)
            assert x1 - x0 == pytest.approx(2 * TOP_HALF_WINDOW) == y1 - y0
            psi = float(heading(rotated.body_rot[row]))
            outline = scene.robot.fill.get_xy()
            want = _hexagon(psi, np.array([cx, cy]))
            gap = np.linalg.norm(want[:, None, :] - outline[None, :, :], axis=2).min(axis=1)
            assert gap.max() < 1e-6  # every vertex of the turned hexagon is on the outline
            assert f"heading {math.degrees(psi):.1f} deg" in scene.title.get_text()
            outlines.append(outline)
        assert not np.allclose(outlines[0][:6], outlines[-1][:6])
    finally:
        plt.close(scene.fig)


def test_animate_writes_a_top_view_gif_of_a_turning_run(run_with_route, tmp_path):
    out = tmp_path / "top.gif"
    assert main(["animate", str(run_with_route / "trajectory.csv"), "--terrain", "flat",
                 "--out", str(out), "--view", "top", "--max-frames", "4", "--quiet"]) == 0
    with Image.open(out) as im:
        assert im.n_frames == 4
        first = np.asarray(im.convert("RGB"))
        im.seek(im.n_frames - 1)
        assert not np.array_equal(first, np.asarray(im.convert("RGB")))


def test_the_top_animation_of_a_run_off_the_grid(north, flat, tmp_path):
    out = render_animation(north, flat, tmp_path / "north.gif", view="top", max_frames=3,
                           progress=False)
    with Image.open(out) as im:
        assert im.n_frames == 3
    assert BLOCK * flat.heights_cm.shape[1] < north.body_pos[-1, 1]
