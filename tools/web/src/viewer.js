// Browser side of urcam's HTML report (`urcam view`). Everything the page shows was computed in
// C++ (core/src/html_report.cpp) and embedded as JSON in <script id="urcam-data">: the link poses
// of every sample (forward kinematics), TCP poses, speeds, issues. This script only draws and
// animates; it has no kinematics of its own. Frames: Base (Z up), metres; the screen shows mm/deg.
import {
  AmbientLight,
  AxesHelper,
  BoxGeometry,
  BufferAttribute,
  BufferGeometry,
  Color,
  CylinderGeometry,
  DirectionalLight,
  GridHelper,
  Group,
  Line,
  LineBasicMaterial,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const DEG = 180 / Math.PI;
const JOINT_COLOURS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b'];
const POSE_SIZE = 7;  // px py pz qx qy qz qw

const data = JSON.parse(document.getElementById('urcam-data').textContent);
const n = data.samples.t.length;
const t = data.samples.t;
const linkCount = data.links.length;  // chain links moved by joints 1..6 (+ base link, static)
const posesPerSample = data.samples.poses_per_sample;

// ---- state exposed for tests (window.urcamViewer) ----
const state = { time: 0, index: 0, playing: false, frames: 0, webgl: false };

function sampleAt(time) {
  // Largest k with t[k] <= time (binary search), and the fraction towards k + 1.
  if (time <= t[0]) return [0, 0];
  if (time >= t[n - 1]) return [n - 1, 0];
  let lo = 0;
  let hi = n - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= time) lo = mid; else hi = mid;
  }
  const dt = t[hi] - t[lo];
  return [lo, dt > 0 ? (time - t[lo]) / dt : 0];
}

function poseOf(k, slot) {
  const p = data.samples.poses;
  const o = (k * posesPerSample + slot) * POSE_SIZE;
  return [p[o], p[o + 1], p[o + 2], p[o + 3], p[o + 4], p[o + 5], p[o + 6]];
}

const _qa = new Quaternion();
const _qb = new Quaternion();
function interpolatedPose(k, f, slot, outPos, outQuat) {
  const a = poseOf(k, slot);
  outPos.set(a[0], a[1], a[2]);
  outQuat.set(a[3], a[4], a[5], a[6]);
  if (f > 0 && k + 1 < n) {
    const b = poseOf(k + 1, slot);
    outPos.lerp(new Vector3(b[0], b[1], b[2]), f);
    _qa.copy(outQuat);
    _qb.set(b[3], b[4], b[5], b[6]);
    outQuat.slerpQuaternions(_qa, _qb, f);
  }
}

// ---- header ----
document.title = data.title;
document.getElementById('title').textContent = data.title;
document.getElementById('summary').textContent =
  `${data.robot} · ${n} waypoints · ${data.timed ? `${t[n - 1].toFixed(3)} s` : 'untimed'} · ${data.source}`;
document.getElementById('time-note').textContent = data.time_note || '';

// ---- 3D scene ----
const view = document.getElementById('view');
const scene = new Scene();
scene.background = new Color(0xe9edf2);
const camera = new PerspectiveCamera(40, 1, 0.005, 100);
camera.up.set(0, 0, 1);
let renderer = null;
try {
  renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  state.webgl = true;
} catch (e) {
  document.getElementById('overlay').textContent =
    'WebGL is not available in this browser: the 3D view is off (plots and lists still work).';
}

scene.add(new AmbientLight(0xffffff, 0.6));
const sun = new DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 4);
scene.add(sun);
const fill = new DirectionalLight(0xffffff, 0.5);
fill.position.set(-3, 2, 1);
scene.add(fill);
const grid = new GridHelper(2, 20, 0x9aa5b1, 0xc9d0d8);
grid.rotation.x = Math.PI / 2;  // GridHelper lies in XZ; the Base floor is XY
scene.add(grid);
const baseAxes = new AxesHelper(0.15);
scene.add(baseAxes);

function meshGeometry(m) {
  const g = new BufferGeometry();
  g.setAttribute('position', new BufferAttribute(new Float32Array(m.positions), 3));
  g.setIndex(new BufferAttribute(new Uint32Array(m.indices), 1));
  g.computeVertexNormals();
  return g;
}

