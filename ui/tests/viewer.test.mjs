// The viewer in a real browser (Debian's Chromium through playwright-core): a server on
// loopback with an API key, the page at /, an upload through the page, a streamed plan whose
// list must be the API's plan of the same request, a grasp's metrics, the keyboard, an upload
// error, scoring, the downloads, and a screenshot that must not be blank (kept in
// target/ui/viewer.png). Run by scripts/test: `node --test ui/tests/`.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync, readFileSync, writeFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { ROOT, startServer, launchBrowser } from './harness.mjs';

const KEY = 'viewer-test-key';
const OUT = join(ROOT, 'target/ui');
let server;
let browser;
let page;

/** The API called from the test itself (not through the page), with the key. */
async function api(path, options = {}) {
  const response = await fetch(`${server.url}${path}`, { ...options, headers: { Authorization: `Bearer ${KEY}`, ...options.headers } });
  return response;
}

/** A closed box mesh (OBJ, metres), 40 × 30 × 60 mm, 12 triangles, outward winding. */
function boxObj() {
  const [x, y, z] = [0.02, 0.015, 0.03];
  const v = [];
  for (const i of [0, 1]) for (const j of [0, 1]) for (const k of [0, 1]) v.push([i ? x : -x, j ? y : -y, k ? 2 * z : 0]);
  const f = [[1, 2, 4], [1, 4, 3], [5, 7, 8], [5, 8, 6], [1, 5, 6], [1, 6, 2], [3, 4, 8], [3, 8, 7], [1, 3, 7], [1, 7, 5], [2, 6, 8], [2, 8, 4]];
  return `${v.map((p) => `v ${p.join(' ')}`).join('\n')}\n${f.map((t) => `f ${t.join(' ')}`).join('\n')}\n`;
}

before(async () => {
  mkdirSync(OUT, { recursive: true });
  server = await startServer(['--api-key', KEY]);
  browser = await launchBrowser();
  const context = await browser.newContext({ viewport: { width: 1400, height: 860 }, acceptDownloads: true });
  page = await context.newPage();
  page.on('pageerror', (e) => { throw e; });
});

after(async () => {
  await browser?.close();
  await server?.stop();
});

test('the page loads from the server alone and asks for the key', async () => {
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  await page.goto(`${server.url}/`);
  // Without the key the mesh list fails with the server's 401 problem.
  await page.waitForSelector('#upload-error:not([hidden])');
  assert.match(await page.textContent('#upload-error'), /API key/);
  for (const url of requests) assert.ok(url.startsWith(server.url), `the page fetched ${url}`);
  await page.fill('#api-key', KEY);
  await page.dispatchEvent('#api-key', 'change');
  await page.waitForSelector('#mesh-list li[data-name="pawn.obj"]');
  const names = await page.$$eval('#mesh-list li', (lis) => lis.map((li) => li.dataset.name));
  const listed = (await (await api('/v1/meshes?page_size=50')).json()).meshes.map((m) => m.name);
  assert.deepEqual(names, listed);
  assert.equal(await page.isHidden('#upload-error'), true);
});

let uploaded;

test('an upload through the page stores the mesh and shows its report', async () => {
  const file = join(server.dir, 'box40x30x60.obj');
  writeFileSync(file, boxObj());
  await page.selectOption('#upload-units', 'm');
  await page.setInputFiles('#upload-file', file);
  await page.waitForSelector('#mesh-list li[data-name="box40x30x60.obj"].selected');
  const stored = (await (await api('/v1/meshes?name=box40x30x60.obj')).json()).meshes;
  assert.equal(stored.length, 1);
  uploaded = stored[0];
  assert.equal(await page.textContent('#mesh-report dd[data-field="triangles"]'), String(uploaded.report.triangles));
  assert.equal(await page.textContent('#mesh-report dd[data-field="size"]'), '40.0 × 30.0 × 60.0 mm');
  await page.waitForFunction((id) => document.body.dataset.meshShown === id, uploaded.id);
});

