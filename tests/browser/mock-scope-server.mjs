// A stand-in for pamctl's live-scope server, for the page tests (page.test.mjs) and for working
// on web/ without the C++ side. It speaks the protocol of issue 22 from a real log.csv:
//   GET /meta      {"mode", "scenario", "controller", "dof", "period", "rate_hz", "frame_hz", "signals"}
//   GET /stream    (live) Server-Sent Events: "frame" {seq, rows, loop, supervisor, finishing} at frame_hz,
//                  then "end" (the last frame says "finishing": "writing results")
//   GET /log.csv   (offline) the log itself; ?t0=A&t1=B: the rows of [A, B] and one either side
//   GET /, /scope.js, /scope.css (web/), /uPlot.iife.min.js, /uPlot.min.css (web/node_modules/uplot/dist)
// The "run" is the log replayed against the wall clock (times pace) from t = startAt at the first
// GET /stream; a client's first frame carries up to historyS seconds of rows before that.
// The supervisor goes safe at the first row whose loop.safe is 1 (or at safeAt), with safeReason.
// mode "static" serves the page and nothing else (/meta is 404): the page is then a file viewer.
//
// As a program: node tests/browser/mock-scope-server.mjs --log LOG.csv [--mode live|offline|static]
//   [--port 0] [--pace 1] [--start-at 0] [--frame-hz 60] [--scenario NAME] [--controller NAME]
// prints "live scope: http://127.0.0.1:PORT/" on stderr, like pamctl run --live.
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(here, '..', '..');

const logCache = new Map();
export function readLog(file) {
  const st = fs.statSync(file);
  const key = `${file}:${st.mtimeMs}:${st.size}`;
  if (!logCache.has(key)) logCache.set(key, parseLog(file));
  return logCache.get(key);
}

function parseLog(file) {
  const text = fs.readFileSync(file, 'utf8');
  const lines = text.split('\n');
  const signals = lines[0].replace(/\r$/, '').split(',');
  const rows = [];
  for (let i = 1; i < lines.length; i++) {
    const l = lines[i];
    if (!l) continue;
    rows.push(
      l.split(',').map((s) => {
        if (s === '') return null;
        const v = Number(s);
        return Number.isFinite(v) ? v : null; // JSON has no NaN: the server sends null
      }),
    );
  }
  return { signals, rows };
}

