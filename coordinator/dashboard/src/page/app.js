// The dashboard's page: fetches the folder's JSON, draws it as SVG, and fetches again when
// the server's event stream says the folder changed. Charts are drawn by hand (a line chart
// and a scatter are a few dozen lines; no library to vendor, load or keep up to date).
'use strict';

// With a token, the first load's `?token=` is now a cookie (HttpOnly: this script never sees
// it), so the address bar drops it: it is not bookmarked, shared or shown.
if (new URLSearchParams(location.search).has('token')) history.replaceState(null, '', location.pathname + location.hash);

const $ = (id) => document.getElementById(id);
const SVG = 'http://www.w3.org/2000/svg';
const COLOURS = ['#1f77b4', '#d62728', '#2ca02c', '#ff7f0e', '#9467bd', '#8c564b', '#17becf'];
let overview = null;
let chosen = null; // { kind: 'run' | 'evolution', name }
let liveRates = []; // [seconds since the page opened, evaluations / s]
const opened = performance.now();
let sortBy = { column: 0, down: false };

function url(path, params = {}) {
  const u = new URL(path, location.origin);
  for (const [k, v] of Object.entries(params)) u.searchParams.set(k, v);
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

// Round ticks over [lo, hi]: steps of 1, 2 or 5 × 10^k (whole numbers only if `integer`),
// and the axis widened to the ticks around the data.
function ticks(lo, hi, integer) {
  const raw = (hi - lo) / 5;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const r = raw / mag;
  let step = (r >= 7.5 ? 10 : r >= 3.5 ? 5 : r >= 1.5 ? 2 : 1) * mag;
  if (integer) step = Math.max(1, Math.round(step));
  const first = Math.floor(lo / step + 1e-9) * step, last = Math.ceil(hi / step - 1e-9) * step;
  const values = [];
  for (let i = 0; first + i * step <= last + step * 1e-6; i++) values.push(+(first + i * step).toPrecision(12));
  const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return { lo: first, hi: last, values, label: (v) => v.toFixed(digits) };
}

function range(points, integer) {
  const xs = points.filter((v) => v !== null && isFinite(v));
  let [lo, hi] = [Math.min(...xs), Math.max(...xs)];
  if (hi === lo) { lo -= Math.abs(lo) * 0.1 + (integer ? 1 : 0.1); hi += Math.abs(hi) * 0.1 + (integer ? 1 : 0.1); }
  return ticks(lo, hi, integer);
}

const finite = (p) => p[0] !== null && p[1] !== null && isFinite(p[0]) && isFinite(p[1]);

// series: [{ name, points: [[x, y]], dots, right }]; a series marked `right` is read on a
// second axis (its unit differs). The SVG's data-points counts what is drawn.
function chart(svg, series, axes) {
  const W = 430, H = 250, L = 58, T = 12, B = 38;
  const twin = series.some((s) => s.right);
  const R = twin ? 52 : 18;
  svg.replaceChildren();
  svg.setAttribute('viewBox', `0 0 ${W} ${H}`);
  const all = series.flatMap((s) => s.points.filter(finite));
  svg.dataset.points = all.length;
  if (all.length === 0) {
    svg.appendChild(svgEl('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle' })).textContent = 'no data yet';
    return;
  }
  const xt = range(all.map((p) => p[0]), axes.integerX);
  const side = (right) => series.filter((s) => !!s.right === right).flatMap((s) => s.points.filter(finite)).map((p) => p[1]);
  const yt = range(side(false).length ? side(false) : side(true));
  const yt2 = twin ? range(side(true)) : null;
  const X = (x) => L + ((x - xt.lo) / (xt.hi - xt.lo)) * (W - L - R);
  const Y = (t) => (y) => H - B - ((y - t.lo) / (t.hi - t.lo)) * (H - T - B);
  svg.appendChild(svgEl('line', { x1: L, y1: H - B, x2: W - R, y2: H - B, stroke: '#999' }));
  svg.appendChild(svgEl('line', { x1: L, y1: T, x2: L, y2: H - B, stroke: '#999' }));
  for (const v of xt.values) svg.appendChild(svgEl('text', { x: X(v), y: H - B + 14, 'text-anchor': 'middle' })).textContent = xt.label(v);
  for (const v of yt.values) {
    svg.appendChild(svgEl('line', { x1: L, y1: Y(yt)(v), x2: W - R, y2: Y(yt)(v), stroke: '#f0f0f0' }));
    svg.appendChild(svgEl('text', { x: L - 4, y: Y(yt)(v) + 4, 'text-anchor': 'end' })).textContent = yt.label(v);
  }
  svg.appendChild(svgEl('text', { x: (L + W - R) / 2, y: H - 4, 'text-anchor': 'middle' })).textContent = axes.x;
  svg.appendChild(svgEl('text', { x: 12, y: (T + H - B) / 2, transform: `rotate(-90 12 ${(T + H - B) / 2})`, 'text-anchor': 'middle' })).textContent = axes.y;
  if (twin) {
    svg.appendChild(svgEl('line', { x1: W - R, y1: T, x2: W - R, y2: H - B, stroke: '#999' }));
    for (const v of yt2.values) svg.appendChild(svgEl('text', { x: W - R + 4, y: Y(yt2)(v) + 4, 'text-anchor': 'start' })).textContent = yt2.label(v);
    svg.appendChild(svgEl('text', { x: W - 8, y: (T + H - B) / 2, transform: `rotate(90 ${W - 8} ${(T + H - B) / 2})`, 'text-anchor': 'middle' })).textContent = axes.y2;
  }
  series.forEach((s, k) => {
    const colour = s.colour || COLOURS[k % COLOURS.length];
    const y = Y(s.right ? yt2 : yt);
    // Past the seven colours a series is told apart by its dashes.
    const dashed = s.dashed || (!s.colour && Math.floor(k / COLOURS.length) % 2 === 1);
    const pts = s.points.filter(finite);
    if (s.dots) {
      for (const p of pts) svg.appendChild(svgEl('circle', { cx: X(p[0]), cy: y(p[1]), r: 3, fill: colour }));
    } else {
      const line = svgEl('polyline', { points: pts.map((p) => `${X(p[0])},${y(p[1])}`).join(' '), fill: 'none', stroke: colour, 'stroke-width': 2 });
      if (dashed) line.setAttribute('stroke-dasharray', '4 3');
      svg.appendChild(line);
    }
  });
  // The legends after every line: each one's halo then lies over all the lines, not under the next.
  let row = 0;
  series.forEach((s, k) => {
    if (s.legend === false) return;
    const colour = s.colour || COLOURS[k % COLOURS.length];
    const dashed = !s.colour && Math.floor(k / COLOURS.length) % 2 === 1 ? ' (dashed)' : '';
    svg.appendChild(svgEl('text', { x: L + 8, y: T + 12 + 13 * row++, fill: colour, class: 'legend' })).textContent = s.name + (s.right ? ' (right axis)' : '') + (s.dots ? '' : dashed);
  });
}

