// Page tests: web/scope.html in headless chromium against the MOCK scope server
// (mock-scope-server.mjs), fed with real logs that $PAMCTL writes here. They test the page, not
// the C++ server: that is live.test.mjs.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { startMockServer } from './mock-scope-server.mjs';
import { launch, watch, pamctl, PAMCTL, root, tmpdir, artifact, scopeState, seriesPixels, seriesPixelsOf, waitFor, sleep } from './helpers.mjs';

const RIG_PANELS = ['joint-1', 'joint-2', 'e', 's', 'command', 'pressures'];
const SERVED = new Set(['/', '/scope.js', '/scope.css', '/uPlot.iife.min.js', '/uPlot.min.css', '/meta', '/stream', '/log.csv']);
let browser, dir;
const logs = {};

before(async () => {
  assert.ok(fs.existsSync(PAMCTL), `no pamctl at ${PAMCTL}: build it, or set PAMCTL`);
  dir = tmpdir('page');
  // real logs: the PAM rig with pressure regulators (plant.P_* columns), a fault whose supervisor
  // goes to the safe state at t = 6.036 s (the fault diagnosis), and the paper's plant (no pressures, tau commands)
  const runs = {
    rig: [path.join(root, 'scenarios/rig-pressure-valve.yaml')],
    fault: [path.join(root, 'scenarios/faults/encoder-stuck.yaml')],
    paper: ['paper-steps'],
  };
  for (const [k, args] of Object.entries(runs)) {
    const out = path.join(dir, k);
    const r = pamctl(['run', ...args, '-o', out, '--no-plots', '-q']);
    assert.equal(r.status, 0, `pamctl run ${args.join(' ')}: ${r.stderr}`);
    logs[k] = path.join(out, 'log.csv');
  }
  browser = await launch();
});