function shapeObject(s, material) {
  let g;
  if (s.kind === 'mesh') g = meshGeometry(data.meshes[s.mesh]);
  else if (s.kind === 'box') g = new BoxGeometry(s.size[0], s.size[1], s.size[2]);
  else if (s.kind === 'sphere') g = new SphereGeometry(s.radius, 24, 16);
  else if (s.kind === 'cylinder') {
    g = new CylinderGeometry(s.radius, s.radius, s.length, 32);
    g.rotateX(Math.PI / 2);  // three's cylinders run along y; URDF cylinders along z
  } else return null;
  const o = new Mesh(g, material);
  const p = s.pose;
  o.position.set(p[0], p[1], p[2]);
  o.quaternion.set(p[3], p[4], p[5], p[6]);
  if (s.scale) o.scale.set(s.scale[0], s.scale[1], s.scale[2]);
  return o;
}

const linkMaterial = new MeshStandardMaterial({ color: 0xb8c2cc, metalness: 0.2, roughness: 0.6, flatShading: true });
const jointMaterial = new MeshStandardMaterial({ color: 0x5d7ea8, metalness: 0.2, roughness: 0.6, flatShading: true });
const linkGroups = [];
data.links.forEach((link, i) => {
  const grp = new Group();
  grp.name = link.name;
  grp.matrixAutoUpdate = true;
  for (const s of link.shapes) {
    const o = shapeObject(s, i % 2 === 0 ? linkMaterial : jointMaterial);
    if (o) grp.add(o);
  }
  scene.add(grp);
  linkGroups.push(grp);
});
if (data.base_link) {
  const grp = new Group();
  for (const s of data.base_link.shapes) {
    const o = shapeObject(s, jointMaterial);
    if (o) grp.add(o);
  }
  scene.add(grp);
}

// Tool: a rod from the flange to the TCP and the TCP frame.
const toolGroup = new Group();
{
  const p = data.tool.X_FT;
  const len = Math.hypot(p[0], p[1], p[2]);
  if (len > 1e-3) {
    const g = new CylinderGeometry(0.008, 0.008, len, 16);
    g.translate(0, len / 2, 0);
    const rod = new Mesh(g, new MeshStandardMaterial({ color: 0x444b55 }));
    rod.quaternion.setFromUnitVectors(new Vector3(0, 1, 0), new Vector3(p[0], p[1], p[2]).normalize());
    toolGroup.add(rod);
  }
}
scene.add(toolGroup);
const tcpAxes = new AxesHelper(0.06);
scene.add(tcpAxes);

if (data.part) {
  const g = meshGeometry(data.meshes[data.part.mesh]);
  const o = new Mesh(g, new MeshStandardMaterial({ color: 0xd9a55b, metalness: 0.05, roughness: 0.8, flatShading: true }));
  const p = data.part.pose;
  o.position.set(p[0], p[1], p[2]);
  o.quaternion.set(p[3], p[4], p[5], p[6]);
  scene.add(o);
}

// ---- path, coloured by the selected field ----
const tcpSlot = posesPerSample - 1;
const pathPositions = new Float32Array(n * 3);
for (let k = 0; k < n; ++k) {
  const p = poseOf(k, tcpSlot);
  pathPositions.set([p[0], p[1], p[2]], 3 * k);
}
const pathGeometry = new BufferGeometry();
pathGeometry.setAttribute('position', new BufferAttribute(pathPositions, 3));
const pathColours = new Float32Array(n * 3);
pathGeometry.setAttribute('color', new BufferAttribute(pathColours, 3));
scene.add(new Line(pathGeometry, new LineBasicMaterial({ vertexColors: true })));

const issueMaterial = new MeshStandardMaterial({ color: 0xd0021b, emissive: 0x600000 });
const issueGeometry = new SphereGeometry(0.01, 16, 12);  // 10 mm: visible next to the 1 px path
for (const issue of data.issues) {
  const p = poseOf(issue.index, tcpSlot);
  const o = new Mesh(issueGeometry, issueMaterial);
  o.position.set(p[0], p[1], p[2]);
  scene.add(o);
}

// Colour fields: [name, values, unit, scale to display].
const fields = [];
for (const f of data.colour_fields) fields.push(f);
const modeSelect = document.getElementById('colour-mode');
for (const f of fields) {
  const opt = document.createElement('option');
  opt.value = f.name;
  opt.textContent = f.label;
  modeSelect.appendChild(opt);
}