test('a bad file shows the server\'s upload error', async () => {
  const file = join(server.dir, 'broken.stl');
  writeFileSync(file, 'solid nothing\nendsolid nothing\n');
  await page.setInputFiles('#upload-file', file);
  await page.waitForSelector('#upload-error:not([hidden])');
  const shown = await page.textContent('#upload-error');
  const problem = await (await api('/v1/meshes?name=broken.stl&units=m&format=auto', { method: 'POST', body: readFileSync(file) })).json();
  assert.ok(shown.includes(problem.detail), `${shown} does not show ${problem.detail}`);
});

let planned;

test('an empty plan shows its reason; a mesh in the wrong units shows its warning', async () => {
  const file = join(server.dir, 'box-read-as-mm.obj');
  writeFileSync(file, boxObj());
  await page.selectOption('#upload-units', 'mm');
  await page.setInputFiles('#upload-file', file);
  await page.waitForSelector('#mesh-list li[data-name="box-read-as-mm.obj"].selected');
  await page.selectOption('#upload-units', 'm');
  assert.match(await page.textContent('#mesh-warnings'), /units/);
  await page.waitForSelector('#plan-button:not([disabled])');
  await page.click('#plan-button');
  await page.waitForFunction(() => document.body.dataset.planState === 'done', null, { timeout: 60000 });
  const shown = await page.textContent('#plan-error');
  assert.match(shown, /^No grasps \(no_candidates_in_reach\)/);
  assert.equal(await page.$$eval('#grasp-list li', (l) => l.length), 0);
});

test('a streamed plan lists the API\'s plan of the same request, each grasp drawn', async () => {
  const pawn = (await (await api('/v1/meshes?name=pawn.obj')).json()).meshes[0].id;
  await page.click('#mesh-list li[data-name="pawn.obj"]');
  await page.waitForFunction((id) => document.body.dataset.meshShown === id, pawn);
  await page.selectOption('#gripper-preset', 'sawyer');
  await page.fill('#plan-top', '4');
  await page.click('#plan-button');
  await page.waitForFunction(() => document.body.dataset.planState === 'done', null, { timeout: 60000 });
  const request = await page.evaluate(() => window.graspdPlanRequest());
  const mesh = await page.evaluate(() => document.body.dataset.meshShown);
  const response = await api(`/v1/meshes/${mesh}/plan`, { method: 'POST', body: JSON.stringify(request), headers: { 'Content-Type': 'application/json' } });
  planned = await response.json();
  assert.ok(planned.grasps.length >= 2, 'the pawn gets at least two grasps');
  const listed = await page.$$eval('#grasp-list li', (lis) => lis.map((li) => [Number(li.dataset.rank), Number(li.dataset.score)]));
  assert.deepEqual(listed, planned.grasps.map((g) => [g.rank, g.score]));
  assert.match(await page.textContent('#plan-status'), new RegExp(`^${planned.grasps.length} grasps ranked by ${planned.summary.metric}`));
  // One group per grasp in the scene, each with the closed gripper's three boxes.
  assert.equal(await page.evaluate(() => document.querySelectorAll('#grasp-list li').length), planned.grasps.length);
  for (const g of planned.grasps) assert.equal(g.gripper_boxes.length, 3);
});

test('choosing a grasp shows its metrics and pose; the keyboard moves along the list', async () => {
  await page.click('#grasp-list li[data-rank="2"]');
  assert.equal(await page.textContent('#detail-title'), 'Grasp #2');
  // The same metrics as the API's plan, but for the seconds each took.
  const untimed = ({ timing_s, ...m }) => m;
  const shown = JSON.parse(await page.textContent('#detail-metrics'));
  assert.deepEqual(untimed(shown), untimed(planned.grasps[1].metrics));
  const [px, py, pz] = planned.grasps[1].position.map((x) => (x * 1000).toFixed(2));
  assert.equal(await page.textContent('#detail-fields dd[data-field="position"]'), `${px}, ${py}, ${pz} mm`);
  await page.locator('#canvas').focus();
  await page.keyboard.press('ArrowDown');
  assert.equal(await page.textContent('#detail-title'), 'Grasp #3');
  await page.keyboard.press('k');
  await page.keyboard.press('k');
  assert.equal(await page.textContent('#detail-title'), 'Grasp #1');
});

