// ltdscore dashboard: a single-page app over /api/v1 (docs/api.md, "Responses").
// Plain ES module, no build step; ECharts is the classic script
// node_modules/echarts/dist/echarts.min.js loaded before this module.
// Hash routes: #/  #/driver/{id}  #/trip/{id}  #/scene/{id}
// index.html?fixtures=1 answers the API from dev/fixtures/*.json instead.
import { t, getLang, setLang, has } from './i18n.js';

const PARAMS = new URLSearchParams(location.search);
const FIXTURES = PARAMS.get('fixtures') === '1';
const PROFILES = ['safety_first', 'energy_first'];
const COLORS = ['#2563eb', '#ea580c', '#16a34a', '#9333ea', '#0891b2', '#be123c', '#854d0e', '#4d7c0f'];
const KIND_COLOR = { B: '#dc2626', C1: '#f59e0b', C: '#16a34a', C2: '#0ea5e9', D: '#7c3aed' };

const state = {
  profile: (() => { try { const p = localStorage.getItem('ltd.profile'); return PROFILES.includes(p) ? p : 'safety_first'; } catch { return 'safety_first'; } })(),
  token: (() => { try { return localStorage.getItem('ltd.token') || ''; } catch { return ''; } })(),
  tripFilters: { driver: '', from: '', to: '', min_score: '', max_score: '', limit: 20, offset: 0 },
  routeSeq: 0,
};

// ---------------------------------------------------------------- API client
class ApiError extends Error {
  constructor(status, code, message, path) {
    super(message);
    this.status = status; this.code = code; this.path = path;
  }
}

let fixtureApi = null;
async function api(path, params = {}) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v != null && v !== '') q.set(k, String(v));
  if (FIXTURES) {
    if (!fixtureApi) fixtureApi = (await import('./dev/fixtures.js')).fixtureApi;
    try { return await fixtureApi(path, Object.fromEntries(q)); } catch (e) {
      throw new ApiError(e.status || 500, e.code || 'Internal', e.message, path);
    }
  }
  const url = new URL(`api/v1${path}${q.toString() ? `?${q}` : ''}`, document.baseURI);
  const headers = { Accept: 'application/json' };
  if (state.token) headers.Authorization = `Bearer ${state.token}`;
  let res;
  try { res = await fetch(url, { headers }); } catch (e) {
    throw new ApiError(0, 'Network', t('error_network', { message: e.message }), path);
  }
  const text = await res.text();
  let body = null;
  try { body = JSON.parse(text); } catch { /* handled below */ }
  if (!res.ok) {
    if (res.status === 401) showTokenBox();
    if (body && typeof body === 'object' && body.code) throw new ApiError(res.status, body.code, body.message || '', path);
    throw new ApiError(res.status, `HTTP ${res.status}`, t('error_not_json', { status: res.status }), path);
  }
  if (body === null) throw new ApiError(res.status, 'BadResponse', t('error_not_json', { status: res.status }), path);
  return body;
}

// ------------------------------------------------------------- DOM helpers
function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v == null || v === false) continue;
      if (k === 'class') el.className = v;
      else if (k === 'text') el.textContent = v;
      else if (k.startsWith('on')) el.addEventListener(k.slice(2), v);
      else if (k === 'dataset') Object.assign(el.dataset, v);
      else el.setAttribute(k, v === true ? '' : v);
    }
  }
  for (const c of children.flat(Infinity)) {
    if (c == null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}
const enc = encodeURIComponent;
const isNum = (v) => typeof v === 'number' && Number.isFinite(v);
function num(v, digits = 1) {
  if (!isNum(v)) return t('none');
  return v.toLocaleString(getLang() === 'zh' ? 'zh-CN' : 'en-GB', { minimumFractionDigits: digits, maximumFractionDigits: digits });
}
const int = (v) => (isNum(v) ? num(v, 0) : t('none'));
const score = (v) => num(v, 3);
const km = (m, d = 2) => (isNum(m) ? num(m / 1000, d) : t('none'));
const pad = (n) => String(n).padStart(2, '0');
// *_ms are LKJ local-clock milliseconds: format with UTC getters so the
// browser's time zone does not shift the driver's clock.
function dateTime(ms) {
  if (!isNum(ms)) return t('none');
  const d = new Date(ms);
  return `${d.getUTCFullYear()}-${pad(d.getUTCMonth() + 1)}-${pad(d.getUTCDate())} ${pad(d.getUTCHours())}:${pad(d.getUTCMinutes())}`;
}
const dateOnly = (ms) => (isNum(ms) ? dateTime(ms).slice(0, 10) : t('none'));
function duration(s) {
  if (!isNum(s)) return t('none');
  return `${Math.floor(s / 3600)}:${pad(Math.floor((s % 3600) / 60))}:${pad(Math.round(s % 60))}`;
}
const profileName = (p) => (has(`profile_${p}`) ? t(`profile_${p}`) : p);
const ruleName = (id) => (has(`rule_${id}`) ? t(`rule_${id}`) : id);
// Check-list items (docs/checks.md) carry their names: the chosen language's.
const itemName = (c) => (getLang() === 'zh' ? c.item : c.name_en) || c.id;
const hitMessage = (x) => (getLang() === 'zh' ? x.message_zh : x.message_en) || '';
const groupName = (g) => (has(`group_${g}`) ? t(`group_${g}`) : g || '');
const kpName = (n) => (has(`kp_${n}`) ? t(`kp_${n}`) : n);
const unitName = (u) => ({ 'km/h': t('unit_kmh'), kPa: t('unit_kpa'), kN: t('unit_kn'), kWh: t('unit_kwh'), s: t('unit_s'), level: t('unit_level') }[u] || u || '');
const link = (href, text) => h('a', { href }, text);
const tripLink = (id) => link(`#/trip/${enc(id)}`, `#${id}`);
const driverLink = (id, name) => link(`#/driver/${enc(id)}`, name ? `${name} (${id})` : String(id));
const sceneLink = (id) => link(`#/scene/${enc(id)}`, id);

// columns: [{label, value: row => node|string, num: bool, cls: row => string}]
function table(caption, columns, rows, opts = {}) {
  return h('div', { class: 'table-wrap', tabindex: '0', role: 'region', 'aria-label': caption },
    h('table', { class: opts.cls || null },
      h('caption', null, caption),
      h('thead', null, h('tr', null, columns.map((c) => h('th', { scope: 'col', class: c.num ? 'num' : null }, c.label)))),
      h('tbody', null, rows.map((r) => h('tr', { class: opts.rowClass ? opts.rowClass(r) : null },
        columns.map((c, i) => {
          const v = c.value(r);
          return h(i === 0 && opts.rowHeader ? 'th' : 'td', { class: c.num ? 'num' : null, scope: i === 0 && opts.rowHeader ? 'row' : null }, v);
        }))))));
}

function section(title, ...children) {
  const id = `s-${Math.random().toString(36).slice(2, 8)}`;
  return h('section', { class: 'card', 'aria-labelledby': id }, h('h2', { id }, title), ...children);
}

// ------------------------------------------------------------------ errors
const errorBox = () => document.getElementById('error-box');
function showError(e) {
  console.error(e);
  const li = h('li', null,
    e instanceof ApiError
      ? [h('code', null, e.code), ' ', e.message, e.path ? h('span', { class: 'err-path' }, ` (${e.status ? `${e.status} ` : ''}${e.path})`) : null]
      : String(e && e.message ? e.message : e));
  document.getElementById('error-list').append(li);
  errorBox().hidden = false;
}
function clearErrors() {
  document.getElementById('error-list').replaceChildren();
  errorBox().hidden = true;
}
function showTokenBox() {
  const box = document.getElementById('token-box');
  box.hidden = false;
  document.getElementById('token-input').value = state.token;
}

// ------------------------------------------------------------------ charts
// The test reads window.__ltdCharts[name] (an ECharts instance).
const charts = new Map();
window.__ltdCharts = {};
function disposeCharts() {
  for (const c of charts.values()) c.dispose();
  charts.clear();
  window.__ltdCharts = {};
}
function chartBox(label, cls = '') {
  return h('div', { class: `chart ${cls}`, role: 'img', 'aria-label': label });
}
function baseOption() {
  return {
    animationDuration: 300,
    textStyle: { fontFamily: 'system-ui, "Noto Sans CJK SC", "PingFang SC", "Microsoft YaHei", "WenQuanYi Micro Hei", sans-serif' },
    tooltip: { trigger: 'axis', confine: true },
    legend: { type: 'scroll', top: 0 },
    grid: { left: 56, right: 56, top: 60, bottom: 48, containLabel: false },
  };
}
function makeChart(el, name, option, group) {
  if (!window.echarts) throw new Error('ECharts did not load (node_modules/echarts/dist/echarts.min.js)');
  if (charts.has(name)) charts.get(name).dispose();
  const c = window.echarts.init(el, null, { renderer: 'canvas' });
  c.__ltdFinished = false;
  c.on('finished', () => { c.__ltdFinished = true; });
  c.setOption({ ...baseOption(), ...option });
  if (group) c.group = group;
  charts.set(name, c);
  window.__ltdCharts[name] = c;
  return c;
}
let resizeTimer = 0;
window.addEventListener('resize', () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => { for (const c of charts.values()) c.resize(); }, 120);
});
// Print: render every chart at the width of an A4 text column (~180 mm).
// Small charts (key points) go two to a row (style.css @media print).
window.addEventListener('beforeprint', () => {
  for (const c of charts.values()) {
    const small = c.getDom().classList.contains('small');
    c.resize({ width: small ? 330 : 680, height: small ? 230 : 320, animation: { duration: 0 } });
  }
});
window.addEventListener('afterprint', () => { for (const c of charts.values()) c.resize(); });

