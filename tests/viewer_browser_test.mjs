// Browser test of `urcam view` (run by ctest, see tests/viewer.cmake): writes a timed UR5 trajectory
// and a part, generates report.html with the urcam executable, opens it from file:// in Debian's
// headless chromium driven by playwright-core (no browser download) with every network request
// blocked, and checks: no request was attempted, no console error, the canvas is drawn, the slider
// moves the robot and puts it at the last waypoint (TCP checked against `urcam fk`), the plots
// have one line per joint, the marked waypoints are listed and clicking one jumps there. Saves a
// screenshot. Exit 77 (ctest: skipped) when chromium or tools/web/node_modules is missing.
//
// usage: node viewer_browser_test.mjs --urcam PATH --web TOOLS_WEB_DIR --out DIR
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const SKIP = 77;
const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
for (const k of ['urcam', 'web', 'out']) {
  if (!args[k]) { console.error(`viewer_browser_test: missing --${k}`); process.exit(2); }
}

const chromiumPath = process.env.URCAM_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) {
  console.log(`SKIPPED: no chromium at ${chromiumPath} (apt-get install chromium, or set URCAM_CHROMIUM)`);
  process.exit(SKIP);
}
let chromium;
try {
  const require = createRequire(path.join(path.resolve(args.web), 'package.json'));
  ({ chromium } = require('playwright-core'));
} catch (e) {
  console.log(`SKIPPED: playwright-core not found in ${args.web}/node_modules (run scripts/install-deps.sh)`);
  process.exit(SKIP);
}

let passed = 0;
let failed = 0;
function check(name, ok, detail = '') {
  if (ok) { passed += 1; console.log(`ok   ${name}`); } else { failed += 1; console.log(`FAIL ${name} ${detail}`); }
}

// ---- inputs ----
mkdirSync(args.out, { recursive: true });
const csv = path.join(args.out, 'trajectory.csv');
const N = 241;
const dt = 0.0125;
const q0 = [0.3, -1.9, 1.7, -1.4, -1.5708, 0.2];
const rows = ['move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6,t,process,collision'];
const jointsAt = (k) => q0.map((v, j) => v + 0.5 * Math.sin(2 * Math.PI * k / (N - 1) + j) * (j === 0 ? 1.6 : 0.6));
for (let k = 0; k < N; ++k) {
  const q = jointsAt(k);
  rows.push(`1,,,,,,,${q.join(',')},${k * dt},${k >= 40 && k < 200 ? 1 : 0},${k >= 150 && k <= 152 ? 1 : 0}`);
}
writeFileSync(csv, `${rows.join('\n')}\n`);
// A 200 x 150 x 60 mm box part (ASCII STL, mm), placed in front of the robot.
const box = (sx, sy, sz) => {
  const v = [[0, 0, 0], [sx, 0, 0], [sx, sy, 0], [0, sy, 0], [0, 0, sz], [sx, 0, sz], [sx, sy, sz], [0, sy, sz]];
  const f = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]];
  let s = 'solid box\n';
  for (const t of f) s += `facet normal 0 0 0\nouter loop\n${t.map((i) => `vertex ${v[i].join(' ')}`).join('\n')}\nendloop\nendfacet\n`;
  return `${s}endsolid box\n`;
};
const stl = path.join(args.out, 'box.stl');
writeFileSync(stl, box(200, 150, 60));
const html = path.join(args.out, 'report.html');
const tcp = '0,0,0.12,0,0,0';
let viewOut;
try {
  viewOut = execFileSync(args.urcam, ['view', args.out, '--robot', 'ur5', '--tcp', tcp, '--part', stl,
    '--part-pose', '0.25,-0.55,0,0,0,0', '--units', 'mm', '-o', html], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
} catch (e) {
  if (/built without the viewer's page/.test(String(e.stderr))) {
    console.log(`SKIPPED: ${String(e.stderr).trim()}`);
    process.exit(SKIP);
  }
  console.error(`urcam view failed (${e.status}): ${e.stderr}`);
  process.exit(1);
}
console.log(viewOut.trim());
check('urcam view reports the waypoints and the 3 marked ones', /241 waypoints, 3\.000 s, 3 marked waypoints/.test(viewOut), viewOut);

// Independent truth for the last waypoint: `urcam fk` of its joints with the same TCP.
const qLast = jointsAt(N - 1);
const fkOut = execFileSync(args.urcam, ['fk', '--robot', 'ur5', '--tcp', tcp, '--joints', qLast.join(',')], { encoding: 'utf8' });
const fkPose = (fkOut.match(/p\[([^\]]+)\]/) || [null, ''])[1].split(',').map(Number);
check('urcam fk gives a pose', fkPose.length === 6 && fkPose.every(Number.isFinite), fkOut);

