// The live scope against the REAL server: `pamctl run SCENARIO --pace 1 --live --port 0` prints
// "live scope: http://127.0.0.1:PORT/" on stderr and serves web/ with /meta and /stream while the
// run goes on. Skipped (and said so) while `pamctl run --help` does not list --live.
// Two runs at once, 8 s each (the scenarios with simulation.duration set to 8 s in a copy):
// scenarios/rig-pressure-valve.yaml (rows arrive, the panels are drawn, closing the page mid-run
// leaves the run whole) and scenarios/faults/encoder-stuck.yaml (the supervisor goes to the safe
// state at t = 6.499 s: the SAFE STATE banner).
import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import {
  launch, watch, pamctlHelp, PAMCTL, root, tmpdir, artifact, scopeState, seriesPixelsOf, waitFor, sleep, within, csvRows,
} from './helpers.mjs';

const DURATION = 8; // s of each run
const help = pamctlHelp('run');
const skip =
  help == null
    ? `no pamctl at ${PAMCTL} (build it, or set PAMCTL)`
    : /--live\b/.test(help)
      ? false
      : `${PAMCTL} run --help does not list --live: the live-scope server has not landed, the real-server test is skipped`;
if (skip) console.log(`live.test.mjs: SKIPPED: ${skip}`);

let browser, dir;
const children = new Set();

// A copy of a scenario with simulation.duration set (the file must not set simulation: itself).
function shortScenario(rel, name) {
  const text = fs.readFileSync(path.join(root, rel), 'utf8');
  assert.doesNotMatch(text, /^simulation:/m, `${rel} sets simulation: itself; the test cannot shorten it`);
  const file = path.join(dir, `${name}.yaml`);
  fs.writeFileSync(file, `${text.replace(/\n*$/, '\n')}simulation:\n  duration: ${DURATION}\n`);
  return file;
}