// ------------------------------------------------------------------ router
function route() {
  const parts = (location.hash.replace(/^#\/?/, '').split('?')[0] || '').split('/').filter(Boolean).map(decodeURIComponent);
  if (parts.length === 0) return { page: 'overview' };
  if (parts.length === 2 && ['driver', 'trip', 'scene'].includes(parts[0])) return { page: parts[0], id: parts[1] };
  return { page: 'notfound' };
}

async function render() {
  const seq = ++state.routeSeq;
  const main = document.getElementById('main');
  disposeCharts();
  clearErrors();
  main.setAttribute('aria-busy', 'true');
  delete main.dataset.ready;
  main.replaceChildren(h('p', { class: 'loading' }, t('loading')));
  const r = route();
  const current = () => seq === state.routeSeq;
  // pages build into a detached fragment and mount() it once their data is in
  const mount = (...nodes) => {
    if (!current()) return false;
    main.replaceChildren(...nodes.flat(Infinity).filter((n) => n != null && n !== false));
    return true;
  };
  try {
    if (r.page === 'overview') await pageOverview(mount, current);
    else if (r.page === 'driver') await pageDriver(r.id, mount, current);
    else if (r.page === 'trip') await pageTrip(r.id, mount, current);
    else if (r.page === 'scene') await pageScene(r.id, mount, current);
    else mount(section(t('not_found'), h('p', null, link('#/', t('back_overview')))));
  } catch (e) {
    if (!current()) return;
    main.replaceChildren(h('p', null, link('#/', t('back_overview'))));
    showError(e);
  }
  if (!current()) return;
  main.setAttribute('aria-busy', 'false');
  main.dataset.ready = r.page;
}

// ---------------------------------------------------------------- overview
async function loadAllTrips(profile) {
  try { return await api('/trips', { profile, limit: 500 }); } catch (e) {
    if (e.code === 'InvalidParameter') return api('/trips', { profile, limit: 50 });
    throw e;
  }
}

async function pageOverview(mount) {
  const profile = state.profile;
  const [drivers, scenes, all, fleetChecks] = await Promise.all([api('/drivers', { profile }), api('/scenes', { profile }), loadAllTrips(profile),
    api('/checks').catch((e) => { showError(e); return null; })]);
  const dl = drivers.drivers || [];

  const driversTable = table(t('drivers_caption'), [
    { label: t('col_rank'), value: (d) => int(d.rank), num: true },
    { label: t('col_driver'), value: (d) => driverLink(d.driver_id, d.driver_name) },
    { label: t('col_trips'), value: (d) => int(d.trips), num: true },
    { label: t('col_scored_trips'), value: (d) => int(d.scored_trips), num: true },
    { label: t('col_mean_score'), value: (d) => score(d.mean_score), num: true },
    { label: t('col_best_score'), value: (d) => score(d.best_score), num: true },
    { label: t('col_worst_score'), value: (d) => score(d.worst_score), num: true },
    { label: t('col_violations'), value: (d) => int(d.violations), num: true },
    { label: t('col_last_trip'), value: (d) => dateTime(d.last_trip_ms) },
  ], dl);

  const distEl = chartBox(t('dist_title'));
  const items = all.items || [];
  const distNote = h('p', { class: 'hint' }, items.length < (all.total || 0)
    ? t('dist_note_partial', { n: items.length, total: all.total, profile: profileName(profile) })
    : t('dist_note', { n: items.length, profile: profileName(profile) }));

  // trips table with filters + pagination
  const f = state.tripFilters;
  const tripsArea = h('div', { class: 'trips-area' });
  const field = (key, label, attrs) => h('label', null, h('span', null, label), h('input', { name: key, value: f[key], ...attrs }));
  const form = h('form', { class: 'filters no-print', 'aria-label': t('filters') },
    h('label', null, h('span', null, t('filter_driver')),
      h('select', { name: 'driver' }, h('option', { value: '' }, t('filter_all_drivers')),
        dl.map((d) => h('option', { value: d.driver_id, selected: d.driver_id === f.driver }, `${d.driver_name} (${d.driver_id})`)))),
    field('from', t('filter_from'), { type: 'date' }),
    field('to', t('filter_to'), { type: 'date' }),
    field('min_score', t('filter_min_score'), { type: 'number', min: 0, max: 1, step: 0.01, inputmode: 'decimal' }),
    field('max_score', t('filter_max_score'), { type: 'number', min: 0, max: 1, step: 0.01, inputmode: 'decimal' }),
    h('label', null, h('span', null, t('filter_page_size')),
      h('select', { name: 'limit' }, [10, 20, 50, 100].map((n) => h('option', { value: n, selected: n === Number(f.limit) }, n)))),
    h('div', { class: 'buttons' },
      h('button', { type: 'submit' }, t('filter_apply')),
      h('button', { type: 'reset', class: 'secondary' }, t('filter_reset'))));
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    const fd = new FormData(form);
    for (const k of ['driver', 'from', 'to', 'min_score', 'max_score']) f[k] = String(fd.get(k) || '');
    f.limit = Number(fd.get('limit')) || 20;
    f.offset = 0;
    loadTrips();
  });
  form.addEventListener('reset', () => {
    Object.assign(f, { driver: '', from: '', to: '', min_score: '', max_score: '', limit: 20, offset: 0 });
    setTimeout(loadTrips, 0);
  });
  async function loadTrips() {
    tripsArea.setAttribute('aria-busy', 'true');
    try {
      const res = await api('/trips', { profile: state.profile, driver: f.driver, from: f.from, to: f.to, min_score: f.min_score, max_score: f.max_score, limit: f.limit, offset: f.offset });
      const rows = res.items || [];
      const total = res.total || 0;
      const from = total ? res.offset + 1 : 0, to = res.offset + rows.length;
      const pager = h('nav', { class: 'pager no-print', 'aria-label': t('trips_title') },
        h('button', { type: 'button', class: 'secondary', disabled: res.offset <= 0, onclick: () => { f.offset = Math.max(0, res.offset - res.limit); loadTrips(); } }, `‹ ${t('page_prev')}`),
        h('span', { 'aria-live': 'polite' }, total ? t('page_info', { from, to, total }) : t('page_empty')),
        h('button', { type: 'button', class: 'secondary', disabled: to >= total, onclick: () => { f.offset = res.offset + res.limit; loadTrips(); } }, `${t('page_next')} ›`));
      tripsArea.replaceChildren(
        table(t('trips_caption'), [
          { label: t('col_trip'), value: (r) => tripLink(r.trip_id) },
          { label: t('col_start'), value: (r) => dateTime(r.start_ms) },
          { label: t('col_train'), value: (r) => r.train_number ?? t('none') },
          { label: t('col_driver'), value: (r) => driverLink(r.driver_id, r.driver_name) },
          { label: t('col_loco'), value: (r) => r.loco_type ?? t('none') },
          { label: t('col_gross'), value: (r) => int(r.gross_t), num: true },
          { label: t('col_rows'), value: (r) => int(r.rows), num: true },
          { label: t('col_score'), value: (r) => score(r.score), num: true },
          { label: t('col_violations'), value: (r) => int(r.violations), num: true },
          { label: t('col_status'), value: (r) => (r.status === 'ok' ? t('status_ok') : (r.status ?? t('none'))) },
        ], rows, { cls: 'trips' }),
        pager);
    } catch (e) {
      showError(e);
    } finally {
      tripsArea.setAttribute('aria-busy', 'false');
    }
  }

  const scenesTable = table(t('scenes_caption'), [
    { label: t('col_scene'), value: (s) => sceneLink(s.scene_id) },
    { label: t('col_line'), value: (s) => s.line ?? t('none') },
    { label: t('col_section'), value: (s) => `${km(s.from_km_post_m, 1)}–${km(s.to_km_post_m, 1)}` },
    { label: t('col_length'), value: (s) => km(s.length_m, 1), num: true },
    { label: t('col_grade'), value: (s) => num(s.mean_grade_permille, 1), num: true },
    { label: t('col_trips'), value: (s) => int(s.trips), num: true },
    { label: t('col_best'), value: (s) => score(s.best_score), num: true },
    { label: t('col_mean'), value: (s) => score(s.mean_score), num: true },
    { label: t('scene_leaderboard'), value: (s) => link(`#/scene/${enc(s.scene_id)}`, t('scene_leaderboard')) },
  ], scenes.scenes || []);

  const csv = h('a', { class: 'button', href: `api/v1/scores.csv?profile=${enc(profile)}`, download: `scores_${profile}.csv`, id: 'csv-link' },
    t('export_csv', { profile: profileName(profile) }));
  csv.addEventListener('click', (ev) => downloadWithToken(ev, csv));
  const checksCsv = h('a', { class: 'button', href: 'api/v1/checks.csv', download: 'checks.csv', id: 'checks-csv-link' }, t('export_checks_csv'));
  const checksXlsx = h('a', { class: 'button', href: 'api/v1/checks.xlsx', download: 'checks.xlsx', id: 'checks-xlsx-link' }, t('export_checks_xlsx'));
  for (const a of [checksCsv, checksXlsx]) a.addEventListener('click', (ev) => downloadWithToken(ev, a));
  const checksSection = section(t('fleet_checks_title'), fleetChecksTable(fleetChecks, dl));

  const ok = mount(
    h('h1', null, t('overview_title')),
    h('div', { class: 'grid2' },
      section(t('drivers_title', { profile: profileName(profile) }), driversTable),
      section(t('dist_title'), distEl, distNote)),
    section(t('trips_title'), form, tripsArea),
    h('div', { class: 'grid2' },
      section(t('scenes_title'), scenesTable),
      section(t('export_title'), h('p', null, csv), h('p', null, checksCsv, ' ', checksXlsx))),
    checksSection);
  if (!ok) return;

  // histogram: 20 bins of 0.05, stacked by driver
  const bins = Array.from({ length: 20 }, (_, i) => i * 0.05);
  const byDriver = new Map();
  for (const it of items) {
    if (!isNum(it.score)) continue;
    const key = it.driver_id;
    if (!byDriver.has(key)) byDriver.set(key, { name: it.driver_name ? `${it.driver_name} (${key})` : key, counts: bins.map(() => 0) });
    byDriver.get(key).counts[Math.min(19, Math.max(0, Math.floor(it.score / 0.05)))] += 1;
  }
  makeChart(distEl, 'distribution', {
    tooltip: { trigger: 'axis', axisPointer: { type: 'shadow' }, confine: true },
    xAxis: { type: 'category', name: t('dist_axis_score'), nameLocation: 'middle', nameGap: 30, data: bins.map((b) => b.toFixed(2)) },
    yAxis: { type: 'value', name: t('dist_axis_count'), minInterval: 1 },
    series: [...byDriver.values()].map((d, i) => ({ name: d.name, type: 'bar', stack: 'all', data: d.counts, itemStyle: { color: COLORS[i % COLORS.length] } })),
  });
  await loadTrips();
}

