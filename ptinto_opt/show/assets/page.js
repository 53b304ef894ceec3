/* The controls of a ptinto-opt show page: plain DOM around meshcat's viewer, which draws
   the scene. The page's data (meshcat commands as base64 msgpack, the sections, the legend)
   is the JSON of #ptinto-data; nothing is fetched. */
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("ptinto-data").textContent);
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.ptintoViewer = viewer;

  // Replay the recorded commands in order (meshcat's own decoder and handlers).
  for (const command of data.commands) {
    const text = atob(command);
    const bytes = new Uint8Array(text.length);
    for (let i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }
  data.commands = null;

  const anim = viewer.animator;
  anim.play();  // activates the clips' actions: seeking moves nothing without
  anim.pause();
  const duration = data.last_row / data.fps;
  const el = (id) => document.getElementById(id);
  const slider = el("ptinto-time"), label = el("ptinto-label"), play = el("ptinto-play");
  const speed = el("ptinto-speed"), follow = el("ptinto-follow");
  slider.max = String(duration);
  slider.step = String(1 / data.fps);
  slider.value = "0";

  const starts = data.sections.map((s) => s[0]);
  function sectionAt(row) {  // the last section run starting at or before row
    let lo = 0, hi = starts.length - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (starts[mid] <= row) lo = mid; else hi = mid - 1;
    }
    return data.sections[lo];
  }
  let shown = null;
  function describe(t) {
    const row = Math.min(data.n_rows - 1, Math.max(0, Math.floor(t * data.fps + 1e-6)));
    const text = `t = ${t.toFixed(1)} s of ${duration.toFixed(1)} s \u00b7 pace ` +
      `${sectionAt(row)[1]} \u00b7 ${sectionAt(row)[2]} \u00b7 row ${row} of ${data.n_rows - 1}`;
    if (text !== shown) label.textContent = shown = text;
  }
  function seek(t) {
    anim.seek(t);
    anim.display_progress(t);
    describe(t);
  }
  slider.addEventListener("input", () => seek(parseFloat(slider.value)));
  function toggle() {
    if (anim.playing) {
      anim.pause();
    } else {
      if (anim.time >= duration - 1e-9) seek(0);
      anim.play();
    }
  }
  play.addEventListener("click", toggle);
  document.addEventListener("keydown", (e) => {
    if (e.key === " " && e.target.tagName !== "SELECT") { e.preventDefault(); toggle(); }
  });
  const setSpeed = () => { anim.mixer.timeScale = parseFloat(speed.value); };
  speed.addEventListener("change", setSpeed);
  setSpeed();

  // Camera presets about the body centre, in world coordinates (z up); meshcat's camera
  // hangs under a node turned so that its y is the world's z: local = (x, z, -y).
  const body = viewer.scene_tree.find(data.body_node.split("/").filter((s) => s)).object;
  const local = (x, y, z) => [x, z, -y];
  viewer.camera.fov = data.fov;  // narrower than meshcat's 75 deg: nearer the paper's views
  viewer.camera.updateProjectionMatrix();
  function aim(view) {
    const [dx, dy, dz] = data.views[view];
    const b = body.position;
    viewer.camera.position.set(...local(b.x + dx, b.y + dy, b.z + dz));
    viewer.controls.target.set(...local(b.x, b.y, b.z));
    viewer.controls.update();
    viewer.set_dirty();
  }
  for (const button of document.querySelectorAll("[data-view]")) {
    button.addEventListener("click", () => aim(button.dataset.view));
  }

  let last = null;
  function tick() {
    if (anim.playing) slider.value = String(anim.time);
    describe(anim.time);
    play.textContent = anim.playing ? "\u275a\u275a pause" : "\u25b6 play";
    const b = body.position;
    if (follow.checked && last !== null && !b.equals(last)) {
      const d = local(b.x - last.x, b.y - last.y, b.z - last.z);
      viewer.camera.position.x += d[0]; viewer.camera.position.y += d[1];
      viewer.camera.position.z += d[2];
      viewer.controls.target.x += d[0]; viewer.controls.target.y += d[1];
      viewer.controls.target.z += d[2];
      viewer.controls.update();
      viewer.set_dirty();
    }
    last = b.clone();
    requestAnimationFrame(tick);
  }
  seek(0);
  aim("3d");
  tick();
  window.ptintoReady = true;
})();
