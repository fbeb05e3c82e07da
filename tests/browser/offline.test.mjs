// The offline scope against the REAL server: `pamctl scope RUN --port 0` over finished runs
// (`pamctl run` without --live: copies of scenarios/rig-pressure-valve.yaml, 20 s, and
// scenarios/faults/encoder-stuck.yaml, 8 s). The header names the scenario, controller and period
// from the run's config.yaml; the SAFE STATE banner gives the supervisor's reason from
// metrics.json; a 2 s zoom of the 20 s log, with the page's buffer thinned (?maxRows=1000), is
// read again from the server (GET /log.csv?t0&t1) and drawn at least at the log's own density.
import { describe, it, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { launch, watch, pamctl, pamctlHelp, PAMCTL, root, tmpdir, artifact, scopeState, waitFor } from './helpers.mjs';

const help = pamctlHelp('scope');
const skip = help == null ? `no pamctl at ${PAMCTL} (build it, or set PAMCTL)` : false;
if (skip) console.log(`offline.test.mjs: SKIPPED: ${skip}`);

let browser, dir;
const children = new Set();

function scenarioCopy(rel, name, duration) {
  const text = fs.readFileSync(path.join(root, rel), 'utf8');
  assert.doesNotMatch(text, /^simulation:/m, `${rel} sets simulation: itself`);
  const file = path.join(dir, `${name}.yaml`);
  fs.writeFileSync(file, `${text.replace(/\n*$/, '\n')}simulation:\n  duration: ${duration}\n`);
  return file;
}

function runTo(rel, name, duration) {
  const out = path.join(dir, name);
  const r = pamctl(['run', scenarioCopy(rel, name, duration), '--no-plots', '-q', '-o', out]);
  assert.equal(r.status, 0, `pamctl run ${name}: ${r.stderr}`);
  return out;
}

// `pamctl scope DIR --port 0`: resolves with the URL it prints.
function startScope(run) {
  const child = spawn(PAMCTL, ['scope', run, '--port', '0'], { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  children.add(child);
  child.on('exit', () => children.delete(child));
  let stderr = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no URL from pamctl scope in 10 s: ${stderr}`)), 10000);
    child.stderr.on('data', (d) => {
      stderr += d;
      const m = /(http:\/\/127\.0\.0\.1:\d+\/)/.exec(stderr);
      if (m) {
        clearTimeout(timer);
        resolve(m[1]);
      }
    });
    child.on('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`pamctl scope exited (${code}): ${stderr}`));
    });
  });
}

// config.yaml's name, controller type and period (top-level keys as pamctl writes them)
function config(run) {
  const cfg = fs.readFileSync(path.join(run, 'config.yaml'), 'utf8');
  const name = /^name:\s*(.+)$/m.exec(cfg)[1].trim();
  const ctrl = /^controller:\n(?:[ \t]+.*\n)*?[ \t]+type:\s*(\S+)/m.exec(cfg)[1];
  const sim = /^simulation:\n((?:[ \t]+.*\n?)*)/m.exec(cfg)[1];
  const period = Number(/^\s+period:\s*([-+0-9.eE]+)/m.exec(sim)[1]);
  return { name, ctrl, period };
}

async function openLoaded(url) {
  const page = await browser.newPage();
  const problems = watch(page);
  await page.goto(url, { waitUntil: 'load' });
  await waitFor(async () => (await scopeState(page)).connection === 'loaded', { timeout: 20000, what: 'the log loaded' });
  return { page, problems };
}

// drags on panel-joint-1 from t = a to t = b (the x scale as drawn)
async function dragTo(page, a, b) {
  const [p] = await page.evaluate(() => window.scopePanels());
  const box = await page.$eval('[data-testid="panel-joint-1"] .u-over', (el) => {
    const r = el.getBoundingClientRect();
    return { x: r.x, y: r.y, w: r.width, h: r.height };
  });
  const px = (t) => box.x + ((t - p.xMin) / (p.xMax - p.xMin)) * box.w;
  await page.mouse.move(px(a), box.y + box.h / 2);
  await page.mouse.down();
  await page.mouse.move(px(b), box.y + box.h / 2, { steps: 10 });
  await page.mouse.up();
}

describe('offline scope, real server (pamctl scope RUN)', { concurrency: true }, () => {
  let rig, fault;
  before(async () => {
    if (skip) return;
    dir = tmpdir('offline');
    rig = runTo('scenarios/rig-pressure-valve.yaml', 'rig-20s', 20);
    fault = runTo('scenarios/faults/encoder-stuck.yaml', 'fault-8s', 8);
    browser = await launch();
  });
  after(async () => {
    for (const c of children) c.kill('SIGINT'); // only the scopes this test started
    await browser?.close();
    if (dir) fs.rmSync(dir, { recursive: true, force: true });
  });

  it('the header names the scenario, controller and period from config.yaml; a 2 s zoom of a 20 s log is drawn at least at the log\'s own density', { skip }, async (t) => {
    const url = await startScope(rig);
    const cfg = config(rig);
    const { page, problems } = await openLoaded(url + '?maxRows=1000');
    const text = (id) => page.$eval(`[data-testid="${id}"]`, (el) => el.textContent.trim());
    assert.equal(await text('scenario'), cfg.name, 'scenario from config.yaml (not the folder name)');
    assert.equal(await text('controller'), cfg.ctrl, 'controller from config.yaml');
    assert.equal(await page.$eval('#period', (el) => el.textContent), `${+(cfg.period * 1000).toPrecision(4)} ms`);
    const s0 = await scopeState(page);
    assert.ok(s0.buffered <= 1000 && s0.buffered > 500, `the page holds a thinned log: ${s0.buffered} rows`);

    // the log's rows in [a, b], read from the file
    const log = fs.readFileSync(path.join(rig, 'log.csv'), 'utf8').split('\n').slice(1).filter(Boolean).map((l) => +l.split(',', 1)[0]);
    assert.ok(Math.abs(log[log.length - 1] - 20) < 1e-9, 'a 20 s log');
    await dragTo(page, 9, 11);
    await waitFor(async () => (await scopeState(page)).zoomSource === 'server', { timeout: 10000, what: 'the window from the server' }).catch(async (e) => {
      throw new Error(`${e.message}: ${JSON.stringify(await scopeState(page))} ${JSON.stringify(await page.evaluate(() => window.scopePanels()))} ${problems.join('; ')}`);
    });
    const s = await scopeState(page);
    assert.equal(s.paused, false, 'offline, a zoom pauses nothing');
    assert.ok(Math.abs(s.zoom.max - s.zoom.min - 2) < 0.1, `a 2 s zoom: ${JSON.stringify(s.zoom)}`);
    assert.match(await text('view-state'), /zoomed: .* s, full resolution from the log/);
    for (const p of await page.evaluate(() => window.scopePanels())) {
      const inLog = log.filter((x) => x >= p.xMin && x <= p.xMax).length;
      t.diagnostic(`${p.id}: ${p.points} points drawn in [${p.xMin.toFixed(3)}, ${p.xMax.toFixed(3)}], the log has ${inLog} rows there`);
      assert.ok(p.points >= inLog, `${p.id}: ${p.points} points drawn, the log has ${inLog} rows in the window`);
    }
    await page.screenshot({ path: artifact('scope-offline-zoomed.png'), fullPage: true });
    await page.click('[data-testid="reset-zoom"]');
    assert.equal((await scopeState(page)).zoomed, false);
    assert.deepEqual(problems, []);
    await page.close();
  });

  it('the SAFE STATE banner gives the supervisor\'s reason and time from metrics.json, not the log column', { skip }, async () => {
    const url = await startScope(fault);
    const metrics = JSON.parse(fs.readFileSync(path.join(fault, 'metrics.json'), 'utf8'));
    assert.equal(metrics.supervisor.safe_state, true);
    const { page, problems } = await openLoaded(url);
    const s = await scopeState(page);
    assert.equal(s.safe, true);
    const reason = await page.$eval('[data-testid="safe-reason"]', (el) => el.textContent);
    assert.doesNotMatch(reason, /loop\.safe = 1/);
    assert.ok(metrics.supervisor.fault.startsWith(reason.slice(0, 12)), `"${reason}" is metrics.json's "${metrics.supervisor.fault}"`);
    assert.equal(s.safeTime, metrics.supervisor.safe_state_time_s);
    const banner = await page.$eval('[data-testid="safe-banner"]', (el) => el.innerText);
    assert.equal((banner.match(/\bt\s*=/g) || []).length, 1, `the time once: "${banner}"`);
    assert.deepEqual(problems, []);
    await page.close();
  });
});