// Starts pamctl run --live; resolves with the URL it prints, the child and its exit.
function startLive(scenario, out, extra = []) {
  const args = ['run', scenario, '--pace', '1', '--live', '--port', '0', '--no-plots', '-q', '-o', out, ...extra];
  const child = spawn(PAMCTL, args, { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  children.add(child);
  let stderr = '';
  let stdout = '';
  child.stdout.on('data', (d) => (stdout += d));
  const exited = new Promise((resolve) =>
    child.on('exit', (code, signal) => {
      children.delete(child);
      resolve({ code, signal, stderr, stdout });
    }),
  );
  const url = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no "live scope:" line in 15 s; stderr: ${stderr}`)), 15000);
    child.stderr.on('data', (d) => {
      stderr += d;
      const m = /live scope: (http:\/\/127\.0\.0\.1:\d+\/)/.exec(stderr);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    exited.then((e) => {
      clearTimeout(timer);
      reject(new Error(`pamctl exited (${e.code ?? e.signal}) before serving; stderr: ${e.stderr}`));
    });
  });
  return { child, url, exited, args };
}

// rows log.csv must have: duration / period / log_every + 1, from the run's config.yaml
function expectedRows(out) {
  const cfg = fs.readFileSync(path.join(out, 'config.yaml'), 'utf8');
  const sim = /^simulation:\n((?:[ \t]+.*\n?)*)/m.exec(cfg);
  assert.ok(sim, 'config.yaml has a simulation section');
  const num = (k, d) => {
    const m = new RegExp(`^\\s+${k}:\\s*([-+0-9.eE]+)`, 'm').exec(sim[1]);
    return m ? Number(m[1]) : d;
  };
  const duration = num('duration'),
    period = num('period'),
    every = num('log_every', 1);
  return Math.floor(Math.round(duration / period) / every) + 1;
}

const visible = (page, testid) =>
  page.$eval(`[data-testid="${testid}"]`, (el) => !el.hidden && el.offsetHeight > 0 && getComputedStyle(el).display !== 'none');

describe('live scope, real server (pamctl run --live)', { concurrency: true }, () => {
  before(async () => {
    if (skip) return;
    dir = tmpdir('live');
    browser = await launch();
  });
  after(async () => {
    for (const c of children) c.kill('SIGTERM'); // only the runs this test started
    await browser?.close();
    if (dir) fs.rmSync(dir, { recursive: true, force: true });
  });

  it('rows arrive and t advances, the panels are drawn; closing the page mid-run leaves the run whole (exit 0, every row)', { skip }, async (t) => {
    const out = path.join(dir, 'rig');
    const run = startLive(shortScenario('scenarios/rig-pressure-valve.yaml', 'rig-pressure-valve'), out);
    const url = await run.url;
    t.diagnostic(`serving at ${url}`);
    const meta = await (await fetch(url + 'meta')).json();
    assert.equal(meta.mode, 'live');
    assert.equal(meta.signals[0], 't');
    assert.equal(meta.dof, 2);
    assert.ok(meta.period > 0, JSON.stringify(meta));

    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    await waitFor(async () => (await scopeState(page)).frames > 0, { timeout: 10000, what: 'a frame' });
    const a = await scopeState(page);
    await sleep(2000);
    const b = await scopeState(page);
    t.diagnostic(`rows ${a.rows} -> ${b.rows}, t ${a.lastT} -> ${b.lastT}, frames ${a.frames} -> ${b.frames}`);
    assert.equal(b.mode, 'live');
    assert.ok(b.rows > a.rows, `rows grow: ${a.rows} -> ${b.rows}`);
    assert.ok(b.lastT > a.lastT + 1.0, `t advances at pace 1: ${a.lastT} -> ${b.lastT}`);
    assert.equal(b.ended, false, 'still running');
    const panels = ['joint-1', 'joint-2', 'e', 's', 'command', 'pressures'];
    assert.deepEqual(b.panels, panels);
    const px = await seriesPixelsOf(page, panels.map((p) => `panel-${p}`));
    for (const p of panels) assert.ok(px[`panel-${p}`] > 50, `panel ${p}: ${px[`panel-${p}`]} coloured pixels sampled`);
    assert.equal(await page.$$eval('canvas', (cs) => cs.length), panels.length);
    await page.screenshot({ path: artifact('scope.png'), fullPage: true });
    assert.deepEqual(problems, []);
    assert.ok(b.lastT < DURATION - 0.5, `the page is closed mid-run (t = ${b.lastT})`);
    await page.close(); // mid-run: the server's stream to it breaks

    const e = await within(run.exited, (DURATION + 30) * 1000);
    assert.ok(e, 'pamctl exits by itself');
    assert.equal(e.code, 0, `pamctl exit ${e.code ?? e.signal}; stderr: ${e.stderr}`);
    const log = path.join(out, 'log.csv');
    const want = expectedRows(out);
    assert.equal(csvRows(log), want, 'log.csv has every row');
    const header = fs.readFileSync(log, 'utf8').slice(0, 4096).split('\n')[0].split(',');
    assert.deepEqual(meta.signals, header, "/meta's signals are log.csv's columns");
  });

  it('a fault run: the SAFE STATE banner, with the reason and time, once the supervisor goes safe', { skip }, async (t) => {
    const out = path.join(dir, 'fault');
    const run = startLive(shortScenario('scenarios/faults/encoder-stuck.yaml', 'fault-encoder-stuck'), out);
    const url = await run.url;
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    await waitFor(() => visible(page, 'safe-banner'), { timeout: (DURATION + 10) * 1000, what: 'the SAFE STATE banner' });
    const s = await scopeState(page);
    assert.equal(s.safe, true);
    t.diagnostic(`banner at page t = ${s.lastT}: ${s.safeReason} (t = ${s.safeTime})`);
    const reason = await page.$eval('[data-testid="safe-reason"]', (el) => el.innerText.trim());
    assert.ok(reason.length > 3, `a reason: "${reason}"`);
    assert.match(await page.$eval('[data-testid="safe-time"]', (el) => el.innerText), /^at t = \d+\.\d{3} s$/);
    assert.ok(Math.abs(s.safeTime - 6.499) < 0.05, `the supervisor's time ${s.safeTime}`);
    await sleep(300);
    await page.screenshot({ path: artifact('scope-safe.png'), fullPage: true });
    await waitFor(async () => (await scopeState(page)).ended, { timeout: (DURATION + 10) * 1000, what: 'the end event' });
    const end = await scopeState(page);
    t.diagnostic(`end: ${end.status}, ${end.rows} rows, t = ${end.lastT}`);
    assert.deepEqual(problems, []);
    await page.close();
    const e = await within(run.exited, 30000);
    assert.ok(e, 'pamctl exits by itself');
    assert.equal(e.code, 0, `pamctl exit ${e.code ?? e.signal}; stderr: ${e.stderr}`);
    assert.equal(csvRows(path.join(out, 'log.csv')), expectedRows(out));
  });
});
