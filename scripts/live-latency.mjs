// The live scope's cost to the real-time loop (docs/live.md, "What it costs the loop"): the same
// `pamctl rt` run (sim backend, wall clock, 1 kHz) without --live, with --live and no browser,
// with --live and two plain readers of /stream (the server's work, no rendering), and with --live
// and two headless chromium pages watching it (the server and two renderers on the same cores),
// alternated ROUNDS times in one invocation so the four see the same machine. Prints each run's wake-up latency from its
// timing.json and the medians per configuration.
//
//   node scripts/live-latency.mjs [PAMCTL] [SECONDS] [ROUNDS] [PRIORITY]
//   (defaults build/pamctl, 20, 3, 0; PRIORITY > 0 asks for SCHED_FIFO, which needs root)
import { spawn } from 'node:child_process';
import http from 'node:http';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { launch, root, sleep } from '../tests/browser/helpers.mjs';

const pamctl = path.resolve(root, process.argv[2] || 'build/pamctl');
const seconds = Number(process.argv[3] || 20);
const rounds = Number(process.argv[4] || 3);
const priority = String(process.argv[5] || 0);
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'pamctl-live-latency-'));
const scenario = path.join(root, 'scenarios/robustness/nominal.yaml');

function rt(name, live) {
  const out = path.join(tmp, name);
  const args = ['rt', scenario, '--hardware', 'sim', '--duration', String(seconds), '--priority', priority, '-q',
    '-o', out, ...(live ? ['--live', '--live-port', '0'] : [])];
  const child = spawn(pamctl, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  const url = new Promise((resolve) => {
    child.stderr.on('data', (d) => {
      stderr += d;
      const m = /live scope: (http:\/\/127\.0\.0\.1:\d+\/)/.exec(stderr);
      if (m) resolve(m[1]);
    });
  });
  const done = new Promise((resolve, reject) =>
    child.on('exit', (code) => (code === 0 ? resolve(out) : reject(new Error(`pamctl rt exit ${code}: ${stderr}`)))));
  return { url, done };
}

function latency(out) {
  const j = JSON.parse(fs.readFileSync(path.join(out, 'timing.json'), 'utf8'));
  const w = j.wake_up_latency;  // microseconds
  return { p50: w.p50_us, p99: w.p99_us, p999: w.p99_9_us, max: w.max_us };
}

const browser = await launch();
const results = { 'no --live': [], '--live, no browser': [], '--live, 2 stream readers': [], '--live, 2 browsers': [] };

// A reader of /stream that only counts bytes (no parsing, no drawing).
function reader(url) {
  let bytes = 0;
  const req = http.get(new URL('stream', url), (res) => res.on('data', (d) => { bytes += d.length; }));
  req.on('error', () => {});
  return { bytes: () => bytes, close: () => req.destroy() };
}
for (let r = 0; r < rounds; ++r) {
  for (const [name, live, viewers, readers] of [['no --live', false, 0, 0], ['--live, no browser', true, 0, 0],
    ['--live, 2 stream readers', true, 0, 2], ['--live, 2 browsers', true, 2, 0]]) {
    const run = rt(`${r}-${name.replace(/[^a-z0-9]+/g, '-')}`, live);
    const pages = [];
    const streams = [];
    if (readers) {
      const url = await run.url;
      for (let i = 0; i < readers; ++i) streams.push(reader(url));
    }
    if (viewers) {
      const url = await run.url;
      for (let i = 0; i < viewers; ++i) {
        const p = await browser.newPage();
        await p.goto(url, { waitUntil: 'load' });
        pages.push(p);
      }
    }
    const out = await run.done;
    let frames = '';
    if (streams.length) {
      frames = ` (readers got ${streams.map((x) => (x.bytes() / 1e6).toFixed(1)).join(', ')} MB)`;
      streams.forEach((x) => x.close());
    }
    if (pages.length) {
      await sleep(200);
      frames = ` (pages got ${(await Promise.all(pages.map((p) => p.evaluate(() => window.scopeState.frames)))).join(', ')} frames)`;
      await Promise.all(pages.map((p) => p.close()));
    }
    const l = latency(out);
    results[name].push(l);
    console.log(`round ${r + 1}, ${name}: p50 ${l.p50.toFixed(1)} us, p99 ${l.p99.toFixed(1)} us, ` +
      `p99.9 ${l.p999.toFixed(1)} us, max ${l.max.toFixed(1)} us${frames}`);
  }
}
await browser.close();
const median = (v) => [...v].sort((a, b) => a - b)[Math.floor(v.length / 2)];
console.log(`\nmedians over ${rounds} rounds of ${seconds} s at 1 kHz (pamctl rt, sim backend, priority ${priority}):`);
console.log('| configuration | p50 [us] | p99 [us] | p99.9 [us] | max [us] |');
console.log('|---|---:|---:|---:|---:|');
for (const [name, v] of Object.entries(results)) {
  const f = (k) => median(v.map((x) => x[k])).toFixed(1);
  console.log(`| ${name} | ${f('p50')} | ${f('p99')} | ${f('p999')} | ${f('max')} |`);
}
fs.rmSync(tmp, { recursive: true, force: true });
