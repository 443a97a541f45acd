// Browser side of `urcam pick`: shows the part (embedded JSON, part frame P, metres), turns clicks
// on its surface into picks (face index + point), and after every change asks the server
// (POST /api/path, same origin) for the surface path, which the same C++ code as `urcam surface`
// computes. The server also snaps and validates the picks; this page keeps what it answers.
import {
  AmbientLight,
  AxesHelper,
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  Line,
  LineBasicMaterial,
  LineSegments,
  Mesh,
  MeshStandardMaterial,
  PerspectiveCamera,
  Raycaster,
  Scene,
  SphereGeometry,
  Vector2,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const data = JSON.parse(document.getElementById('urcam-data').textContent);
document.title = data.title;
document.getElementById('title').textContent = data.title;

const state = { picks: [], path: [], length: 0, busy: 0, requests: 0, error: '', saved: [], moving: -1, quit: false };

const view = document.getElementById('view');
const scene = new Scene();
scene.background = new Color(0xe9edf2);
const camera = new PerspectiveCamera(40, 1, 0.001, 100);
camera.up.set(0, 0, 1);
const renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio || 1);
view.appendChild(renderer.domElement);
scene.add(new AmbientLight(0xffffff, 0.6));
const sun = new DirectionalLight(0xffffff, 1.6);
sun.position.set(2, -3, 4);
scene.add(sun);

const geometry = new BufferGeometry();
geometry.setAttribute('position', new BufferAttribute(new Float32Array(data.mesh.positions), 3));
geometry.setIndex(new BufferAttribute(new Uint32Array(data.mesh.indices), 1));
geometry.computeVertexNormals();
geometry.computeBoundingBox();
geometry.computeBoundingSphere();
const part = new Mesh(geometry, new MeshStandardMaterial({ color: 0xd9a55b, roughness: 0.8, flatShading: true }));
scene.add(part);
const radius = geometry.boundingSphere.radius;
scene.add(new AxesHelper(radius * 0.3));

const centre = geometry.boundingSphere.center.clone();
camera.position.copy(centre).add(new Vector3(0.9, -1.3, 1.4).normalize().multiplyScalar(radius * 3.2));
camera.near = radius / 100;
camera.far = radius * 100;
camera.lookAt(centre);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.copy(centre);
controls.update();
controls.addEventListener('change', () => render());

const pickMaterial = new MeshStandardMaterial({ color: 0x1f5fd1, emissive: 0x0a2050 });
const pickGeometry = new SphereGeometry(radius * 0.015, 16, 12);
let pickObjects = [];
const pathMaterial = new LineBasicMaterial({ color: 0xd0021b });
const normalMaterial = new LineBasicMaterial({ color: 0x1d8a3a });
let pathObjects = [];

function render() { renderer.render(scene, camera); }
function resize() {
  camera.aspect = view.clientWidth / Math.max(view.clientHeight, 1);
  camera.updateProjectionMatrix();
  renderer.setSize(view.clientWidth, view.clientHeight);
  render();
}
window.addEventListener('resize', resize);

function setStatus(text, error = false) {
  const el = document.getElementById('status');
  el.textContent = text;
  el.className = error ? 'error' : '';
  state.error = error ? text : '';
}

