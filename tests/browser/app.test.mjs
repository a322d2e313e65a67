// The web app in real headless Chromium (Debian's, WebGL2 through SwiftShader):
// it draws, logs no errors, its JS API calibrates, and nothing leaves 127.0.0.1.
// Needs `cargo xtask build-web` first (dist/); `cargo xtask test` does both.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { decodePng, pixelStats } from './png.mjs';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const dist = path.join(root, 'dist');
const artifacts = path.join(root, 'artifacts');
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.svg': 'image/svg+xml' };

let server, base, browser;

async function renderedStats(page, name) {
  await page.waitForTimeout(500);
  fs.mkdirSync(artifacts, { recursive: true });
  const png = await page.screenshot({ path: path.join(artifacts, name) });
  return pixelStats(decodePng(png));
}

before(async () => {
  assert.ok(fs.existsSync(path.join(dist, 'fingercal_bg.wasm')), 'dist/ is missing: run `cargo xtask build-web`');
  server = http.createServer((req, res) => {
    const rel = decodeURIComponent(new URL(req.url, 'http://x').pathname).replace(/^\/+/, '') || 'index.html';
    const file = path.join(dist, rel);
    if (!file.startsWith(dist) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
      res.writeHead(404).end('not found');
      return;
    }
    res.writeHead(200, { 'Content-Type': types[path.extname(file)] ?? 'application/octet-stream' });
    fs.createReadStream(file).pipe(res);
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  base = `http://127.0.0.1:${server.address().port}`;
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--disable-quic'],
  });
});

after(async () => {
  await browser?.close();
  server?.close();
});

// Known harmless noise from a GPU-less headless Chromium.
const NOISE = [/GPU stall due to ReadPixels/, /Software rasterizer/i, /No available adapters/i, /WebGPU/i, /Automatic fallback to software WebGL/i];

