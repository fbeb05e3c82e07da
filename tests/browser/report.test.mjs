// report.html as a reader sees it: the real CLI writes it, headless chromium opens it from disk.
// The cheapest run that writes a report with figures is `pamctl reproduce --noise-only` (the
// noise-robustness study alone: one figure, one table); PAMCTL_REPORT_ARGS replaces those
// arguments, e.g. "--no-campaign --no-noise" for the paper study's 21 figures (slower).
import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { launch, watch, pamctl, PAMCTL, tmpdir, artifact } from './helpers.mjs';

const args = (process.env.PAMCTL_REPORT_ARGS || '--noise-only').split(/\s+/).filter(Boolean);
let browser, dir;

after(async () => {
  await browser?.close();
  if (dir) fs.rmSync(dir, { recursive: true, force: true });
});

test(`report.html of \`pamctl reproduce ${args.join(' ')}\`: figures load, no template leaks, whole tables`, async (t) => {
  assert.ok(fs.existsSync(PAMCTL), `no pamctl at ${PAMCTL}: build it, or set PAMCTL`);
  dir = tmpdir('report');
  const out = path.join(dir, 'out');
  const r = pamctl(['reproduce', ...args, '-q', '-o', out]);
  t.diagnostic(`pamctl reproduce ${args.join(' ')}: ${(r.ms / 1000).toFixed(1)} s`);
  assert.equal(r.status, 0, `pamctl reproduce: ${r.stderr}\n${r.stdout}`);
  const html = path.join(out, 'report.html');
  assert.ok(fs.existsSync(html), 'report.html written');

  browser = await launch();
  const page = await browser.newPage();
  const problems = watch(page);
  const requests = [];
  page.on('request', (q) => requests.push(q.url()));
  await page.goto(pathToFileURL(html).href, { waitUntil: 'load' });

  const imgs = await page.$$eval('img', (els) =>
    els.map((i) => ({ src: i.src.slice(0, 60), alt: i.alt, complete: i.complete, w: i.naturalWidth, h: i.naturalHeight })),
  );
  assert.ok(imgs.length >= 1, 'the report has figures');
  for (const i of imgs) assert.ok(i.complete && i.w > 0 && i.h > 0, `figure not loaded: ${JSON.stringify(i)}`);
  t.diagnostic(`${imgs.length} figures, all loaded`);

  // nothing fetched from outside the file system (figures are files or data: URIs)
  for (const u of requests) assert.match(u, /^(file|data):/, `the report fetched ${u}`);

  const text = await page.evaluate(() => document.body.innerText);
  const leaks = [
    [/gnuplot_quote\(/, 'gnuplot_quote('],
    [/\{\{|\}\}/, '{{ or }}'],
    [/%[-+ #0]*\d*(\.\d+)?[sdfge]\b/, 'a printf conversion (%s, %d, %.3f …)'],
    [/\bTODO\b/, 'TODO'],
    [/\(null\)/, '(null)'],
    [/\bundefined\b/, 'undefined'],
    [/\[object Object\]/, '[object Object]'],
  ];
  for (const [re, what] of leaks) {
    const m = re.exec(text);
    assert.equal(m, null, `template text in the visible report: ${what}: …${m ? text.slice(Math.max(0, m.index - 60), m.index + 60) : ''}…`);
  }

  // every table: each row has the header's cell count; no NaN / inf as a value
  const tables = await page.$$eval('table', (ts) =>
    ts.map((tb) => {
      const width = (tr) => [...tr.cells].reduce((n, c) => n + (c.colSpan || 1), 0);
      const rows = [...tb.rows];
      return {
        header: rows.length ? width(rows[0]) : 0,
        widths: rows.map(width),
        cells: rows.slice(1).flatMap((tr) => [...tr.cells].map((c) => c.innerText.trim())),
        first: rows.length ? rows[0].innerText.replace(/\s+/g, ' ').slice(0, 80) : '',
      };
    }),
  );
  assert.ok(tables.length >= 1, 'the report has tables');
  for (const tb of tables) {
    tb.widths.forEach((w, i) => assert.equal(w, tb.header, `table "${tb.first}": row ${i} has ${w} cells, the header ${tb.header}`));
    for (const c of tb.cells) assert.doesNotMatch(c, /(^|[\s/(])[-+]?(nan|inf|infinity)($|[\s/)])/i, `table "${tb.first}": cell "${c}"`);
  }
  t.diagnostic(`${tables.length} tables, ${tables.reduce((n, tb) => n + tb.widths.length, 0)} rows`);

  await page.screenshot({ path: artifact('report.png'), fullPage: true });
  assert.deepEqual(problems, []);
});