function rampColour(u, out) {
  // Blue (low) -> cyan -> green -> yellow -> red (high).
  const stops = [[0.1, 0.3, 0.9], [0.0, 0.75, 0.85], [0.2, 0.75, 0.2], [0.95, 0.8, 0.1], [0.85, 0.1, 0.1]];
  const x = Math.min(Math.max(u, 0), 1) * (stops.length - 1);
  const i = Math.min(Math.floor(x), stops.length - 2);
  const f = x - i;
  for (let c = 0; c < 3; ++c) out[c] = stops[i][c] * (1 - f) + stops[i + 1][c] * f;
  return out;
}

function applyColourMode(name) {
  const f = fields.find((x) => x.name === name) || fields[0];
  let lo = Infinity;
  let hi = -Infinity;
  for (const v of f.values) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!Number.isFinite(lo)) { lo = 0; hi = 1; }  // every value missing: all grey
  if (!(hi > lo)) { hi = lo + 1; }
  const c = [0, 0, 0];
  for (let k = 0; k < n; ++k) {
    const v = f.values[k];
    if (v === null) pathColours.set([0.5, 0.5, 0.5], 3 * k);
    else pathColours.set(rampColour((v - lo) / (hi - lo), c), 3 * k);
  }
  pathGeometry.attributes.color.needsUpdate = true;
  const bar = document.getElementById('colour-bar');
  const ctx = bar.getContext('2d');
  for (let x = 0; x < bar.width; ++x) {
    rampColour(x / (bar.width - 1), c);
    ctx.fillStyle = `rgb(${255 * c[0]},${255 * c[1]},${255 * c[2]})`;
    ctx.fillRect(x, 0, 1, bar.height);
  }
  document.getElementById('colour-min').textContent = (lo * f.scale).toFixed(f.digits);
  document.getElementById('colour-max').textContent = `${(hi * f.scale).toFixed(f.digits)} ${f.unit}`;
  state.colourMode = f.name;
  requestRender();
}
modeSelect.addEventListener('change', () => applyColourMode(modeSelect.value));

// ---- camera framing ----
const controlsTarget = new Vector3();
{
  const min = new Vector3(Infinity, Infinity, Infinity);
  const max = new Vector3(-Infinity, -Infinity, -Infinity);
  for (let k = 0; k < n; k += Math.max(1, Math.floor(n / 200))) {
    for (let s = 0; s < posesPerSample; ++s) {
      const p = poseOf(k, s);
      min.min(new Vector3(p[0], p[1], p[2]));
      max.max(new Vector3(p[0], p[1], p[2]));
    }
  }
  min.min(new Vector3(0, 0, 0));
  max.max(new Vector3(0, 0, 0));
  if (data.part) {
    // The part's corners in Base, so that it is in the picture too.
    const m = data.meshes[data.part.mesh].positions;
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i < m.length; i += 3) {
      for (let c = 0; c < 3; ++c) { lo[c] = Math.min(lo[c], m[i + c]); hi[c] = Math.max(hi[c], m[i + c]); }
    }
    const p = data.part.pose;
    const X = new Matrix4().compose(new Vector3(p[0], p[1], p[2]), new Quaternion(p[3], p[4], p[5], p[6]), new Vector3(1, 1, 1));
    for (let c = 0; c < 8; ++c) {
      const v = new Vector3(c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]).applyMatrix4(X);
      min.min(v);
      max.max(v);
    }
  }
  const centre = min.clone().add(max).multiplyScalar(0.5);
  const size = Math.max(max.clone().sub(min).length(), 0.5);
  camera.position.copy(centre).add(new Vector3(1.2, -1.6, 1.0).normalize().multiplyScalar(size * 1.4));
  camera.lookAt(centre);
  controlsTarget.copy(centre);
}

let controls = null;
if (renderer) {
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  view.appendChild(renderer.domElement);
  controls = new OrbitControls(camera, renderer.domElement);
  controls.target.copy(controlsTarget);
  controls.update();
  controls.addEventListener('change', () => requestRender());
}

function resize() {
  const w = view.clientWidth;
  const h = view.clientHeight;
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  if (renderer) renderer.setSize(w, h);
  requestRender();
}
window.addEventListener('resize', resize);

let renderPending = false;
function requestRender() {
  if (renderPending || !renderer) return;
  renderPending = true;
  requestAnimationFrame(() => {
    renderPending = false;
    renderer.render(scene, camera);
    state.frames += 1;
  });
}