test('the app draws, calibrates through the JS API and stays on 127.0.0.1', async () => {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  const requests = [];
  page.on('console', (m) => {
    if (m.type() === 'error' && !NOISE.some((re) => re.test(m.text()))) errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => requests.push(r.url()));

  await page.goto(base + '/', { waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
  assert.equal(await page.evaluate(() => window.fingercalError ?? null), null);
  const backend = await page.evaluate(() => window.fingercal.backend());
  console.log(`backend: ${backend}`);
  // Time from navigation to the first frame (performance.now() is measured from navigation start).
  await page.waitForFunction(() => JSON.parse(window.fingercal.frame_stats_json()).frames > 0, null, { timeout: 30_000 });
  const firstFrame = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json())).first_frame_at_ms;
  assert.ok(firstFrame > 0, `first frame at ${firstFrame}`);
  console.log(`time to first frame: ${firstFrame.toFixed(0)} ms`);
  const layout = async () => JSON.parse(await page.evaluate(() => window.fingercal.layout_json()));
  const centre = (r) => [r.x + r.w / 2, r.y + r.h / 2];

  // Load the sample through the API, then step three times: RMS falls.
  const csv = fs.readFileSync(path.join(root, 'assets/trial1.csv'), 'utf8');
  await page.evaluate((text) => window.fingercal.load_trial_csv(text), csv);
  const report = async () => JSON.parse(await page.evaluate(() => window.fingercal.report_json()));
  const r0 = await report();
  assert.equal(r0.iterations, 0);
  const rms = [r0.rms_mm];
  for (let i = 0; i < 3; i++) {
    assert.equal(await page.evaluate(() => window.fingercal.step()), true);
    rms.push((await report()).rms_mm);
  }
  assert.ok(rms[1] < rms[0] && rms[3] <= rms[1], `RMS should fall: ${rms}`);
  const stop = await page.evaluate(() => window.fingercal.run());
  const done = await report();
  assert.equal(done.converged, true, stop);
  assert.ok(done.rms_mm < r0.rms_mm && done.vaf_percent > 99, JSON.stringify({ rms: done.rms_mm, vaf: done.vaf_percent }));

  // The SVD of Table 2 through the JS API: 12 planar singular values, 3 of
  // them numerically zero, and unit-norm right singular vectors.
  const analysis = JSON.parse(await page.evaluate(() => window.fingercal.analysis_json()));
  const sv = analysis.planar.singular_values;
  assert.equal(sv.length, 12);
  assert.equal(sv.filter((s) => s <= 1e-12 * sv[0]).length, 3, JSON.stringify(sv));
  for (const section of [analysis.planar, analysis.identified]) {
    assert.equal(section.right_singular_vectors.length, section.parameters.length);
    for (const v of section.right_singular_vectors) {
      const norm = Math.hypot(...v);
      assert.ok(Math.abs(norm - 1) < 1e-9, `|v| = ${norm}`);
    }
  }

  // Export report JSON (the button in the data panel, found by name) is a download in the browser.
  const exportButton = (await layout()).export_report;
  assert.ok(exportButton && exportButton.w > 0, JSON.stringify(await layout()));
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 10_000 }),
    page.mouse.click(...centre(exportButton)),
  ]);
  assert.equal(download.suggestedFilename(), 'fingercal-report.json');
  const exported = JSON.parse(fs.readFileSync(await download.path(), 'utf8'));
  assert.equal(exported.converged, true);

  // Dropping a file on the canvas loads it (here the first 120 poses of trial 2).
  const dropped = fs.readFileSync(path.join(root, 'assets/trial2.csv'), 'utf8').split('\n');
  const header = dropped.findIndex((l) => l.startsWith('t,'));
  const small = dropped.slice(0, header + 121).join('\n') + '\n';
  await page.evaluate((text) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], 'dropped.csv', { type: 'text/csv' }));
    const canvas = document.getElementById('fingercal_canvas');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, small);
  await page.waitForFunction(() => JSON.parse(window.fingercal.report_json()).poses === 120, null, { timeout: 10_000 });
  assert.equal((await report()).iterations, 0);
  await page.evaluate((text) => window.fingercal.load_trial_csv(text), csv);
  await page.evaluate(() => window.fingercal.run());

  // A bad file is refused with its message; the loaded trial stays.
  const bad = await page.evaluate(() => {
    try { window.fingercal.load_trial_csv('t,theta2,theta3,theta4,x,y,z\n0,0.1,abc,0.1,1,2,3\n'); return null; } catch (e) { return String(e); }
  });
  assert.match(bad, /trial\.csv:2:/);
  assert.equal((await report()).iterations, done.iterations);

  // Animated runs: every frame takes one step and redraws all views.
  await page.evaluate(() => window.fingercal.reset_frame_stats());
  for (let run = 0; run < 4; run++) {
    await page.evaluate(() => { window.fingercal.reset(); window.fingercal.run_animated(); });
    await page.waitForFunction(() => !JSON.parse(window.fingercal.frame_stats_json()).running, null, { timeout: 60_000 });
    assert.equal((await report()).converged, true);
  }
  const stats = JSON.parse(await page.evaluate(() => window.fingercal.frame_stats_json()));
  const summary = (values) => {
    const v = [...values].sort((a, b) => a - b);
    const q = (f) => v[Math.round((v.length - 1) * f)];
    return { n: v.length, median: q(0.5), p90: q(0.9), max: v.at(-1) };
  };
  const ui = summary(stats.step_frames_ms);
  const cpu = summary(stats.step_frames_cpu_ms);
  // Reported as figures, not judged against a frame budget: the time depends on the machine.
  console.log(`step frames, 500 poses (ms): ui ${JSON.stringify(ui)}; whole frame CPU ${JSON.stringify(cpu)}`);
  assert.ok(ui.n >= 16 && cpu.n >= 12, `too few step frames: ${ui.n}, ${cpu.n}`);
  assert.ok(Number.isFinite(ui.median) && Number.isFinite(cpu.median));

  // A full solve inside the browser, timed by the engine over a reset copy.
  const solve = JSON.parse(await page.evaluate(() => window.fingercal.time_solve_json(50)));
  console.log(`solve in the browser, 500 poses: ${JSON.stringify(solve)}`);
  assert.equal(solve.stop_reason, 'converged');
  assert.equal(solve.runs, 50);
  assert.ok(solve.mean_solve_s > 0 && solve.median_solve_s >= solve.best_solve_s);

  // The canvas has drawn content.
  const st = await renderedStats(page, 'browser.png');
  console.log(`screenshot: ${JSON.stringify(st)}`);
  assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page? ${JSON.stringify(st)}`);

  assert.deepEqual(errors, []);
  const outside = requests.filter((u) => !u.startsWith(base) && !u.startsWith('data:') && !u.startsWith('blob:'));
  assert.deepEqual(outside, [], 'requests left 127.0.0.1');
  await page.close();
});

// WebGPU where the browser offers it: SwiftShader's Vulkan gives headless
// Chromium a WebGPU adapter with these flags (see RENDERING.md).
test('the app draws through WebGPU when the browser has an adapter', async () => {
  const gpu = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: ['--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--disable-quic', '--enable-unsafe-webgpu', '--enable-features=Vulkan',
      '--use-vulkan=swiftshader', '--use-angle=swiftshader'],
  });
  try {
    const page = await gpu.newPage({ viewport: { width: 1280, height: 800 } });
    const errors = [];
    page.on('pageerror', (e) => errors.push(String(e)));
    await page.goto(base + '/', { waitUntil: 'load' });
    await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
    assert.equal(await page.evaluate(() => window.fingercalError ?? null), null);
    assert.equal(await page.evaluate(() => window.fingercal.backend()), 'webgpu');
    assert.equal(await page.evaluate(() => window.fingercal.step()), true);
    const st = await renderedStats(page, 'browser-webgpu.png');
    console.log(`webgpu screenshot: ${JSON.stringify(st)}`);
    assert.ok(st.variance > 100 && st.distinctColors > 50, `blank page? ${JSON.stringify(st)}`);
    assert.deepEqual(errors, []);
  } finally {
    await gpu.close();
  }
});