async function downloadWithToken(ev, a) {
  if (FIXTURES) { ev.preventDefault(); showError(new ApiError(0, 'NotAvailable', 'CSV export needs the server (fixtures mode)', '/scores.csv')); return; }
  if (!state.token) return; // a plain link works when anonymous reads are allowed
  ev.preventDefault();
  try {
    const res = await fetch(a.href, { headers: { Authorization: `Bearer ${state.token}` } });
    if (!res.ok) {
      let body = {}; try { body = await res.json(); } catch { /* not JSON */ }
      if (res.status === 401) showTokenBox();
      throw new ApiError(res.status, body.code || `HTTP ${res.status}`, body.message || '', '/scores.csv');
    }
    const url = URL.createObjectURL(await res.blob());
    const tmp = h('a', { href: url, download: a.getAttribute('download') });
    document.body.append(tmp); tmp.click(); tmp.remove();
    setTimeout(() => URL.revokeObjectURL(url), 5000);
  } catch (e) { showError(e); }
}

// ------------------------------------------------------------ check list
// Fleet: one row per fired item, one column per driver (hits), docs/checks.md.
function fleetChecksTable(fc, driverList) {
  if (!fc) return h('p', null, t('checks_unavailable'));
  const fired = (fc.items || []).filter((i) => i.hits > 0);
  if (!fired.length) return h('p', null, t('checks_none_fired', { n: int(fc.trips) }));
  const names = new Map((driverList || []).map((d) => [d.driver_id, d.driver_name]));
  const drivers = (fc.drivers || []).filter((d) => fired.some((i) => i.by_driver && i.by_driver[d]));
  return table(t('fleet_checks_caption', { n: int(fc.trips) }), [
    { label: t('col_item'), value: (i) => h('span', { title: i.id }, itemName(i)) },
    { label: t('col_group'), value: (i) => groupName(i.group) },
    { label: t('col_hits'), value: (i) => int(i.hits), num: true },
    { label: t('col_fired_trips'), value: (i) => `${int(i.fired_trips)} / ${int(i.evaluated_trips)}`, num: true },
    ...drivers.map((d) => ({ label: names.get(d) ? `${names.get(d)} (${d})` : d, num: true,
      value: (i) => { const x = i.by_driver && i.by_driver[d]; return x ? link(`#/driver/${enc(d)}`, int(x.hits)) : '·'; } })),
  ], fired, { rowHeader: true, cls: 'checks-fleet' });
}