after(async () => {
  await browser?.close();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

async function open(server, query = '', watchOpts) {
  const page = await browser.newPage();
  const problems = watch(page, watchOpts);
  await page.goto(server.url + query, { waitUntil: 'load' });
  return { page, problems };
}

// every panel has a canvas with the series drawn on it (coloured pixels: grid and text are grey)
async function drawn(page, ids) {
  const px = await seriesPixelsOf(page, ids.map((id) => `panel-${id}`));
  for (const id of ids) assert.ok(px[`panel-${id}`] > 50, `panel ${id}: ${px[`panel-${id}`]} coloured pixels sampled`);
}

const visible = (page, testid) =>
  page.$eval(`[data-testid="${testid}"]`, (el) => !el.hidden && el.offsetHeight > 0 && getComputedStyle(el).display !== 'none');

test('page (mock server), live: rows arrive, t advances, one drawn panel per signal group, status and loop timing', async () => {
  // joined at t = 12 s: the first frame carries the 10 s history (10001 rows)
  const server = await startMockServer({ log: logs.rig, mode: 'live', startAt: 12, scenario: 'rig-pressure-valve' });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).frames > 2, { what: 'frames' });
    const a = await scopeState(page);
    await sleep(2000);
    const b = await scopeState(page);
    assert.equal(a.mode, 'live');
    assert.ok(a.rows >= 10001, `the history: ${a.rows} rows in the first frames`);
    assert.ok(b.rows > a.rows + 1000, `rows ${a.rows} -> ${b.rows}`);
    assert.ok(b.lastT > a.lastT + 1.0, `lastT ${a.lastT} -> ${b.lastT}`);
    assert.ok(b.frames > a.frames + 30, `frames ${a.frames} -> ${b.frames}`);
    assert.equal(b.safe, false);
    assert.equal(b.ended, false);
    assert.equal(b.connection, 'live');
    assert.deepEqual(b.panels, RIG_PANELS);
    await drawn(page, RIG_PANELS);
    // the 10 s window: the newest 10 s
    const [j1] = await page.evaluate(() => window.scopePanels());
    assert.deepEqual(j1.series, ['q1', 'qd1']);
    assert.ok(j1.xMax >= b.lastT - 0.5 && j1.xMax - j1.xMin >= 9.99, JSON.stringify(j1));
    const status = await page.$eval('[data-testid="status"]', (el) => el.innerText);
    assert.match(status, /rig-pressure-valve/);
    assert.match(status, /eafsmc/);
    assert.match(status, /live/);
    const loop = await page.$eval('[data-testid="loop-timing"]', (el) => el.innerText);
    assert.match(loop, /p99 14\.2 µs/);
    assert.match(loop, /max 41\.7 µs/);
    assert.match(loop, /overruns 0/);
    assert.equal(await visible(page, 'safe-banner'), false);
    await page.screenshot({ path: artifact('page-live.png'), fullPage: true });
    assert.deepEqual(problems, []);
    for (const r of server.requests) assert.ok(SERVED.has(r), `the page asked for ${r}`);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), live: pause stops drawing while rows keep arriving; the window selector; the signal picker', async () => {
  const server = await startMockServer({ log: logs.rig, mode: 'live', startAt: 1 });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).draws > 1, { what: 'a draw' });
    await page.click('[data-testid="pause"]');
    const a = await scopeState(page);
    await sleep(1000);
    const b = await scopeState(page);
    assert.equal(b.draws, a.draws, 'no draw while paused');
    assert.ok(b.rows > a.rows + 500, `rows while paused ${a.rows} -> ${b.rows}`);
    assert.equal(await page.$eval('[data-testid="pause"]', (el) => el.textContent), 'Resume');
    await page.click('[data-testid="pause"]');
    await waitFor(async () => (await scopeState(page)).draws > b.draws, { what: 'a draw after resume' });

    await page.select('[data-testid="window"]', '2');
    await sleep(300);
    let [j1] = await page.evaluate(() => window.scopePanels());
    assert.ok(Math.abs(j1.xMax - j1.xMin - 2) < 0.05, `2 s window: ${JSON.stringify(j1)}`);
    await page.select('[data-testid="window"]', '0');
    await sleep(300);
    [j1] = await page.evaluate(() => window.scopePanels());
    assert.ok(j1.xMin <= 0.01, `all: from t = 0: ${JSON.stringify(j1)}`);

    // a column of no group goes to "other"; unpicking one takes it out of its panel
    await page.click('[data-testid="signal-picker"] summary');
    await page.click('[data-testid="pick-meas.q1"]');
    await page.click('[data-testid="pick-qd1"]');
    await sleep(300);
    const ps = await page.evaluate(() => window.scopePanels());
    const other = ps.find((p) => p.id === 'other');
    assert.ok(other, JSON.stringify(ps.map((p) => p.id)));
    assert.deepEqual(other.series, ['meas.q1']);
    assert.deepEqual(ps.find((p) => p.id === 'joint-1').series, ['q1']);
    assert.ok((await seriesPixels(page, 'panel-other')) > 25);
    await page.click('[data-testid="pick-meas.q1"]');
    await sleep(200);
    assert.equal(await page.$('[data-testid="panel-other"]'), null);
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), live: a frame with supervisor.safe shows the SAFE STATE banner with reason and time', async () => {
  const reason = 'stale measurement: joint 2 reading unchanged for 0.5 s';
  // held at t = 6 s (pace 0) until the page has shown the run without the banner
  const server = await startMockServer({ log: logs.fault, mode: 'live', startAt: 6, pace: 0, safeReason: reason, scenario: 'fault-encoder-stuck' });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).frames > 2, { what: 'frames' });
    assert.equal((await scopeState(page)).safe, false);
    assert.equal(await visible(page, 'safe-banner'), false);
    server.setPace(1);
    await waitFor(() => visible(page, 'safe-banner'), { timeout: 8000, what: 'the banner' });
    const s = await scopeState(page);
    assert.equal(s.safe, true);
    const text = await page.$eval('[data-testid="safe-banner"]', (el) => el.innerText);
    assert.match(text, /SAFE STATE/);
    assert.ok(text.includes(reason), text);
    assert.match(text, /at t = 6\.036 s/);
    const bg = await page.$eval('[data-testid="safe-banner"]', (el) => getComputedStyle(el).backgroundColor);
    assert.equal(bg, 'rgb(179, 38, 30)');
    await sleep(300);
    await page.screenshot({ path: artifact('page-safe.png'), fullPage: true });
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), live: the end event ends the view, and the page does not reconnect', async () => {
  // a reconnect would come 200 ms after the stream closed
  const server = await startMockServer({ log: logs.rig, mode: 'live', startAt: 19.2, retryMs: 200 });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).ended, { timeout: 5000, what: 'the end event' });
    const s = await scopeState(page);
    assert.equal(s.connection, 'ended: ok');
    assert.equal(s.status, 'ok');
    assert.equal(s.lastT, 20);
    await sleep(1000);
    assert.equal(server.requests.filter((r) => r === '/stream').length, 1, 'no reconnect after the end');
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), live: pamctl gone without an end event: the page stops reconnecting, keeps its rows and says the run is over', async () => {
  const server = await startMockServer({ log: logs.rig, mode: 'live', startAt: 5, retryMs: 200 });
  let closed = false;
  try {
    // the stream's and /meta's failures once the server is gone are expected, nothing else
    const { page, problems } = await open(server, '', { ignore: [/\/stream|\/meta|ERR_CONNECTION_REFUSED/] });
    await waitFor(async () => (await scopeState(page)).rows > 100, { timeout: 5000, what: 'rows' });
    await server.close(); // as pamctl exiting (or killed) without the end event
    closed = true;
    await waitFor(async () => (await scopeState(page)).over, { timeout: 10000, what: 'the run over on the page' });
    const a = await scopeState(page);
    assert.equal(a.connection, 'pamctl exited');
    assert.equal(a.ended, false, 'no end event came');
    assert.deepEqual(a.history, ['live', 'ended']);
    assert.equal(await page.$eval('[data-testid="pause"]', (el) => el.disabled), true);
    assert.match(await page.$eval('[data-testid="note"]', (el) => el.textContent), /the run is over/);
    await sleep(1500);
    const b = await scopeState(page);
    assert.equal(b.rows, a.rows, 'the rows are kept');
    assert.equal(b.connection, 'pamctl exited', 'and it stays so: no reconnecting');
    assert.equal(page.url(), server.url, 'the page did not navigate');
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    if (!closed) await server.close();
  }
});