test('the plan downloads as JSON and as GLB', async () => {
  const [json] = await Promise.all([page.waitForEvent('download'), page.click('#download-json')]);
  const doc = JSON.parse(readFileSync(await json.path(), 'utf8'));
  assert.deepEqual(doc.grasps.map((g) => g.score), planned.grasps.map((g) => g.score));
  assert.equal(doc.summary.grasps, planned.grasps.length);
  const [glb] = await Promise.all([page.waitForEvent('download'), page.click('#download-glb')]);
  const bytes = readFileSync(await glb.path());
  assert.equal(bytes.subarray(0, 4).toString('latin1'), 'glTF');
  assert.equal(bytes.readUInt32LE(8), bytes.length);
  const scene = JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
  assert.equal(scene.nodes.filter((n) => /^grasp \d+$/.test(n.name || '')).length, planned.grasps.length);
});

test('a pasted grasp list is scored', async () => {
  const g = planned.grasps[0];
  await page.fill('#score-input', JSON.stringify({ grasps: [{ tip_pose: g.tip_pose, opening: g.opening }] }));
  await page.click('#score-button');
  await page.waitForFunction(() => document.body.dataset.scored === '1');
  const results = JSON.parse(await page.textContent('#score-output'));
  assert.equal(results.length, 1);
  assert.equal(results[0].index, 0);
});

test('the view is drawn, and a screenshot is kept', async () => {
  await page.click('#grasp-list li[data-rank="1"]');
  await page.waitForTimeout(500);
  // Pixels of the WebGL canvas that are not the background: the mesh, the table, the grippers.
  const drawn = await page.evaluate(() => {
    const c = document.getElementById('canvas');
    window.graspdRender();
    const copy = document.createElement('canvas');
    copy.width = c.width;
    copy.height = c.height;
    const ctx = copy.getContext('2d');
    ctx.drawImage(c, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    let other = 0;
    const colours = new Set();
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - 0xf0) + Math.abs(px[i + 1] - 0xf0) + Math.abs(px[i + 2] - 0xee) > 12) other += 1;
      colours.add((px[i] >> 3) * 1024 + (px[i + 1] >> 3) * 32 + (px[i + 2] >> 3));
    }
    return { fraction: other / (px.length / 4), colours: colours.size };
  });
  assert.ok(drawn.fraction > 0.05, `only ${(drawn.fraction * 100).toFixed(1)} % of the view is drawn`);
  assert.ok(drawn.colours > 50, `only ${drawn.colours} colours`);
  await page.evaluate(() => { document.getElementById('side').scrollTop = 0; });
  const file = join(OUT, 'viewer.png');
  await page.screenshot({ path: file });
  assert.ok(statSync(file).size > 20000);
});

test('the page works behind TLS', async () => {
  const secure = await startServer([], { tls: true });
  try {
    const context = await browser.newContext({ ignoreHTTPSErrors: true });
    const p = await context.newPage();
    p.on('pageerror', (e) => { throw e; });
    await p.goto(`${secure.url}/`);
    await p.waitForSelector('#mesh-list li[data-name="box.obj"]');
    await p.click('#mesh-list li[data-name="box.obj"]');
    await p.waitForSelector('#plan-button:not([disabled])');
    await p.fill('#plan-top', '2');
    await p.click('#plan-button');
    await p.waitForFunction(() => document.body.dataset.planState === 'done', null, { timeout: 60000 });
    assert.equal(await p.$$eval('#grasp-list li', (l) => l.length), 2);
    await context.close();
  } finally {
    await secure.stop();
  }
});