// Driver: counts per item over all his trips, with the trips.
function driverChecksSection(dc) {
  const items = (dc && dc.items) || [];
  return section(t('driver_checks_title'), !dc ? h('p', null, t('checks_unavailable'))
    : items.length ? table(t('driver_checks_caption', { n: int(dc.trips) }), [
      { label: t('col_item'), value: (i) => h('span', { title: i.id }, itemName(i)) },
      { label: t('col_group'), value: (i) => groupName(i.group) },
      { label: t('col_rule_text'), value: (i) => (getLang() === 'zh' ? i.rule_zh : i.rule_en) || t('none') },
      { label: t('col_hits'), value: (i) => int(i.hits), num: true },
      { label: t('col_fired_trips'), value: (i) => `${int(i.fired_trips)} / ${int(i.evaluated_trips)}`, num: true },
      { label: t('col_trips'), value: (i) => (i.trips || []).slice(0, 8).flatMap((x, k) => [k ? ' ' : '', tripLink(x.trip_id)]) },
    ], items, { rowHeader: true, cls: 'checks-driver' }) : h('p', null, t('checks_none_fired', { n: int(dc.trips) })));
}

// Trip: the fired items and every hit, each hit a link to its place on the charts.
function tripChecksSection(tc, onShow) {
  const list = (tc && tc.checks) || [];
  const fired = list.filter((c) => c.status === 'fired');
  const skipped = list.filter((c) => c.status === 'skipped').length;
  const passed = list.filter((c) => c.status === 'passed').length;
  const rows = fired.flatMap((c) => (c.hits || []).map((x) => ({ c, x })));
  const at = (r) => {
    const a = h('a', { href: `#/trip/${enc(tc.trip_id)}`, class: 'hit-link', 'data-t': r.x.t_s ?? '', 'data-km': r.x.km_post_m ?? '' },
      `${int(r.x.t_s)} s / km ${km(r.x.km_post_m)}`);
    a.addEventListener('click', (ev) => { ev.preventDefault(); onShow(r.x); });
    return a;
  };
  return section(t('trip_checks_title'),
    h('p', { class: 'hint' }, t('trip_checks_summary', { fired: fired.length, passed, skipped })),
    !tc ? h('p', null, t('checks_unavailable'))
      : rows.length ? table(t('trip_checks_caption'), [
        { label: t('col_item'), value: (r) => h('span', { title: r.c.id }, itemName(r.c)) },
        { label: t('col_group'), value: (r) => groupName(r.c.group) },
        { label: t('col_position'), value: at },
        { label: t('col_value'), value: (r) => num(r.x.value), num: true },
        { label: t('col_limit'), value: (r) => num(r.x.limit), num: true },
        { label: t('col_message'), value: (r) => hitMessage(r.x) || t('none') },
      ], rows, { cls: 'checks-trip' }) : h('p', null, t('trip_checks_none')));
}

// ------------------------------------------------------------------ driver
async function pageDriver(id, mount) {
  const profile = state.profile;
  const [fb, dc] = await Promise.all([api(`/drivers/${enc(id)}/feedback`, { profile, lang: getLang() }),
    api(`/drivers/${enc(id)}/checks`).catch((e) => { showError(e); return null; })]);
  const d = fb.driver || { driver_id: id };
  const trend = fb.trend || {};
  const trendEl = chartBox(t('trend_title'));

  // key points per scene
  const sceneBlocks = (fb.scenes || []).map((sc, si) => {
    const kps = sc.key_points || [];
    const groups = new Map();
    const known = (k) => isNum(k.driver) || isNum(k.cohort_best) || isNum(k.recommended);
    // One chart per unit that has a value to show (the table lists every key point).
    for (const k of kps) { if (!groups.has(k.unit)) groups.set(k.unit, []); groups.get(k.unit).push(k); }
    for (const [unit, list] of groups) if (!list.some(known)) groups.delete(unit);
    const boxes = [...groups.entries()].map(([unit, list]) => ({ unit, list, el: chartBox(`${t('keypoints_title', { scene: sc.scene_id })} (${unitName(unit)})`, 'small') }));
    const ind = sc.indicators || {};
    const block = section(t('keypoints_title', { scene: sc.scene_id }),
      kps.length ? table(t('keypoints_caption', { n: sc.trips ?? '?' }), [
        { label: t('col_key_point'), value: (k) => kpName(k.name) },
        { label: t('col_unit'), value: (k) => unitName(k.unit) },
        { label: t('col_you'), value: (k) => num(k.driver, k.unit === 'level' ? 2 : 1), num: true },
        { label: t('col_cohort_best'), value: (k) => num(k.cohort_best, k.unit === 'level' ? 2 : 1), num: true },
        { label: t('col_recommended'), value: (k) => num(k.recommended, k.unit === 'level' ? 2 : 1), num: true },
      ], kps, { rowHeader: true }) : h('p', null, t('keypoints_none')),
      h('div', { class: 'chart-row' }, boxes.map((b) => b.el)),
      Object.keys(ind).length ? table(t('indicators_caption'), [
        { label: t('col_indicator'), value: ([k]) => (has(`ind_${k}`) ? t(`ind_${k}`) : k) },
        { label: t('col_you'), value: ([, v]) => num(v && v.driver, 0), num: true },
        { label: t('col_cohort_best'), value: ([, v]) => num(v && v.cohort_best, 0), num: true },
      ], Object.entries(ind), { rowHeader: true }) : null);
    return { sc, si, boxes, block };
  });

  const viol = fb.top_violations || [];
  const violSection = section(t('violations_top_title'), viol.length ? table(t('violations_top_caption'), [
    { label: t('col_rule'), value: (v) => h('span', { title: v.rule_id }, v.item || ruleName(v.rule_id)) },
    { label: t('col_count'), value: (v) => int(v.count), num: true },
    { label: t('col_score_cost'), value: (v) => score(v.score_cost), num: true },
    { label: t('col_example'), value: (v) => (v.example ? [tripLink(v.example.trip_id), ' ', `km ${km(v.example.km_post_m)}: `, v.example.message || `${num(v.example.value)} / ${num(v.example.limit)}`] : t('none')) },
  ], viol) : h('p', null, t('violations_none')));

  const advice = fb.advice || [];
  const adviceSection = section(t('advice_title'), advice.length
    ? h('ul', { class: 'advice' }, advice.map((a) => h('li', null, a)))
    : h('p', null, t('advice_none')));

  const trips = fb.trips || [];
  const tripsSection = section(t('driver_trips_title'), table(t('driver_trips_caption'), [
    { label: t('col_trip'), value: (r) => tripLink(r.trip_id) },
    { label: t('col_start'), value: (r) => dateTime(r.start_ms) },
    { label: t('col_train'), value: (r) => r.train_number ?? t('none') },
    { label: t('col_score'), value: (r) => score(r.score), num: true },
  ], trips.slice(-50).reverse()));

  const ok = mount(
    h('div', { class: 'title-row' },
      h('h1', null, t('driver_title', { name: d.driver_name || d.driver_id, id: d.driver_id })),
      h('button', { type: 'button', class: 'no-print', onclick: () => window.print() }, t('print'))),
    h('p', { class: 'subtitle' }, t('driver_subtitle', { n: trips.length, profile: profileName(fb.profile || profile) })),
    adviceSection,
    section(t('trend_title'), trendEl, h('p', { class: 'hint' }, t('trend_caption'))),
    sceneBlocks.map((b) => b.block),
    violSection,
    driverChecksSection(dc),
    tripsSection);
  if (!ok) return;

  // trend: one category per trip (dates on the LKJ clock), both profiles
  const order = [];
  const seen = new Set();
  for (const p of Object.keys(trend)) for (const pt of trend[p] || []) if (!seen.has(pt.trip_id)) { seen.add(pt.trip_id); order.push(pt); }
  order.sort((a, b) => (a.start_ms ?? 0) - (b.start_ms ?? 0));
  const idx = new Map(order.map((p, i) => [p.trip_id, i]));
  const tc = makeChart(trendEl, 'trend', {
    xAxis: { type: 'category', data: order.map((p) => `${dateOnly(p.start_ms).slice(5)} #${p.trip_id}`), axisLabel: { hideOverlap: true } },
    yAxis: { type: 'value', name: t('trend_axis'), min: 0, max: 1 },
    series: Object.keys(trend).map((p, i) => {
      const data = order.map(() => null);
      for (const pt of trend[p] || []) data[idx.get(pt.trip_id)] = pt.total;
      return { name: profileName(p), type: 'line', data, connectNulls: true, symbolSize: 7, lineStyle: { width: p === profile ? 3 : 1.5 }, itemStyle: { color: COLORS[i % COLORS.length] } };
    }),
  });
  tc.on('click', (e) => { const p = order[e.dataIndex]; if (p) location.hash = `#/trip/${enc(p.trip_id)}`; });

  for (const { si, boxes } of sceneBlocks) {
    for (const b of boxes) {
      const digits = b.unit === 'level' ? 2 : 1;
      const round = (v) => (isNum(v) ? Number(v.toFixed(digits)) : null);
      makeChart(b.el, `keypoints_${si}_${b.unit}`, {
        tooltip: { trigger: 'axis', axisPointer: { type: 'shadow' }, confine: true },
        legend: { type: 'scroll', bottom: 0 },
        grid: { left: 48, right: 12, top: 36, bottom: 70 },
        xAxis: { type: 'category', data: b.list.map((k) => kpName(k.name)), axisLabel: { interval: 0, hideOverlap: false, width: 90, overflow: 'break' } },
        yAxis: { type: 'value', name: unitName(b.unit), max: b.unit === 'level' ? 1 : null },
        series: [
          { name: t('col_you'), type: 'bar', data: b.list.map((k) => round(k.driver)), itemStyle: { color: COLORS[0] } },
          { name: t('col_cohort_best'), type: 'bar', data: b.list.map((k) => round(k.cohort_best)), itemStyle: { color: COLORS[2] } },
          { name: t('col_recommended'), type: 'bar', data: b.list.map((k) => round(k.recommended)), itemStyle: { color: '#94a3b8' } },
        ],
      });
    }
  }
}

