// The shared harness of the browser tests: a static server of dist/ on
// 127.0.0.1, one headless Chromium per test file, and a fresh page of the app
// with its errors collected and the helpers the tests share.
import { before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { decodePng, pixelStats } from './png.mjs';

export const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const dist = path.join(root, 'dist');
export const artifacts = path.join(root, 'artifacts');
const types = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.svg': 'image/svg+xml' };

let server;
export let base, browser;

export async function renderedStats(page, name) {
  await page.waitForTimeout(500);
  fs.mkdirSync(artifacts, { recursive: true });
  const png = await page.screenshot({ path: path.join(artifacts, name) });
  return pixelStats(decodePng(png));
}

// Starts the server and the browser before a file's tests, and stops them after.
export function useApp() {
  before(start);
  after(stop);
}

async function start() {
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
}

async function stop() {
  await browser?.close();
  server?.close();
}

// Known harmless noise from a GPU-less headless Chromium.
export const NOISE = [/GPU stall due to ReadPixels/, /Software rasterizer/i, /No available adapters/i, /WebGPU/i, /Automatic fallback to software WebGL/i];

// A fresh page of the app at 1280x800, ready, with its errors collected and
// the helpers the tests below share.
export async function openApp(hash = '') {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('console', (m) => {
    if (m.type() === 'error' && !NOISE.some((re) => re.test(m.text()))) errors.push(m.text());
  });
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(base + '/' + hash, { waitUntil: 'load' });
  await page.waitForFunction(() => window.fingercalReady || window.fingercalError, null, { timeout: 90_000 });
  assert.equal(await page.evaluate(() => window.fingercalError ?? null), null);
  const api = (f, ...args) => page.evaluate(({ f, args }) => window.fingercal[f](...args), { f, args });
  const frames = async (n) => {
    for (let i = 0; i < n; i++) await page.evaluate(() => new Promise((ok) => requestAnimationFrame(() => ok())));
  };
  // Waits, frame by frame, until a click has taken effect in the app; a busy
  // machine may need many frames, so the wait is by condition, not by count.
  const until = (what, cond, arg) => page
    .waitForFunction(cond, arg, { polling: 'raf', timeout: 60_000 })
    .catch((e) => { throw new Error(`waited 60 s for ${what}: ${e.message}`); });
  return {
    page, errors, api, frames, until,
    report: async () => JSON.parse(await api('report_json')),
    layout: async () => JSON.parse(await api('layout_json')),
    centre: (r) => [r.x + r.w / 2, r.y + r.h / 2],
  };
}


// Answers the open lesson step's questions as a student does, with the
// mouse and the keys: the engine's answer (`solve_lesson_question`) ticked,
// picked or typed into the question's widget, then *Commit answer*; or
// *Skip*. Before each answer it checks what the question locks: no *Try
// it*, the views veiled, Next and the solver's keys doing nothing.
// Returns the replies of the step.
export async function answerLesson(app, { skip = false } = {}) {
  const { page, api, frames, until, layout, centre } = app;
  const lesson = async () => JSON.parse(await api('lesson_json'));
  const click = async (name) => {
    await frames(2);
    const r = await intoView(app, name);
    await page.mouse.click(...centre(r));
    await frames(2);
  };
  const step = (await lesson()).step;
  let q = (await lesson()).questions;
  assert.ok(q.ask.length > 0, `step ${step} asks a question`);
  while (q.asking) {
    const id = q.asking;
    assert.equal(q.explanation_shown, false, `step ${step} shows its text before ${id} is answered`);
    const l = await layout();
    assert.equal(l.lesson_try, undefined, `step ${step}: Try it before ${id} is answered`);
    assert.ok(l.veil_plots && l.veil_side, `step ${step}: the views are veiled while ${id} is asked`);
    const iterations = JSON.parse(await api('report_json')).iterations;
    await page.mouse.click(...centre(l.lesson_next));
    await page.mouse.move(l.veil_plots.x + l.veil_plots.w / 2, l.veil_plots.y + 20);
    await page.keyboard.press('r');
    await page.keyboard.press('Space');
    await frames(3);
    const locked = await lesson();
    assert.equal(locked.step, step, `step ${step}: Next is locked while ${id} is asked`);
    assert.equal(JSON.parse(await api('report_json')).iterations, iterations, `step ${step}: the solver's keys are locked`);
    assert.equal(JSON.parse(await api('frame_stats_json')).running, false);
    if (skip) {
      await click('lesson_skip');
    } else {
      const answer = JSON.parse(await api('solve_lesson_question'));
      if (Array.isArray(answer)) {
        for (const name of answer) await click(`exercise_parameter_${name}`);
      } else if ((await layout()).exercise_number) {
        await click('exercise_number');
        await page.keyboard.press('Control+A');
        await page.keyboard.type(String(answer));
      } else {
        await click(`exercise_option_${answer}`);
      }
      await click('lesson_commit');
    }
    await until(`${id} answered`, (id) => JSON.parse(window.fingercal.lesson_json()).questions.replies.some((r) => r.id === id), id);
    q = (await lesson()).questions;
  }
  assert.equal(q.explanation_shown, true, `step ${step} shows its text once answered`);
  await frames(2);
  const l = await layout();
  assert.ok(!l.veil_plots && !l.veil_side && l.lesson_next, `step ${step}: the views and Next once answered`);
  return q;
}

// Scrolls the widget `name` into the lesson's panel (it scrolls inside,
// above its buttons) and returns its rectangle.
export async function intoView(app, name) {
  const { page, frames, layout, centre } = app;
  for (let i = 0; i < 12; i++) {
    const l = await layout();
    const r = l[name];
    assert.ok(r, `${name} is drawn`);
    const box = l.lesson_scroll ?? l.lesson;
    if (!box || name.startsWith('lesson_') || (r.y >= box.y && r.y + r.h <= box.y + box.h)) return r;
    await page.mouse.move(...centre(box));
    await page.mouse.wheel(0, r.y < box.y ? -120 : 120);
    await frames(3);
  }
  return (await layout())[name];
}

// Drops text files on the canvas, as a user drags them from the desktop.
export async function dropFiles(page, files) {
  await page.evaluate((files) => {
    const dt = new DataTransfer();
    for (const [name, text] of files) dt.items.add(new File([text], name, { type: 'text/plain' }));
    const canvas = document.getElementById('fingercal_canvas');
    for (const type of ['dragenter', 'dragover', 'drop']) {
      canvas.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, files);
}
