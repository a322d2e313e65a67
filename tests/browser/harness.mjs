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