// ---- robot pose at a time ----
const _p = new Vector3();
const _q = new Quaternion();
function setRobotTime(time) {
  const [k, f] = sampleAt(time);
  for (let i = 0; i < linkCount; ++i) {
    interpolatedPose(k, f, i, _p, _q);
    linkGroups[i].position.copy(_p);
    linkGroups[i].quaternion.copy(_q);
  }
  interpolatedPose(k, f, linkCount, _p, _q);  // flange
  toolGroup.position.copy(_p);
  toolGroup.quaternion.copy(_q);
  interpolatedPose(k, f, tcpSlot, _p, _q);
  tcpAxes.position.copy(_p);
  tcpAxes.quaternion.copy(_q);
  state.time = time;
  state.index = f > 0.5 && k + 1 < n ? k + 1 : k;
  updateInfo();
  updateCursor();
  requestRender();
}

// ---- info panel ----
const info = document.getElementById('info');
function fmt(v, d) { return v === null || v === undefined ? '–' : Number(v).toFixed(d); }
function rotationVector(qx, qy, qz, qw) {
  const s = Math.hypot(qx, qy, qz);
  if (s < 1e-12) return [0, 0, 0];
  const angle = 2 * Math.atan2(s, qw);
  return [qx / s * angle, qy / s * angle, qz / s * angle];
}
function updateInfo() {
  const k = state.index;
  const p = poseOf(k, tcpSlot);
  const rv = rotationVector(p[3], p[4], p[5], p[6]);
  const q = data.samples.q[k];
  const rows = [
    ['waypoint', `${k} of ${n - 1}`],
    ['t (s)', data.timed ? fmt(t[k], 4) : `${fmt(t[k], 3)} (untimed)`],
    ['TCP x y z (mm)', `${fmt(p[0] * 1000, 2)} ${fmt(p[1] * 1000, 2)} ${fmt(p[2] * 1000, 2)}`],
    ['TCP rx ry rz (rad)', `${fmt(rv[0], 4)} ${fmt(rv[1], 4)} ${fmt(rv[2], 4)}`],
    ['joints (deg)', q.map((v) => fmt(v * DEG, 2)).join(' ')],
    ['TCP speed (mm/s)', data.timed ? fmt(data.samples.tcp_speed[k] * 1000, 2) : '– (no t column)'],
  ];
  if (data.samples.clearance) rows.push(['clearance (mm)', fmt(data.samples.clearance[k] === null ? null : data.samples.clearance[k] * 1000, 2)]);
  if (data.samples.process) rows.push(['process', data.samples.process[k] === null ? '–' : (data.samples.process[k] ? 'on' : 'off')]);
  rows.push(['singularity margin', `${fmt(data.samples.sigma_min[k], 4)} (smallest singular value of the flange Jacobian)`]);
  const issue = issueByIndex.get(k);
  if (issue) rows.push(['problem', issue.reason]);
  info.replaceChildren(...rows.map(([a, b]) => {
    const tr = document.createElement('tr');
    const td1 = document.createElement('td');
    td1.textContent = a;
    const td2 = document.createElement('td');
    td2.textContent = b;
    if (a === 'problem') td2.style.color = 'var(--bad)';
    tr.append(td1, td2);
    return tr;
  }));
}

// ---- issues list ----
const issueByIndex = new Map(data.issues.map((x) => [x.index, x]));
const issueList = document.getElementById('issues');
document.getElementById('issues-title').textContent =
  `Infeasible / colliding waypoints (${data.issues.length})`;
if (data.issues.length === 0) {
  const li = document.createElement('li');
  li.textContent = 'none';
  li.style.color = 'var(--muted)';
  li.style.cursor = 'default';
  issueList.appendChild(li);
}
for (const issue of data.issues) {
  const li = document.createElement('li');
  li.textContent = `#${issue.index}: ${issue.reason}`;
  li.dataset.index = String(issue.index);
  li.addEventListener('click', () => { pause(); jumpTo(t[issue.index]); });
  issueList.appendChild(li);
}

