// imuq view: the page. Draws the body with three.js in the earth frame of imuq (ENU, z up) and shows what the
// server sends over the WebSocket (docs/VIEW.md): hello, state (the orientation, counters, link), ack, text.
// window.imuqView holds what the page received and what it last rendered (the browser test reads it).
import * as THREE from "three";
import { OrbitControls } from "three/addons/OrbitControls.js";

THREE.Object3D.DEFAULT_UP.set(0, 0, 1); // z up, as imuq's earth frame

const $ = (id) => document.getElementById(id);
const view = (window.imuqView = {
  hello: null, state: null, rendered: null, renders: 0, acks: [], errors: [], texts: [], connected: false,
  closed: false,
});

// ---- the scene -------------------------------------------------------------------------------------------
const box = $("scene");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
box.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1d2330);
const camera = new THREE.PerspectiveCamera(40, 1, 0.1, 100);
camera.position.set(-4.4, -5.8, 3.6);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 0);
controls.update();

scene.add(new THREE.HemisphereLight(0xffffff, 0x404860, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 1.8);
sun.position.set(-3, -4, 8);
scene.add(sun);

const grid = new THREE.GridHelper(10, 20, 0x56627a, 0x363f52);
grid.rotation.x = Math.PI / 2; // into the east-north plane
grid.position.z = -1.4;
scene.add(grid);
for (const [dir, color] of [[[1, 0, 0], 0xa04040], [[0, 1, 0], 0x40a050], [[0, 0, 1], 0x4060b0]]) {
  scene.add(new THREE.ArrowHelper(new THREE.Vector3(...dir), new THREE.Vector3(-4.5, -4.5, -1.4), 1.2, color));
}

const body = new THREE.Group();
const board = new THREE.Mesh(
  new THREE.BoxGeometry(2.4, 1.5, 0.16),
  [0xd9731c, 0xd9731c, 0xd9731c, 0xd9731c, 0xf08a2c, 0x8a4a14].map(
    (c) => new THREE.MeshStandardMaterial({ color: c, roughness: 0.6 })));
body.add(board);
const chip = new THREE.Mesh(new THREE.BoxGeometry(0.5, 0.5, 0.1),
  new THREE.MeshStandardMaterial({ color: 0x202020, roughness: 0.4 }));
chip.position.z = 0.13;
body.add(chip);
const nose = new THREE.Mesh(new THREE.ConeGeometry(0.28, 0.6, 24),
  new THREE.MeshStandardMaterial({ color: 0xe04040 }));
nose.rotation.z = -Math.PI / 2; // the cone's +y to +x: forward
nose.position.x = 1.5;
body.add(nose);
for (const [dir, color] of [[[1, 0, 0], 0xff4040], [[0, 1, 0], 0x40d060], [[0, 0, 1], 0x4080ff]]) {
  body.add(new THREE.ArrowHelper(new THREE.Vector3(...dir), new THREE.Vector3(0, 0, 0), 1.9, color, 0.25, 0.12));
}
scene.add(body);

function resize() {
  const w = box.clientWidth, h = box.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener("resize", resize);
resize();

// ---- what the server says ----------------------------------------------------------------------------------
let pending = null; // the newest state not drawn yet
let indicators = [];
let dragging = false;

const deg = (v) => (v >= 0 ? "+" : "") + v.toFixed(2) + "°";
const hex4 = (v) => "0x" + v.toString(16).padStart(4, "0");

function onHello(m) {
  view.hello = m;
  $("source").textContent = (m.mode === "file" ? "playing back " : "live from ") + m.source;
  $("device").textContent = m.device || "";
  indicators = m.indicators || [];
  $("indicators").replaceChildren(...indicators.map((ind) => {
    const s = document.createElement("span");
    s.dataset.flag = ind.key;
    s.dataset.on = "0";
    s.textContent = ind.label;
    return s;
  }));
  $("live-controls").hidden = !(m.commands || []).includes("calibrate");
  $("player").hidden = m.mode !== "file";
  if (m.mode === "file") {
    const sl = $("slider");
    sl.min = String(m.t0);
    sl.max = String(m.t1);
    sl.value = String(m.t0);
  }
}

function showCounters(counters) {
  const tbody = $("counters").tBodies[0];
  for (const c of counters) {
    let row = tbody.querySelector(`tr[data-key="${c.key}"]`);
    if (!row) {
      row = document.createElement("tr");
      row.dataset.key = c.key;
      row.append(document.createElement("td"), document.createElement("td"));
      tbody.append(row);
    }
    row.cells[0].textContent = c.label;
    row.cells[1].textContent = String(c.value) + (c.unit ? " " + c.unit : "");
    row.dataset.value = String(c.value);
  }
}

// the compass: the needle points where the body's nose points, clockwise from north (0) seen from above; a
// 6-axis estimate's heading is relative to wherever the filter started (no magnetometer): said so, and drawn amber
function showHeading(f) {
  const h = f.heading;
  const source = f.heading_source || "relative";
  $("compass").dataset.source = source;
  if (h === null || h === undefined) {
    $("heading").textContent = "–";
    return;
  }
  $("needle").setAttribute("transform", `rotate(${h.toFixed(2)})`);
  $("heading").textContent = h.toFixed(1) + "°";
  $("heading-source").textContent = source === "magnetometer" ? "from north (magnetometer)"
    : "relative (6-axis: no magnetometer)";
  view.heading = { deg: h, source };
}

function apply(m) {
  const f = m.frame;
  if (f && !f.valid) {  // a zero or non-finite quaternion in the data: nothing to draw, say so
    for (const id of ["roll", "pitch", "yaw", "heading"]) $(id).textContent = "–";
    $("quat").textContent = "not a rotation: " + f.q.map((v) => (v === null ? "null" : String(v))).join(", ");
  } else if (f) {
    const [w, x, y, z] = f.q;
    const n = Math.hypot(w, x, y, z) || 1;
    body.quaternion.set(x / n, y / n, z / n, w / n); // three.js order x, y, z, w; body -> earth as imuq's
    $("roll").textContent = deg(f.euler[0]);
    $("pitch").textContent = deg(f.euler[1]);
    $("yaw").textContent = deg(f.euler[2]);
    $("quat").textContent = f.q.map((v) => v.toFixed(6)).join(", ");
    showHeading(f);
    $("time").textContent = (f.t_us / 1e6).toFixed(3);
    $("seq").textContent = f.seq === null ? "–" : String(f.seq);
    const flags = f.flags === null ? 0 : f.flags;
    for (const ind of indicators) {
      const el = $("indicators").querySelector(`span[data-flag="${ind.key}"]`);
      const on = (flags & ind.bit) !== 0;
      el.classList.toggle("on", on);
      el.dataset.on = on ? "1" : "0";
    }
    $("flags").textContent = f.flags === null ? "–" : hex4(f.flags) + " " + f.flag_names.join(" ");
  }
  showCounters(m.counters || []);
  const link = $("link");
  const up = m.link && m.link.up && !m.final;
  link.classList.toggle("down", !up);
  link.textContent = up ? (view.hello && view.hello.mode === "file" ? "file" : "live")
    : (m.final ? "stopped: " : "link down: ") + ((m.link && m.link.message) || "");
  if (m.playback) {
    if (!dragging) $("slider").value = String(m.playback.pos);
    $("slider-t").textContent = m.playback.t.toFixed(3) + " s";
    $("play").textContent = m.playback.playing ? "Pause" : "Play";
  }
  if (m.final) view.final = m;
}

function animate() {
  requestAnimationFrame(animate);
  const m = pending;
  pending = null;
  if (m) apply(m);
  renderer.render(scene, camera);
  if (m) {
    // what is on the screen now: the state drawn and the body's world matrix the renderer used
    view.rendered = { state: m, frame: m.frame, matrix: Array.from(body.matrixWorld.elements) };
    view.renders += 1;
  }
}
requestAnimationFrame(animate);

// the session's token: the server writes it into the page, which no other origin can read (docs/VIEW.md)
const token = document.querySelector('meta[name="imuq-token"]').content;
const ws = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
const send = (msg) => { if (ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(msg)); };
ws.onopen = () => { view.connected = true; };
ws.onclose = () => {
  view.closed = true;
  const link = $("link");
  link.classList.add("down");
  if (!view.final) link.textContent = "server stopped";
};
ws.onmessage = (ev) => {
  const m = JSON.parse(ev.data);
  if (m.type === "hello") onHello(m);
  else if (m.type === "state") { view.state = m; pending = m; }
  else if (m.type === "error") { view.errors.push(m.error); $("cal-result").textContent = "refused: " + m.error; }
  else if (m.type === "ack") { view.acks.push(m); $("cal-result").textContent = `${m.cmd}: ${m.result}`; }
  else if (m.type === "text") {
    view.texts.push(m.text);
    if (view.texts.length > 200) view.texts.shift();
    $("text").textContent = "device: " + m.text;
  }
};

// ---- controls ------------------------------------------------------------------------------------------------
$("calibrate").addEventListener("click", () => {
  const ms = parseInt($("cal-ms").value || "0", 10);
  $("cal-result").textContent = "calibrate: sending";
  send({ cmd: "calibrate", ms: Number.isFinite(ms) ? ms : 0 });
});
const slider = $("slider");
slider.addEventListener("pointerdown", () => { dragging = true; });
slider.addEventListener("pointerup", () => { dragging = false; });
slider.addEventListener("input", () => send({ cmd: "seek", t: parseFloat(slider.value) }));
$("play").addEventListener("click", () => {
  const playing = view.state && view.state.playback && view.state.playback.playing;
  send({ cmd: playing ? "pause" : "play" });
});
$("speed").addEventListener("change", () => send({ cmd: "speed", speed: parseFloat($("speed").value) }));
