// The dashboard's page: fetches the folder's JSON, draws it as SVG, and fetches again when
// the server's event stream says the folder changed. Charts are drawn by hand (a line chart
// and a scatter are a few dozen lines; no library to vendor, load or keep up to date).
'use strict';

const token = new URLSearchParams(location.search).get('token');
const $ = (id) => document.getElementById(id);
const SVG = 'http://www.w3.org/2000/svg';
const COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#17becf'];
let overview = null;
let chosen = null; // { kind: 'run' | 'evolution', name }
let liveRates = [];

function url(path, params = {}) {
  const u = new URL(path, location.origin);
  for (const [k, v] of Object.entries(params)) u.searchParams.set(k, v);
  if (token) u.searchParams.set('token', token);
  return u.toString();
}

async function get(path, params) {
  const r = await fetch(url(path, params));
  if (!r.ok) throw new Error(`${path}: ${r.status} ${await r.text()}`);
  return r.json();
}

function fmt(v, digits = 3) {
  return v === null || v === undefined || Number.isNaN(v) ? '–' : Number(v).toFixed(digits);
}

function duration(s) {
  if (s === null || s === undefined) return '–';
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60);
  return h > 0 ? `${h} h ${m} min` : m > 0 ? `${m} min` : `${Math.round(s)} s`;
}

function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function svgEl(tag, attrs) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}

// series: [{ name, points: [[x, y]], dots }]; the SVG's data-points counts what is drawn.
function chart(svg, series, xLabel, yLabel) {
  const W = 460, H = 260, L = 58, R = 12, T = 12, B = 38;
  svg.replaceChildren();
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  const all = series.flatMap((s) => s.points).filter((p) => p[0] !== null && p[1] !== null && isFinite(p[0]) && isFinite(p[1]));
  svg.dataset.points = all.length;
  if (all.length === 0) {
    svg.appendChild(svgEl('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle' })).textContent = 'no data yet';
    return;
  }
  let [x0, x1] = [Math.min(...all.map((p) => p[0])), Math.max(...all.map((p) => p[0]))];
  let [y0, y1] = [Math.min(...all.map((p) => p[1])), Math.max(...all.map((p) => p[1]))];
  if (x1 === x0) { x0 -= 1; x1 += 1; }
  if (y1 === y0) { y0 -= Math.abs(y0) * 0.1 + 0.1; y1 += Math.abs(y1) * 0.1 + 0.1; }
  const X = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
  const Y = (y) => H - B - ((y - y0) / (y1 - y0)) * (H - T - B);
  svg.appendChild(svgEl('line', { x1: L, y1: H - B, x2: W - R, y2: H - B, stroke: '#999' }));
  svg.appendChild(svgEl('line', { x1: L, y1: T, x2: L, y2: H - B, stroke: '#999' }));
  for (let i = 0; i <= 4; i++) {
    const xv = x0 + ((x1 - x0) * i) / 4, yv = y0 + ((y1 - y0) * i) / 4;
    svg.appendChild(svgEl('text', { x: X(xv), y: H - B + 14, 'text-anchor': 'middle' })).textContent = +xv.toPrecision(3);
    svg.appendChild(svgEl('text', { x: L - 4, y: Y(yv) + 4, 'text-anchor': 'end' })).textContent = +yv.toPrecision(3);
  }
  svg.appendChild(svgEl('text', { x: (L + W - R) / 2, y: H - 4, 'text-anchor': 'middle' })).textContent = xLabel;
  svg.appendChild(svgEl('text', { x: 12, y: (T + H - B) / 2, transform: `rotate(-90 12 ${(T + H - B) / 2})`, 'text-anchor': 'middle' })).textContent = yLabel;
  series.forEach((s, k) => {
    const colour = COLOURS[k % COLOURS.length];
    const pts = s.points.filter((p) => p[0] !== null && p[1] !== null && isFinite(p[0]) && isFinite(p[1]));
    if (s.dots) {
      for (const p of pts) svg.appendChild(svgEl('circle', { cx: X(p[0]), cy: Y(p[1]), r: 3, fill: colour }));
    } else {
      svg.appendChild(svgEl('polyline', { points: pts.map((p) => `${X(p[0])},${Y(p[1])}`).join(' '), fill: 'none', stroke: colour, 'stroke-width': 2 }));
    }
    svg.appendChild(svgEl('text', { x: L + 8, y: T + 12 + 13 * k, fill: colour })).textContent = s.name;
  });
}

