// The live scope's residual panel (issue 34 item 7) against the REAL server. A run with the fault
// diagnosis on has fdi.* columns and /meta sends the run's CUSUM thresholds ("fdi": the
// FdiConfig's encoder / chamber / torque thresholds per fdi.g_* column, and the component names);
// the page plots each statistic over its threshold (1 = the alarm line) and labels the isolation
// from fdi.alarm / fdi.joint. scenarios/faults/valve-stuck.yaml (joint 1's spool stuck at 7 V from
// 6 s; shortened to 10 s), watched through
//   * `pamctl run --live` (the simulation paced at wall-clock speed),
//   * `pamctl rt --hardware sim --live` (the real-time loop, normal scheduling),
//   * `pamctl scope RUN` over the finished run (the thresholds from its metrics.json):
// the panel appears, a chamber statistic crosses 1 and the label says "valve 1". A run without
// the diagnosis (scenarios/rig-pressure-valve.yaml, live and offline) has no residual panel and
// /meta no "fdi". Screenshots scope-fdi.png (the live run after the isolation) and
// scope-fdi-panel.png (the residual panel alone: docs/figures/live-scope-fdi.png).
import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { launch, watch, pamctlHelp, PAMCTL, root, tmpdir, artifact, scopeState, seriesPixelsOf, waitFor, within } from './helpers.mjs';

const DURATION = 10; // s: the valve sticks at 6 s (room for a page that connects late on a busy machine)
const help = pamctlHelp('run');
const skip = help == null ? `no pamctl at ${PAMCTL} (build it, or set PAMCTL)` : false;
if (skip) console.log(`fdi.test.mjs: SKIPPED: ${skip}`);

let browser, dir;
const children = new Set();

function scenarioCopy(rel, name, duration = DURATION) {
  const text = fs.readFileSync(path.join(root, rel), 'utf8');
  assert.doesNotMatch(text, /^simulation:/m, `${rel} sets simulation: itself`);
  const file = path.join(dir, `${name}.yaml`);
  fs.writeFileSync(file, `${text.replace(/\n*$/, '\n')}simulation:\n  duration: ${duration}\n`);
  return file;
}

