"""``ptinto-opt show``: the recorded scene (robot from the URDF, marks, forces), the page it
is written into (self-contained, no server), bad input, and the page in a real browser."""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ptinto_opt.cli import main
from ptinto_opt.errors import TrajectoryFormatError
from ptinto_opt.robot.geometry import LEG_NAMES, PTINTO
from ptinto_opt.robot.trajectory import Trajectory, read_csv, write_csv
from ptinto_opt.show import build_scene, read_show_csv
from ptinto_opt.show.marks import FORCE_SCALE, MIN_FORCE
from ptinto_opt.terrain.ground import load_terrain
from ptinto_opt.viz.scene import robot_frames

CHROMIUM = shutil.which("chromium") or next(
    (p for p in ("/usr/bin/chromium",) if os.access(p, os.X_OK)), None)
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync",
                 "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]


@pytest.fixture(scope="module")
def statics_csv(tmp_path_factory) -> tuple[Path, np.ndarray]:
    """An exported run (it carries section 8's columns) and its foot forces [N]."""
    out = tmp_path_factory.mktemp("run")
    assert main(["baseline", "--terrain", "paper", "--paces", "2", "--lift-cm", "25",
                 "--out", str(out), "--quiet"]) == 0
    path = out / "trajectory.csv"
    return path, read_csv(path).foot_force


@pytest.fixture(scope="module")
def run_csv(statics_csv, tmp_path_factory) -> Path:
    """The same run with section 6's columns alone."""
    traj = read_csv(statics_csv[0])
    plain = Trajectory(traj.pace, traj.section, traj.body_pos, traj.body_rot, traj.angles,
                       traj.feet_world, traj.supp)
    path = tmp_path_factory.mktemp("plain") / "trajectory.csv"
    write_csv(path, plain)
    return path


@pytest.fixture(scope="module")
def scene(statics_csv):
    traj, forces = read_show_csv(statics_csv[0])
    return traj, forces, build_scene(traj, load_terrain("paper"), forces)


def _key(scene_, node: str, prop: str, row: int) -> np.ndarray:
    """The value of a track at a keyed row (thinned keys: the last key at or before)."""
    track = scene_.animation.tracks[f"/meshcat/ptinto/{node}"][prop].thinned(
        int(scene_.rows[-1]))
    k = np.searchsorted(track.rows, row, side="right") - 1
    return np.asarray(track.values[k])


# --- reading -----------------------------------------------------------------------------

def test_the_statics_columns_give_the_forces_and_the_same_trajectory(run_csv, statics_csv):
    path, forces = statics_csv
    traj, read = read_show_csv(path)
    plain, none = read_show_csv(run_csv)
    assert none is None
    np.testing.assert_allclose(read, forces, atol=1e-4)
    np.testing.assert_array_equal(traj.angles, plain.angles)
    np.testing.assert_array_equal(traj.supp, plain.supp)
    assert len(read_csv(run_csv)) == len(traj)


def test_a_bad_statics_number_names_its_line_and_column(statics_csv, tmp_path):
    lines = statics_csv[0].read_text().splitlines()
    fields = lines[3].split(",")
    fields[-4] = "nan"
    lines[3] = ",".join(fields)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(TrajectoryFormatError, match=r"line 4, column \d+ \(fz_6_N\)"):
        read_show_csv(bad)


# --- the scene ---------------------------------------------------------------------------