const zip = (xs, ys) => (xs || []).map((x, i) => [x, ys ? ys[i] : null]);
const bestSoFar = (ys) => { let b = -Infinity; return (ys || []).map((y) => (b = Math.max(b, y ?? -Infinity))); };

function table(t, header, rows, pick) {
  t.replaceChildren();
  if (rows.length === 0) return;
  const head = el('tr');
  for (const h of header) head.appendChild(el('th', {}, h));
  t.appendChild(head);
  for (const r of rows) {
    const tr = el('tr', pick ? { class: 'pick' } : {});
    for (const c of r.cells) tr.appendChild(el('td', {}, c));
    if (pick) tr.addEventListener('click', () => pick(r));
    if (r.chosen) tr.classList.add('chosen');
    t.appendChild(tr);
  }
}

function renderOverview() {
  const o = overview;
  $('folder').textContent = `${o.folder} (${o.kind})`;
  const count = (s) => o.runs.filter((r) => r.state === s).length;
  $('totals').textContent = o.runs.length
    ? `${o.runs.length} runs: ${count('finished')} finished, ${count('running')} running, ${count('stopped')} stopped, ${count('planned')} not started`
    : `${o.evolutions.length} evolution(s)`;
  // A grid of robot × target, one square per run (seed, learner), for suites.
  const grid = $('grid');
  grid.replaceChildren();
  if (o.runs.length > 1) {
    const robots = [...new Set(o.runs.map((r) => r.robot))];
    const targets = [...new Set(o.runs.map((r) => r.target))].sort((a, b) => a - b);
    const t = el('table');
    const head = el('tr');
    head.appendChild(el('th', {}, 'robot \\ target'));
    for (const tg of targets) head.appendChild(el('th', {}, `${tg}°`));
    t.appendChild(head);
    for (const robot of robots) {
      const tr = el('tr');
      tr.appendChild(el('td', {}, robot));
      for (const tg of targets) {
        const td = el('td');
        for (const r of o.runs.filter((r) => r.robot === robot && r.target === tg)) {
          const c = el('span', { class: `cell ${r.state}`, title: `${r.name}: ${r.state}, ${r.evaluations}/${r.budget} evaluations, best ${fmt(r.best_fitness)}` });
          if (chosen && chosen.name === r.name) c.classList.add('chosen-cell');
          c.addEventListener('click', () => choose({ kind: 'run', name: r.name }));
          td.appendChild(c);
        }
        tr.appendChild(td);
      }
      t.appendChild(tr);
    }
    grid.appendChild(t);
  }
  table($('runs'), ['run', 'learner', 'state', 'generation', 'evaluations', 'best fitness', 'δ (°)', 'ETA'],
    o.runs.map((r) => ({ name: r.name, chosen: chosen && chosen.name === r.name, cells: [r.name || o.folder, r.learner, r.state, r.done, `${r.evaluations} / ${r.budget}`, fmt(r.best_fitness), fmt(r.best_delta_deg, 1), duration(r.eta_seconds)] })),
    (r) => choose({ kind: 'run', name: r.name }));
  table($('evolutions'), ['evolution', 'learner', 'inheritance', 'state', 'generation', 'best', 'mean', 'evaluations'],
    o.evolutions.map((e) => ({ name: e.name, chosen: chosen && chosen.name === e.name, cells: [e.name || o.folder, e.learner, e.inheritance, e.state, `${e.done} / ${e.planned}`, fmt(e.best_fitness), fmt(e.mean_fitness), e.evaluations] })),
    (e) => choose({ kind: 'evolution', name: e.name }));
}