// -------------------------------------------------------------------- trip
function pointCell(p) {
  if (!p) return t('none');
  return h('span', { class: 'kp' }, km(p.km_post_m), h('br'), num(p.speed_kmh, 1));
}

function cyclesTable(cycles) {
  return table(t('cycles_caption'), [
    { label: t('col_cycle'), value: (c) => int(c.index), num: true },
    { label: t('col_B'), value: (c) => pointCell(c.B), num: true },
    { label: t('col_reduction'), value: (c) => int(c.B && c.B.reduction_kpa), num: true },
    { label: t('col_C1'), value: (c) => pointCell(c.C1), num: true },
    { label: t('col_C'), value: (c) => pointCell(c.C), num: true },
    { label: t('col_C2'), value: (c) => pointCell(c.C2), num: true },
    { label: t('col_D'), value: (c) => pointCell(c.D), num: true },
    { label: t('col_N_BC1'), value: (c) => num(c.N_BC1, 2), num: true },
    { label: t('col_N_C1C2'), value: (c) => num(c.N_C1C2, 2), num: true },
    { label: t('col_N_C2D'), value: (c) => num(c.N_C2D, 2), num: true },
    { label: t('col_release_to_next'), value: (c) => int(c.release_to_next_s), num: true },
    { label: t('col_recharge'), value: (c) => int(c.recharge_needed_s), num: true },
  ], cycles, { cls: 'cycles', rowClass: (c) => (isNum(c.release_to_next_s) && isNum(c.recharge_needed_s) && c.release_to_next_s < c.recharge_needed_s ? 'warn' : null) });
}