test('page (mock server), live: after a broken stream the page reconnects, and the history sent again is not held twice', async () => {
  const server = await startMockServer({ log: logs.rig, mode: 'live', startAt: 3, retryMs: 200 });
  try {
    const { page, problems } = await open(server, '', { ignore: [/\/stream/, /ERR_/] });
    await waitFor(async () => (await scopeState(page)).frames > 5, { what: 'frames' });
    server.dropStreams();
    await waitFor(async () => server.requests.filter((r) => r === '/stream').length === 2, { what: 'a reconnect' });
    const f = (await scopeState(page)).frames;
    await waitFor(async () => (await scopeState(page)).frames > f + 10, { what: 'frames after the reconnect' });
    const [s, ts] = await page.evaluate(() => [{ ...window.scopeState }, window.scopeTimes()]);
    assert.equal(s.connection, 'live');
    assert.equal(ts.length, s.rows);
    for (let i = 1; i < ts.length; i++) assert.ok(ts[i] > ts[i - 1], `t not increasing at row ${i}: ${ts[i - 1]}, ${ts[i]}`);
    assert.equal(ts[0], 0);
    assert.equal(s.rows, Math.round(s.lastT / 0.001) + 1, 'every row from t = 0 once');
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), live: the buffer stays bounded (?maxRows) while rows keep arriving', async () => {
  const server = await startMockServer({ log: logs.rig, mode: 'live', pace: 8 });
  try {
    const { page, problems } = await open(server, '?maxRows=2000');
    await waitFor(async () => (await scopeState(page)).rows > 8000, { timeout: 8000, what: '8000 rows' });
    const s = await scopeState(page);
    assert.equal(s.maxRows, 2000);
    assert.ok(s.buffered <= 2000 * 1.25 + 16 && s.buffered >= 2000, `buffered ${s.buffered}`);
    const [j1] = await page.evaluate(() => window.scopePanels());
    assert.ok(j1.points > 0);
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), offline: GET /log.csv, every row, the banner from the loop.safe column', async () => {
  const server = await startMockServer({ log: logs.fault, mode: 'offline', scenario: 'fault-encoder-stuck' });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).ended, { what: 'the log loaded' });
    const s = await scopeState(page);
    assert.equal(s.mode, 'offline');
    assert.equal(s.rows, 20001);
    assert.equal(s.lastT, 20);
    assert.equal(s.safe, true);
    assert.ok(Math.abs(s.safeTime - 6.036) < 1e-9, String(s.safeTime));
    assert.equal(await visible(page, 'safe-banner'), true);
    assert.match(await page.$eval('[data-testid="safe-banner"]', (el) => el.innerText), /SAFE STATE[\s\S]*loop\.safe[\s\S]*at t = 6\.036 s/);
    assert.deepEqual(s.panels, RIG_PANELS);
    const [j1] = await page.evaluate(() => window.scopePanels());
    assert.ok(j1.xMin <= 0.001 && j1.xMax >= 19.99, `the whole run: ${JSON.stringify(j1)}`);
    await drawn(page, RIG_PANELS);
    assert.equal(await visible(page, 'loop-timing'), false);
    await page.screenshot({ path: artifact('page-offline.png'), fullPage: true });
    // a drag across a plot zooms in on t
    const box = await (await page.$('[data-testid="panel-joint-1"] .u-over')).boundingBox();
    await page.mouse.move(box.x + box.width * 0.25, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await sleep(200);
    const [z] = await page.evaluate(() => window.scopePanels());
    assert.ok(z.xMin > 3 && z.xMax < 12 && z.xMax > z.xMin, `zoomed: ${JSON.stringify(z)}`);
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), offline: a paper run has no pressures panel and its tau commands in "command"', async () => {
  const server = await startMockServer({ log: logs.paper, mode: 'offline', scenario: 'paper-steps', controller: 'smc' });
  try {
    const { page, problems } = await open(server);
    await waitFor(async () => (await scopeState(page)).ended, { what: 'the log loaded' });
    const s = await scopeState(page);
    assert.equal(s.rows, 20001);
    assert.equal(s.safe, false);
    assert.deepEqual(s.panels, ['joint-1', 'joint-2', 'e', 's', 'command']);
    const ps = await page.evaluate(() => window.scopePanels());
    assert.deepEqual(ps.find((p) => p.id === 'command').series, ['tau1', 'tau2']);
    // every panel has its unit; the torque-driven arm's command is in N m
    const titles = await page.$$eval('.panel h2', (hs) => hs.map((h) => h.textContent));
    for (const h of titles) assert.match(h, /\[(rad|rad\/s|N m|V|Pa)\]/, `a unit in "${h}"`);
    assert.ok(titles.some((h) => /^command τ \[N m\]/.test(h)), titles.join(' | '));
    assert.ok(titles.some((h) => /^sliding variable s \[rad\/s\]/.test(h)), titles.join(' | '));
    assert.equal(await visible(page, 'safe-banner'), false);
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});

