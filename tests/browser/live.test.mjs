// The live scope against the REAL server: `pamctl run SCENARIO --pace 1 --live --port 0` prints
// "live scope: http://127.0.0.1:PORT/" on stderr and serves web/ with /meta and /stream while the
// run goes on. Skipped (and said so) while `pamctl run --help` does not list --live.
// Two runs at once, 8 s each (the scenarios with simulation.duration set to 8 s in a copy):
// scenarios/rig-pressure-valve.yaml (rows arrive, the panels are drawn, closing the page mid-run
// leaves the run whole) and scenarios/faults/encoder-stuck.yaml (the fault diagnosis goes to the safe
// state at t = 6.036 s: the SAFE STATE banner).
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
function startLive(scenario, out, extra = [], { plots = false } = {}) {
  const args = ['run', scenario, '--pace', '1', '--live', '--port', '0', ...(plots ? [] : ['--no-plots']), '-q', '-o', out, ...extra];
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

  it('a fault run, watched to the end: a drag zooms and pauses; the SAFE STATE banner overlays (the first plot does not move), states the reason and the time once; finishing, then ended; after pamctl exits the page keeps its data', { skip }, async (t) => {
    const out = path.join(dir, 'fault');
    // with plots: writing the results takes seconds (gnuplot), the "finishing" state shows meanwhile
    const run = startLive(shortScenario('scenarios/faults/encoder-stuck.yaml', 'fault-encoder-stuck'), out, [], { plots: true });
    const url = await run.url;
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    await waitFor(async () => (await scopeState(page)).rows > 10, { timeout: 10000, what: 'rows' });
    const firstPlot = () => page.$eval('[data-testid="panel-joint-1"] canvas', (el) => {
      const r = el.getBoundingClientRect();
      return { x: r.x, y: r.y, width: r.width, height: r.height };
    });
    const before = await firstPlot();

    // A drag while live: every panel zooms to it and the view pauses, visibly; frames that come
    // after do not undo it; Resume follows the run again.
    const over = await page.$eval('[data-testid="panel-joint-1"] .u-over', (el) => {
      const r = el.getBoundingClientRect();
      return { x: r.x, y: r.y, w: r.width, h: r.height };
    });
    await page.mouse.move(over.x + over.w * 0.2, over.y + over.h / 2);
    await page.mouse.down();
    await page.mouse.move(over.x + over.w * 0.5, over.y + over.h / 2, { steps: 10 });
    await page.mouse.up();
    const z = await scopeState(page);
    assert.equal(z.zoomed, true, 'the drag zoomed');
    assert.equal(z.paused, true, 'and paused');
    assert.ok(z.zoom.max > z.zoom.min, JSON.stringify(z.zoom));
    assert.equal(await visible(page, 'view-state'), true, 'the view says so');
    assert.match(await page.$eval('[data-testid="view-state"]', (el) => el.textContent), /paused — zoomed/);
    assert.equal(await page.$eval('[data-testid="pause"]', (el) => el.textContent), 'Resume');
    const rows0 = z.rows;
    await waitFor(async () => (await scopeState(page)).rows > rows0 + 30, { timeout: 5000, what: 'rows while zoomed' });
    await sleep(300); // frames came: the zoom stays
    for (const p of await page.evaluate(() => window.scopePanels())) {
      assert.equal(p.xMin, z.zoom.min, `${p.id} keeps the zoom's start`);
      assert.equal(p.xMax, z.zoom.max, `${p.id} keeps the zoom's end`);
    }
    await page.screenshot({ path: artifact('scope-zoomed.png'), fullPage: true });
    await page.click('[data-testid="pause"]'); // Resume
    const r = await scopeState(page);
    assert.equal(r.paused, false);
    assert.equal(r.zoomed, false);
    assert.equal(await visible(page, 'view-state'), false);
    await waitFor(async () => {
      const [p] = await page.evaluate(() => window.scopePanels());
      const s = await scopeState(page);
      return p.xMax >= s.lastT - 0.5 && p.xMax > z.zoom.max;
    }, { timeout: 5000, what: 'the view following the run again' });

    await waitFor(() => visible(page, 'safe-banner'), { timeout: (DURATION + 10) * 1000, what: 'the SAFE STATE banner' });
    const s = await scopeState(page);
    assert.equal(s.safe, true);
    t.diagnostic(`banner at page t = ${s.lastT}: ${s.safeReason} (t = ${s.safeTime})`);
    assert.deepEqual(await firstPlot(), before, 'the banner overlays: the first plot has not moved');
    const reason = await page.$eval('[data-testid="safe-reason"]', (el) => el.innerText.trim());
    assert.ok(reason.length > 3, `a reason: "${reason}"`);
    const bannerText = await page.$eval('[data-testid="safe-banner"]', (el) => el.innerText);
    assert.equal((bannerText.match(/\bt\s*=/g) || []).length, 1, `the time once: "${bannerText}"`);
    assert.match(await page.$eval('[data-testid="safe-time"]', (el) => el.innerText), /^at t = \d+\.\d{3} s$/);
    assert.ok(Math.abs(s.safeTime - 6.036) < 0.05, `the supervisor's time ${s.safeTime}`);
    await sleep(300);
    await page.screenshot({ path: artifact('scope-safe.png'), fullPage: true });

    // After the last row: finishing (results being written), then the end; the badge and the
    // controls follow.
    await waitFor(async () => (await scopeState(page)).finishing, { timeout: (DURATION + 10) * 1000, what: 'finishing' });
    const f = await scopeState(page);
    assert.equal(f.finishing, 'writing results');
    assert.ok(Math.abs(f.lastT - DURATION) < 1e-9, `the last row has come: t = ${f.lastT}`);
    await waitFor(async () => (await scopeState(page)).ended, { timeout: 60000, what: 'the end event' });
    const end = await scopeState(page);
    t.diagnostic(`end: ${end.status}, ${end.rows} rows, t = ${end.lastT}; badge ${end.history.join(' -> ')}`);
    assert.deepEqual(end.history, ['live', 'finishing', 'ended'], 'live, then finishing, then ended');
    assert.equal(await page.$eval('[data-testid="mode"]', (el) => el.textContent), 'ended');
    assert.equal(await page.$$eval('.badge.live', (els) => els.length), 0, 'no LIVE badge');
    assert.equal(await page.$eval('[data-testid="pause"]', (el) => el.disabled), true, 'Pause disabled');
    assert.match(end.connection, /^ended: safe state/);

    const e = await within(run.exited, 60000);
    assert.ok(e, 'pamctl exits by itself');
    assert.equal(e.code, 0, `pamctl exit ${e.code ?? e.signal}; stderr: ${e.stderr}`);
    assert.equal(csvRows(path.join(out, 'log.csv')), expectedRows(out));
    // pamctl is gone: the open page keeps its data, stays where it is and says the run is over
    const times = await page.evaluate(() => window.scopeTimes().length);
    await sleep(1500);
    const gone = await scopeState(page);
    assert.equal(page.url(), url, 'the page did not navigate');
    assert.equal(gone.rows, end.rows, 'the rows are kept');
    assert.equal(await page.evaluate(() => window.scopeTimes().length), times);
    assert.equal(gone.over, true);
    assert.doesNotMatch(gone.connection, /reconnecting|disconnected/);
    assert.match(await page.$eval('[data-testid="note"]', (el) => el.textContent), /the run is over/);
    const px = await seriesPixelsOf(page, ['panel-joint-1']);
    assert.ok(px['panel-joint-1'] > 50, 'the plots still show the run');
    await page.screenshot({ path: artifact('scope-ended.png'), fullPage: true });
    assert.deepEqual(problems, []);
    await page.close();
  });
});
