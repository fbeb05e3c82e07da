// Shared by the browser tests: paths from the environment, headless Debian chromium through
// puppeteer-core (installed by `npm ci --prefix web`), and what a page did wrong.
//   PAMCTL            the pamctl binary (default build/pamctl)
//   PAMCTL_ARTIFACTS  where screenshots go (default build/browser-artifacts)
//   CHROMIUM          the browser (default /usr/bin/chromium)
import { createRequire } from 'node:module';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const root = path.resolve(here, '..', '..');
export const PAMCTL = path.resolve(root, process.env.PAMCTL || 'build/pamctl');
export const ARTIFACTS = path.resolve(root, process.env.PAMCTL_ARTIFACTS || 'build/browser-artifacts');
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

const require = createRequire(path.join(root, 'web', 'package.json'));
let puppeteer = null;
try {
  puppeteer = require('puppeteer-core');
} catch (e) {
  throw new Error(`puppeteer-core is not installed: run 'npm ci --prefix web' (${e.message})`);
}

export function artifact(name) {
  fs.mkdirSync(ARTIFACTS, { recursive: true });
  return path.join(ARTIFACTS, name);
}

export function tmpdir(prefix) {
  return fs.mkdtempSync(path.join(os.tmpdir(), `pamctl-browser-${prefix}-`));
}

// The probe's flags for this machine: root needs --no-sandbox; without the background-networking
// flags chromium keeps trying hosts it cannot reach.
export async function launch() {
  if (!fs.existsSync(CHROMIUM)) throw new Error(`no browser at ${CHROMIUM} (set CHROMIUM, or apt-get install chromium)`);
  return puppeteer.launch({
    executablePath: CHROMIUM,
    headless: false, // the mode is set by --headless=new below, not by puppeteer
    args: [
      '--headless=new',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--disable-dev-shm-usage',
      '--hide-scrollbars',
      '--mute-audio',
      '--font-render-hinting=none',
    ],
    defaultViewport: { width: 1400, height: 1000 },
    protocolTimeout: 60000,
  });
}

// Collects console errors, uncaught exceptions, failed requests and HTTP errors of a page.
export function watch(page, { ignore = [] } = {}) {
  const problems = [];
  const skip = (s) => ignore.some((re) => re.test(s));
  page.on('console', (m) => {
    if (m.type() === 'error' && !skip(m.text())) problems.push(`console error: ${m.text()}`);
  });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('requestfailed', (r) => {
    const s = `request failed: ${r.url()} (${r.failure()?.errorText})`;
    // The page closes its EventSource on the end event (and on unload): when that beats the
    // server's own close, chromium reports the stream request as aborted. Not a problem; a
    // stream that never delivered shows in the tests' row and state checks instead.
    if (/\/stream$/.test(r.url()) && r.failure()?.errorText === 'net::ERR_ABORTED') return;
    if (!skip(s)) problems.push(s);
  });
  page.on('response', (r) => {
    const s = `HTTP ${r.status()}: ${r.url()}`;
    if (r.status() >= 400 && !skip(s)) problems.push(s);
  });
  return problems;
}

export function pamctlHelp(sub) {
  if (!fs.existsSync(PAMCTL)) return null;
  const r = spawnSync(PAMCTL, [sub, '--help'], { encoding: 'utf8' });
  return (r.stdout || '') + (r.stderr || '');
}

// Runs pamctl to completion; returns {status, stdout, stderr, ms}.
export function pamctl(args, opts = {}) {
  const t0 = Date.now();
  const r = spawnSync(PAMCTL, args, { encoding: 'utf8', cwd: root, maxBuffer: 64 << 20, ...opts });
  return { status: r.status, signal: r.signal, stdout: r.stdout, stderr: r.stderr, ms: Date.now() - t0, error: r.error };
}

// Pixels of a panel's canvases that are of a saturated colour (the series: the grid, axes and
// text are grey), counted in the page on every other pixel of every other line.
export async function seriesPixels(page, testid) {
  return (await seriesPixelsOf(page, [testid]))[testid];
}

export async function seriesPixelsOf(page, testids) {
  return page.evaluate((ids) => {
    const out = {};
    for (const id of ids) {
      const el = document.querySelector(`[data-testid="${id}"]`);
      let n = 0;
      for (const c of el ? el.querySelectorAll('canvas') : []) {
        if (!c.width || !c.height) continue;
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const line = 4 * c.width;
        for (let y = 0; y < c.height; y += 2)
          for (let i = y * line; i < (y + 1) * line; i += 8) {
            if (d[i + 3] < 128) continue;
            const mx = Math.max(d[i], d[i + 1], d[i + 2]);
            const mn = Math.min(d[i], d[i + 1], d[i + 2]);
            if (mx - mn > 60) n++;
          }
      }
      out[id] = el ? n : null;
    }
    return out;
  }, testids);
}

export const scopeState = (page) => page.evaluate(() => ({ ...window.scopeState }));

export async function waitFor(fn, { timeout = 10000, interval = 100, what = 'a condition' } = {}) {
  const t0 = Date.now();
  let last;
  for (;;) {
    last = await fn();
    if (last) return last;
    if (Date.now() - t0 > timeout) throw new Error(`timed out after ${timeout} ms waiting for ${what}`);
    await new Promise((r) => setTimeout(r, interval));
  }
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// promise's value, or null after ms (the timer does not keep the process alive after)
export function within(promise, ms) {
  let timer;
  const t = new Promise((r) => (timer = setTimeout(() => r(null), ms)));
  return Promise.race([promise, t]).finally(() => clearTimeout(timer));
}

// Rows in a log.csv (the header not counted).
export function csvRows(file) {
  const text = fs.readFileSync(file, 'utf8');
  let n = 0;
  for (let i = text.indexOf('\n'); i >= 0; i = text.indexOf('\n', i + 1)) n++;
  if (text.length && !text.endsWith('\n')) n++;
  return n - 1;
}