async function renderRun(name) {
  const r = await get('/api/run', { name });
  const g = r.generations;
  $('run').hidden = false;
  $('evolution').hidden = true;
  $('run-title').textContent = `${name || overview.folder}: ${r.robot}, target ${r.target}°, seed ${r.seed}, ${r.learner}`;
  $('run-generations').textContent = (g.generation || []).length;
  const spent = g.evaluations && g.evaluations.length ? g.evaluations[g.evaluations.length - 1] : 0;
  $('run-evaluations').textContent = `${spent} of ${r.budget}`;
  $('run-best').textContent = fmt(Math.max(...bestSoFar(g.best_fitness), -Infinity));
  chart($('fitness-chart'), [{ name: 'best', points: zip(g.generation, g.best_fitness) }, { name: 'mean', points: zip(g.generation, g.mean_fitness) }], 'generation', 'fitness');
  chart($('delta-chart'), [{ name: 'mean δ (°)', points: zip(g.generation, g.mean_delta_deg) }, { name: 'movers (%)', points: zip(g.generation, (g.mover_share || []).map((s) => (s === null ? null : 100 * s))) }], 'generation', 'δ (°), movers (%)');
  const rate = (g.evaluations || []).map((e, i) => [i, i === 0 ? e / g.wall_seconds[0] : (e - g.evaluations[i - 1]) / (g.wall_seconds[i] - g.wall_seconds[i - 1])]);
  chart($('rate-chart'), [{ name: 'evaluations / s', points: rate }], 'generation', 'evaluations / s');
  $('front-figure').hidden = r.front.length === 0;
  if (r.front.length) chart($('front-chart'), [{ name: `front (${r.front.length} points)`, points: r.front, dots: true }], 'distProjection (m)', 'δ (°)');
  $('trajectories-figure').hidden = !r.trajectories;
  if (r.trajectories) $('trajectories').src = url(`/files/${name ? name + '/' : ''}trajectories.png`, { v: g.generation ? g.generation.length : 0 });
  $('replay').hidden = !r.replay;
  $('replay').href = url('/viewer', { name });
  // The other learners on the same case (robot, target, seed).
  const others = overview.runs.filter((o) => o.robot === r.robot && o.target === r.target && o.seed === r.seed);
  $('compare-figure').hidden = others.length < 2;
  if (others.length > 1) {
    const series = [];
    for (const o of others) {
      const d = o.name === name ? r : await get('/api/run', { name: o.name });
      series.push({ name: o.learner, points: zip(d.generations.evaluations, bestSoFar(d.generations.best_fitness)) });
    }
    chart($('compare-chart'), series, 'evaluations', 'best fitness so far');
  }
}

