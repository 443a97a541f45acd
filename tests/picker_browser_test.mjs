// Browser test of `urcam pick` (run by ctest, see tests/viewer.cmake): starts the picker on a
// generated 100 x 80 x 40 mm box, checks that malformed, off-part and huge requests are refused
// with a clear error, then opens the page in Debian's headless chromium (playwright-core), clicks
// two known points of the top face, and checks that the picks land there (± 1 mm), the surface path
// appears (straight on the flat face: length = distance), "Save" writes picks.csv and the job
// snippet, and "Quit" stops the server. Only 127.0.0.1 is contacted. Exit 77 (ctest: skipped) when
// chromium or tools/web/node_modules is missing.
//
// usage: node picker_browser_test.mjs --urcam PATH --web TOOLS_WEB_DIR --out DIR
import { spawn } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';

const SKIP = 77;
const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
const chromiumPath = process.env.URCAM_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromiumPath)) {
  console.log(`SKIPPED: no chromium at ${chromiumPath} (apt-get install chromium, or set URCAM_CHROMIUM)`);
  process.exit(SKIP);
}
let chromium;
try {
  ({ chromium } = createRequire(path.join(path.resolve(args.web), 'package.json'))('playwright-core'));
} catch (e) {
  console.log(`SKIPPED: playwright-core not found in ${args.web}/node_modules (run scripts/install-deps.sh)`);
  process.exit(SKIP);
}

let passed = 0;
let failed = 0;
function check(name, ok, detail = '') {
  if (ok) { passed += 1; console.log(`ok   ${name}`); } else { failed += 1; console.log(`FAIL ${name} ${detail}`); }
}

rmSync(args.out, { recursive: true, force: true });
mkdirSync(args.out, { recursive: true });
const v = [[0, 0, 0], [100, 0, 0], [100, 80, 0], [0, 80, 0], [0, 0, 40], [100, 0, 40], [100, 80, 40], [0, 80, 40]];
const f = [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]];
let stl = 'solid box\n';
for (const t of f) stl += `facet normal 0 0 0\nouter loop\n${t.map((i) => `vertex ${v[i].join(' ')}`).join('\n')}\nendloop\nendfacet\n`;
const part = path.join(args.out, 'box.stl');
writeFileSync(part, `${stl}endsolid box\n`);