async function pageTrip(id, mount) {
  const [trip, series, forces, checks] = await Promise.allSettled([
    api(`/trips/${enc(id)}`), api(`/trips/${enc(id)}/series`, { points: 1000 }), api(`/trips/${enc(id)}/forces`),
    api(`/trips/${enc(id)}/checks`)]);
  if (checks.status === 'rejected') showError(checks.reason);
  if (trip.status === 'rejected') throw trip.reason;
  if (series.status === 'rejected') showError(series.reason);
  if (forces.status === 'rejected') showError(forces.reason);
  const T = trip.value.trip || {};
  const an = trip.value.analysis || {};
  const scenes = trip.value.scenes || [];
  const S = series.status === 'fulfilled' ? series.value : null;
  const F = forces.status === 'fulfilled' ? forces.value : null;

  // An inferred line profile: its grades with the 95 % band (/lines/{name}).
  const LP = an.line_profile && an.line_profile.inferred ? an.line_profile : null;
  let lineDetail = null;
  if (LP) {
    try { lineDetail = await api(`/lines/${enc(LP.name)}`); } catch (e) { showError(e); }
  }
  const FZ = an.forces || null;  // {available, reason}; null for an older analysis
  const noForces = FZ && FZ.available === false;
  const noForcesNote = (key) => h('p', { class: 'no-forces' }, t(key, { reason: FZ.reason || t('none') }));
  const fact = (k, v) => [h('dt', null, t(k)), h('dd', null, v)];
  const facts = section(t('trip_facts'), h('dl', { class: 'facts' },
    fact('fact_driver', T.driver_id != null ? driverLink(T.driver_id, T.driver_name) : t('none')),
    fact('fact_train', T.train_number ?? t('none')),
    fact('fact_loco', T.loco_type ?? t('none')),
    fact('fact_gross', `${int(T.gross_t)} ${t('unit_t')}`),
    fact('fact_cars', int(T.cars)),
    fact('fact_start', dateTime(T.start_ms)),
    fact('fact_end', dateTime(T.end_ms)),
    fact('fact_duration', isNum(T.start_ms) && isNum(T.end_ms) ? duration((T.end_ms - T.start_ms) / 1000) : t('none')),
    fact('fact_rows', int(T.rows)),
    fact('fact_route', T.route ?? t('none')),
    an.train ? fact('fact_class', h('span', { title: an.train.basis || '' }, t(`class_${an.train.class}`))) : null,
    FZ ? fact('fact_forces', noForces ? h('span', { class: 'no-forces' }, FZ.reason) : t('forces_ok')) : null,
    // Forces that rest on a line profile inferred from the records (docs/line-infer.md).
    an.line_profile && an.line_profile.inferred
      ? fact('fact_line', h('span', { class: 'inferred-line' }, t('line_inferred_note', {
        name: an.line_profile.name, version: an.line_profile.version,
        trips: an.line_profile.inferred_from_trips, se: num(an.line_profile.max_permille_se, 2) })))
      : null,
    fact('fact_analysis', an.status === 'ok' ? t('status_ok') : (an.status ?? t('none'))),
    fact('fact_run', an.run_id ?? t('none')),
    fact('fact_engine', an.engine_version ?? t('none')),
    an.error ? fact('fact_analysis_error', h('span', { class: 'bad' }, an.error)) : null));

  const chartEls = {
    speed: chartBox(t('chart_speed')), pressures: chartBox(t('chart_pressures')),
    eb: chartBox(t('chart_eb')), envelope: chartBox(t('chart_envelope')),
  };
  const hasSeries = S && Array.isArray(S.km_post_m) && S.km_post_m.length > 0;
  const chartsSection = section(t('charts_title'), hasSeries
    ? [h('h3', null, `${t('chart_speed')} (${t('unit_kmh')})`), chartEls.speed,
      h('h3', null, `${t('chart_pressures')} (${t('unit_kpa')})`), chartEls.pressures,
      h('h3', null, t('chart_eb')), chartEls.eb,
      h('h3', null, `${t('chart_envelope')} (${t('unit_kn')})`),
      noForces ? noForcesNote('envelope_unavailable') : chartEls.envelope]
    : h('p', null, t('series_none')));
  if (noForces) delete chartEls.envelope;  // no chart: the note stands where it would be

  const gradeEl = lineDetail ? chartBox(t('chart_inferred_grade')) : null;
  const gradeSection = lineDetail ? section(t('inferred_line_title', { name: lineDetail.name, version: lineDetail.version }),
    h('p', { class: 'hint inferred-line' }, t('inferred_line_sub', { trips: lineDetail.inference ? lineDetail.inference.trips : t('none') })),
    gradeEl) : null;

  const forceScenes = (F && F.scenes) || [];
  const forceEls = forceScenes.map((fs) => chartBox(t('chart_forces', { scene: fs.scene_id })));
  const forcesSection = section(t('chart_forces', { scene: '' }).replace(/\s*[—-]\s*$/, ''), forceScenes.length
    ? forceScenes.map((fs, i) => [h('h3', null, t('chart_forces', { scene: fs.scene_id })),
      h('p', { class: 'hint' }, t('chart_forces_sub', { kind: t(`kind_${fs.kind}`), km: km(fs.km_post_m), t: int(fs.t_s) })), forceEls[i]])
    : (noForces ? noForcesNote('forces_unavailable') : h('p', null, t('forces_none'))));

  const tests = an.standstill_tests || [];
  const charging = an.charging || [];
  const testRows = [
    ...charging.map((c) => ({ t_s: c.t_s, kind: t(c.after_emergency ? 'test_charging_after_emergency' : 'test_charging', { from: int(c.from_kpa), to: int(c.to_kpa) }), reduction: null, held: null, dep: null })),
    ...tests.map((x) => ({ t_s: x.t_s, kind: t(`test_${x.kind}`), reduction: x.reduction_kpa, held: x.held_s, dep: x.departure_test })),
  ].sort((a, b) => a.t_s - b.t_s);
  const testsSection = testRows.length ? section(t('tests_title'), table(t('tests_caption'), [
    { label: t('col_t_s'), value: (r) => int(r.t_s), num: true },
    { label: t('col_test_kind'), value: (r) => r.kind },
    { label: t('col_reduction'), value: (r) => int(r.reduction), num: true },
    { label: t('col_held'), value: (r) => int(r.held), num: true },
    { label: t('col_departure_test'), value: (r) => (r.dep == null ? t('none') : r.dep ? t('yes') : t('no')) },
  ], testRows, { cls: 'tests' })) : null;

  // Beyond the draft gear's capacity (a gear solid, a force over the coupler
  // limit): the passage's safety score is a failure, not a large number.
  const gearCapacity = (g) => {
    if (!g || g.exceeded == null) return t('none');
    if (!g.exceeded) return h('span', { class: 'gear-capacity', dataset: { exceeded: 'false' } }, t('recon_gear_within'));
    return h('strong', { class: 'gear-capacity gear-exceeded', dataset: { exceeded: 'true' } },
      t('recon_gear_exceeded', { solid: g.solid_connections ?? 0, over: g.over_limit_connections ?? 0 }));
  };
  const sceneSections = scenes.map((sc) => {
    const cycles = sc.cycles || [];
    const rec = sc.reconstruction || {};
    const ind = sc.indicators || {};
    const sco = sc.scores || {};
    const forceAt = (x) => (x ? t('recon_force_at', { force: num(x.force_kn, 0), coupler: x.coupler ?? t('none'), km: km(x.km_post_m), t: int(x.t_s) }) : t('none'));
    return section(t('scene_section', { scene: sc.scene_id, from: km(sc.from_km_post_m, 1), to: km(sc.to_km_post_m, 1) }),
      h('p', null, link(`#/scene/${enc(sc.scene_id)}`, t('scene_leaderboard'))),
      table(t('scores_caption'), [
        { label: t('col_profile'), value: ([p]) => profileName(p) },
        { label: t('col_total'), value: ([, s]) => h('strong', null, score(s && s.total)), num: true },
        { label: t('col_part_f'), value: ([, s]) => score(s && s.f), num: true },
        { label: t('col_part_e'), value: ([, s]) => score(s && s.e), num: true },
        { label: t('col_part_t'), value: ([, s]) => score(s && s.t), num: true },
        { label: t('col_part_m'), value: ([, s]) => score(s && s.m), num: true },
      ], Object.entries(sco), { rowHeader: true }),
      table(t('indicators_caption'), [
        { label: t('col_indicator'), value: ([k]) => (has(`ind_${k}`) ? t(`ind_${k}`) : k) },
        { label: t('col_value'), value: ([, v]) => num(v, 0), num: true },
      ], Object.entries(ind), { rowHeader: true }),
      h('h3', null, t('cycles_title')),
      cycles.length ? cyclesTable(cycles) : h('p', null, t('cycles_none')),
      h('h3', null, t('recon_title')),
      table(t('recon_caption'), [
        { label: t('col_indicator'), value: (r) => r[0] },
        { label: t('col_value'), value: (r) => r[1] },
      ], [
        [t('recon_speed_mean'), num(rec.speed_error_mean_kmh, 2)],
        [t('recon_speed_max'), num(rec.speed_error_max_kmh, 2)],
        [t('recon_max_tensile'), forceAt(rec.max_tensile)],
        [t('recon_max_compressive'), forceAt(rec.max_compressive)],
        [t('recon_calibrated'), rec.calibrated == null ? t('none') : rec.calibrated ? t('yes') : t('no')],
        [t('recon_resistance'), num(rec.resistance_scale, 2)],
        [t('recon_gear_capacity'), gearCapacity(rec.gear_capacity)],
      ], { rowHeader: true, cls: 'kv' }));
  });

  const tripCycles = trip.value.cycles || [];
  const tripCyclesSection = tripCycles.length ? section(t('trip_cycles_title'), cyclesTable(tripCycles)) : null;

  const viol = trip.value.violations || [];
  const violSection = section(t('violations_title'), viol.length ? table(t('violations_caption'), [
    { label: t('col_rule'), value: (v) => h('span', { title: v.rule_id }, ruleName(v.rule_id)) },
    { label: t('col_t_s'), value: (v) => int(v.t_s), num: true },
    { label: t('col_km_post'), value: (v) => km(v.km_post_m), num: true },
    { label: t('col_value'), value: (v) => num(v.value), num: true },
    { label: t('col_limit'), value: (v) => num(v.limit), num: true },
    { label: t('col_message'), value: (v) => v.message ?? t('none') },
  ], viol) : h('p', null, t('violations_none')));

  const byTime = noForces && !an.line;
  // A hit's place on the charts: zoom every trip chart around it (±2 km or ±5 min).
  const showOnCharts = (x) => {
    const c = charts.get('speed');
    const centre = byTime ? (isNum(x.t_s) ? x.t_s / 60 : null) : (isNum(x.km_post_m) ? x.km_post_m / 1000 : null);
    if (!c || centre == null) return;
    const half = byTime ? 5 : 2;
    c.dispatchAction({ type: 'dataZoom', startValue: centre - half, endValue: centre + half });
    chartEls.speed.scrollIntoView({ block: 'center' });
    chartEls.speed.dataset.focus = String(centre);
  };
  const checksSection = tripChecksSection(checks.status === 'fulfilled' ? checks.value : null, showOnCharts);

  const ok = mount(
    h('h1', null, t('trip_title', { id: T.trip_id ?? id, train: T.train_number ?? t('none') })),
    facts, checksSection, chartsSection, gradeSection, forcesSection, tripCyclesSection, testsSection, sceneSections, violSection);
  if (!ok) return;
  if (gradeEl) inferredGradeChart(gradeEl, lineDetail);

  if (hasSeries) tripCharts(S, scenes, chartEls, byTime);
  forceScenes.forEach((fs, i) => {
    const data = (fs.coupler_force_kn || []).map((v) => ({ value: v, itemStyle: { color: isNum(v) && v < 0 ? '#dc2626' : '#2563eb' } }));
    makeChart(forceEls[i], `forces_${i}`, {
      tooltip: { trigger: 'axis', axisPointer: { type: 'shadow' }, confine: true, valueFormatter: (v) => `${num(v, 0)} ${t('unit_kn')}` },
      legend: { show: false },
      grid: { left: 64, right: 16, top: 24, bottom: 48 },
      xAxis: { type: 'category', name: t('axis_coupler'), nameLocation: 'middle', nameGap: 30, data: data.map((_, k) => k + 1) },
      yAxis: { type: 'value', name: t('axis_force') },
      dataZoom: [{ type: 'inside' }],
      series: [{ name: t('s_force'), type: 'bar', data, barCategoryGap: '10%', large: data.length > 600 }],
    });
  });
}