const zip = (xs, ys) => (xs || []).map((x, i) => [x, ys ? ys[i] : null]);
const bestSoFar = (ys) => { let b = -Infinity; return (ys || []).map((y) => (b = Math.max(b, y ?? -Infinity))); };

// A table whose header sorts it (click again: the other way) and that `filter` narrows.
function table(t, header, rows, pick, sortable) {
  t.replaceChildren();
  if (rows.length === 0) return;
  const head = el('tr');
  header.forEach((h, i) => {
    const th = el('th', {}, h + (sortable && sortBy.column === i ? (sortBy.down ? ' ▼' : ' ▲') : ''));
    if (sortable) {
      th.classList.add('sort');
      th.addEventListener('click', () => { sortBy = { column: i, down: sortBy.column === i ? !sortBy.down : false }; renderOverview(); });
    }
    head.appendChild(th);
  });
  t.appendChild(head);
  if (sortable) {
    const key = (r) => r.sort?.[sortBy.column] ?? r.cells[sortBy.column];
    const order = (a, b) => {
      const [x, y] = [key(a), key(b)];
      const c = typeof x === 'number' && typeof y === 'number' ? x - y : String(x).localeCompare(String(y), undefined, { numeric: true });
      return sortBy.down ? -c : c;
    };
    rows = [...rows].sort(order);
  }
  for (const r of rows) {
    const tr = el('tr', pick ? { class: 'pick' } : {});
    for (const c of r.cells) tr.appendChild(el('td', {}, c));
    if (r.title) tr.title = r.title;
    if (r.state) tr.classList.add(`row-${r.state}`);
    if (pick) tr.addEventListener('click', () => pick(r));
    if (r.chosen) tr.classList.add('chosen');
    t.appendChild(tr);
  }
}