function redraw() {
  for (const o of pickObjects) scene.remove(o);
  pickObjects = state.picks.map((p) => {
    const o = new Mesh(pickGeometry, pickMaterial);
    o.position.set(p.p[0], p.p[1], p.p[2]);
    scene.add(o);
    return o;
  });
  for (const o of pathObjects) scene.remove(o);
  pathObjects = [];
  if (state.path.length >= 2) {
    const g = new BufferGeometry();
    g.setAttribute('position', new BufferAttribute(new Float32Array(state.path.flatMap((q) => q.slice(0, 3))), 3));
    pathObjects.push(new Line(g, pathMaterial));
    // Pose markers: the tool's Z axis is minus the surface normal; draw the normal at each point.
    const len = radius * 0.05;
    const seg = [];
    for (const q of state.path) seg.push(q[0], q[1], q[2], q[0] + q[3] * len, q[1] + q[4] * len, q[2] + q[5] * len);
    const gn = new BufferGeometry();
    gn.setAttribute('position', new BufferAttribute(new Float32Array(seg), 3));
    pathObjects.push(new LineSegments(gn, normalMaterial));
    for (const o of pathObjects) scene.add(o);
  }
  const list = document.getElementById('picks');
  list.replaceChildren(...state.picks.map((p, i) => {
    const li = document.createElement('li');
    if (i === state.moving) li.className = 'moving';
    const span = document.createElement('span');
    span.textContent = `${i + 1}: ${p.p.map((v) => (v * 1000).toFixed(2)).join(', ')}`;
    li.appendChild(span);
    const button = (label, title, fn) => {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = label;
      b.title = title;
      b.addEventListener('click', fn);
      li.appendChild(b);
    };
    button('↑', 'earlier', () => { if (i > 0) { [state.picks[i - 1], state.picks[i]] = [state.picks[i], state.picks[i - 1]]; update(); } });
    button('↓', 'later', () => { if (i + 1 < state.picks.length) { [state.picks[i + 1], state.picks[i]] = [state.picks[i], state.picks[i + 1]]; update(); } });
    button('move', 'click the part to move this pick', () => { state.moving = state.moving === i ? -1 : i; redraw(); });
    button('✕', 'delete', () => { state.picks.splice(i, 1); state.moving = -1; update(); });
    return li;
  }));
  document.getElementById('path-info').textContent = state.path.length >= 2
    ? `path: ${state.path.length} points, ${(state.length * 1000).toFixed(1)} mm` : '';
  render();
}

async function post(url, body) {
  const r = await fetch(url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
  const j = await r.json().catch(() => ({ error: `HTTP ${r.status}` }));
  if (!r.ok) throw new Error(j.error || `HTTP ${r.status}`);
  return j;
}

function requestBody() {
  return { picks: state.picks.map((p) => ({ face: p.face, p: p.p })), snap: document.getElementById('snap').checked ? 'node' : 'surface' };
}

async function update() {
  state.busy += 1;
  state.requests += 1;
  try {
    const j = await post('/api/path', requestBody());
    state.picks = j.picks;
    state.path = j.path;
    state.length = j.length;
    setStatus(j.message || (state.picks.length < 2 ? 'add at least two picks' : 'path ok'), Boolean(j.message));
  } catch (e) {
    setStatus(String(e.message), true);
  } finally {
    state.busy -= 1;
    redraw();
  }
}

// Click (not drag) on the part: add a pick, or move the selected one.
const raycaster = new Raycaster();
let down = null;
renderer.domElement.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
renderer.domElement.addEventListener('pointerup', (e) => {
  if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4 || e.button !== 0) return;
  const r = renderer.domElement.getBoundingClientRect();
  const ndc = new Vector2((e.clientX - r.left) / r.width * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObject(part, false)[0];
  if (!hit) return;
  const pick = { face: hit.faceIndex, p: [hit.point.x, hit.point.y, hit.point.z] };
  if (state.moving >= 0) { state.picks[state.moving] = pick; state.moving = -1; } else state.picks.push(pick);
  update();
});
document.getElementById('snap').addEventListener('change', () => update());

document.getElementById('save').addEventListener('click', async () => {
  try {
    const j = await post('/api/save', requestBody());
    state.saved = j.files;
    setStatus(`saved ${j.files.join(', ')}`);
  } catch (e) { setStatus(String(e.message), true); }
});
document.getElementById('quit').addEventListener('click', async () => {
  try { await post('/api/quit', {}); } catch (e) { /* the server may close before answering */ }
  state.quit = true;
  setStatus('server stopped: close this tab');
});

resize();
redraw();

// Hook for tests: screen position (CSS px, page coordinates) of a point in P, and the state.
window.urcamPicker = {
  state: () => JSON.parse(JSON.stringify(state)),
  screenOf: (p) => {
    const v = new Vector3(p[0], p[1], p[2]).project(camera);
    const r = renderer.domElement.getBoundingClientRect();
    return { x: r.left + (v.x + 1) / 2 * r.width, y: r.top + (1 - v.y) / 2 * r.height };
  },
};