// An inferred line's grade sections (docs/line-infer.md) as steps over the km
// post, with the 95 % band (grade ± 1.96 standard errors) the API gives.
function inferredGradeChart(el, L) {
  const steps = (key) => (L.grades || []).flatMap((g) => [[g.from_km, g[key]], [g.to_km, g[key]]]);
  const low = steps('band_low');
  const width = (L.grades || []).flatMap((g) => [[g.from_km, g.band_high - g.band_low], [g.to_km, g.band_high - g.band_low]]);
  const band = { type: 'line', stack: 'band', showSymbol: false, lineStyle: { opacity: 0 }, emphasis: { disabled: true } };
  makeChart(el, 'inferred_grade', {
    tooltip: { trigger: 'axis', confine: true, valueFormatter: (v) => `${num(v, 2)} ‰` },
    xAxis: { type: 'value', name: t('axis_km'), nameLocation: 'middle', nameGap: 28, scale: true, axisLabel: { formatter: (v) => num(v, 1), hideOverlap: true } },
    yAxis: { type: 'value', name: t('unit_permille') },
    dataZoom: [{ type: 'inside', filterMode: 'none' }],
    series: [
      { ...band, name: t('s_band_low'), data: low, tooltip: { show: false } },
      { ...band, name: t('s_band'), data: width, areaStyle: { color: COLORS[0], opacity: 0.2 }, tooltip: { show: false } },
      { name: t('s_grade'), type: 'line', data: steps('permille'), showSymbol: false, lineStyle: { width: 1.8 }, itemStyle: { color: COLORS[0] }, emphasis: { disabled: true } },
    ],
    legend: { data: [t('s_grade'), t('s_band')], top: 0 },
  });
}

// byTime: x = trip time in minutes (a trip without a line profile: its km
// posts jump where the record changes line, and there are no scenes to place).
function tripCharts(S, scenes, els, byTime = false) {
  const xOf = (kmPostM, tS) => (byTime ? (isNum(tS) ? tS / 60 : null) : (isNum(kmPostM) ? kmPostM / 1000 : null));
  const x = S.km_post_m.map((m, i) => xOf(m, S.t_s && S.t_s[i]));
  const axisName = byTime ? t('axis_time_min') : t('axis_km');
  const pairs = (arr) => (Array.isArray(arr) ? x.map((k, i) => [k, isNum(arr[i]) ? arr[i] : null]) : []);
  const line = (name, arr, color, extra = {}) => ({ name, type: 'line', data: pairs(arr), showSymbol: false, connectNulls: false, lineStyle: { width: 1.6 }, itemStyle: { color }, emphasis: { disabled: true }, ...extra });
  const markers = S.markers || [];
  const kmFmt = (v) => num(v, 1);
  const narrow = els.speed.clientWidth < 520;
  const xAxis = { type: 'value', name: axisName, nameLocation: 'middle', nameGap: 28, scale: true, splitNumber: narrow ? 4 : 8, axisLabel: { formatter: kmFmt, hideOverlap: true } };
  const zoom = [{ type: 'inside', xAxisIndex: 0, filterMode: 'none' }];
  const areas = byTime ? [] : scenes.filter((s) => isNum(s.from_km_post_m) && isNum(s.to_km_post_m)).map((s) => [
    { xAxis: s.from_km_post_m / 1000, name: t('scene_boundary', { scene: s.scene_id }) }, { xAxis: s.to_km_post_m / 1000 }]);
  const markArea = { silent: true, itemStyle: { color: 'rgba(148,163,184,0.15)' }, label: { show: true, position: 'insideBottom', color: '#64748b', fontSize: 10 }, data: areas };
  const vlines = (kinds) => ({
    silent: true, symbol: 'none', animation: false,
    label: { show: true, formatter: (p) => p.name, position: 'end', fontSize: 10 },
    data: markers.filter((m) => kinds.includes(m.kind) && isNum(xOf(m.km_post_m, m.t_s))).map((m) => ({
      xAxis: xOf(m.km_post_m, m.t_s), name: m.kind === 'C1' ? 'C′' : m.kind === 'C2' ? 'C″' : m.kind,
      lineStyle: { color: KIND_COLOR[m.kind] || '#475569', type: 'dashed', width: 1 } })),
  });
  const tooltip = { trigger: 'axis', confine: true, axisPointer: { type: 'line' },
    formatter: (ps) => {
      if (!ps.length) return '';
      const head = `${axisName}: ${num(ps[0].value[0], byTime ? 1 : 3)}`;
      return [head, ...ps.filter((p) => p.value[1] != null).map((p) => `${p.marker}${p.seriesName}: ${num(p.value[1], 1)}`)].join('<br>');
    } };
  const common = { tooltip, dataZoom: zoom, grid: { left: 56, right: 56, top: 60, bottom: 44 } };

  const pins = markers.filter((m) => isNum(xOf(m.km_post_m, m.t_s)) && isNum(m.speed_kmh)).map((m) => ({
    name: `${m.kind}${m.cycle ?? ''}`, coord: [xOf(m.km_post_m, m.t_s), m.speed_kmh], value: m.kind === 'C1' ? 'C′' : m.kind === 'C2' ? 'C″' : m.kind,
    symbol: ['B', 'C', 'D'].includes(m.kind) ? 'pin' : 'circle', symbolSize: ['B', 'C', 'D'].includes(m.kind) ? 30 : 9,
    itemStyle: { color: KIND_COLOR[m.kind] || '#475569' },
    label: { show: ['B', 'C', 'D'].includes(m.kind), fontSize: 10, color: '#fff' },
  }));
  makeChart(els.speed, 'speed', {
    ...common,
    xAxis, yAxis: { type: 'value', name: t('axis_speed'), min: 0 },
    series: [
      line(t('s_speed'), S.speed_kmh, COLORS[0], { markPoint: { data: pins, animation: false }, markArea }),
      line(t('s_speed_rec'), S.speed_reconstructed_kmh, COLORS[1], { lineStyle: { width: 1.4, type: 'dashed' } }),
      line(t('s_limit'), S.limit_kmh, '#dc2626', { step: 'end', lineStyle: { width: 1.2 } }),
    ],
  }, 'trip');
  makeChart(els.pressures, 'pressures', {
    ...common,
    xAxis, yAxis: { type: 'value', name: t('axis_pressure'), min: 0 },
    series: [
      line(t('s_pipe'), S.pipe_kpa, COLORS[0], { markLine: vlines(['B', 'C']), markArea }),
      line(t('s_eq'), S.eq_res_kpa, COLORS[3], { lineStyle: { width: 1.2, type: 'dashed' } }),
      line(t('s_cyl'), S.cylinder_kpa, COLORS[5]),
    ],
  }, 'trip');
  makeChart(els.eb, 'eb', {
    ...common,
    xAxis,
    yAxis: [{ type: 'value', name: t('axis_eb'), min: 0, max: 1 }, { type: 'value', name: t('axis_handle'), splitLine: { show: false } }],
    series: [
      line(t('s_eb'), S.eb_level, COLORS[2], { step: 'end', areaStyle: { opacity: 0.15 }, markLine: vlines(['B', 'C1', 'C', 'C2']), markArea }),
      line(t('s_handle'), S.handle_level, COLORS[4], { step: 'end', yAxisIndex: 1, lineStyle: { width: 1, type: 'dotted' } }),
    ],
  }, 'trip');
  if (els.envelope) makeChart(els.envelope, 'envelope', {
    ...common,
    dataZoom: [...zoom, { type: 'slider', xAxisIndex: 0, height: 18, bottom: 4, filterMode: 'none', labelFormatter: kmFmt }],
    grid: { left: 64, right: 56, top: 60, bottom: 64 },
    xAxis: { ...xAxis, nameGap: 24 }, yAxis: { type: 'value', name: t('axis_force') },
    series: [
      line(t('s_tensile'), S.max_tensile_kn, COLORS[0], { areaStyle: { opacity: 0.12 }, markArea }),
      line(t('s_compressive'), S.max_compressive_kn, '#dc2626', { areaStyle: { opacity: 0.12 } }),
    ],
  }, 'trip');
  window.echarts.connect('trip');
}