// ---- plots (plain SVG) ----
const SVG_NS = 'http://www.w3.org/2000/svg';
const plots = [];
function makePlot(id, series, limits, legendId) {
  const svg = document.getElementById(id);
  const W = 400;
  const H = 190;
  const M = { l: 44, r: 6, t: 6, b: 20 };
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  svg.setAttribute('preserveAspectRatio', 'none');
  let lo = Infinity;
  let hi = -Infinity;
  for (const s of series) for (const v of s.values) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  for (const l of limits) { lo = Math.min(lo, l.value); hi = Math.max(hi, l.value); }
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) { lo = -1; hi = 1; }  // nothing to plot
  if (!(hi > lo)) { lo -= 1; hi += 1; }
  const pad = 0.05 * (hi - lo);
  lo -= pad; hi += pad;
  const t0 = t[0];
  const t1 = t[n - 1] > t0 ? t[n - 1] : t0 + 1;
  const X = (time) => M.l + (time - t0) / (t1 - t0) * (W - M.l - M.r);
  const Y = (v) => H - M.b - (v - lo) / (hi - lo) * (H - M.t - M.b);
  const el = (name, attrs) => {
    const e = document.createElementNS(SVG_NS, name);
    for (const [a, v] of Object.entries(attrs)) e.setAttribute(a, v);
    svg.appendChild(e);
    return e;
  };
  el('rect', { x: M.l, y: M.t, width: W - M.l - M.r, height: H - M.t - M.b, fill: '#fbfcfd', stroke: '#d0d4da' });
  for (let i = 0; i <= 4; ++i) {
    const v = lo + (hi - lo) * i / 4;
    el('line', { x1: M.l, x2: W - M.r, y1: Y(v), y2: Y(v), stroke: '#eceff2' });
    const txt = el('text', { x: M.l - 3, y: Y(v) + 3, 'text-anchor': 'end', 'font-size': 9, fill: '#5b6673' });
    txt.textContent = v.toFixed(Math.abs(hi - lo) < 10 ? 2 : 0);
  }
  for (let i = 0; i <= 4; ++i) {
    const time = t0 + (t1 - t0) * i / 4;
    const txt = el('text', { x: X(time), y: H - 6, 'text-anchor': 'middle', 'font-size': 9, fill: '#5b6673' });
    txt.textContent = `${time.toFixed(2)}${i === 4 ? (data.timed ? ' s' : ' (untimed)') : ''}`;
  }
  for (const l of limits) {
    el('line', { x1: M.l, x2: W - M.r, y1: Y(l.value), y2: Y(l.value), stroke: l.colour, 'stroke-dasharray': '4 3', 'stroke-width': 0.8, class: 'limit' });
  }
  // Decimate to at most ~2 points per pixel column so big trajectories stay light.
  const stride = Math.max(1, Math.floor(n / 800));
  for (const s of series) {
    let d = '';
    let pen = false;
    const ks = [];
    for (let k = 0; k < n; k += stride) ks.push(k);
    if (ks[ks.length - 1] !== n - 1) ks.push(n - 1);
    for (const k of ks) {
      const v = s.values[k];
      if (v === null) { pen = false; continue; }
      d += `${pen ? 'L' : 'M'}${X(t[k]).toFixed(1)},${Y(v).toFixed(1)}`;
      pen = true;
    }
    el('path', { d, fill: 'none', stroke: s.colour, 'stroke-width': 1.2, class: 'series', 'data-name': s.name, 'vector-effect': 'non-scaling-stroke' });
  }
  for (const issue of data.issues) {
    el('line', { x1: X(t[issue.index]), x2: X(t[issue.index]), y1: M.t, y2: H - M.b, stroke: '#d0021b', 'stroke-opacity': 0.35 });
  }
  const cursor = el('line', { x1: M.l, x2: M.l, y1: M.t, y2: H - M.b, stroke: '#111', 'stroke-width': 1, class: 'cursor' });
  svg.addEventListener('click', (ev) => {
    const r = svg.getBoundingClientRect();
    const x = (ev.clientX - r.left) / r.width * W;
    const time = t0 + (x - M.l) / (W - M.l - M.r) * (t1 - t0);
    pause();
    jumpTo(Math.min(Math.max(time, t0), t[n - 1]));
  });
  if (legendId) {
    const legend = document.getElementById(legendId);
    for (const s of series) {
      const span = document.createElement('span');
      span.style.color = s.colour;
      span.textContent = s.name;
      legend.appendChild(span);
    }
  }
  plots.push({ cursor, X });
}