const server = spawn(args.urcam, ['pick', part, '--out', args.out, '--port', '0', '--step', '5mm'], { stdio: ['ignore', 'pipe', 'pipe'] });
let stderr = '';
server.stderr.on('data', (d) => { stderr += d; });
const exited = new Promise((resolve) => server.on('exit', (code) => resolve(code)));
const url = await new Promise((resolve, reject) => {
  let out = '';
  server.stdout.on('data', (d) => {
    out += d;
    const m = out.match(/http:\/\/127\.0\.0\.1:\d+\//);
    if (m) resolve(m[0]);
  });
  exited.then((code) => reject(new Error(`urcam pick exited ${code}: ${stderr}`)));
  setTimeout(() => reject(new Error(`no URL from urcam pick: ${out} ${stderr}`)), 20000);
}).catch((e) => {
  if (/built without/.test(stderr)) { console.log(`SKIPPED: ${stderr.trim()}`); process.exit(SKIP); }
  console.error(String(e));
  process.exit(1);
});
console.log(`server: ${url}`);

// ---- bad requests ----
const postRaw = async (p, body) => {
  const r = await fetch(url + p.replace(/^\//, ''), { method: 'POST', headers: { 'Content-Type': 'application/json' }, body });
  const text = await r.text();
  return { status: r.status, text };
};
const bad = await postRaw('/api/path', '{"picks": [');
check('malformed JSON gets 400 with a message', bad.status === 400 && /not JSON/.test(bad.text), JSON.stringify(bad));
const off = await postRaw('/api/path', JSON.stringify({ picks: [{ face: 2, p: [0.05, 0.04, 0.09] }] }));
check('a pick off the part gets 400 naming it', off.status === 400 && /pick 1 is off the part: 50\.000 mm/.test(off.text), JSON.stringify(off));
const face = await postRaw('/api/path', JSON.stringify({ picks: [{ face: 99, p: [0, 0, 0] }] }));
check('a face that does not exist gets 400', face.status === 400 && /face 99 is not on the part \(12 faces\)/.test(face.text), JSON.stringify(face));
const huge = await postRaw('/api/path', `{"picks": [], "pad": "${'x'.repeat(2 << 20)}"}`);
check('a 2 MB request is refused (413)', huge.status === 413, JSON.stringify({ status: huge.status }));
const fewSave = await postRaw('/api/save', JSON.stringify({ picks: [] }));
check('saving no picks gets 400', fewSave.status === 400 && /at least 2 picks/.test(fewSave.text), JSON.stringify(fewSave));

// ---- the page ----
const browser = await chromium.launch({
  executablePath: chromiumPath,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
let exitCode = 1;
try {
  const context = await browser.newContext({ viewport: { width: 1300, height: 760 } });
  const page = await context.newPage();
  const foreign = [];
  const consoleErrors = [];
  await context.route('**/*', (route) => {
    if (route.request().url().startsWith(url)) return route.continue();
    foreign.push(route.request().url());
    return route.abort();
  });
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(String(e)));
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction(() => window.urcamPicker !== undefined, null, { timeout: 20000 });

  const A = [0.02, 0.02, 0.04];
  const B = [0.08, 0.065, 0.04];
  for (const [i, P] of [A, B].entries()) {
    const s = await page.evaluate((p) => window.urcamPicker.screenOf(p), P);
    await page.mouse.click(s.x, s.y);
    await page.waitForFunction((n) => { const st = window.urcamPicker.state(); return st.busy === 0 && st.picks.length === n; }, i + 1, { timeout: 10000 });
  }
  const st = await page.evaluate(() => window.urcamPicker.state());
  const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  check('two clicks give two picks', st.picks.length === 2, JSON.stringify(st.picks));
  check('pick 1 is at the clicked point (± 1 mm)', dist(st.picks[0].p, A) < 1e-3, JSON.stringify(st.picks[0]));
  check('pick 2 is at the clicked point (± 1 mm)', dist(st.picks[1].p, B) < 1e-3, JSON.stringify(st.picks[1]));
  check('the path appears', st.path.length >= 10 && st.error === '', JSON.stringify({ n: st.path.length, e: st.error }));
  const straight = dist(st.picks[0].p, st.picks[1].p);
  check('the path on the flat top is straight (length = distance)', Math.abs(st.length - straight) < 1e-6, `${st.length} vs ${straight}`);
  check('path normals point up (+z)', st.path.every((q) => Math.abs(q[5] - 1) < 1e-9), JSON.stringify(st.path[0]));

  await page.locator('#save').click();
  await page.waitForFunction(() => window.urcamPicker.state().saved.length === 2, null, { timeout: 10000 });
  const csv = readFileSync(path.join(args.out, 'picks.csv'), 'utf8').trim().split('\n');
  check('Save writes picks.csv with the two picks', csv.length === 3 && csv[0] === 'index,x,y,z,face', csv.join(' | '));
  const row = csv[1].split(',').map(Number);
  check('picks.csv holds the first pick in m (part frame)', dist(row.slice(1, 4), A) < 1e-3, csv[1]);
  const snippet = readFileSync(path.join(args.out, 'job-snippet.yaml'), 'utf8');
  check('Save writes a job snippet', /source: surface/.test(snippet) && /picks: \[\[/.test(snippet), snippet);

  const shot = path.join(args.out, 'picker.png');
  await page.screenshot({ path: shot });
  console.log(`screenshot: ${shot}`);
  check('no request left 127.0.0.1', foreign.length === 0, JSON.stringify(foreign));
  check('no console errors', consoleErrors.length === 0, JSON.stringify(consoleErrors));

  await page.locator('#quit').click();
  const code = await Promise.race([exited, new Promise((r) => setTimeout(() => r('timeout'), 10000))]);
  check('Quit stops the server (exit 0)', code === 0, `exit ${code} ${stderr}`);
  exitCode = failed === 0 ? 0 : 1;
} finally {
  await browser.close();
  if (server.exitCode === null) server.kill();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(exitCode);
