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

// The claims as a reader sees them: the paper study and the rig's studies (no figures: faster).
// Two claims tables at the top (simulation, PAM rig), every verdict led by its mark, every row
// with its window; the rig section with its numbers per controller.
test('report.html of `pamctl reproduce --no-figures`: claims with marks and windows, on both plants', async (t) => {
  assert.ok(fs.existsSync(PAMCTL), `no pamctl at ${PAMCTL}: build it, or set PAMCTL`);
  const cdir = tmpdir('claims');
  try {
    const out = path.join(cdir, 'out');
    const r = pamctl(['reproduce', '--no-figures', '-q', '-o', out]);
    t.diagnostic(`pamctl reproduce --no-figures: ${(r.ms / 1000).toFixed(1)} s`);
    assert.equal(r.status, 0, `pamctl reproduce: ${r.stderr}\n${r.stdout}`);
    // the terminal table: one [mark] per claim
    const marks = (r.stdout.match(/^ {2}\[(✓|partly|✗)\] /gmu) || []).length;
    assert.ok(marks >= 13, `terminal claims with a mark: ${marks}\n${r.stdout}`);
    browser ??= await launch();
    const page = await browser.newPage();
    const problems = watch(page);
    await page.goto(pathToFileURL(path.join(out, 'report.html')).href, { waitUntil: 'load' });
    const claims = await page.$$eval('table', (ts) =>
      ts
        .filter((tb) => tb.rows[0] && tb.rows[0].innerText.replace(/\s+/g, ' ').trim() === 'claim verdict window measured')
        .map((tb) => [...tb.rows].slice(1).map((tr) => [...tr.cells].map((c) => c.innerText.trim()))),
    );
    assert.equal(claims.length, 2, 'two claims tables: the simulation and the PAM rig');
    assert.ok(claims[0].length >= 7 && claims[1].length >= 6, `rows: ${claims.map((c) => c.length)}`);
    for (const row of claims.flat()) {
      assert.match(row[1], /^(✓ confirmed|partly: holds: .*Does not hold: |✗ not confirmed)/su, `verdict "${row[1]}"`);
      assert.ok(row[2].length > 0, `no window for "${row[0]}"`);
    }
    for (const row of claims[1]) assert.match(row[0], /on the PAM rig$/, row[0]);
    // the chattering claim: judged on both references
    const chat = claims[0].find((row) => row[0].startsWith('EAFSMC removes chattering'));
    assert.ok(chat && /paper-steps/.test(chat[3]) && /paper-ellipse/.test(chat[3]), `chattering: ${chat}`);
    const text = await page.evaluate(() => document.body.innerText);
    assert.match(text, /The paper's claims on the PAM rig model/);
    assert.match(text, /FSMC, SOFSMC and ASOFSMC give identical rows here/);
    const top = await page.$('h2');
    const section = await page.evaluateHandle(() => {
      const h = [...document.querySelectorAll('h2')].find((e) => e.textContent.startsWith('Claims checked'));
      const r = document.createRange();
      r.setStartBefore(h);
      let end = h;
      while (end.nextElementSibling && end.nextElementSibling.tagName !== 'H2') end = end.nextElementSibling;
      const box = h.getBoundingClientRect(), last = end.getBoundingClientRect();
      const w = Math.max(document.documentElement.scrollWidth, document.body.scrollWidth);
      return { x: box.left, y: box.top + window.scrollY, w, h: last.bottom - box.top };
    });
    const clip = await section.jsonValue();
    if (top && clip.h > 0)
      await page.screenshot({ path: artifact('report-claims.png'), clip: { x: 0, y: clip.y, width: clip.w, height: clip.h } });
    assert.deepEqual(problems, []);
    await page.close();
  } finally {
    fs.rmSync(cdir, { recursive: true, force: true });
  }
});