// Colours from low (dark blue) to high (yellow), as viridis runs.
const VIRIDIS = ['#440154', '#3b528b', '#21918c', '#5ec962', '#fde725'];
function scale(v, lo, hi) {
  if (v === null || !isFinite(v) || !isFinite(lo) || hi <= lo) return null;
  const t = Math.min(1, Math.max(0, (v - lo) / (hi - lo))) * (VIRIDIS.length - 1);
  return VIRIDIS[Math.round(t)];
}

function renderGrid(o) {
  const grid = $('grid');
  grid.replaceChildren();
  $('grid-controls').hidden = o.runs.length < 2;
  if (o.runs.length < 2) return;
  const by = $('colour-by').value;
  // Fitness: higher is better; δ: lower is better, so its scale runs the other way.
  const value = (r) => (by === 'delta' ? (r.best_delta_deg === null ? null : -r.best_delta_deg) : r.best_fitness);
  const values = o.runs.map(value).filter((v) => v !== null && v !== undefined && isFinite(v));
  const [lo, hi] = [Math.min(...values), Math.max(...values)];
  $('grid-scale').textContent = values.length
    ? (by === 'delta' ? `δ of the best: ${fmt(-lo, 1)}° (dark) to ${fmt(-hi, 1)}° (yellow)` : `best fitness: ${fmt(lo)} (dark) to ${fmt(hi)} (yellow)`)
    : '';
  const robots = [...new Set(o.runs.filter((r) => r.robot !== undefined).map((r) => r.robot))];
  const targets = [...new Set(o.runs.filter((r) => r.target !== undefined).map((r) => r.target))].sort((a, b) => a - b);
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
        const what = r.state === 'damaged' ? `damaged: ${r.reason}` : `${r.state}, ${r.evaluations}/${r.budget} evaluations, best ${fmt(r.best_fitness)}, δ ${fmt(r.best_delta_deg, 1)}°`;
        // The learner's initial marks the square (b: bo, c: cmaes, h: hyperneat, …).
        const c = el('span', { class: `cell ${r.state}`, title: `${r.name} (${r.learner}): ${what}` }, (r.learner || '?')[0]);
        const colour = r.state === 'damaged' ? null : scale(value(r), lo, hi);
        if (colour) c.style.background = colour;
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

function renderOverview() {
  const o = overview;
  $('folder').textContent = `${o.folder} (${o.kind})`;
  const count = (s) => o.runs.filter((r) => r.state === s).length;
  const damaged = count('damaged') + o.evolutions.filter((e) => e.state === 'damaged').length;
  $('totals').textContent = (o.runs.length
    ? `${o.runs.length} runs: ${count('finished')} finished, ${count('running')} running, ${count('stopped')} stopped, ${count('planned')} not started`
    : `${o.evolutions.length} evolution(s)`) + (damaged ? `; ${damaged} damaged (hover for why)` : '');
  renderGrid(o);
  const filter = $('filter').value.trim().toLowerCase();
  const shown = o.runs.filter((r) => !filter || [r.name, r.learner, r.state, r.robot].some((c) => String(c ?? '').toLowerCase().includes(filter)));
  $('filter-count').textContent = filter ? `${shown.length} of ${o.runs.length}` : '';
  $('filter-row').hidden = o.runs.length < 2;
  table($('runs'), ['run', 'learner', 'state', 'generation', 'evaluations', 'best fitness', 'δ (°)', 'ETA'],
    shown.map((r) => ({
      name: r.name, state: r.state, title: r.reason, chosen: chosen && chosen.name === r.name,
      cells: [r.name || o.folder, r.learner ?? '', r.state, r.done ?? '', r.state === 'damaged' ? r.reason : `${r.evaluations} / ${r.budget}`, fmt(r.best_fitness), fmt(r.best_delta_deg, 1), duration(r.eta_seconds)],
      sort: [r.name, r.learner ?? '', r.state, r.done ?? -1, r.evaluations ?? -1, r.best_fitness ?? -Infinity, r.best_delta_deg ?? Infinity, r.eta_seconds ?? Infinity],
    })),
    (r) => choose({ kind: 'run', name: r.name }), true);
  table($('evolutions'), ['evolution', 'learner', 'inheritance', 'state', 'generation', 'best', 'mean', 'evaluations'],
    o.evolutions.map((e) => ({
      name: e.name, state: e.state, title: e.reason, chosen: chosen && chosen.name === e.name,
      cells: e.state === 'damaged' ? [e.name || o.folder, '', '', 'damaged', e.reason, '', '', ''] : [e.name || o.folder, e.learner, e.inheritance, e.state, `${e.done} / ${e.planned}`, fmt(e.best_fitness), fmt(e.mean_fitness), e.evaluations],
    })),
    (e) => choose({ kind: 'evolution', name: e.name }));
  renderRelearnings(o.relearnings || []);
}

// Each relearning's comparison, as its relearn.md has it: per group the mean of the bodies'
// means with its 95% interval, and every body's mean as a dot beside it.
function renderRelearnings(relearnings) {
  const boxes = relearnings.map((r) => {
    const box = el('div', { class: 'relearning' });
    box.appendChild(el('h3', {}, `bodies learned again: ${r.name || overview.folder}`));
    if (r.state === 'damaged') {
      box.appendChild(el('p', { class: 'error' }, r.reason));
      return box;
    }
    box.appendChild(el('p', {}, `${r.done} of ${r.planned} runs finished · ${r.evaluations} evaluations a run · seeds ${r.seeds.join(', ')}`));
    const t = el('table', { class: 'relearn-groups' });
    table(t, ['group', 'bodies', 'mean of the bodies', '95% interval', 'median'],
      r.groups.map((g) => ({ cells: [g.group, g.bodies, fmt(g.mean), `${fmt(g.low)} – ${fmt(g.high)}`, fmt(g.median)] })));
    box.appendChild(t);
    const fig = el('figure');
    fig.appendChild(el('figcaption', {}, 'each group: its bodies\' means (dots) and the mean with its 95% interval (line), by group number'));
    const svg = svgEl('svg', {});
    fig.appendChild(svg);
    box.appendChild(fig);
    const series = [];
    r.groups.forEach((g, k) => {
      const colour = COLOURS[k % COLOURS.length];
      const x = k + 1;
      series.push({ name: `${x}: ${g.group} (${g.bodies})`, colour, points: [[x, g.low], [x, g.high]] });
      series.push({ name: '', colour, dots: true, legend: false, points: g.means.map((m) => [x + 0.15, m]) });
      series.push({ name: '', colour, dots: true, legend: false, points: [[x, g.mean]] });
    });
    chart(svg, series.filter((s) => s.points.every((p) => p[1] !== null)), { x: 'group', y: 'best fitness re-learned', integerX: true });
    return box;
  });
  $('relearnings').replaceChildren(...boxes);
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
  // A generation's best falls when the learner explores (BO's batches do): the best so far
  // is what the run has found.
  chart($('fitness-chart'), [
    { name: 'best so far', points: zip(g.generation, bestSoFar(g.best_fitness)) },
    { name: 'best of the generation', points: zip(g.generation, g.best_fitness), dashed: true },
    { name: 'mean', points: zip(g.generation, g.mean_fitness) },
  ], { x: 'generation', y: 'fitness', integerX: true });
  chart($('delta-chart'), [
    { name: 'mean δ (°)', points: zip(g.generation, g.mean_delta_deg) },
    { name: 'movers (%)', points: zip(g.generation, (g.mover_share || []).map((s) => (s === null ? null : 100 * s))), right: true },
  ], { x: 'generation', y: 'mean δ (°)', y2: 'movers (%)', integerX: true });
  // Simulations only: an evaluation the cache answered cost no worker anything.
  const done = g.simulations && g.simulations.some((v) => v !== null) ? g.simulations : g.evaluations;
  const rate = (done || []).map((e, i) => [g.generation[i], i === 0 ? e / g.wall_seconds[0] : (e - done[i - 1]) / (g.wall_seconds[i] - g.wall_seconds[i - 1])]);
  chart($('rate-chart'), [{ name: 'simulations / s', points: rate }], { x: 'generation', y: 'simulations / s', integerX: true });
  $('front-figure').hidden = r.front.length === 0;
  if (r.front.length) chart($('front-chart'), [{ name: `front (${r.front.length} points)`, points: r.front, dots: true }], { x: 'distProjection (m)', y: 'δ (°)' });
  $('trajectories-figure').hidden = !r.trajectories;
  if (r.trajectories) $('trajectories').src = url(`/files/${name ? name + '/' : ''}trajectories.png`, { v: g.generation ? g.generation.length : 0 });
  $('replay').hidden = !r.replay;
  $('replay').href = url('/viewer', { name });
  // The other learners on the same case (robot, target, seed).
  const others = overview.runs.filter((o) => o.state !== 'damaged' && o.robot === r.robot && o.target === r.target && o.seed === r.seed);
  $('compare-figure').hidden = others.length < 2;
  if (others.length > 1) {
    const series = [];
    for (const o of others) {
      const d = o.name === name ? r : await get('/api/run', { name: o.name });
      series.push({ name: o.learner, points: zip(d.generations.evaluations, bestSoFar(d.generations.best_fitness)) });
    }
    chart($('compare-chart'), series, { x: 'evaluations', y: 'best fitness so far', integerX: true });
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
  const prefix = name ? `${name}/` : '';
  $('evolution-replay').hidden = !e.replay;
  if (e.replay) $('evolution-replay').href = e.replay.file ? url(`/files/${prefix}${e.replay.file}`) : url('/viewer', { name: prefix + e.replay.run });
  chart($('evolution-chart'), [{ name: 'best', points: zip(g.generation, g.best_fitness) }, { name: 'mean', points: zip(g.generation, g.mean_fitness) }], { x: 'generation', y: 'learned fitness', integerX: true });
  chart($('lineage-chart'), [{ name: 'ancestors', points: e.lineage.map((l) => [l.generation, l.fitness]) }], { x: 'generation born', y: 'learned fitness', integerX: true });
  $('lineage').replaceChildren(...e.lineage.map((l) => el('li', {}, `b${String(l.id).padStart(5, '0')}, born in generation ${l.generation} (${l.made}): ${fmt(l.fitness)}`)));
  $('bodies').replaceChildren(...e.bodies.map(drawBody));
  // Every evolution of the folder on one budget axis: the same evaluations, which found more?
  const all = overview.evolutions.filter((o) => o.state !== 'damaged');
  $('evolutions-figure').hidden = all.length < 2;
  if (all.length > 1) {
    const series = [];
    for (const o of all) {
      const d = o.name === name ? e : await get('/api/evolution', { name: o.name });
      series.push({ name: o.name || overview.folder, points: zip(d.generations.evaluations, d.generations.best_fitness) });
    }
    chart($('evolutions-chart'), series, { x: 'evaluations', y: 'best learned fitness', integerX: true });
  }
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
  liveRates.push([(performance.now() - opened) / 1000, live.per_second]);
  if (liveRates.length > 300) liveRates.shift();
  $('live').textContent = `Live: ${live.workers} worker(s), ${live.slots} slots, ${live.busy} busy, ${live.queued} queued · ${live.completed} evaluations, ${fmt(live.per_second, 2)}/s · ${live.requeued} re-queued · ${live.verified} checked, ${live.mismatches} failed · ${live.quarantined} quarantined`;
  const each = live.each || [];
  table($('live-workers'), ['worker (zid)', 'slots', 'busy', 'connected', 'quarantined'],
    each.map((w) => ({ cells: [w.zid, w.slots, w.busy, w.alive ? 'yes' : 'no', w.quarantined ? 'yes' : 'no'] })));
  $('live-rate-figure').hidden = false;
  chart($('live-rate-chart'), [{ name: 'simulations / s (30 s window)', points: liveRates }], { x: 'seconds since the page opened', y: 'simulations / s' });
}

// The selection lives in the address (#run=NAME or #evolution=NAME): a view can be shared,
// reloaded, and gone back to.
function fromHash() {
  const m = /^#(run|evolution)=(.*)$/.exec(location.hash);
  return m ? { kind: m[1], name: decodeURIComponent(m[2]) } : null;
}

function toHash(c) {
  return `#${c.kind}=${encodeURIComponent(c.name).replace(/%2F/g, '/')}`;
}

async function choose(c, scroll = true) {
  chosen = c;
  if (location.hash !== toHash(c)) history.pushState(null, '', toHash(c));
  await refresh(false);
  if (scroll) $(c.kind).scrollIntoView({ block: 'nearest' });
}

function known(c) {
  return c && (c.kind === 'run' ? overview.runs : overview.evolutions).some((r) => r.name === c.name && r.state !== 'damaged');
}

async function refresh(counted = true) {
  try {
    overview = await get('/api/overview');
    if (!known(chosen)) chosen = known(fromHash()) ? fromHash() : null;
    if (!chosen) {
      const runs = overview.runs.filter((r) => r.state !== 'damaged');
      const evolutions = overview.evolutions.filter((e) => e.state !== 'damaged');
      if (evolutions.length && (overview.kind === 'evolution' || runs.length === 0)) chosen = { kind: 'evolution', name: evolutions[0].name };
      else if (runs.length) chosen = { kind: 'run', name: (runs.find((r) => r.state === 'running') || runs[0]).name };
    }
    renderOverview();
    // One panel's failure (a run whose files are damaged) leaves the others standing.
    const problems = [];
    const panel = async (what, draw) => { try { await draw(); } catch (e) { problems.push(`${what}: ${e.message}`); } };
    if (chosen && chosen.kind === 'run') await panel('run', () => renderRun(chosen.name));
    if (chosen && chosen.kind === 'evolution') await panel('evolution', () => renderEvolution(chosen.name));
    await panel('cluster', renderCluster);
    $('updated').textContent = problems.length ? `error: ${problems.join('; ')}` : `updated ${new Date().toLocaleTimeString()}`;
    $('updated').className = problems.length ? 'error' : '';
    if (counted) document.body.dataset.updates = Number(document.body.dataset.updates) + 1;
    if (!document.body.dataset.firstGenerations) document.body.dataset.firstGenerations = $('run-generations').textContent;
  } catch (e) {
    console.log('error', e.message, e.stack);
    $('updated').textContent = `error: ${e.message}`;
    $('updated').className = 'error';
  }
}

window.addEventListener('popstate', () => { const c = fromHash(); if (c) choose(c); });
$('colour-by').addEventListener('change', () => overview && renderOverview());
$('filter').addEventListener('input', () => overview && renderOverview());

const events = new EventSource(url('/api/events'));
events.addEventListener('open', () => { $('status').textContent = 'live'; $('status').className = 'on'; });
events.addEventListener('error', () => { $('status').textContent = 'reconnecting…'; $('status').className = 'off'; });
events.addEventListener('change', () => refresh());
events.addEventListener('cluster', (e) => renderLive(JSON.parse(e.data)));