export async function startMockServer(opts) {
  const o = {
    mode: 'live',
    port: 0,
    pace: 1,
    startAt: 0,
    frameHz: 60,
    historyS: 10,
    scenario: 'mock',
    controller: 'eafsmc',
    safeReason: null,
    safeAt: null,
    endStatus: 'ok',
    retryMs: null,
    webDir: path.join(repoRoot, 'web'),
    ...opts,
  };
  const uplotDir = o.uplotDir || path.join(o.webDir, 'node_modules', 'uplot', 'dist');
  const { signals, rows } = readLog(o.log);
  const period = rows.length > 1 ? rows[1][0] - rows[0][0] : 0.001;
  let dof = 0;
  for (const s of signals) {
    const m = /^q(\d+)$/.exec(s);
    if (m) dof = Math.max(dof, +m[1]);
  }
  const safeCol = signals.indexOf('loop.safe');
  let safeIndex = -1;
  if (o.safeAt != null) safeIndex = rows.findIndex((r) => r[0] >= o.safeAt);
  else if (safeCol >= 0) safeIndex = rows.findIndex((r) => r[safeCol] >= 0.5);
  const safeReason = o.safeReason || 'mock: loop.safe = 1 in log.csv';
  const meta = {
    mode: o.mode === 'live' ? 'live' : 'offline',
    scenario: o.scenario,
    controller: o.controller,
    dof,
    period: +period.toPrecision(12),
    rate_hz: Math.round(1 / period),
    frame_hz: o.frameHz,
    signals,
  };
  // the run's clock starts at the first GET /stream (so a slow page load does not eat the run)
  let t0 = null;
  let base = o.startAt;
  let pace = o.pace;
  const simNow = () => (t0 == null ? base : base + ((Date.now() - t0) / 1000) * pace);
  const setPace = (p) => {
    if (t0 != null) {
      base = simNow();
      t0 = Date.now();
    }
    pace = p;
  };
  // the index one past the last row whose t <= simNow()
  const rowsUpTo = (t) => {
    let lo = 0,
      hi = rows.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (rows[mid][0] <= t + 1e-9) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  };
  const requests = [];
  const streams = new Set();
  const stats = { framesSent: 0, rowsSent: 0, clients: 0, clientsClosed: 0, ended: 0 };

  const files = {
    '/': [path.join(o.webDir, 'scope.html'), 'text/html; charset=utf-8'],
    '/scope.js': [path.join(o.webDir, 'scope.js'), 'text/javascript; charset=utf-8'],
    '/scope.css': [path.join(o.webDir, 'scope.css'), 'text/css; charset=utf-8'],
    '/uPlot.iife.min.js': [path.join(uplotDir, 'uPlot.iife.min.js'), 'text/javascript; charset=utf-8'],
    '/uPlot.min.css': [path.join(uplotDir, 'uPlot.min.css'), 'text/css; charset=utf-8'],
  };

  function stream(req, res) {
    res.writeHead(200, {
      'Content-Type': 'text/event-stream',
      'Cache-Control': 'no-cache',
      Connection: 'keep-alive',
    });
    if (o.retryMs != null) res.write(`retry: ${o.retryMs}\n\n`); // EventSource's reconnect delay
    stats.clients++;
    if (t0 == null) t0 = Date.now();
    let seq = 0;
    let next = Math.max(0, rowsUpTo(simNow() - o.historyS));
    const entry = { res, timer: null };
    streams.add(entry);
    const loop = { latency_p99_us: 14.2, latency_max_us: 41.7, overruns: 0, dropped_rows: 0, dropped_frames: 0 };
    const send = () => {
      const end = rowsUpTo(simNow());
      const out = rows.slice(next, end);
      next = end;
      const last = end - 1;
      const safe = safeIndex >= 0 && last >= safeIndex;
      const frame = {
        seq: seq++,
        rows: out,
        loop,
        supervisor: {
          safe,
          reason: safe ? safeReason : '',
          time: safe ? rows[safeIndex][0] : null,
        },
        finishing: end >= rows.length ? 'writing results' : null, // as the C++ server after the last row
      };
      res.write(`event: frame\ndata: ${JSON.stringify(frame)}\n\n`);
      stats.framesSent++;
      stats.rowsSent += out.length;
      if (end >= rows.length) {
        res.write(`event: end\ndata: ${JSON.stringify({ status: o.endStatus })}\n\n`);
        stats.ended++;
        clearInterval(entry.timer);
        streams.delete(entry);
        res.end();
      }
    };
    send();
    if (streams.has(entry)) entry.timer = setInterval(send, 1000 / o.frameHz);
    req.on('close', () => {
      if (streams.has(entry)) stats.clientsClosed++;
      clearInterval(entry.timer);
      streams.delete(entry);
    });
  }

  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    requests.push(url.pathname);
    if (req.method !== 'GET' && req.method !== 'HEAD') {
      res.writeHead(405).end();
      return;
    }
    if (files[url.pathname]) {
      const [f, type] = files[url.pathname];
      fs.readFile(f, (err, data) => {
        if (err) res.writeHead(500, { 'Content-Type': 'text/plain' }).end(String(err));
        else res.writeHead(200, { 'Content-Type': type, 'Cache-Control': 'no-store' }).end(data);
      });
      return;
    }
    if (url.pathname === '/meta' && o.mode !== 'static') {
      res.writeHead(200, { 'Content-Type': 'application/json', 'Cache-Control': 'no-store' });
      res.end(JSON.stringify(meta));
      return;
    }
    if (url.pathname === '/stream' && o.mode === 'live') return stream(req, res);
    if (url.pathname === '/log.csv' && o.mode === 'offline' && url.searchParams.has('t0')) {
      // a zoom's window (the C++ server: read_log_window): the rows in [t0, t1] and one either side
      const t0 = Number(url.searchParams.get('t0')), t1 = Number(url.searchParams.get('t1'));
      const text = fs.readFileSync(o.log, 'utf8').split('\n');
      const body = [text[0]];
      let prev = null;
      for (const line of text.slice(1)) {
        if (!line) continue;
        const t = Number(line.slice(0, line.indexOf(',')));
        if (t < t0) prev = line;
        else {
          if (prev) body.push(prev), (prev = null);
          body.push(line);
          if (t > t1) break;
        }
      }
      res.writeHead(200, { 'Content-Type': 'text/csv; charset=utf-8' }).end(body.join('\n') + '\n');
      return;
    }
    if (url.pathname === '/log.csv' && o.mode === 'offline') {
      res.writeHead(200, { 'Content-Type': 'text/csv; charset=utf-8' });
      fs.createReadStream(o.log).pipe(res);
      return;
    }
    res.writeHead(404, { 'Content-Type': 'text/plain' }).end('not found\n');
  });
  await new Promise((resolve) => server.listen(o.port, '127.0.0.1', resolve));
  const port = server.address().port;
  return {
    url: `http://127.0.0.1:${port}/`,
    port,
    meta,
    rows,
    requests,
    stats,
    simNow,
    setPace, // 0 holds the run where it is
    // ends every open stream without "end", as a broken connection would
    dropStreams: () => {
      for (const s of streams) {
        clearInterval(s.timer);
        s.res.destroy();
      }
      streams.clear();
    },
    close: () =>
      new Promise((resolve) => {
        for (const s of streams) {
          clearInterval(s.timer);
          s.res.end();
        }
        streams.clear();
        server.closeAllConnections?.();
        server.close(() => resolve());
      }),
  };
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const a = process.argv.slice(2);
  const opt = {};
  const keys = { '--log': 'log', '--mode': 'mode', '--port': 'port', '--pace': 'pace', '--start-at': 'startAt',
    '--frame-hz': 'frameHz', '--scenario': 'scenario', '--controller': 'controller', '--safe-reason': 'safeReason' };
  for (let i = 0; i < a.length; i += 2) {
    const k = keys[a[i]];
    if (!k) {
      console.error(`mock-scope-server: unknown option ${a[i]}`);
      process.exit(2);
    }
    opt[k] = ['port', 'pace', 'startAt', 'frameHz'].includes(k) ? Number(a[i + 1]) : a[i + 1];
  }
  if (!opt.log) {
    console.error('usage: node tests/browser/mock-scope-server.mjs --log LOG.csv [--mode live|offline|static] [--port 0]');
    process.exit(2);
  }
  const s = await startMockServer(opt);
  console.error(`live scope: ${s.url}`);
  process.on('SIGINT', () => s.close().then(() => process.exit(0)));
  process.on('SIGTERM', () => s.close().then(() => process.exit(0)));
}