// ---- browser ----
const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
let exitCode = 1;
try {
  const context = await browser.newContext({ viewport: { width: 1400, height: 1000 }, offline: true });
  const page = await context.newPage();
  const network = [];
  const consoleErrors = [];
  page.on('request', (r) => { if (!r.url().startsWith('file:')) network.push(r.url()); });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await context.route('**/*', (route) => {
    if (route.request().url().startsWith('file:')) return route.continue();
    network.push(route.request().url());
    return route.abort();
  });
  await page.goto(pathToFileURL(html).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.urcamViewer && window.urcamViewer.state().frames > 0, null, { timeout: 20000 });

  const s0 = await page.evaluate(() => window.urcamViewer.state());
  check('page reads all samples', s0.sampleCount === N, JSON.stringify(s0));
  check('WebGL is on', s0.webgl === true);

  // The canvas has drawn something other than the background.
  const drawn = await page.evaluate(() => {
    window.urcamViewer.renderNow();
    const gl = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = gl.width; c.height = gl.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(gl, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    let other = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - 0xe9) + Math.abs(px[i + 1] - 0xed) + Math.abs(px[i + 2] - 0xf2) > 24) other += 1;
    }
    return other / (px.length / 4);
  });
  check('canvas has non-background pixels (> 3 %)', drawn > 0.03, `fraction ${drawn}`);

  // Slider: the middle moves the robot; the end puts it at the last waypoint.
  const before = await page.evaluate(() => [0, 1, 2, 3, 4, 5].map((i) => window.urcamViewer.linkPose(i)));
  const max = await page.locator('#slider').getAttribute('max');
  await page.locator('#slider').fill(String(Math.round(Number(max) / 2)));
  const mid = await page.evaluate(() => ({ s: window.urcamViewer.state(), p: [0, 1, 2, 3, 4, 5].map((i) => window.urcamViewer.linkPose(i)) }));
  const moved = Math.max(...mid.p.map((p, i) => Math.hypot(p[0] - before[i][0], p[1] - before[i][1], p[2] - before[i][2])));
  check('slider to the middle moves the links (> 5 cm)', moved > 0.05, `moved ${moved}`);
  check('slider to the middle is near waypoint 120', Math.abs(mid.s.index - 120) <= 1, `index ${mid.s.index}`);

  await page.locator('#slider').fill(max);
  const end = await page.evaluate((n) => ({
    s: window.urcamViewer.state(),
    links: [0, 1, 2, 3, 4, 5].map((i) => [window.urcamViewer.linkPose(i), window.urcamViewer.expectedPose(n - 1, i)]),
    tcp: window.urcamViewer.tcpPose(),
  }), N);
  check('slider at the end shows the last waypoint', end.s.index === N - 1, `index ${end.s.index}`);
  const linkErr = Math.max(...end.links.map(([a, b]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2])));
  check('links are at the last sample\'s poses', linkErr < 1e-6, `err ${linkErr}`);
  const tcpErr = Math.hypot(end.tcp[0] - fkPose[0], end.tcp[1] - fkPose[1], end.tcp[2] - fkPose[2]);
  check('TCP at the end equals urcam fk of the last joints (< 1e-6 m)', tcpErr < 1e-6, `err ${tcpErr} tcp ${end.tcp} fk ${fkPose}`);
  // Rotation: the page's quaternion against fk's rotation vector.
  const [qx, qy, qz, qw] = end.tcp.slice(3);
  const angle = Math.hypot(...fkPose.slice(3));
  const axis = angle > 0 ? fkPose.slice(3).map((v) => v / angle) : [1, 0, 0];
  const fq = [...axis.map((v) => v * Math.sin(angle / 2)), Math.cos(angle / 2)];
  const dot = Math.abs(qx * fq[0] + qy * fq[1] + qz * fq[2] + qw * fq[3]);
  check('TCP rotation at the end equals urcam fk', 1 - dot < 1e-9, `dot ${dot}`);

  // Plots: one line per joint; speed limits drawn; a cursor.
  const plotCounts = await page.evaluate(() => ({
    q: document.querySelectorAll('#plot-q path.series').length,
    dq: document.querySelectorAll('#plot-dq path.series').length,
    limits: document.querySelectorAll('#plot-dq line.limit').length,
    v: document.querySelectorAll('#plot-v path.series').length,
    cursorX: Number(document.querySelector('#plot-q line.cursor').getAttribute('x1')),
  }));
  check('joint-angle plot has one line per joint', plotCounts.q === 6, JSON.stringify(plotCounts));
  check('joint-speed plot has one line per joint and limit lines', plotCounts.dq === 6 && plotCounts.limits >= 2, JSON.stringify(plotCounts));
  check('TCP speed plot has its line', plotCounts.v === 1, JSON.stringify(plotCounts));
  check('plot cursor follows the slider to the right end', plotCounts.cursorX > 390, JSON.stringify(plotCounts));

  // Marked waypoints: listed, clicking one jumps there.
  const items = await page.locator('#issues li').allTextContents();
  check('the 3 colliding waypoints are listed', items.length === 3 && items[0].startsWith('#150'), JSON.stringify(items));
  await page.locator('#issues li').nth(1).click();
  const jumped = await page.evaluate(() => window.urcamViewer.state());
  check('clicking a listed waypoint jumps there', jumped.index === 151, `index ${jumped.index}`);
  const info = await page.locator('#info').textContent();
  check('info panel names the problem', /problem\s*collision/.test(info), info);

  // Play advances time.
  await page.locator('#slider').fill('0');
  await page.locator('#play').click();
  await page.waitForTimeout(400);
  const playing = await page.evaluate(() => window.urcamViewer.state());
  check('play advances the animation', playing.time > 0.1 && playing.playing, JSON.stringify(playing));
  await page.locator('#play').click();

  // Colour modes: speed (default), process, ...
  const modes = await page.locator('#colour-mode option').evaluateAll((os) => os.map((o) => o.value));
  check('path colour modes include speed and process', modes[0] === 'tcp_speed' && modes.includes('process'), JSON.stringify(modes));

  await page.evaluate(() => window.urcamViewer.jumpToIndex(151));
  await page.evaluate(() => window.urcamViewer.renderNow());
  const shot = path.join(args.out, 'viewer.png');
  await page.screenshot({ path: shot, fullPage: true });
  console.log(`screenshot: ${shot}`);

  // An untimed plan (no t column): the page says so, animates anyway, shows no speeds.
  const untimedDir = path.join(args.out, 'untimed');
  mkdirSync(untimedDir, { recursive: true });
  writeFileSync(path.join(untimedDir, 'trajectory.csv'), `${rows.map((r, k) => (k === 0
    ? 'move,x,y,z,rx,ry,rz,q1,q2,q3,q4,q5,q6' : r.split(',').slice(0, 13).join(','))).join('\n')}\n`);
  execFileSync(args.urcam, ['view', untimedDir, '--robot', 'ur5'], { encoding: 'utf8' });
  await page.goto(pathToFileURL(path.join(untimedDir, 'report.html')).href, { waitUntil: 'load' });
  await page.waitForFunction(() => window.urcamViewer && window.urcamViewer.state().frames > 0, null, { timeout: 20000 });
  const untimed = await page.evaluate(() => ({
    note: document.getElementById('time-note').textContent,
    q: document.querySelectorAll('#plot-q path.series').length,
    dq: document.querySelectorAll('#plot-dq path.series').length,
    n: window.urcamViewer.state().sampleCount,
  }));
  check('an untimed plan says so and plots joints but no speeds',
    /no t column/.test(untimed.note) && untimed.q === 6 && untimed.dq === 0 && untimed.n === N, JSON.stringify(untimed));

  check('no network request was attempted', network.length === 0, JSON.stringify(network));
  check('no console errors', consoleErrors.length === 0, JSON.stringify(consoleErrors));
  exitCode = failed === 0 ? 0 : 1;
} finally {
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(exitCode);
