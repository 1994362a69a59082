#!/usr/bin/env node
// Headless-Chromium test of the dashboard (web_static/).
//   LTD_BASE_URL=http://127.0.0.1:18080/ node tests/browser/dashboard_test.mjs [OUT_DIR]
// Env: LTD_BASE_URL (required), LTD_OUT_DIR (screenshots; default ./browser-out),
//      LTD_FIXTURES=1 (open the pages with ?fixtures=1: data from web_static/dev/fixtures),
//      LTD_CHROMIUM (default /usr/bin/chromium), LTD_DRIVER_ID / LTD_TRIP_ID (else the
//      first ones linked from the overview), LTD_TIMEOUT_MS (per wait, default 30000),
//      LTD_ONLY_TRIP=1 (open only the trip page LTD_TRIP_ID, desktop and phone),
//      LTD_EXPECT_NO_LINE=1 (the trip has no line profile: timeline charts, no
//      envelope or force charts, "no line profile" shown where they would be),
//      LTD_EXPECT_INFERRED=1 (the trip's forces rest on an inferred line profile:
//      the facts say so, and the inferred grade chart with its 95 % band).
// Opens the overview, a driver page and a trip page (and the scene page linked
// from the overview), waits for the charts, checks in the DOM that every chart
// has series with data points and a non-empty canvas, takes a screenshot of
// each page and checks it is not blank (decoded in the page via <canvas>),
// also checks the phone layout (375 px: no horizontal scroll), the zh/en
// switch, the print stylesheet (PDF of the driver report) and that no page
// logs a JavaScript error. Exit 0 = all passed; 1 = a check failed (message on
// stderr); 2 = setup problem (no browser, bad arguments).
import { createRequire } from 'node:module';
import { mkdtempSync, mkdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const HERE = dirname(fileURLToPath(import.meta.url));
const ROOT = resolve(HERE, '../..');
const require = createRequire(join(ROOT, 'web_static', 'package.json'));
let chromium;
try {
  ({ chromium } = require('playwright-core'));
} catch (e) {
  console.error(`dashboard_test: playwright-core missing (run "npm ci" in web_static/): ${e.message}`);
  process.exit(2);
}

const BASE = process.env.LTD_BASE_URL;
if (!BASE) {
  console.error('dashboard_test: set LTD_BASE_URL, e.g. http://127.0.0.1:18080/');
  process.exit(2);
}
const OUT = resolve(process.argv[2] || process.env.LTD_OUT_DIR || 'browser-out');
const FIXTURES = process.env.LTD_FIXTURES === '1';
const EXE = process.env.LTD_CHROMIUM || '/usr/bin/chromium';
const TIMEOUT = Number(process.env.LTD_TIMEOUT_MS || 30000);
const ONLY_TRIP = process.env.LTD_ONLY_TRIP === '1';
const NO_LINE = process.env.LTD_EXPECT_NO_LINE === '1';
const INFERRED = process.env.LTD_EXPECT_INFERRED === '1';
if (ONLY_TRIP && !process.env.LTD_TRIP_ID) {
  console.error('dashboard_test: LTD_ONLY_TRIP=1 needs LTD_TRIP_ID');
  process.exit(2);
}
mkdirSync(OUT, { recursive: true });

const pageUrl = (hash) => {
  const u = new URL(BASE);
  if (FIXTURES) u.searchParams.set('fixtures', '1');
  u.hash = hash;
  return u.toString();
};

const failures = [];
let checks = 0;
function check(cond, msg) {
  checks += 1;
  if (!cond) { failures.push(msg); console.error(`  FAIL ${msg}`); } else console.log(`  ok   ${msg}`);
  return cond;
}
class Fatal extends Error {}

const userDir = mkdtempSync(join(tmpdir(), 'ltd-chromium-'));
let ctx;
try {
  ctx = await chromium.launchPersistentContext(userDir, {
    executablePath: EXE,
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    viewport: { width: 1280, height: 900 },
    deviceScaleFactor: 1,
    locale: 'zh-CN',
    timeout: 60000,
  });
} catch (e) {
  console.error(`dashboard_test: cannot start ${EXE}: ${e.message}`);
  rmSync(userDir, { recursive: true, force: true });
  process.exit(2);
}

const jsErrors = [];
function watch(page, label) {
  page.on('pageerror', (e) => jsErrors.push(`${label}: ${e.message}`));
  page.on('console', (m) => { if (m.type() === 'error') jsErrors.push(`${label}: console: ${m.text()}`); });
  page.on('requestfailed', (r) => jsErrors.push(`${label}: request failed ${r.url()} ${r.failure() && r.failure().errorText}`));
  // anything outside the server under test (CDN, fonts) is a failure: the dashboard must be self-contained
  page.route('**/*', (route) => {
    const u = new URL(route.request().url());
    if (u.origin !== new URL(BASE).origin && u.protocol !== 'data:' && u.protocol !== 'blob:') {
      jsErrors.push(`${label}: external request ${u.href}`);
      return route.abort();
    }
    return route.continue();
  });
}

// Wait for the route to finish and every chart's first render to finish.
async function openAndWait(page, hash, pageName) {
  const t0 = Date.now();
  await page.goto(pageUrl(hash), { waitUntil: 'load', timeout: TIMEOUT });
  const loadMs = Date.now() - t0;
  // informational: a slow static file (e.g. 1 MB echarts.min.js compressed per request) shows here
  console.log(`  info ${pageName}: document load ${loadMs} ms${loadMs > 10000 ? ' (WARNING: slow; check the server\'s static file delivery)' : ''}`);
  try {
    await page.waitForFunction((name) => document.querySelector('main')?.dataset.ready === name, pageName, { timeout: TIMEOUT });
  } catch {
    throw new Fatal(`${pageName}: page did not finish loading in ${TIMEOUT} ms`);
  }
  const err = await page.evaluate(() => {
    const b = document.getElementById('error-box');
    return b && !b.hidden ? b.innerText : null;
  });
  if (err) throw new Fatal(`${pageName}: the page shows an error: ${err.replace(/\s+/g, ' ')}`);
  try {
    await page.waitForFunction(() => {
      const cs = Object.values(window.__ltdCharts || {});
      return cs.length > 0 && cs.every((c) => c.__ltdFinished);
    }, null, { timeout: TIMEOUT, polling: 100 });
  } catch {
    throw new Fatal(`${pageName}: charts did not finish rendering in ${TIMEOUT} ms`);
  }
}

// Per chart: series, non-null points, canvas size, distinct colours on the canvas.
async function chartReport(page) {
  return page.evaluate(() => Object.entries(window.__ltdCharts || {}).map(([name, c]) => {
    const opt = c.getOption();
    const series = (opt.series || []).map((s) => {
      const pts = (s.data || []).filter((d) => {
        const v = d && typeof d === 'object' && !Array.isArray(d) ? d.value : d;
        if (Array.isArray(v)) return v[v.length - 1] != null;
        return v != null;
      }).length;
      return { name: s.name, type: s.type, points: pts, markPoints: (s.markPoint && s.markPoint.data || []).length };
    });
    const dom = c.getDom();
    const canvas = dom.querySelector('canvas');
    let colours = 0, inked = 0, w = canvas ? canvas.width : 0, hgt = canvas ? canvas.height : 0;
    if (canvas && canvas.width > 0 && canvas.height > 0) {
      w = canvas.width; hgt = canvas.height;
      const g = canvas.getContext('2d');
      const data = g.getImageData(0, 0, w, hgt).data;
      const seen = new Set();
      for (let i = 0; i < data.length; i += 4 * 7) {
        if (data[i + 3] === 0) continue;
        inked += 1;
        seen.add(((data[i] >> 3) << 10) | ((data[i + 1] >> 3) << 5) | (data[i + 2] >> 3));
      }
      colours = seen.size;
    }
    const box = dom.getBoundingClientRect();
    return { name, series, canvas: !!canvas, w, h: hgt, colours, inked, boxW: Math.round(box.width), boxH: Math.round(box.height) };
  }));
}

function checkCharts(pageName, report, expected) {
  const names = report.map((r) => r.name);
  for (const e of expected) check(names.some((n) => (e instanceof RegExp ? e.test(n) : n === e)), `${pageName}: chart ${e} present (have ${names.join(', ')})`);
  for (const r of report) {
    const pts = r.series.reduce((a, s) => a + s.points, 0);
    check(r.series.length > 0 && pts > 0, `${pageName}/${r.name}: ${r.series.length} series with ${pts} points (${r.series.map((s) => `${s.name}=${s.points}`).join(', ')})`);
    check(r.canvas && r.w > 50 && r.h > 50 && r.boxW > 50, `${pageName}/${r.name}: canvas ${r.w}x${r.h} in a ${r.boxW}x${r.boxH} box`);
    check(r.colours >= 4 && r.inked > 50, `${pageName}/${r.name}: canvas drawn (${r.colours} colours, ${r.inked} inked samples)`);
  }
}

// Screenshot, then decode it in the page and count colours / non-white pixels.
async function screenshot(page, file, label) {
  const path = join(OUT, file);
  const buf = await page.screenshot({ path, fullPage: true });
  const size = statSync(path).size;
  const stats = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const cv = document.createElement('canvas');
    cv.width = img.naturalWidth; cv.height = img.naturalHeight;
    const g = cv.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, cv.width, cv.height).data;
    const seen = new Set();
    let nonBg = 0, n = 0;
    const stride = Math.max(1, Math.floor(d.length / 4 / 200000));
    const bg = [d[d.length - 4], d[d.length - 3], d[d.length - 2]];
    for (let i = 0; i < d.length; i += 4 * stride) {
      n += 1;
      seen.add(((d[i] >> 3) << 10) | ((d[i + 1] >> 3) << 5) | (d[i + 2] >> 3));
      if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 30) nonBg += 1;
    }
    return { w: cv.width, h: cv.height, colours: seen.size, nonBgShare: nonBg / n };
  }, buf.toString('base64'));
  check(size > 20000 && stats.colours >= 40 && stats.nonBgShare > 0.05,
    `${label}: screenshot ${file} not blank (${stats.w}x${stats.h}, ${Math.round(size / 1024)} KiB, ${stats.colours} colours, ${(stats.nonBgShare * 100).toFixed(1)}% non-background)`);
  return stats;
}