test('page (mock server), no run to show: "Open log.csv…" reads a local file (FileReader)', async () => {
  const server = await startMockServer({ log: logs.rig, mode: 'static' });
  try {
    // the static server has no /meta: the page says so and waits for a file
    const { page, problems } = await open(server, '', { ignore: [/\/meta\b/, /404 \(Not Found\)/] });
    await waitFor(async () => (await scopeState(page)).connection === 'no server', { what: 'no server' });
    const input = await page.$('[data-testid="file-input"]');
    await input.uploadFile(logs.rig);
    await waitFor(async () => (await scopeState(page)).ended, { what: 'the file loaded' });
    let s = await scopeState(page);
    assert.equal(s.mode, 'file');
    assert.equal(s.rows, 20001);
    assert.equal(s.safe, false);
    assert.deepEqual(s.panels, RIG_PANELS);
    await drawn(page, RIG_PANELS);
    assert.equal(await visible(page, 'safe-banner'), false);
    await page.screenshot({ path: artifact('page-file.png'), fullPage: true });
    // another file replaces it, and its safe state shows
    await input.uploadFile(logs.fault);
    await waitFor(async () => (await scopeState(page)).safe, { what: 'the fault log loaded' });
    s = await scopeState(page);
    assert.equal(s.rows, 20001);
    assert.equal(await visible(page, 'safe-banner'), true);
    assert.deepEqual(server.requests.filter((r) => r === '/stream' || r === '/log.csv'), [], 'no data from the server');
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    await server.close();
  }
});