// Starts pamctl with args; resolves url with the "live scope:" (or scope's) URL it prints.
function serve(args) {
  const child = spawn(PAMCTL, args, { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  children.add(child);
  let stderr = '';
  child.stdout.on('data', () => {});
  const exited = new Promise((resolve) =>
    child.on('exit', (code, signal) => {
      children.delete(child);
      resolve({ code, signal, stderr });
    }),
  );
  const url = new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no URL in 15 s: pamctl ${args.join(' ')}: ${stderr}`)), 15000);
    child.stderr.on('data', (d) => {
      stderr += d;
      const m = /(http:\/\/127\.0\.0\.1:\d+\/)/.exec(stderr);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    exited.then((e) => {
      clearTimeout(timer);
      reject(new Error(`pamctl exited (${e.code ?? e.signal}) before serving: ${e.stderr}`));
    });
  });
  return { child, url, exited };
}

// The chamber statistics (fdi.g_ag<j>, fdi.g_an<j>) over their threshold, largest first.
function chamberPeak(fdi) {
  const ch = Object.entries(fdi.peaks).filter(([c]) => /^fdi\.g_a[gn]\d+$/.test(c));
  assert.ok(ch.length >= 2, `chamber statistics in the panel: ${JSON.stringify(fdi.peaks)}`);
  return ch.sort((a, b) => b[1].peak - a[1].peak)[0];
}

// The page of a run with the diagnosis: the panel, its thresholds as /meta says, the crossing,
// the label. Returns the state it checked.
async function checkValvePanel(page, meta, t, { live }) {
  assert.ok(meta.fdi, `/meta has "fdi": ${JSON.stringify(meta).slice(0, 300)}`);
  assert.equal(meta.fdi.components[2], 'valve');
  const want = { encoder: meta.fdi.threshold.encoder, chamber: meta.fdi.threshold.chamber, torque: meta.fdi.threshold.torque };
  for (const [c, h] of Object.entries(meta.fdi.columns)) {
    const kind = /^fdi\.g_q\d+$/.test(c) ? 'encoder' : /^fdi\.g_a[gn]\d+$/.test(c) ? 'chamber' : 'torque';
    assert.equal(h, want[kind], `${c}'s threshold is the ${kind}'s`);
    assert.ok(meta.signals.includes(c), `${c} is a log column`);
  }
  await waitFor(async () => (await scopeState(page)).panels.includes('fdi'), { timeout: 30000, what: 'the residual panel' });
  const label = () => page.$eval('[data-testid="fdi-isolation"]', (el) => el.textContent);
  // a page that connects after the fault gets the rows before it too (the stream's history); the
  // label and the newest row read together, since frames keep coming between two reads
  const early = await waitFor(
    () =>
      page.evaluate(() => {
        const st = window.scopeState;
        const el = document.querySelector('[data-testid="fdi-isolation"]');
        return st.rows > 0 && el ? { lastT: st.lastT, label: el.textContent } : null;
      }),
    { timeout: 30000, what: 'rows' },
  );
  if (live && early.lastT < 6.0) assert.match(early.label, /no fault isolated/, `before the fault (t = ${early.lastT}): nothing isolated`);
  else t.diagnostic(`the page's first rows reached t = ${early.lastT}: the label before the fault not checked`);
  await waitFor(async () => /isolated: valve 1\b/.test(await label()), {
    timeout: (DURATION + 50) * 1000,
    what: 'the isolation label "valve 1"',
  });
  const fdi = await page.evaluate(() => window.scopeFdi());
  const [col, { peak, threshold }] = chamberPeak(fdi);
  t.diagnostic(`label "${fdi.label}"; largest chamber statistic ${col}: ${peak.toFixed(2)} x its threshold ${threshold}`);
  assert.ok(peak > 1, `a chamber statistic crosses 1: ${col} peaks at ${peak}`);
  assert.equal(threshold, meta.fdi.threshold.chamber);
  assert.equal(fdi.isolation.component, 'valve');
  assert.equal(fdi.isolation.joint, 1);
  assert.ok(fdi.isolation.t >= 6 && fdi.isolation.t < 6.2, `isolated after the onset at 6 s: ${fdi.isolation.t}`);
  // the series drawn are the CUSUM columns, in the log's order; the legend names each threshold
  const panel = (await page.evaluate(() => window.scopePanels())).find((p) => p.id === 'fdi');
  assert.deepEqual(panel.series, meta.signals.filter((c) => c in meta.fdi.columns));
  assert.deepEqual([...panel.series].sort(), Object.keys(fdi.peaks).sort());
  const legend = await page.$$eval('[data-testid="panel-fdi"] .u-legend .u-label', (els) => els.map((e) => e.textContent));
  assert.ok(legend.includes(`${col} / ${threshold}`), `the legend names the threshold: ${legend}`);
  const px = await seriesPixelsOf(page, ['panel-fdi']);
  assert.ok(px['panel-fdi'] > 50, `the residual panel is drawn: ${px['panel-fdi']} coloured pixels sampled`);
  return fdi;
}

describe('the residual panel (fault diagnosis) on the real server', { concurrency: true }, () => {
  before(async () => {
    if (skip) return;
    dir = tmpdir('fdi');
    browser = await launch();
  });
  after(async () => {
    for (const c of children) c.kill('SIGTERM'); // only the runs this test started
    await browser?.close();
    if (dir) fs.rmSync(dir, { recursive: true, force: true });
  });

  it('pamctl run --live, valve stuck: the panel, a chamber statistic past 1, "valve 1"; then pamctl scope over the run', { skip }, async (t) => {
    const out = path.join(dir, 'valve-run');
    const run = serve(['run', scenarioCopy('scenarios/faults/valve-stuck.yaml', 'valve-stuck'), '--pace', '1', '--live', '--port', '0', '--no-plots', '-q', '-o', out]);
    const url = await run.url;
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    await checkValvePanel(page, await (await fetch(url + 'meta')).json(), t, { live: true });
    await page.screenshot({ path: artifact('scope-fdi.png'), fullPage: true });
    await (await page.$('[data-testid="panel-fdi"]')).screenshot({ path: artifact('scope-fdi-panel.png') });
    const e = await within(run.exited, 60000);
    assert.ok(e, 'pamctl exits by itself');
    assert.equal(e.code, 0, `pamctl exit ${e.code ?? e.signal}: ${e.stderr}`);
    const m = JSON.parse(fs.readFileSync(path.join(out, 'metrics.json'), 'utf8'));
    assert.equal(m.fdi.component, 'valve');
    assert.equal(m.fdi.joint, 1);
    assert.deepEqual(problems, []);
    await page.close();

    // the finished run's folder: the thresholds from its metrics.json, the same panel and label
    const scope = serve(['scope', out, '--port', '0']);
    const surl = await scope.url;
    const meta = await (await fetch(surl + 'meta')).json();
    assert.deepEqual(meta.fdi.threshold, m.fdi.threshold, "offline, /meta's thresholds are metrics.json's");
    const off = await browser.newPage();
    const offProblems = watch(off);
    await off.goto(surl, { waitUntil: 'load' });
    await waitFor(async () => (await scopeState(off)).ended, { timeout: 15000, what: 'the log loaded' });
    await checkValvePanel(off, meta, t, { live: false });
    assert.deepEqual(offProblems, []);
    await off.close();
    scope.child.kill('SIGINT');
    assert.ok(await within(scope.exited, 10000), 'pamctl scope exits on SIGINT');
  });

  // The real-time loop at wall-clock time (SCHED_FIFO where granted): an overrun (a late reading,
  // then a skipped period) moves the chamber residuals and can raise a false alarm before the
  // fault (docs/live.md "The residual panel"), so "valve 1 after 6 s" is asserted when timing.json
  // counts no overrun; otherwise the page must say what the run decided (timing.json's "fdi").
  it('pamctl rt --hardware sim --live, valve stuck: the panel and the run\'s isolation (valve 1 when no period was skipped)', { skip }, async (t) => {
    const out = path.join(dir, 'valve-rt');
    const scen = scenarioCopy('scenarios/faults/valve-stuck.yaml', 'valve-stuck-rt');
    const run = serve(['rt', scen, '--hardware', 'sim', '--live', '--live-port', '0', '-q', '-o', out]);
    const url = await run.url;
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    const meta = await (await fetch(url + 'meta')).json();
    assert.ok(meta.fdi && meta.fdi.columns['fdi.g_ag1'] === meta.fdi.threshold.chamber, JSON.stringify(meta.fdi));
    await waitFor(async () => (await scopeState(page)).panels.includes('fdi'), { timeout: 30000, what: 'the residual panel' });
    const e = await within(run.exited, 60000);
    assert.ok(e, 'pamctl rt exits by itself');
    assert.equal(e.code, 0, `pamctl rt exit ${e.code ?? e.signal}: ${e.stderr}`);
    const timing = JSON.parse(fs.readFileSync(path.join(out, 'timing.json'), 'utf8'));
    t.diagnostic(`rt: ${timing.overruns} overruns, ${timing.skipped_periods} periods skipped; the diagnosis: ${timing.fdi.detail}`);
    if (timing.overruns === 0) {
      await checkValvePanel(page, meta, t, { live: false }); // the run is over: the page keeps its rows
    } else {
      t.diagnostic('periods were skipped: the isolation is checked against the run\'s own, not against the fault');
      const fdi = await waitFor(async () => {
        const f = await page.evaluate(() => window.scopeFdi());
        return f && f.isolation ? f : null;
      }, { timeout: 5000, what: 'the isolation on the page' });
      assert.equal(fdi.isolation.component, timing.fdi.component);
      assert.equal(fdi.isolation.joint, timing.fdi.joint);
      assert.ok(fdi.isolation.t >= timing.fdi.isolation_time_s - 1e-9, `${fdi.isolation.t} vs ${timing.fdi.isolation_time_s}`);
      assert.match(fdi.label, new RegExp(`isolated: ${timing.fdi.component} ${timing.fdi.joint}\\b`));
    }
    assert.deepEqual(problems, []);
    await page.close();
  });

  it('a run without the diagnosis: no residual panel, live or offline, and no "fdi" in /meta', { skip }, async () => {
    const scen = scenarioCopy('scenarios/rig-pressure-valve.yaml', 'no-fdi', DURATION);
    assert.doesNotMatch(fs.readFileSync(scen, 'utf8'), /^fdi:/m);
    const out = path.join(dir, 'no-fdi');
    const run = serve(['run', scen, '--pace', '1', '--live', '--port', '0', '--no-plots', '-q', '-o', out]);
    const url = await run.url;
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(url, { waitUntil: 'load' });
    await waitFor(async () => (await scopeState(page)).rows > 10, { timeout: 30000, what: 'rows' });
    const meta = await (await fetch(url + 'meta')).json();
    assert.equal(meta.fdi, undefined);
    assert.ok(!meta.signals.some((c) => c.startsWith('fdi.')), 'no fdi.* columns');
    const s = await scopeState(page);
    assert.deepEqual(s.panels, ['joint-1', 'joint-2', 'e', 's', 'command', 'pressures']);
    assert.equal(s.fdi, null);
    assert.equal(await page.$('[data-testid="panel-fdi"]'), null);
    assert.equal(await page.$('[data-testid="fdi-isolation"]'), null);
    const e = await within(run.exited, 60000);
    assert.equal(e && e.code, 0, `pamctl exit: ${e && e.stderr}`);
    assert.deepEqual(problems, []);
    await page.close();

    const scope = serve(['scope', out, '--port', '0']);
    const surl = await scope.url;
    const off = await browser.newPage();
    await off.goto(surl, { waitUntil: 'load' });
    await waitFor(async () => (await scopeState(off)).ended, { timeout: 15000, what: 'the log loaded' });
    assert.equal((await (await fetch(surl + 'meta')).json()).fdi, undefined);
    assert.ok(!(await scopeState(off)).panels.includes('fdi'));
    await off.close();
    scope.child.kill('SIGINT');
    await within(scope.exited, 10000);
  });
});