function drawBody(body) {
  const fig = el('figure');
  const svg = svgEl('svg', {});
  const xs = body.cells.map((c) => c[0]), ys = body.cells.map((c) => c[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const n = Math.max(x1 - x0, y1 - y0) + 1;
  svg.setAttribute('viewBox', `0 0 ${n} ${n}`);
  for (const [x, y, kind] of body.cells) {
    const k = kind === 'Core' ? 'core' : kind === 'ActiveHinge' ? 'hinge' : 'brick';
    svg.appendChild(svgEl('rect', { x: x - x0 + 0.05, y: y1 - y + 0.05, width: 0.9, height: 0.9, class: k }));
  }
  fig.appendChild(svg);
  fig.appendChild(el('figcaption', {}, `b${String(body.id).padStart(5, '0')}: ${fmt(body.fitness)}`));
  return fig;
}

async function renderEvolution(name) {
  const e = await get('/api/evolution', { name });
  const g = e.generations;
  $('run').hidden = true;
  $('evolution').hidden = false;
  $('evolution-title').textContent = name || overview.folder;
  $('evolution-generations').textContent = (g.generation || []).length;
  $('evolution-planned').textContent = e.planned;
  const learning = e.newborns.filter((n) => n.evaluations < e.infancy_evaluations);
  $('newborns').textContent = `${e.newborns.length} newborn infancies this generation, ${learning.length} still learning (${e.newborns.reduce((s, n) => s + n.evaluations, 0)} of their ${e.newborns.length * e.infancy_evaluations} evaluations done)`;
  chart($('evolution-chart'), [{ name: 'best', points: zip(g.generation, g.best_fitness) }, { name: 'mean', points: zip(g.generation, g.mean_fitness) }], 'generation', 'learned fitness');
  chart($('lineage-chart'), [{ name: 'ancestors', points: e.lineage.map((l) => [l.generation, l.fitness]) }], 'generation born', 'learned fitness');
  $('lineage').replaceChildren(...e.lineage.map((l) => el('li', {}, `b${String(l.id).padStart(5, '0')}, born in generation ${l.generation} (${l.made}): ${fmt(l.fitness)}`)));
  $('bodies').replaceChildren(...e.bodies.map(drawBody));
}

async function renderCluster() {
  // The whole folder's workers: a suite's runs share them.
  const c = await get('/api/cluster');
  table($('workers'), ['worker', 'evaluations', 'mean s', 're-queued', 'checks', 'failed checks', 'redone here', 'quarantined'],
    c.workers.map((w) => ({ cells: [w.worker, w.accepted, fmt(w.mean_seconds, 2), w.requeued, w.verified, w.wrong, w.redone, w.quarantined ? 'yes' : 'no'] })));
  if (c.live) renderLive(c.live);
  else if (!liveRates.length) $('live').textContent = `From the dispatch logs of ${c.runs} run(s); ${c.cached} evaluations served by the cache.`;
}

function renderLive(live) {
  liveRates.push([liveRates.length, live.per_second]);
  if (liveRates.length > 300) liveRates.shift();
  $('live').textContent = `Live: ${live.workers} worker(s), ${live.slots} slots, ${live.busy} busy, ${live.queued} queued · ${live.completed} evaluations, ${fmt(live.per_second, 2)}/s · ${live.requeued} re-queued · ${live.verified} checked, ${live.mismatches} failed · ${live.quarantined} quarantined`;
  const each = live.each || [];
  table($('live-workers'), ['worker (zid)', 'slots', 'busy', 'connected', 'quarantined'],
    each.map((w) => ({ cells: [w.zid, w.slots, w.busy, w.alive ? 'yes' : 'no', w.quarantined ? 'yes' : 'no'] })));
  $('live-rate-figure').hidden = false;
  chart($('live-rate-chart'), [{ name: 'evaluations / s (30 s window)', points: liveRates.map((p, i) => [i, p[1]]) }], 'seconds (every 1.2 s)', 'evaluations / s');
}

async function choose(c) {
  chosen = c;
  await refresh(false);
}

async function refresh(counted = true) {
  try {
    overview = await get('/api/overview');
    if (!chosen) {
      if (overview.kind === 'evolution' || (overview.runs.length === 0 && overview.evolutions.length)) chosen = { kind: 'evolution', name: overview.evolutions[0].name };
      else if (overview.runs.length) chosen = { kind: 'run', name: (overview.runs.find((r) => r.state === 'running') || overview.runs[0]).name };
    }
    renderOverview();
    if (chosen && chosen.kind === 'run') await renderRun(chosen.name);
    if (chosen && chosen.kind === 'evolution') await renderEvolution(chosen.name);
    await renderCluster();
    $('updated').textContent = `updated ${new Date().toLocaleTimeString()}`;
    if (counted) document.body.dataset.updates = Number(document.body.dataset.updates) + 1;
    if (!document.body.dataset.firstGenerations) document.body.dataset.firstGenerations = $('run-generations').textContent;
  } catch (e) {
    console.log('error', e.message, e.stack);
    $('updated').textContent = `error: ${e.message}`;
    $('updated').className = 'error';
  }
}

const events = new EventSource(url('/api/events'));
events.addEventListener('open', () => { $('status').textContent = 'live'; $('status').className = 'on'; });
events.addEventListener('error', () => { $('status').textContent = 'reconnecting…'; $('status').className = 'off'; });
events.addEventListener('change', () => refresh());
events.addEventListener('cluster', (e) => renderLive(JSON.parse(e.data)));
