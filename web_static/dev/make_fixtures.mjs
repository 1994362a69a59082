// Generates web_static/dev/fixtures/*.json: a small, deterministic data set in
// the exact response shapes of docs/api.md ("Responses"), for developing the
// dashboard (index.html?fixtures=1) and for the JS-only smoke test.
//   node web_static/dev/make_fixtures.mjs
// 3 drivers, 21 trips of a 20,000 t train (2 x HXD1 + 210 C80), one 12.8 km
// -10.5 permille downgrade scene with 3-5 brake cycles per trip. Kinematics
// are a crude point-mass model: good enough to look like a real run.
import { mkdirSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const OUT = join(dirname(fileURLToPath(import.meta.url)), 'fixtures');
mkdirSync(OUT, { recursive: true });

let seed = 20251201;
const rnd = () => ((seed = (seed * 1664525 + 1013904223) >>> 0) / 4294967296);
const between = (a, b) => a + (b - a) * rnd();
const r1 = (x) => (x == null ? null : Math.round(x * 10) / 10);
const r2 = (x) => (x == null ? null : Math.round(x * 100) / 100);
const r3 = (x) => (x == null ? null : Math.round(x * 1000) / 1000);

const SCENE = 'daqin-demo:31.2-44.0';
const SC_FROM = 31200, SC_TO = 44000, GRADE = -10.5;
const TRIP_FROM = 22000, TRIP_TO = 52000;
const COUPLERS = 211;
const DRIVERS = [
  // release speed range, EB level before release, reduction choices, skill
  { driver_id: '2034', driver_name: '张三', vc: [46, 57], eb: [0.35, 0.5], red: [50, 50, 60], skill: 0.9 },
  { driver_id: '2051', driver_name: '李四', vc: [38, 48], eb: [0.5, 0.75], red: [50, 70, 80], skill: 0.6 },
  { driver_id: '2077', driver_name: '王五', vc: [30, 40], eb: [0.7, 1.0], red: [70, 90, 100], skill: 0.3 },
];
const DAY0 = Date.UTC(2025, 11, 1, 6, 0, 0); // LKJ local clock, 2025-12-01 06:00

function limitAt(x) {
  if (x > 36500 && x < 38200) return 75;
  if (x > 49000) return 65;
  return 80;
}
function gradeAt(x) {
  return x >= SC_FROM && x <= SC_TO ? GRADE : x < SC_FROM ? -1.0 : -2.0;
}

// One trip: integrate at 1 s; the driver brakes at v_B, releases at v_C.
function simulate(d, tripIdx) {
  const vB = () => between(68, 76);
  const s = { t: [], x: [], v: [], pipe: [], cyl: [], eq: [], handle: [], eb: [] };
  let x = TRIP_FROM, v = between(52, 60) / 3.6, t = 0;
  let braking = false, red = 0, cyl = 0, pipe = 600, eq = 600, ebTarget = 0.2, eb = 0.2;
  let nextB = vB(), vC = between(...d.vc);
  let handle = 0; // traction positive, EB negative notch (handle level -12..12)
  const cycles = [];
  let cur = null, lastEbChange = -1, prevEb = eb;
  const inScene = () => x >= SC_FROM && x <= SC_TO;
  while (x < TRIP_TO) {
    const kmh = v * 3.6;
    if (inScene()) {
      if (!braking && kmh >= nextB && x < SC_TO - 1500) {
        braking = true;
        red = d.red[Math.floor(rnd() * d.red.length)];
        eq = 600 - red;
        if (cur && cur.D == null) cur.D = { t_s: t, km_post_m: Math.round(x), speed_kmh: r1(kmh) };
        cur = { index: cycles.length + 1, B: { t_s: t, km_post_m: Math.round(x), speed_kmh: r1(kmh), reduction_kpa: red },
          C1: null, C: null, C2: null, D: null, N_BC1: null, N_C1C2: null, N_C2D: null };
        cycles.push(cur);
        ebTarget = between(0.2, 0.35);
        vC = Math.max(31.2, between(...d.vc) - (red - 50) * 0.05);
      } else if (braking && kmh <= vC + 4 && cur.C1 == null) {
        ebTarget = between(...d.eb);
      } else if (braking && kmh <= vC) {
        braking = false;
        eq = 600;
        cur.C = { t_s: t, km_post_m: Math.round(x), speed_kmh: r1(kmh) };
        nextB = vB();
        cur._c2at = t + between(15, 40);
      }
      if (cur && !braking && cur.C2 == null && t >= cur._c2at) {
        ebTarget = between(0.45, 0.7);
      }
    } else if (x > SC_TO) {
      braking = false; eq = 600; ebTarget = kmh > 66 ? 0.6 : 0.1;
    } else {
      ebTarget = kmh > 62 ? 0.3 : 0.0;
    }
    // EB level moves in notch steps towards the target
    if (Math.abs(eb - ebTarget) > 0.04) {
      eb += Math.sign(ebTarget - eb) * 0.05;
      eb = Math.max(0, Math.min(1, eb));
      if (cur) {
        if (braking && cur.C1 == null && Math.abs(eb - ebTarget) <= 0.04) {
          cur.C1 = { t_s: t, km_post_m: Math.round(x), speed_kmh: r1(kmh) };
          cur.N_BC1 = r2(prevEb);
        }
        if (!braking && cur.C && cur.C2 == null && t >= cur._c2at) {
          cur.C2 = { t_s: t, km_post_m: Math.round(x), speed_kmh: r1(kmh) };
        }
      }
      lastEbChange = t;
    } else if (cur && cur.C2 == null && !braking && cur.C) {
      prevEb = eb;
    }
    if (!(Math.abs(eb - ebTarget) > 0.04) && braking && cur && cur.C1 == null) prevEb = eb;
    // pneumatics
    const pipeTarget = braking ? 600 - red : 600;
    pipe += (pipeTarget - pipe) * (braking ? 0.18 : 0.035);
    const cylTarget = braking ? Math.min(420, 2.5 * red + 5) : 0;
    cyl += (cylTarget - cyl) * (braking ? 0.12 : 0.1);
    handle = eb > 0.01 ? -Math.round(eb * 12) : (kmh < 55 ? 4 : 0);
    // forces per tonne (m/s^2)
    const g = -9.81 * gradeAt(x) / 1000;
    const res = (0.9 + 0.0045 * kmh + 0.00012 * kmh * kmh) * 9.81 / 1000;
    const ebAcc = eb * 0.045;
    const airAcc = cyl / 130 * 0.155;
    const trac = handle > 0 ? 0.02 : 0;
    v = Math.max(3, v + (g - res - ebAcc - airAcc + trac));
    x += v; t += 1;
    s.t.push(t); s.x.push(Math.round(x)); s.v.push(kmh); s.pipe.push(pipe); s.cyl.push(cyl);
    s.eq.push(eq); s.handle.push(handle); s.eb.push(eb);
  }
  for (const c of cycles) {
    if (c.C1 == null) { c.C1 = { ...c.B, reduction_kpa: undefined }; delete c.C1.reduction_kpa; }
    if (c.N_BC1 == null) c.N_BC1 = 0.3;
    c.N_C1C2 = r2(between(...d.eb));
    c.N_C2D = r2(between(0.45, 0.7));
    if (c.C == null) c.C = null;
    c.release_to_next_s = c.C && c.D ? c.D.t_s - c.C.t_s : null;
    c.recharge_needed_s = Math.round(20 + c.B.reduction_kpa * 0.9);
    delete c._c2at;
  }
  return { s, cycles };
}

function forcesFor(d, cycles) {
  // the compressive peak scales with reduction and EB level (poorer skill = harder)
  const worstRed = Math.max(...cycles.map((c) => c.B.reduction_kpa));
  const fc = -(600 + (1 - d.skill) * 900 + (worstRed - 50) * 5 + between(-80, 120));
  const ft = 450 + (1 - d.skill) * 600 + between(-60, 100);
  return { fc: Math.max(-1800, fc), ft: Math.min(1300, ft) };
}

const trips = [], details = {}, series = {}, forces = {};
for (let i = 0; i < 21; i++) {
  const d = DRIVERS[i % 3];
  const trip_id = 101 + i;
  const start_ms = DAY0 + i * 86400000 + Math.round(between(0, 10)) * 1800000;
  const { s, cycles } = simulate(d, i);
  const n = s.t.length;
  const end_ms = start_ms + (n + 1200) * 1000;
  const { fc, ft } = forcesFor(d, cycles);
  const wt = 250 + (1 - d.skill) * 90 + cycles.length * 6 + between(-15, 15);
  const scIdx = s.x.map((x, k) => (x >= SC_FROM && x <= SC_TO ? k : -1)).filter((k) => k >= 0);
  const tr = scIdx.length;
  const wc = cycles.reduce((a, c) => (c.B.reduction_kpa > a.B.reduction_kpa ? c : a), cycles[0]);
  const maxComp = { force_kn: r1(fc), coupler: 95 + Math.round(between(0, 30)), t_s: wc.B.t_s + 6, km_post_m: wc.B.km_post_m + 120 };
  const wcC = cycles.find((c) => c.C) || cycles[0];
  const maxTens = { force_kn: r1(ft), coupler: 100 + Math.round(between(0, 20)), t_s: (wcC.C || wcC.B).t_s + 12, km_post_m: (wcC.C || wcC.B).km_post_m + 180 };
  const train_number = String(3501 + (i % 4) * 2);
  trips.push({ d, trip_id, start_ms, end_ms, train_number, cycles, fc, ft, wt, tr, maxComp, maxTens });
  // series with envelope
  const eps = s.x.map((x) => (x >= SC_FROM && x <= SC_TO));
  const env = s.t.map((t, k) => {
    if (!eps[k]) return [null, null];
    let comp = -(180 + s.eb[k] * 320), tens = 60 + (1 - s.eb[k]) * 120;
    for (const c of cycles) {
      const dtB = t - c.B.t_s;
      if (dtB >= 0 && dtB < 60) comp += (fc + 400) * Math.exp(-Math.pow((dtB - 8) / 9, 2));
      if (c.C) {
        const dtC = t - c.C.t_s;
        if (dtC >= 0 && dtC < 80) tens += (ft - 150) * Math.exp(-Math.pow((dtC - 14) / 12, 2));
      }
    }
    return [tens + between(-15, 15), comp + between(-15, 15)];
  });
  const STEP = Math.ceil(n / 500);
  const pick = (arr, f = r1) => arr.filter((_, k) => k % STEP === 0).map(f);
  const vrec = s.v.map((v, k) => (eps[k] ? v + between(-1.6, 1.6) : null));
  series[trip_id] = {
    trip_id, points: Math.ceil(n / STEP),
    t_s: pick(s.t, (x) => x), km_post_m: pick(s.x, (x) => x),
    speed_kmh: pick(s.v), speed_reconstructed_kmh: pick(vrec), limit_kmh: pick(s.x.map(limitAt), (x) => x),
    pipe_kpa: pick(s.pipe), cylinder_kpa: pick(s.cyl), eq_res_kpa: pick(s.eq), handle_level: pick(s.handle, (x) => x),
    eb_level: pick(s.eb, r2), max_tensile_kn: pick(env.map((e) => e[0])), max_compressive_kn: pick(env.map((e) => e[1])),
    markers: cycles.flatMap((c) => ['B', 'C1', 'C', 'C2', 'D'].filter((k) => c[k]).map((k) => ({
      kind: k, scene_id: SCENE, cycle: c.index, t_s: c[k].t_s, km_post_m: c[k].km_post_m, speed_kmh: c[k].speed_kmh,
    }))),
  };
  const along = [];
  for (let j = 0; j < COUPLERS; j++) {
    const u = j / (COUPLERS - 1);
    const peak = Math.exp(-Math.pow((j - maxComp.coupler) / 55, 2));
    along.push(r1(-120 * (1 - u) + fc * peak + between(-20, 20)));
  }
  forces[trip_id] = { trip_id, scenes: [{ scene_id: SCENE, kind: 'compressive', t_s: maxComp.t_s, km_post_m: maxComp.km_post_m, coupler_force_kn: along }] };
}

// scoring: min/max normalisation over the 21 trips (ltd-model section 10)
const W = { safety_first: { f: 0.4, e: 0.25, t: 0.25, m: 0.1 }, energy_first: { f: 0.2, e: 0.5, t: 0.2, m: 0.1 } };
const mm = (k) => [Math.min(...trips.map(k)), Math.max(...trips.map(k))];
const [fcMin, fcMax] = mm((t) => Math.abs(t.fc)), [wMin, wMax] = mm((t) => t.wt);
const T_PLAN = Math.round(trips.reduce((a, t) => a + t.tr, 0) / trips.length);
const [tMin, tMax] = mm((t) => Math.abs(t.tr - T_PLAN));
for (const t of trips) {
  const nf = (fcMax - Math.abs(t.fc)) / (fcMax - fcMin), ne = (wMax - t.wt) / (wMax - wMin);
  const nt = (tMax - Math.abs(t.tr - T_PLAN)) / (tMax - tMin || 1);
  t.omega = t.d.skill > 0.5 && t.cycles.every((c) => c.B.reduction_kpa <= 60) ? 1 : (t.d.skill > 0.5 ? 1 : 0);
  t.scores = {};
  for (const [p, w] of Object.entries(W)) {
    const parts = { f: r3(w.f * nf), e: r3(w.e * ne), t: r3(w.t * nt), m: r3(w.m * t.omega) };
    t.scores[p] = { total: r3(parts.f + parts.e + parts.t + parts.m), ...parts };
  }
  // rule breaks
  t.violations = [];
  for (const c of t.cycles) {
    if (c.C && c.C.speed_kmh < 35) t.violations.push({ rule_id: 'release_speed_low', t_s: c.C.t_s, km_post_m: c.C.km_post_m, value: c.C.speed_kmh, limit: 35.0, message: `release at ${c.C.speed_kmh} km/h below 35 km/h` });
    if (c.release_to_next_s != null && c.release_to_next_s < c.recharge_needed_s) t.violations.push({ rule_id: 'recharge_too_short', t_s: c.D.t_s, km_post_m: c.D.km_post_m, value: c.release_to_next_s, limit: c.recharge_needed_s, message: `next application ${c.release_to_next_s} s after release, recharge needs ${c.recharge_needed_s} s` });
    if (c.N_C1C2 >= 0.95) t.violations.push({ rule_id: 'eb_full_level', t_s: c.C1.t_s, km_post_m: c.C1.km_post_m, value: c.N_C1C2, limit: 0.95, message: `electric brake at level ${c.N_C1C2} (full) before release` });
    if (c.B.reduction_kpa > 80) t.violations.push({ rule_id: 'reduction_large', t_s: c.B.t_s, km_post_m: c.B.km_post_m, value: c.B.reduction_kpa, limit: 80, message: `pipe reduction ${c.B.reduction_kpa} kPa over the 80 kPa preferred maximum` });
  }
  if (Math.abs(t.fc) > 1500) t.violations.push({ rule_id: 'coupler_force_high', t_s: t.maxComp.t_s, km_post_m: t.maxComp.km_post_m, value: r1(t.fc), limit: -1500, message: `compressive coupler force ${Math.round(-t.fc)} kN over 1500 kN` });
}

const write = (name, obj) => writeFileSync(join(OUT, name), JSON.stringify(obj) + '\n');
const median = (a) => { const b = a.filter((x) => x != null).sort((p, q) => p - q); return b.length ? b[Math.floor(b.length / 2)] : null; };

for (const t of trips) {
  details[t.trip_id] = {
    trip: { trip_id: t.trip_id, train_number: t.train_number, driver_id: t.d.driver_id, driver_name: t.d.driver_name, loco_type: 'HXD1',
      gross_t: 20000 + Math.round(between(-150, 150)), cars: 210, start_ms: t.start_ms, end_ms: t.end_ms, rows: 3600 + Math.round(between(0, 900)), route: '1' },
    analysis: { run_id: 3, status: 'ok', engine_version: '0.1.0', error: null },
    scenes: [{
      scene_id: SCENE, from_km_post_m: SC_FROM, to_km_post_m: SC_TO, cycles: t.cycles,
      indicators: { f_cmax_kn: r1(Math.abs(t.fc)), w_t_kwh: r1(t.wt), t_r_s: t.tr, t_plan_s: T_PLAN, omega_m: t.omega },
      reconstruction: { speed_error_mean_kmh: r2(between(0.5, 1.2)), speed_error_max_kmh: r2(between(1.6, 2.8)), max_tensile: t.maxTens, max_compressive: t.maxComp, calibrated: false, resistance_scale: 1.0,
        gear_capacity: { solid_connections: 0, over_limit_connections: 0, exceeded: false } },
      scores: { safety_first: t.scores.safety_first, energy_first: t.scores.energy_first },
    }],
    violations: t.violations,
  };
  write(`trip_${t.trip_id}.json`, details[t.trip_id]);
  write(`series_${t.trip_id}.json`, series[t.trip_id]);
  write(`forces_${t.trip_id}.json`, forces[t.trip_id]);
}

for (const p of Object.keys(W)) {
  const items = trips.map((t) => ({ trip_id: t.trip_id, start_ms: t.start_ms, end_ms: t.end_ms, train_number: t.train_number,
    driver_id: t.d.driver_id, driver_name: t.d.driver_name, loco_type: 'HXD1', gross_t: details[t.trip_id].trip.gross_t,
    rows: details[t.trip_id].trip.rows, score: t.scores[p].total, violations: t.violations.length, status: 'ok' }))
    .sort((a, b) => b.start_ms - a.start_ms);
  write(`trips_${p}.json`, { total: items.length, limit: 50, offset: 0, profile: p, items });
  const drivers = DRIVERS.map((d) => {
    const mine = trips.filter((t) => t.d === d);
    const sc = mine.map((t) => t.scores[p].total);
    return { driver_id: d.driver_id, driver_name: d.driver_name, trips: mine.length, scored_trips: mine.length,
      mean_score: r3(sc.reduce((a, b) => a + b, 0) / sc.length), best_score: Math.max(...sc), worst_score: Math.min(...sc),
      last_trip_ms: Math.max(...mine.map((t) => t.start_ms)), violations: mine.reduce((a, t) => a + t.violations.length, 0) };
  }).sort((a, b) => b.mean_score - a.mean_score).map((d, k) => ({ ...d, rank: k + 1 }));
  write(`drivers_${p}.json`, { profile: p, drivers });
  const all = trips.map((t) => t.scores[p].total);
  write(`scenes_${p}.json`, { scenes: [{ scene_id: SCENE, line: 'daqin-demo', from_km_post_m: SC_FROM, to_km_post_m: SC_TO, length_m: SC_TO - SC_FROM,
    mean_grade_permille: GRADE, trips: trips.length, best_score: Math.max(...all), mean_score: r3(all.reduce((a, b) => a + b, 0) / all.length) }] });
  const lb = [...trips].sort((a, b) => b.scores[p].total - a.scores[p].total).map((t, k) => ({
    rank: k + 1, trip_id: t.trip_id, driver_id: t.d.driver_id, driver_name: t.d.driver_name, start_ms: t.start_ms,
    total: t.scores[p].total, parts: { f: t.scores[p].f, e: t.scores[p].e, t: t.scores[p].t, m: t.scores[p].m },
    f_cmax_kn: r1(Math.abs(t.fc)), w_t_kwh: r1(t.wt), t_r_s: t.tr, omega_m: t.omega }));
  write(`leaderboard_${p}.json`, { scene_id: SCENE, profile: p, items: lb });
  const best = lb[0] && trips.find((t) => t.trip_id === lb[0].trip_id);
  const kp = (t) => ({
    v_B: median(t.cycles.map((c) => c.B.speed_kmh)), v_C: median(t.cycles.map((c) => c.C && c.C.speed_kmh)),
    reduction: median(t.cycles.map((c) => c.B.reduction_kpa)), N_BC1: median(t.cycles.map((c) => c.N_BC1)),
    N_C1C2: median(t.cycles.map((c) => c.N_C1C2)), N_C2D: median(t.cycles.map((c) => c.N_C2D)),
    release_to_next: median(t.cycles.map((c) => c.release_to_next_s)),
  });
  const UNITS = { v_B: 'km/h', v_C: 'km/h', reduction: 'kPa', N_BC1: 'level', N_C1C2: 'level', N_C2D: 'level', release_to_next: 's' };
  const REC = { v_C: 40.0, reduction: 50 };
  for (const d of DRIVERS) {
    const mine = trips.filter((t) => t.d === d).sort((a, b) => a.start_ms - b.start_ms);
    const per = mine.map(kp), bestKp = kp(best);
    const key_points = Object.keys(UNITS).map((name) => ({ name, unit: UNITS[name], driver: r2(median(per.map((k) => k[name]))), cohort_best: r2(bestKp[name]), recommended: REC[name] ?? null }));
    const viol = {};
    for (const t of mine) for (const v of t.violations) {
      const e = (viol[v.rule_id] ||= { rule_id: v.rule_id, count: 0, score_cost: 0, example: { trip_id: t.trip_id, ...v } });
      e.count += 1; e.score_cost += 0.02 + (v.rule_id === 'coupler_force_high' ? 0.03 : 0);
      delete e.example.rule_id;
    }
    const top = Object.values(viol).map((v) => ({ ...v, score_cost: r3(v.score_cost) })).sort((a, b) => b.score_cost - a.score_cost).slice(0, 5);
    const vC = key_points.find((k) => k.name === 'v_C');
    const advice = [];
    if (vC.driver < 40) advice.push(`Release at 40 km/h or above: your median release speed on ${SCENE} is ${vC.driver} km/h, the best trips release at ${vC.cohort_best} km/h.`);
    const red = key_points.find((k) => k.name === 'reduction');
    if (red.driver > 50) advice.push(`Use a 50 kPa reduction: your median reduction is ${red.driver} kPa; a deeper reduction needs a longer recharge and raises the compressive coupler force.`);
    const nc = key_points.find((k) => k.name === 'N_C1C2');
    if (nc.driver > 0.8) advice.push(`Hold the electric brake below full level before the release: your median level is ${nc.driver}, the best trips hold ${nc.cohort_best}.`);
    if (!advice.length) advice.push(`Keep it up: your key points on ${SCENE} are close to the best trips of the cohort.`);
    const mi = (k) => median(mine.map(k));
    write(`feedback_${d.driver_id}_${p}.json`, {
      driver: { driver_id: d.driver_id, driver_name: d.driver_name }, profile: p,
      trips: mine.map((t) => ({ trip_id: t.trip_id, start_ms: t.start_ms, train_number: t.train_number, score: t.scores[p].total })),
      trend: Object.fromEntries(Object.keys(W).map((q) => [q, mine.map((t) => ({ trip_id: t.trip_id, start_ms: t.start_ms, total: t.scores[q].total }))])),
      scenes: [{ scene_id: SCENE, trips: mine.length, key_points,
        indicators: { f_cmax_kn: { driver: r1(mi((t) => Math.abs(t.fc))), cohort_best: r1(Math.abs(best.fc)) },
          w_t_kwh: { driver: r1(mi((t) => t.wt)), cohort_best: r1(best.wt) }, t_r_s: { driver: mi((t) => t.tr), cohort_best: best.tr } } }],
      top_violations: top, advice,
    });
  }
}
console.log(`wrote ${trips.length} trips to ${OUT}; cycles per trip:`, trips.map((t) => t.cycles.length).join(','),
  '; v_C:', trips.map((t) => t.cycles.map((c) => c.C && c.C.speed_kmh).join('/')).join(' '),
  '; Fc:', trips.map((t) => Math.round(t.fc)).join(','));