const qSeries = [];
const dqSeries = [];
const dqLimits = [];
for (let j = 0; j < 6; ++j) {
  qSeries.push({ name: data.joint_names[j], colour: JOINT_COLOURS[j], values: data.samples.q.map((q) => q[j] * DEG) });
  if (data.timed) {
    dqSeries.push({ name: data.joint_names[j], colour: JOINT_COLOURS[j], values: data.samples.dq.map((dq) => dq[j] * DEG) });
    const lim = data.joint_speed_limits[j] * DEG;
    // Limits equal for several joints would draw on top of each other: one pair per distinct value.
    if (!dqLimits.some((l) => Math.abs(l.value - lim) < 1e-9)) {
      dqLimits.push({ value: lim, colour: '#888' }, { value: -lim, colour: '#888' });
    }
  }
}
makePlot('plot-q', qSeries, [], 'legend-q');
makePlot('plot-dq', dqSeries, dqLimits, 'legend-dq');
makePlot('plot-v', data.timed ? [{ name: 'TCP speed', colour: '#263241', values: data.samples.tcp_speed.map((v) => v * 1000) }] : [], [], null);
if (!data.timed) {
  for (const id of ['plot-dq', 'plot-v']) {
    const svg = document.getElementById(id);
    const txt = document.createElementNS(SVG_NS, 'text');
    txt.setAttribute('x', 200); txt.setAttribute('y', 95); txt.setAttribute('text-anchor', 'middle');
    txt.setAttribute('font-size', 11); txt.setAttribute('fill', '#5b6673');
    txt.textContent = 'no t column: retime the trajectory (urcam retime) to see speeds';
    svg.appendChild(txt);
  }
}

function updateCursor() {
  for (const p of plots) {
    const x = p.X(state.time);
    p.cursor.setAttribute('x1', x);
    p.cursor.setAttribute('x2', x);
  }
}

// ---- slider and playback ----
const slider = document.getElementById('slider');
const timeLabel = document.getElementById('time-label');
const playButton = document.getElementById('play');
const duration = t[n - 1] - t[0];
slider.max = String(Math.max(1000, Math.min(n * 4, 20000)));
function sliderToTime(v) { return t[0] + duration * (v / Number(slider.max)); }
function timeToSlider(time) { return duration > 0 ? Math.round((time - t[0]) / duration * Number(slider.max)) : 0; }
function jumpTo(time) {
  slider.value = String(timeToSlider(time));
  setRobotTime(time);
  timeLabel.textContent = `t = ${state.time.toFixed(3)} s · #${state.index}`;
}
slider.addEventListener('input', () => {
  pause();
  const time = sliderToTime(Number(slider.value));
  setRobotTime(time);
  timeLabel.textContent = `t = ${state.time.toFixed(3)} s · #${state.index}`;
});
let lastFrame = null;
function tick(now) {
  if (!state.playing) return;
  const rate = Number(document.getElementById('rate').value);
  if (lastFrame !== null) {
    let time = state.time + (now - lastFrame) / 1000 * rate;
    if (time >= t[n - 1]) { time = t[n - 1]; pause(); }
    jumpTo(time);
  }
  lastFrame = now;
  if (state.playing) requestAnimationFrame(tick);
}
function play() {
  if (state.time >= t[n - 1]) jumpTo(t[0]);
  state.playing = true;
  playButton.textContent = 'Pause';
  lastFrame = null;
  requestAnimationFrame(tick);
}
function pause() {
  state.playing = false;
  playButton.textContent = 'Play';
}
playButton.addEventListener('click', () => (state.playing ? pause() : play()));

// ---- start ----
applyColourMode(fields[0].name);
resize();
jumpTo(t[0]);

// A small hook for tests and scripting: read the state, jump, read the drawn link poses.
window.urcamViewer = {
  state: () => ({ ...state, sampleCount: n, duration, issues: data.issues.length }),
  jumpTo,
  jumpToIndex: (k) => jumpTo(t[k]),
  linkPose: (i) => {
    const g = i < linkCount ? linkGroups[i] : tcpAxes;
    return [g.position.x, g.position.y, g.position.z, g.quaternion.x, g.quaternion.y, g.quaternion.z, g.quaternion.w];
  },
  tcpPose: () => [tcpAxes.position.x, tcpAxes.position.y, tcpAxes.position.z,
    tcpAxes.quaternion.x, tcpAxes.quaternion.y, tcpAxes.quaternion.z, tcpAxes.quaternion.w],
  expectedPose: (k, slot) => poseOf(k, slot),
  setColourMode: (name) => { modeSelect.value = name; applyColourMode(name); },
  renderNow: () => { if (renderer) { renderer.render(scene, camera); state.frames += 1; } },
};