// ------------------------------------------------------------------- scene
async function pageScene(id, mount) {
  const profile = state.profile;
  const lb = await api(`/scenes/${enc(id)}/leaderboard`, { profile, limit: 50 });
  const items = lb.items || [];
  const chartEl = chartBox(t('scene_chart'));
  const ok = mount(
    h('h1', null, t('scene_title', { scene: lb.scene_id || id })),
    section(t('scene_chart'), chartEl),
    section(t('scene_leaderboard'), table(t('scene_caption', { profile: profileName(lb.profile || profile) }), [
      { label: t('col_rank'), value: (r) => int(r.rank), num: true },
      { label: t('col_driver'), value: (r) => driverLink(r.driver_id, r.driver_name) },
      { label: t('col_trip'), value: (r) => tripLink(r.trip_id) },
      { label: t('col_date'), value: (r) => dateTime(r.start_ms) },
      { label: t('col_total'), value: (r) => h('strong', null, score(r.total)), num: true },
      { label: t('col_part_f'), value: (r) => score(r.parts && r.parts.f), num: true },
      { label: t('col_part_e'), value: (r) => score(r.parts && r.parts.e), num: true },
      { label: t('col_part_t'), value: (r) => score(r.parts && r.parts.t), num: true },
      { label: t('col_part_m'), value: (r) => score(r.parts && r.parts.m), num: true },
      { label: t('col_f_cmax'), value: (r) => num(r.f_cmax_kn, 0), num: true },
      { label: t('col_w_t'), value: (r) => num(r.w_t_kwh, 0), num: true },
      { label: t('col_t_r'), value: (r) => int(r.t_r_s), num: true },
      { label: t('col_omega'), value: (r) => int(r.omega_m), num: true },
    ], items)));
  if (!ok) return;
  const parts = ['f', 'e', 't', 'm'];
  const c = makeChart(chartEl, 'leaderboard', {
    tooltip: { trigger: 'axis', axisPointer: { type: 'shadow' }, confine: true },
    xAxis: { type: 'category', name: t('axis_rank'), nameLocation: 'middle', nameGap: 30, data: items.map((r) => `${r.rank}`) },
    yAxis: { type: 'value', name: t('axis_score'), min: 0, max: 1 },
    series: parts.map((p, i) => ({ name: t(`col_part_${p}`), type: 'bar', stack: 'total', data: items.map((r) => (r.parts && isNum(r.parts[p]) ? r.parts[p] : null)), itemStyle: { color: COLORS[i] } })),
  });
  c.on('click', (e) => { const r = items[e.dataIndex]; if (r) location.hash = `#/trip/${enc(r.trip_id)}`; });
}

// --------------------------------------------------------------------- boot
function applyStaticI18n() {
  document.documentElement.lang = getLang() === 'zh' ? 'zh-CN' : 'en';
  document.title = t('app_title');
  for (const el of document.querySelectorAll('[data-i18n]')) el.textContent = t(el.dataset.i18n);
  for (const el of document.querySelectorAll('[data-i18n-label]')) el.setAttribute('aria-label', t(el.dataset.i18nLabel));
}

function boot() {
  const prof = document.getElementById('profile');
  const lang = document.getElementById('lang');
  prof.value = state.profile;
  lang.value = getLang();
  prof.addEventListener('change', () => {
    state.profile = prof.value;
    try { localStorage.setItem('ltd.profile', state.profile); } catch { /* storage disabled */ }
    render();
  });
  lang.addEventListener('change', () => { setLang(lang.value); applyStaticI18n(); render(); });
  document.getElementById('error-dismiss').addEventListener('click', clearErrors);
  const tokenBox = document.getElementById('token-box');
  tokenBox.addEventListener('submit', (ev) => {
    ev.preventDefault();
    state.token = document.getElementById('token-input').value.trim();
    try { localStorage.setItem('ltd.token', state.token); } catch { /* storage disabled */ }
    tokenBox.hidden = true;
    render();
  });
  document.getElementById('token-clear').addEventListener('click', () => {
    state.token = '';
    try { localStorage.removeItem('ltd.token'); } catch { /* storage disabled */ }
    document.getElementById('token-input').value = '';
  });
  if (FIXTURES) document.getElementById('fixtures-banner').hidden = false;
  applyStaticI18n();
  window.addEventListener('hashchange', () => { render(); document.getElementById('main').focus({ preventScroll: true }); window.scrollTo(0, 0); });
  render();
}

window.__ltd = { render, state, fixtures: FIXTURES };
boot();
