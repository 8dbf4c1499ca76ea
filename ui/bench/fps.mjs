// Frame rate of the viewer in headless Chromium (software WebGL: SwiftShader, no GPU): a
// 16k-triangle scan-like mesh (a noisy ellipsoid, 40 × 35 × 150 mm, 16 020 triangles) with 10
// planned grasps drawn, the camera orbiting once about the object while frames are counted.
// Run by scripts/bench-viewer; prints one JSON line.
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { startServer, launchBrowser } from '../tests/harness.mjs';

const SECONDS = Number(process.env.SECONDS_PER_RUN || 5);

/** A UV ellipsoid with 90 × 90 segments and ±0.3 mm seeded radial noise, as OBJ (m). */
function scan() {
  const [n, m] = [90, 90];
  let seed = 1;
  const noise = () => { seed = (seed * 16807) % 2147483647; return (seed / 2147483647 - 0.5) * 0.0006; };
  const v = ['v 0 0 0.15'];
  for (let i = 1; i < n; i += 1) {
    const t = (Math.PI * i) / n;
    for (let j = 0; j < m; j += 1) {
      const p = (2 * Math.PI * j) / m;
      const r = 1 + noise() / 0.03;
      v.push(`v ${0.02 * r * Math.sin(t) * Math.cos(p)} ${0.0175 * r * Math.sin(t) * Math.sin(p)} ${0.075 + 0.075 * r * Math.cos(t)}`);
    }
  }
  v.push('v 0 0 0');
  const f = [];
  const at = (i, j) => 2 + (i - 1) * m + (j % m);
  for (let j = 0; j < m; j += 1) f.push(`f 1 ${at(1, j)} ${at(1, j + 1)}`);
  for (let i = 1; i < n - 1; i += 1) {
    for (let j = 0; j < m; j += 1) {
      f.push(`f ${at(i, j)} ${at(i + 1, j)} ${at(i + 1, j + 1)}`, `f ${at(i, j)} ${at(i + 1, j + 1)} ${at(i, j + 1)}`);
    }
  }
  const last = v.length;
  for (let j = 0; j < m; j += 1) f.push(`f ${last} ${at(n - 1, j + 1)} ${at(n - 1, j)}`);
  return { text: `${v.join('\n')}\n${f.join('\n')}\n`, triangles: f.length };
}

const server = await startServer(['--no-preload']);
const browser = await launchBrowser();
try {
  const mesh = scan();
  const file = join(server.dir, 'scan16k.obj');
  writeFileSync(file, mesh.text);
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(`${server.url}/`);
  await page.setInputFiles('#upload-file', file);
  await page.waitForFunction(() => document.body.dataset.meshShown);
  // Frames per second while the camera orbits once about the object in SECONDS.
  const orbit = () => page.evaluate(async (seconds) => {
    const start = performance.now();
    const frames0 = window.graspdFrames();
    let last = start;
    await new Promise((done) => {
      const step = (now) => {
        window.graspdOrbit(((now - last) / 1000 / seconds) * 2 * Math.PI);
        last = now;
        if (now - start < seconds * 1000) requestAnimationFrame(step); else done();
      };
      requestAnimationFrame(step);
    });
    return Number(((window.graspdFrames() - frames0) / ((performance.now() - start) / 1000)).toFixed(1));
  }, SECONDS);
  const meshAlone = await orbit();
  await page.selectOption('#gripper-preset', process.env.GRIPPER || 'franka-hand');
  await page.fill('#plan-top', '10');
  await page.fill('#plan-candidates', process.env.CANDIDATES || '3000');
  await page.click('#plan-button');
  await page.waitForFunction(() => document.body.dataset.planState === 'done', null, { timeout: 120000 });
  const grasps = await page.$$eval('#grasp-list li', (l) => l.length);
  const fps = await orbit();
  const gl = await page.evaluate(() => {
    const c = document.createElement('canvas').getContext('webgl2');
    const ext = c && c.getExtension('WEBGL_debug_renderer_info');
    return ext ? c.getParameter(ext.UNMASKED_RENDERER_WEBGL) : 'unknown';
  });
  console.log(JSON.stringify({ triangles: mesh.triangles, seconds: SECONDS, fps_mesh_alone: meshAlone, grasps, fps_with_grasps: fps, renderer: gl, chromium: browser.version() }));
} finally {
  await browser.close();
  await server.stop();
}