def test_the_urdf_links_are_placed_where_the_trajectory_says(scene):
    traj, _, sc = scene
    rows = sc.rows[[0, len(sc.rows) // 3, -1]]
    for frame in robot_frames(traj, rows):
        r = frame.row
        np.testing.assert_allclose(_key(sc, "visuals/body_0", "position", r),
                                   traj.body_pos[r], atol=1e-5)
        for j, leg in enumerate(LEG_NAMES):
            p = frame.legs
            np.testing.assert_allclose(_key(sc, f"visuals/femur_{leg}_0", "position", r),
                                       0.5 * (p.v1[j] + p.knee[j]), atol=1e-5)
            np.testing.assert_allclose(_key(sc, f"visuals/tibia_{leg}_0", "position", r),
                                       0.5 * (p.knee[j] + p.foot[j]), atol=1e-5)
            up = (p.knee[j] - p.foot[j]) / PTINTO.tibia  # the foot cube stands on F
            np.testing.assert_allclose(_key(sc, f"visuals/foot_{leg}_0", "position", r),
                                       p.foot[j] + PTINTO.foot_half_width * up, atol=1e-5)


def test_the_actuators_are_stretched_to_their_recorded_lengths(scene):
    traj, _, sc = scene
    for r in sc.rows[:: max(1, len(sc.rows) // 7)]:
        for j, leg in enumerate(LEG_NAMES):
            assert _key(sc, f"actuators/hip_{leg}", "scale", r)[1] == pytest.approx(
                traj.hip_act[r, j], abs=1e-5)
            assert _key(sc, f"actuators/knee_{leg}", "scale", r)[1] == pytest.approx(
                traj.knee_act[r, j], abs=1e-5)


def test_crosses_follow_the_supports_and_each_support_run_has_a_polygon(scene):
    traj, _, sc = scene
    assert len(traj.section) == sc.n_rows and not traj.supp.all()  # feet were lifted
    for r in range(len(traj)):
        for j, leg in enumerate(LEG_NAMES):
            assert bool(_key(sc, f"crosses/foot_{leg}", "visible", r)) == traj.supp[r, j]
            if traj.supp[r, j]:
                np.testing.assert_allclose(_key(sc, f"crosses/foot_{leg}", "position", r)[:2],
                                           traj.feet_world[r, j, :2], atol=1e-5)
    polygons = sorted(p for p in sc.animation.tracks if "/support/" in p)
    changes = 1 + int(np.any(traj.supp[1:] != traj.supp[:-1], axis=1).sum())
    assert len(polygons) == changes  # three or more supported feet in every row
    shown = [sum(bool(_key(sc, p.split("/ptinto/")[1], "visible", r)) for p in polygons)
             for r in range(len(traj))]
    assert shown == [1] * len(traj)


def test_the_force_arrows_are_the_foot_forces_to_scale(scene):
    traj, forces, sc = scene
    for r in sc.rows[:: max(1, len(sc.rows) // 9)]:
        for j, leg in enumerate(LEG_NAMES):
            size = np.linalg.norm(forces[r, j])
            assert bool(_key(sc, f"forces/foot_{leg}", "visible", r)) == (size >= MIN_FORCE)
            if size >= MIN_FORCE:
                assert _key(sc, f"forces/foot_{leg}", "scale", r)[1] == pytest.approx(
                    FORCE_SCALE * size, rel=1e-5)


def test_a_run_without_forces_draws_no_arrows(run_csv):
    traj, forces = read_show_csv(run_csv)
    sc = build_scene(traj, load_terrain("paper"), forces)
    assert not sc.forces and not any("/forces/" in p for p in sc.animation.tracks)


def test_without_the_models_directory_the_robot_is_drawn_from_generated_files(
        run_csv, monkeypatch, tmp_path):
    import ptinto_opt.show.robot as robot

    monkeypatch.setattr(robot, "URDF_PATH", tmp_path / "missing" / "ptinto.urdf")
    traj, _ = read_show_csv(run_csv)
    sc = build_scene(traj.slice(0, 3), load_terrain("paper"))
    visuals = {p.rsplit("/", 1)[1] for p in sc.animation.tracks if "/visuals/" in p}
    assert visuals == {"body_0"} | {f"{kind}_{leg}_0" for leg in LEG_NAMES
                                    for kind in ("femur", "tibia", "foot")}
    assert not (tmp_path / "missing").exists()


def test_a_long_run_is_subsampled_but_supports_switch_at_their_rows(run_csv):
    traj, _ = read_show_csv(run_csv)
    sc = build_scene(traj, load_terrain("paper"), max_frames=20)
    assert len(sc.rows) <= 20 and sc.rows[0] == 0 and sc.rows[-1] == len(traj) - 1
    switch = int(np.flatnonzero(traj.supp[1:, 0] != traj.supp[:-1, 0])[0]) + 1
    assert switch not in set(sc.rows.tolist())
    track = sc.animation.tracks["/meshcat/ptinto/crosses/foot_1"]["visible"]
    assert switch in track.rows.tolist()


# --- the command -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def page(statics_csv, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("page") / "new_dir" / "show.html"  # the dir is made
    assert main(["show", str(statics_csv[0]), "--terrain", "paper", "--out", str(out)]) == 0
    return out


def test_the_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and "MeshCat.Viewer" in text
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, re.I)
    assert not re.search(r"<link\b", text, re.I)
    assert not re.search(r"""\b(src|href)\s*=\s*["']?\s*(https?:)?//""", text, re.I)
    assert not re.search(r"""(fetch|XMLHttpRequest|WebSocket)\s*\(\s*["'`]https?:""", text)
    assert page.stat().st_size < 20e6


def test_the_page_is_made_without_starting_any_server(statics_csv, tmp_path, monkeypatch):
    import zmq

    def refuse(*args, **kwargs):
        raise AssertionError("show started a process or opened a socket")

    # Children earlier tests left (a compiler, a process pool) are not show's.
    before = set(_children())
    monkeypatch.setattr(subprocess.Popen, "__init__", refuse)
    monkeypatch.setattr(zmq.Context, "socket", refuse)
    out = tmp_path / "show.html"
    assert main(["show", str(statics_csv[0]), "--terrain", "paper", "--out",
                 str(out)]) == 0
    assert out.is_file()
    assert set(_children()) - before == set()


def _children() -> list[Path]:
    return [p for p in Path("/proc").glob("[0-9]*") if _parent(p) == os.getpid()]


def _parent(proc: Path) -> int | None:
    try:
        return int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None


def _bad(args: list[str], capsys) -> str:
    assert main(["show", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ptinto-opt: error:") and err.count("\n") == 1
    return err


def test_bad_input_is_one_line_exit_2_and_nothing_written(run_csv, tmp_path, capsys):
    garbage = tmp_path / "garbage.csv"
    garbage.write_text("not,a,trajectory\n1,2,3\n")
    raised = tmp_path / "raised.csv"  # every block 10 cm: the feet at z = 0 are not on it
    raised.write_text("\n".join(",".join(["10"] * 10) for _ in range(14)) + "\n")
    out_dir = tmp_path / "missing"
    out = out_dir / "show.html"
    cases = {
        "trajectory file not found": [str(tmp_path / "none.csv"), "--terrain", "paper"],
        "header": [str(garbage), "--terrain", "paper"],
        "terrain file not found": [str(run_csv), "--terrain", "no-such-terrain"],
        "another terrain": [str(run_csv), "--terrain", str(raised)],
    }
    for what, args in cases.items():
        assert what in _bad([*args, "--out", str(out)], capsys)
    assert "give an .html" in _bad([str(run_csv), "--terrain", "paper", "--out",
                                    str(tmp_path / "show.png")], capsys)
    (tmp_path / "dir.html").mkdir()
    assert "is a directory" in _bad([str(run_csv), "--terrain", "paper", "--out",
                                     str(tmp_path / "dir.html")], capsys)
    assert "from 2 to 50000" in _bad([str(run_csv), "--terrain", "paper", "--out", str(out),
                                 "--max-frames", "1"], capsys)
    assert not out_dir.exists()
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["dir.html", "garbage.csv",
                                                          "raised.csv"]


# --- in a browser ------------------------------------------------------------------------

def _png(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium on this machine (Debian package "
                    "`chromium`; .ci/run installs it)")
def test_the_page_renders_in_chromium_and_its_slider_camera_and_play_work(page,
                                                                         statics_csv):
    from playwright.sync_api import sync_playwright

    traj, _ = read_show_csv(statics_csv[0])
    outside: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        try:
            tab = browser.new_page(viewport={"width": 1000, "height": 700})

            def offline(route) -> None:  # the page is opened from disk: nothing else
                if route.request.url.startswith(("file:", "data:")):
                    route.continue_()
                else:
                    outside.append(route.request.url)
                    route.abort()

            tab.route("**/*", offline)
            errors: list[str] = []
            tab.on("pageerror", lambda e: errors.append(str(e)))
            tab.goto(page.as_uri())
            tab.wait_for_function("window.ptintoReady === true", timeout=20_000)

            def shot() -> np.ndarray:  # the WebGL canvas alone, without the controls
                url = tab.evaluate("ptintoViewer.capture_image()")
                return _png(base64.b64decode(url.split(",", 1)[1]))

            first = shot()
            row = int(len(traj) * 0.6)
            tab.locator("#ptinto-time").fill(str(row / 10.0))
            moved = shot()
            label = tab.locator("#ptinto-label").inner_text()
            tab.locator("[data-view='top']").click()
            top = shot()
            # Slow enough that no stall of a busy machine lets the run end meanwhile.
            tab.locator("#ptinto-speed").select_option("0.25")
            scale = tab.evaluate("ptintoViewer.animator.mixer.timeScale")
            tab.locator("#ptinto-play").click()
            tab.wait_for_function(f"ptintoViewer.animator.time > {row / 10.0 + 0.05}",
                                  timeout=10_000)
            tab.locator("#ptinto-play").click()
            paused = tab.evaluate("ptintoViewer.animator.playing ? -1 : "
                                  "ptintoViewer.animator.time")
            tab.wait_for_timeout(200)
            played = (paused, tab.evaluate("ptintoViewer.animator.time"),
                      tab.locator("#ptinto-time").input_value())
        finally:
            browser.close()
    assert errors == [] and outside == []
    coloured = (first.max(axis=2) - first.min(axis=2) > 60).mean()  # the background is grey
    assert coloured > 0.01, f"only {coloured:.2%} of the picture is coloured: blank?"
    changed = np.any(np.abs(moved - first) > 24, axis=2).mean()
    assert changed > 0.005, f"the slider changed {changed:.2%} of the picture"
    assert f"pace {traj.pace[row]} \u00b7 {traj.section[row]} \u00b7 row {row}" in label
    assert np.any(np.abs(top - moved) > 24, axis=2).mean() > 0.05
    assert scale == 0.25 and played[0] > row / 10.0  # played on from the slider's time
    assert played[1] == played[0] and float(played[2]) == pytest.approx(played[0], abs=0.1)