const leakedKeys = (page) => page.evaluate(() => {
  const txt = document.body.innerText;
  return [...new Set(txt.match(/\b(?:col|fact|axis|chart|recon|kp|ind|filter|page|dist|trend|marker|s)_[a-z][a-zA-Z0-9_]*\b/g) || [])]
    .filter((k) => !/^(?:kp|ind)_/.test(k) || /^(?:kp_|ind_)(?:v_|N_|reduction|release|f_cmax|w_t|t_r|t_plan|omega)/.test(k));
});

let exitCode = 0;
try {
  const page = await ctx.newPage();
  watch(page, 'desktop');

  let ov = { trips: [], scenes: [] };
  if (!ONLY_TRIP) {
  // ---- overview
  console.log(`overview ${pageUrl('#/')}`);
  await openAndWait(page, '#/', 'overview');
  checkCharts('overview', await chartReport(page), ['distribution']);
  ov = await page.evaluate(() => ({
    drivers: [...document.querySelectorAll('a[href^="#/driver/"]')].map((a) => decodeURIComponent(a.getAttribute('href').slice(9))),
    trips: [...document.querySelectorAll('a[href^="#/trip/"]')].map((a) => decodeURIComponent(a.getAttribute('href').slice(7))),
    scenes: [...document.querySelectorAll('a[href^="#/scene/"]')].map((a) => decodeURIComponent(a.getAttribute('href').slice(8))),
    tripRows: document.querySelectorAll('table.trips tbody tr').length,
    csv: document.getElementById('csv-link')?.getAttribute('href'),
    pager: document.querySelector('.pager span')?.textContent,
    h1: document.querySelector('h1')?.textContent,
  }));
  check(ov.drivers.length > 0, `overview: ${new Set(ov.drivers).size} drivers linked`);
  check(ov.tripRows > 0, `overview: trips table has ${ov.tripRows} rows (${ov.pager})`);
  check(/scores\.csv\?profile=safety_first/.test(ov.csv || ''), `overview: CSV link ${ov.csv}`);
  // check list: the fleet's item x driver table and the CSV / .xlsx exports
  const fc = await page.evaluate(() => {
    const tb = document.querySelector('table.checks-fleet');
    return { rows: tb ? tb.tBodies[0].rows.length : -1, cols: tb ? tb.tHead.rows[0].cells.length : 0,
      driverLinks: tb ? tb.querySelectorAll('a[href^="#/driver/"]').length : 0,
      csv: document.getElementById('checks-csv-link')?.getAttribute('href'),
      xlsx: document.getElementById('checks-xlsx-link')?.getAttribute('href') };
  });
  check(fc.rows > 0 && fc.cols > 4 && fc.driverLinks > 0, `overview: check list item x driver table (${fc.rows} items, ${fc.cols} columns, ${fc.driverLinks} driver cells)`);
  check(fc.csv === 'api/v1/checks.csv' && fc.xlsx === 'api/v1/checks.xlsx', `overview: check list exports ${fc.csv} ${fc.xlsx}`);
  if (!FIXTURES) {
    const got = await page.evaluate(async () => {
      const r = await fetch('api/v1/checks.xlsx');
      const b = new Uint8Array(await r.arrayBuffer());
      return { status: r.status, type: r.headers.get('content-type'), zip: b[0] === 0x50 && b[1] === 0x4b, size: b.length };
    });
    check(got.status === 200 && got.zip && /spreadsheetml/.test(got.type || ''), `overview: checks.xlsx downloads as a workbook (${JSON.stringify(got)})`);
  }
  await screenshot(page, 'overview.png', 'overview');
  check((await leakedKeys(page)).length === 0, `overview: no untranslated i18n keys visible ${JSON.stringify(await leakedKeys(page))}`);

  // pagination and a filter (page 2 differs from page 1 when there are more rows than a page)
  const first = await page.evaluate(() => document.querySelector('table.trips tbody tr a')?.textContent);
  const next = page.locator('.pager button').nth(1);
  if (await next.isEnabled()) {
    await next.click();
    await page.waitForFunction((f) => document.querySelector('table.trips tbody tr a')?.textContent !== f, first, { timeout: TIMEOUT });
    check(true, 'overview: next page of trips loads');
  }
  // The driver page is opened for a driver with fired check items when the
  // store has one (the generator's steady driver rightly fires none: its page
  // then only says so, which the fixtures' first driver shows).
  let firedDriver = null;
  if (!FIXTURES) {
    firedDriver = await page.evaluate(async () => {
      const r = await fetch('api/v1/checks');
      if (!r.ok) return null;
      const j = await r.json();
      const hits = {};
      for (const it of j.items || []) for (const [d, c] of Object.entries(it.by_driver || {})) hits[d] = (hits[d] || 0) + (c.hits || 0);
      return Object.keys(hits).filter((d) => hits[d] > 0).sort()[0] || null;
    });
  }
  const driverId = process.env.LTD_DRIVER_ID || (firedDriver && ov.drivers.includes(firedDriver) ? firedDriver : ov.drivers[0]);
  await page.selectOption('form.filters select[name="driver"]', driverId);
  await page.click('form.filters button[type="submit"]');
  await page.waitForFunction((id) => {
    const rows = [...document.querySelectorAll('table.trips tbody tr')];
    return rows.length > 0 && rows.every((r) => r.textContent.includes(`(${id})`));
  }, driverId, { timeout: TIMEOUT }).then(() => check(true, `overview: driver filter ${driverId} narrows the trips table`),
    () => check(false, `overview: driver filter ${driverId} did not narrow the trips table`));

  // language switch: en labels, remembered in localStorage
  await page.selectOption('#lang', 'en');
  await page.waitForFunction(() => document.querySelector('main')?.dataset.ready === 'overview' && document.querySelector('h1')?.textContent === 'Fleet overview', null, { timeout: TIMEOUT })
    .then(() => check(true, 'overview: language switch to English'), () => check(false, 'overview: language switch did not change the title'));
  check(await page.evaluate(() => localStorage.getItem('ltd.lang')) === 'en', 'overview: language remembered in localStorage');
  await page.waitForFunction(() => Object.values(window.__ltdCharts || {}).every((c) => c.__ltdFinished), null, { timeout: TIMEOUT });
  await screenshot(page, 'overview_en.png', 'overview (en)');
  await page.selectOption('#lang', 'zh');
  await page.waitForFunction(() => document.querySelector('main')?.dataset.ready === 'overview', null, { timeout: TIMEOUT });

  // profile switch re-ranks
  await page.selectOption('#profile', 'energy_first');
  await page.waitForFunction(() => document.querySelector('main')?.dataset.ready === 'overview' && document.getElementById('csv-link')?.href.includes('energy_first'), null, { timeout: TIMEOUT })
    .then(() => check(true, 'overview: profile switch to energy_first'), () => check(false, 'overview: profile switch did not reload'));
  await page.selectOption('#profile', 'safety_first');
  await page.waitForFunction(() => document.querySelector('main')?.dataset.ready === 'overview', null, { timeout: TIMEOUT });

  // ---- driver
  console.log(`driver ${driverId}`);
  await openAndWait(page, `#/driver/${encodeURIComponent(driverId)}`, 'driver');
  checkCharts('driver', await chartReport(page), ['trend', /^keypoints_/]);
  const dv = await page.evaluate(() => ({
    keyRows: [...document.querySelectorAll('table')].filter((t) => t.querySelector('caption')?.textContent.length).map((t) => t.tBodies[0]?.rows.length || 0),
    advice: document.querySelectorAll('.advice li').length,
  }));
  check(dv.keyRows.some((n) => n > 0), `driver: tables with rows ${JSON.stringify(dv.keyRows)}`);
  check(dv.advice > 0, `driver: ${dv.advice} advice sentences`);
  const dck = await page.evaluate(() => {
    const tb = document.querySelector('table.checks-driver');
    return { rows: tb ? tb.tBodies[0].rows.length : -1, trips: tb ? tb.querySelectorAll('a[href^="#/trip/"]').length : 0,
      names: tb ? [...tb.tBodies[0].rows].map((r) => r.cells[0].textContent) : [],
      section: [...document.querySelectorAll('section h2')].some((h) => /项点分析|Check list/.test(h.textContent)),
      advice: [...document.querySelectorAll('.advice li')].map((li) => li.textContent) };
  });
  // The fixtures' first driver breaks no rule (the section says so); a scored store's does.
  check(dck.section && (FIXTURES || (dck.rows > 0 && dck.trips > 0)),
    `driver: check list counts per item (${dck.rows} items, ${dck.trips} trip links: ${dck.names.slice(0, 4).join(', ')})`);
  check(dck.names.every((n) => !/^[a-z]+(?:_[a-z0-9]+)+$/.test(n)), `driver: items named, not ids (${dck.names.join(', ')})`);
  check(dck.advice.every((a) => !/rule break: [a-z]+_[a-z_]+ \(/.test(a)), `driver: advice names items, not ids`);
  await screenshot(page, 'driver.png', 'driver');
  check((await leakedKeys(page)).length === 0, `driver: no untranslated i18n keys visible ${JSON.stringify(await leakedKeys(page))}`);
  // print stylesheet: controls hidden, and a PDF (A4) of the report
  await page.emulateMedia({ media: 'print' });
  const printed = await page.evaluate(() => ({
    controls: getComputedStyle(document.querySelector('.topbar .controls')).display,
    printBtn: getComputedStyle(document.querySelector('.title-row button')).display,
  }));
  check(printed.controls === 'none' && printed.printBtn === 'none', `driver: print media hides controls (${JSON.stringify(printed)})`);
  await page.evaluate(() => window.dispatchEvent(new Event('beforeprint')));
  await page.screenshot({ path: join(OUT, 'driver_print.png'), fullPage: true });
  const pdfPath = join(OUT, 'driver.pdf');
  await page.pdf({ path: pdfPath, format: 'A4', printBackground: true });
  const pdf = readFileSync(pdfPath);
  const pages = (pdf.toString('latin1').match(/\/Type\s*\/Page[^s]/g) || []).length;
  check(pdf.length > 30000 && pages >= 2, `driver: PDF ${Math.round(pdf.length / 1024)} KiB, ${pages} A4 pages`);
  await page.evaluate(() => window.dispatchEvent(new Event('afterprint')));
  await page.emulateMedia({ media: 'screen' });
  }

  // ---- trip
  const tripId = process.env.LTD_TRIP_ID || ov.trips[0];
  console.log(`trip ${tripId}`);
  await openAndWait(page, `#/trip/${encodeURIComponent(tripId)}`, 'trip');
  const tr = await chartReport(page);
  checkCharts('trip', tr, NO_LINE ? ['speed', 'pressures', 'eb']
    : ['speed', 'pressures', 'eb', 'envelope', /^forces_/, ...(INFERRED ? ['inferred_grade'] : [])]);
  const speed = tr.find((r) => r.name === 'speed');
  check(speed && speed.series.some((s) => s.markPoints > 0), `trip/speed: B/C/D markers (${speed && speed.series.map((s) => s.markPoints).join('/')})`);
  if (NO_LINE) {
    const nl = await page.evaluate(() => ({
      notes: [...document.querySelectorAll('.no-forces')].map((e) => e.textContent),
      charts: Object.keys(window.__ltdCharts || {}),
    }));
    check(nl.notes.filter((x) => /no line profile/.test(x)).length >= 3,
      `trip: "no line profile" shown in the facts, the envelope and the forces sections (${JSON.stringify(nl.notes)})`);
    check(!nl.charts.some((n) => n === 'envelope' || /^forces_/.test(n)), `trip: no force charts without a line profile (${nl.charts.join(', ')})`);
  }
  if (INFERRED) {
    // The facts name the inferred profile; its chart draws the API's sections
    // as steps and the band as grade ± 1.96 SE.
    const inf = await page.evaluate(async () => {
      const note = [...document.querySelectorAll('dl.facts .inferred-line')].map((e) => e.textContent);
      const c = window.__ltdCharts.inferred_grade;
      const name = (note[0] || '').match(/inferred-route-[^\s,，]+/);
      if (!c || !name) return { note, grades: [] };
      const o = c.getOption();
      const api = await (await fetch(`api/v1/lines/${encodeURIComponent(name[0])}`)).json();
      return { note, name: name[0], grades: api.grades || [],
        low: o.series[0].data, width: o.series[1].data, grade: o.series[2].data };
    });
    check(inf.note.length === 1 && !!inf.name, `trip: the facts say the forces rest on the inferred profile ${inf.name} (${JSON.stringify(inf.note)})`);
    const n = inf.grades.length;
    check(n > 0 && inf.grade && inf.grade.length === 2 * n, `trip/inferred_grade: ${n} sections drawn as ${inf.grade ? inf.grade.length : 0} step points`);
    const bandOk = n > 0 && inf.grades.every((g, i) => g.permille_se > 0
      && Math.abs(inf.width[2 * i][1] - 2 * 1.96 * g.permille_se) < 1e-6
      && Math.abs(inf.low[2 * i][1] - (g.permille - 1.96 * g.permille_se)) < 1e-6
      && inf.grade[2 * i][0] === g.from_km && inf.grade[2 * i + 1][0] === g.to_km);
    check(bandOk, 'trip/inferred_grade: the band is grade ± 1.96 SE of every section, at its km posts');
  }
  const tv = await page.evaluate(() => ({
    cycles: document.querySelectorAll('table.cycles tbody tr').length,
    facts: document.querySelectorAll('dl.facts dt').length,
  }));
  // check list: fired items with links to their place on the charts
  const tck = await page.evaluate(() => ({
    rows: document.querySelectorAll('table.checks-trip tbody tr').length,
    links: document.querySelectorAll('table.checks-trip a.hit-link').length,
  }));
  // (a generated trip on a test line may fire no item: only the links are checked there)
  check((INFERRED || tck.rows > 0) && tck.links === tck.rows, `trip: check list lists ${tck.rows} hits with ${tck.links} chart links`);
  if (tck.links > 0) {
    const before = await page.evaluate(() => JSON.stringify(window.__ltdCharts.speed.getOption().dataZoom.map((z) => [z.startValue, z.endValue])));
    await page.click('table.checks-trip a.hit-link');
    await page.waitForFunction((b) => JSON.stringify(window.__ltdCharts.speed.getOption().dataZoom.map((z) => [z.startValue, z.endValue])) !== b, before, { timeout: TIMEOUT })
      .then(() => check(true, 'trip: a hit link zooms the charts to its place'), () => check(false, 'trip: a hit link did not move the charts'));
    const focus = await page.evaluate(() => {
      const link = document.querySelector('table.checks-trip a.hit-link');
      const z = window.__ltdCharts.speed.getOption().dataZoom[0];
      const x = Number(document.querySelector('.chart').dataset.focus);
      return { x, start: z.startValue, end: z.endValue, km: Number(link.dataset.km) / 1000, t: Number(link.dataset.t) / 60 };
    });
    check(focus.start <= focus.x && focus.x <= focus.end && (Math.abs(focus.x - focus.km) < 1e-6 || Math.abs(focus.x - focus.t) < 1e-6),
      `trip: the charts show the hit's position (${JSON.stringify(focus)})`);
  }
  if (!NO_LINE) {  // the gear-capacity report of each reconstructed scene (safety failure when exceeded)
    const gc = await page.evaluate(() => [...document.querySelectorAll('.gear-capacity')].map((e) => ({ x: e.dataset.exceeded, text: e.textContent })));
    check(gc.length > 0 && gc.every((g) => (g.x === 'true' || g.x === 'false') && g.text.length > 0),
      `trip: draft-gear capacity shown per reconstructed scene ${JSON.stringify(gc)}`);
  }
  check(tv.cycles > 0, `trip: cycles table has ${tv.cycles} rows`);
  check(tv.facts >= 8, `trip: ${tv.facts} header facts`);
  await screenshot(page, 'trip.png', 'trip');
  check((await leakedKeys(page)).length === 0, `trip: no untranslated i18n keys visible ${JSON.stringify(await leakedKeys(page))}`);

  // ---- scene
  if (ov.scenes.length) {
    console.log(`scene ${ov.scenes[0]}`);
    await openAndWait(page, `#/scene/${encodeURIComponent(ov.scenes[0])}`, 'scene');
    checkCharts('scene', await chartReport(page), ['leaderboard']);
    await screenshot(page, 'scene.png', 'scene');
  }

  // ---- phone (375 px): no horizontal page scroll, charts fit
  const phone = await ctx.newPage();
  watch(phone, 'phone');
  await phone.setViewportSize({ width: 375, height: 800 });
  const phonePages = [[`#/trip/${encodeURIComponent(tripId)}`, 'trip']];
  if (!ONLY_TRIP) phonePages.unshift(['#/', 'overview']);
  for (const [hash, name] of phonePages) {
    await openAndWait(phone, hash, name);
    const m = await phone.evaluate(() => ({ sw: document.documentElement.scrollWidth, cw: document.documentElement.clientWidth,
      charts: Object.values(window.__ltdCharts).map((c) => c.getDom().getBoundingClientRect().width) }));
    check(m.sw <= m.cw + 1, `phone ${name}: page width ${m.sw} px fits the ${m.cw} px viewport`);
    check(m.charts.every((w) => w > 200 && w <= m.cw), `phone ${name}: chart widths ${m.charts.map(Math.round).join(',')} px`);
    await screenshot(phone, `phone_${name}.png`, `phone ${name}`);
  }
  await phone.close();

  check(jsErrors.length === 0, `no JavaScript errors or external requests${jsErrors.length ? `: ${jsErrors.join(' | ')}` : ''}`);
} catch (e) {
  if (e instanceof Fatal) failures.push(e.message);
  else failures.push(`unexpected: ${e.stack || e}`);
  console.error(`  FAIL ${failures[failures.length - 1]}`);
  if (jsErrors.length) console.error(`  JavaScript errors: ${jsErrors.join(' | ')}`);
} finally {
  await ctx.close().catch(() => {});
  rmSync(userDir, { recursive: true, force: true });
}

if (failures.length) {
  console.error(`dashboard_test: FAILED ${failures.length} of ${checks} checks; screenshots in ${OUT}`);
  for (const f of failures) console.error(` - ${f}`);
  exitCode = 1;
} else {
  console.log(`dashboard_test: passed ${checks} checks; screenshots in ${OUT}`);
}
process.exit(exitCode);
