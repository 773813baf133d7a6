// The pulloff explorer: builds a scene from the inputs, runs it with the engine compiled to
// WebAssembly (pkg/, built by web/build.sh) and draws what comes back. The engine returns the
// files `pulloff run` writes for the same scene (results.json and the CSV tables, byte for byte),
// so every number shown here is the one the command gives: "Download scene" proves it.
import init, { run } from './pkg/pulloff_web.js';

// The inputs: the scene's field names are the element ids of the number boxes (the sliders are
// `<id>-slider`). Ranges are those `pulloff check` allows; a slider covers a convenient part of
// it, the number box all of it (and anything else, which gets the engine's message).
const FIELDS = [
  { id: 'radius', group: 'sphere', label: 'radius R', unit: 'm', lo: 1e-9, hi: 1e-3, log: true, def: 5e-8 },
  { id: 'youngs_modulus', group: 'sphere', label: "Young's modulus E", unit: 'Pa', lo: 1e5, hi: 1e12, log: true, def: 1e9 },
  { id: 'poisson_ratio', group: 'sphere', label: "Poisson's ratio ν", unit: '', lo: -0.99, hi: 0.5, def: 0.3 },
  { id: 'relative_humidity', group: 'liquid', label: 'relative humidity', unit: '', lo: 0.001, hi: 0.999, def: 0.3 },
  { id: 'contact_angle_deg', group: 'liquid', label: 'contact angle θ', unit: '°', lo: 0, hi: 89.9, def: 0 },
  { id: 'surface_tension', group: 'liquid', label: 'surface tension γ', unit: 'N/m', lo: 1e-3, hi: 1, log: true, def: 0.072 },
  { id: 'molecular_volume', group: 'liquid', label: 'molecular volume v_m', unit: 'm³', lo: 1e-30, hi: 1e-26, log: true, def: 3e-29 },
  { id: 'temperature', group: 'liquid', label: 'temperature T', unit: 'K', lo: 100, hi: 2000, log: true, def: 300 },
  { id: 'stiffness', group: 'spring', label: 'stiffness k', unit: 'N/m', lo: 1e-3, hi: 1e4, log: true, def: 1 },
  { id: 'trigger_force', group: 'spring', label: 'trigger force (empty: 2 |F_C|)', unit: 'N', optional: true },
];
const MODELS = {
  meniscus: { label: 'meniscus', color: '#1f77b4', options: ['geometry', 'molecular_film_thickness', 'molecular_film_mode'] },
  jkr: { label: 'JKR', color: '#d62728', options: [] },
  dmt: { label: 'DMT', color: '#2ca02c', options: [] },
  maugis_dugdale: { label: 'Maugis–Dugdale', color: '#9467bd', options: [] },
  bradley: { label: 'Bradley', color: '#8c564b', options: ['geometry'] },
  lennard_jones: { label: 'Lennard-Jones', color: '#e377c2', options: ['equilibrium_separation'] },
};
const OPTIONS = {
  geometry: { label: 'geometry', choices: ['paraboloid', 'sphere'], def: 'paraboloid' },
  molecular_film_thickness: { label: 'molecular film h_m (m; empty: none)', number: true, def: '' },
  molecular_film_mode: { label: 'film mode', choices: ['validity', 'exclude'], def: 'validity' },
  equilibrium_separation: { label: 'equilibrium separation z₀ (m; empty: 3e-10)', number: true, def: '' },
};
const LOCUS_POINTS = 200;
// The physical parameters a dropped curve's fit reports, with their units.
const FITTED = { contact_angle_deg: '°', youngs_modulus: 'Pa' };
const $ = (id) => document.getElementById(id);

// ------------------------------------------------------------------------------------------
// State: every input's text (numbers stay as typed, so that an invalid one reaches the engine).

const state = {};
function defaults() {
  for (const f of FIELDS) state[f.id] = f.optional ? '' : String(f.def);
  for (const [k, o] of Object.entries(OPTIONS)) state[k] = o.def;
  state.model = 'meniscus';
  state.compare = [];
  state.unstable = 'fixed_load';
}

function fromQuery() {
  const q = new URLSearchParams(location.search);
  for (const key of Object.keys(state)) {
    if (!q.has(key)) continue;
    const v = q.get(key);
    if (key === 'compare') state.compare = v ? [...new Set(v.split(','))].filter((m) => Object.hasOwn(MODELS, m)) : [];
    else state[key] = v;
  }
  if (!Object.hasOwn(MODELS, state.model)) state.model = 'meniscus';
  state.compare = state.compare.filter((m) => m !== state.model);
  // A choice that is not one of the select's options: its default.
  for (const [k, o] of Object.entries(OPTIONS)) if (o.choices && !o.choices.includes(state[k])) state[k] = o.def;
  if (!['fixed_load', 'spring'].includes(state.unstable)) state.unstable = 'fixed_load';
}

function toQuery() {
  const q = new URLSearchParams();
  for (const f of FIELDS) if (state[f.id] !== '') q.set(f.id, state[f.id]);
  q.set('model', state.model);
  // The options of every model run (the compared ones take them too).
  const used = new Set([state.model, ...state.compare].flatMap((m) => MODELS[m].options));
  for (const k of used) if (state[k] !== '' && state[k] !== OPTIONS[k].def) q.set(k, state[k]);
  if (state.compare.length) q.set('compare', state.compare.join(','));
  if (state.unstable !== 'fixed_load') q.set('unstable', state.unstable);
  const next = `${location.pathname}?${q}`;
  if (next !== `${location.pathname}${location.search}`) history.replaceState(null, '', next);
}

// Chromium answers a flood of history writes (a slider dragged: 60 a second) by ignoring them
// past 200 in 10 s, and each costs up to milliseconds. So a slider's moves write the URL at most
// every 100 ms, the last move always (a trailing write), and everything else at once.
const URL_INTERVAL_MS = 100;
let urlWritten = -Infinity;
let urlTimer = null;
function saveView(continuous) {
  const now = performance.now();
  if (urlTimer !== null) {
    clearTimeout(urlTimer);
    urlTimer = null;
  }
  if (!continuous || now - urlWritten >= URL_INTERVAL_MS) {
    urlWritten = now;
    toQuery();
    return;
  }
  urlTimer = setTimeout(() => {
    urlTimer = null;
    urlWritten = performance.now();
    toQuery();
  }, URL_INTERVAL_MS - (now - urlWritten));
}

// A typed value: the number when it reads as one (JSON has no NaN or infinity: those and
// anything else go to the engine as the text typed, which it refuses naming the field).
function value(text) {
  const t = String(text).trim();
  if (t !== '' && /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(t)) {
    const v = Number(t);
    if (Number.isFinite(v)) return v;
  }
  return t;
}

function modelJson(kind) {
  const m = { kind };
  if (MODELS[kind].options.includes('geometry') && state.geometry !== 'paraboloid') m.geometry = state.geometry;
  if (kind === 'meniscus' && state.molecular_film_thickness !== '') {
    m.molecular_film = { thickness: value(state.molecular_film_thickness), mode: state.molecular_film_mode };
  }
  if (kind === 'lennard_jones' && state.equilibrium_separation !== '') {
    m.equilibrium_separation = value(state.equilibrium_separation);
  }
  return m;
}

// The scene the page shows: its path, force curve (under the one cantilever) and the pull-off
// locus over humidity. "Download scene" gives exactly this.
function scene() {
  const rh = value(state.relative_humidity);
  let from = 0.01;
  let to = 0.99;
  if (typeof rh === 'number' && rh > 0 && rh < 1) {
    from = Math.min(from, rh);
    to = Math.max(to, rh);
  }
  const k = value(state.stiffness);
  const curve = { kind: 'force_curve', stiffness: [k] };
  if (state.trigger_force !== '') curve.trigger_force = value(state.trigger_force);
  return {
    name: 'explorer',
    description: 'A view of the pulloff explorer (web/): the path, the force curve under one cantilever and the pull-off locus over humidity.',
    sphere: {
      radius: value(state.radius),
      youngs_modulus: value(state.youngs_modulus),
      poisson_ratio: value(state.poisson_ratio),
    },
    liquid: {
      contact_angle_deg: value(state.contact_angle_deg),
      surface_tension: value(state.surface_tension),
      molecular_volume: value(state.molecular_volume),
    },
    temperature: value(state.temperature),
    relative_humidity: rh,
    model: modelJson(state.model),
    compare: state.compare.map(modelJson),
    studies: [
      { kind: 'path', stiffness: [k] },
      curve,
      { kind: 'pulloff_locus', from, to, points: LOCUS_POINTS },
    ],
  };
}

// ------------------------------------------------------------------------------------------
// Running the engine and reading its files

function execute(sceneObject) {
  const out = run(JSON.stringify(sceneObject));
  if (out[0] !== 'ok') return { error: out[1], kind: out[0] };
  const files = {};
  for (let i = 1; i + 1 < out.length; i += 2) files[out[i]] = out[i + 1];
  return { files, results: JSON.parse(files['results.json']) };
}

// A CSV table of pulloff's: a header, then rows; numbers as numbers, empty fields null.
function table(text) {
  const lines = text.split('\n').filter((l) => l && !l.startsWith('#'));
  const header = lines[0].split(',');
  const columns = {};
  header.forEach((h) => { columns[h] = []; });
  for (let i = 1; i < lines.length; i++) {
    const cells = lines[i].split(',');
    for (let j = 0; j < header.length; j++) {
      const c = cells[j];
      const n = c === '' || c === undefined ? null : Number(c);
      columns[header[j]].push(n === null || Number.isNaN(n) ? (c === '' ? null : c) : n);
    }
  }
  return columns;
}

// The loci's tables, read once per computed locus (it is reused while only the humidity or the
// cantilever moves); the columns are only read, never changed.
const lociTables = new Map();
function lociTable(text) {
  let t = lociTables.get(text);
  if (!t) {
    if (lociTables.size >= 16) lociTables.clear();
    t = table(text);
    lociTables.set(text, t);
  }
  return t;
}

// ------------------------------------------------------------------------------------------
// Numbers shown

const PREFIXES = [[1e-18, 'a'], [1e-15, 'f'], [1e-12, 'p'], [1e-9, 'n'], [1e-6, 'µ'], [1e-3, 'm'], [1, ''], [1e3, 'k'], [1e6, 'M'], [1e9, 'G']];
function prefix(magnitude) {
  let best = PREFIXES[0];
  for (const p of PREFIXES) if (magnitude >= p[0] * 0.9999) best = p;
  return best;
}
function format(v, unit) {
  if (v === null || v === undefined) return '—';
  // A label (where a jump is, what it lands on) is shown as it is.
  if (typeof v !== 'number') return String(v);
  if (v === 0) return `0 ${unit}`;
  const [scale, p] = prefix(Math.abs(v));
  return `${(v / scale).toPrecision(4)} ${p}${unit}`;
}
function show(id, v, unit, text) {
  const el = $(id);
  if (v === null || v === undefined) {
    el.textContent = text || '—';
    el.removeAttribute('data-value');
  } else {
    el.textContent = text || format(v, unit);
    el.setAttribute('data-value', typeof v === 'number' ? String(v) : v);
  }
}

// ------------------------------------------------------------------------------------------
// Plots (uPlot, in its x-y mode: every series its own points, in path order)

const plots = {};
const SIZE = { width: 480, height: 320 };

function axisUnit(values, unit) {
  if (!unit) return { scale: 1, label: '' };
  let m = 0;
  for (const v of values) if (v !== null && Math.abs(v) > m) m = Math.abs(v);
  const [scale, p] = prefix(m || 1);
  return { scale, label: `${p}${unit}` };
}

// A plot from `curves`: [{label, color, dash, x: [], y: [], points (markers only), width}],
// with `marks` [{x, y, text}] written beside their points and `vline` an x drawn across.
function draw(id, xName, xUnit, yName, yUnit, curves, marks = [], vline = null) {
  curves = curves.filter((c) => c.x.some((v) => v !== null));
  if (curves.length === 0) {
    // Every run behind the plot failed (the warnings say why): an empty plot.
    if (plots[id]) plots[id].u.destroy();
    delete plots[id];
    $(id).replaceChildren(Object.assign(document.createElement('p'), { className: 'empty', textContent: 'nothing to draw: the runs behind this plot failed (see the warnings above)' }));
    return;
  }
  if (!plots[id]) $(id).replaceChildren();
  const xs = curves.flatMap((c) => c.x);
  const ys = curves.flatMap((c) => c.y);
  const ux = axisUnit(xs, xUnit);
  const uy = axisUnit(ys, yUnit);
  const series = [{}];
  const data = [null];
  for (const c of curves) {
    series.push({
      label: c.label,
      stroke: c.color,
      width: c.width || 1.6,
      dash: c.dash ? [6, 4] : undefined,
      paths: c.points ? () => null : undefined,
      points: c.points ? { show: true, size: 7, fill: c.color, stroke: c.color } : { show: false },
    });
    data.push([c.x.map((v) => (v === null ? null : v / ux.scale)), c.y.map((v) => (v === null ? null : v / uy.scale))]);
  }
  const key = JSON.stringify([ux.label, uy.label, curves.map((c) => [c.key || c.label, c.color, !!c.dash, !!c.points])]);
  const old = plots[id];
  // The same series on the same axes: new data into the chart as it is (cheaper than a new one).
  if (old && old.key === key && old.u.root.isConnected) {
    Object.assign(old.view, { marks, vline, ux, uy });
    old.shown = { xName, xUnit, yName, yUnit, curves };
    old.u.setData(data);
    // Labels that carry a value (the loop's energy, the humidity marked) written in place.
    const rows = old.u.root.querySelectorAll('.u-legend .u-series');
    const offset = rows.length === curves.length ? 0 : 1;
    curves.forEach((c, i) => {
      const label = rows[i + offset] && rows[i + offset].querySelector('.u-label');
      if (label && label.textContent !== c.label) label.textContent = c.label;
      old.u.series[i + 1].label = c.label;
    });
    return;
  }
  const view = { marks, vline, ux, uy };
  const readout = $(`readout-${id.slice(5)}`);
  const opts = {
    ...SIZE,
    mode: 2,
    scales: { x: { time: false }, y: {} },
    axes: [{ label: ux.label ? `${xName} (${ux.label})` : xName }, { label: uy.label ? `${yName} (${uy.label})` : yName }],
    series,
    legend: { show: true, live: false },
    cursor: { drag: { x: true, y: true, uni: 20 }, points: { show: false } },
    hooks: {
      draw: [(u) => {
        const ctx = u.ctx;
        ctx.save();
        ctx.font = `${12 * devicePixelRatio}px sans-serif`;
        ctx.fillStyle = '#222';
        for (const m of view.marks) {
          const px = u.valToPos(m.x / view.ux.scale, 'x', true);
          const py = u.valToPos(m.y / view.uy.scale, 'y', true);
          if (Number.isFinite(px) && Number.isFinite(py)) ctx.fillText(m.text, px + 6 * devicePixelRatio, py - 6 * devicePixelRatio);
        }
        if (view.vline !== null) {
          const px = u.valToPos(view.vline / view.ux.scale, 'x', true);
          ctx.strokeStyle = '#888';
          ctx.setLineDash([3, 3]);
          ctx.beginPath();
          ctx.moveTo(px, u.bbox.top);
          ctx.lineTo(px, u.bbox.top + u.bbox.height);
          ctx.stroke();
        }
        ctx.restore();
      }],
      setCursor: [(u) => {
        const { left, top } = u.cursor;
        if (left === undefined || left < 0) { readout.textContent = ''; return; }
        let best = null;
        for (let s = 1; s < u.series.length; s++) {
          if (!u.series[s].show) continue;
          const [sx, sy] = u.data[s];
          for (let i = 0; i < sx.length; i++) {
            if (sx[i] === null || sy[i] === null) continue;
            const dx = u.valToPos(sx[i], 'x') - left;
            const dy = u.valToPos(sy[i], 'y') - top;
            const d = dx * dx + dy * dy;
            if (best === null || d < best.d) best = { d, s, x: sx[i], y: sy[i] };
          }
        }
        readout.textContent = best
          ? `${u.series[best.s].label}: ${xName} = ${best.x.toPrecision(5)} ${view.ux.label}, ${yName} = ${best.y.toPrecision(5)} ${view.uy.label}`
          : '';
      }],
    },
  };
  if (old) old.u.destroy();
  plots[id] = { u: new uPlot(opts, data, $(id)), key, view, shown: { xName, xUnit, yName, yUnit, curves } };
}

// Splits a curve into its stable part (solid) and unstable part (dashed); a point where the
// flag changes belongs to both, so that they join.
function split(x, y, stable) {
  const a = { x: [], y: [] };
  const b = { x: [], y: [] };
  for (let i = 0; i < x.length; i++) {
    const s = stable[i] === 1;
    const edge = (i > 0 && stable[i - 1] !== stable[i]) || (i + 1 < x.length && stable[i + 1] !== stable[i]);
    a.x.push(s || edge ? x[i] : null); a.y.push(s || edge ? y[i] : null);
    b.x.push(!s || edge ? x[i] : null); b.y.push(!s || edge ? y[i] : null);
  }
  return [a, b];
}

// ------------------------------------------------------------------------------------------
// The view

let last = null;
let lastFitScene = null;

function modelsInOrder(results, kind) {
  return results.runs.filter((r) => r.study === kind);
}

function render(out) {
  const { files, results } = out;
  const paths = modelsInOrder(results, 'path');
  const cycles = modelsInOrder(results, 'force_curve');
  const loci = modelsInOrder(results, 'pulloff_locus');
  const main = paths[0];
  const warnings = [];
  for (const r of results.runs) {
    for (const w of r.warnings || []) warnings.push(`${r.study} / ${r.model}: ${w}`);
    if (r.error) warnings.push(`${r.study} / ${r.model} failed: ${r.error}`);
  }
  const ul = $('warnings');
  ul.replaceChildren(...[...new Set(warnings)].map((w) => Object.assign(document.createElement('li'), { textContent: w })));

  const p = main && main.pulloff;
  show('fixed-load-force', p && p.fixed_load ? p.fixed_load.force : null, 'N', p && !p.fixed_load ? 'none' : undefined);
  show('fixed-load-contact-radius', p && p.fixed_load ? p.fixed_load.contact_radius : null, 'm');
  show('fixed-load-approach', p && p.fixed_load ? p.fixed_load.approach : null, 'm');
  show('fixed-grips-force', p && p.fixed_grips ? p.fixed_grips.force : null, 'N', p && !p.fixed_grips ? 'none' : undefined);
  show('fixed-grips-contact-radius', p && p.fixed_grips ? p.fixed_grips.contact_radius : null, 'm');
  show('fixed-grips-approach', p && p.fixed_grips ? p.fixed_grips.approach : null, 'm');
  const jump = p && p.spring && p.spring[0];
  show('jump-force', jump ? jump.force : null, 'N', p && !jump ? 'none' : undefined);
  show('jump-at', jump && jump.at ? jump.at : null, '', jump && !jump.at ? '—' : undefined);
  show('jump-landing', jump && jump.landing ? jump.landing.on : null, '', jump && jump.landing ? `${jump.landing.on}, F = ${format(jump.landing.force, 'N')}` : undefined);
  const fc = cycles[0] && cycles[0].force_curve && cycles[0].force_curve[0];
  show('adhesion-force', fc ? fc.adhesion_force : null, 'N');
  show('hysteresis-energy', fc ? fc.hysteresis_energy : null, 'J');
  show('snap-in-piezo', fc && fc.approach_jump ? fc.approach_jump.piezo : null, 'm', fc && !fc.approach_jump ? 'none' : undefined);
  show('lambda', main && main.derived ? main.derived.lambda : null, '', main && main.derived ? main.derived.lambda.toPrecision(4) : undefined);

  // F(δ) and a(F)
  const pathCurves = [];
  const radiusCurves = [];
  const marks = [];
  for (const r of paths) {
    if (!r.csv) continue;
    const t = table(files[r.csv]);
    const m = MODELS[r.model.split('_sphere')[0]] || { label: r.model, color: '#333' };
    const color = m.color;
    const key = state.unstable === 'spring' ? Object.keys(t).find((c) => c.startsWith('stable_k')) : 'stable_fixed_load';
    const [st, un] = split(t.approach_m, t.force_N, t[key] || t.force_N.map(() => 1));
    pathCurves.push({ label: `${m.label}`, color, ...st }, { label: `${m.label} (unstable)`, color, dash: true, ...un });
    radiusCurves.push({ label: m.label, color, x: t.force_N, y: t.contact_radius_m });
    const lm = (r.landmarks || []).filter((l) => ['C', 'D', 'H'].includes(l.name));
    if (lm.length) {
      pathCurves.push({ label: `${m.label} C, D, H`, color, points: true, x: lm.map((l) => l.approach), y: lm.map((l) => l.force) });
      for (const l of lm) marks.push({ x: l.approach, y: l.force, text: l.name });
    }
  }
  draw('plot-path', 'δ', 'm', 'F', 'N', pathCurves, marks);
  draw('plot-radius', 'F', 'N', 'a', 'm', radiusCurves);

  // F(Z) under the cantilever
  const curveCurves = [];
  const curveMarks = [];
  for (const r of cycles) {
    const m = MODELS[r.model.split('_sphere')[0]] || { label: r.model, color: '#333' };
    for (const c of r.force_curve || []) {
      if (!c.csv) continue;
      const t = table(files[c.csv]);
      const seg = (name) => {
        const x = [];
        const y = [];
        t.segment.forEach((s, i) => { if (s === name) { x.push(t.piezo_m[i]); y.push(t.force_N[i]); } });
        return { x, y };
      };
      curveCurves.push({ label: `${m.label} approach`, color: m.color, dash: true, ...seg('approach') });
      curveCurves.push({ label: `${m.label} retract (loop ${format(c.hysteresis_energy, 'J')})`, key: `${m.label} retract`, color: m.color, ...seg('retract') });
      // The jumps labelled on the main model's curve only: the compared models' jumps lie close
      // to it, and their labels would be written over each other.
      if (r === cycles[0] && c.approach_jump) curveMarks.push({ x: c.approach_jump.piezo, y: c.approach_jump.force, text: 'snap-in' });
      if (r === cycles[0] && c.retract_jump) curveMarks.push({ x: c.retract_jump.piezo, y: c.retract_jump.force, text: 'snap-off' });
    }
  }
  draw('plot-curve', 'Z', 'm', 'F', 'N', curveCurves, curveMarks);

  // Pull-off against humidity
  const locusCurves = [];
  const rh = value(state.relative_humidity);
  const here = [];
  for (const r of loci) {
    if (!r.csv) continue;
    const t = lociTable(files[r.csv]);
    const m = MODELS[r.model.split('_sphere')[0]] || { label: r.model, color: '#333' };
    locusCurves.push({ label: `${m.label} fixed load`, color: m.color, x: t.relative_humidity, y: t.fixed_load_force_N });
    locusCurves.push({ label: `${m.label} fixed grips`, color: m.color, dash: true, x: t.relative_humidity, y: t.fixed_grips_force_N });
  }
  for (const r of paths) {
    if (r.pulloff && r.pulloff.fixed_load) here.push([rh, r.pulloff.fixed_load.force]);
    if (r.pulloff && r.pulloff.fixed_grips) here.push([rh, r.pulloff.fixed_grips.force]);
  }
  if (here.length) locusCurves.push({ label: `RH = ${rh}`, key: 'here', color: '#000', points: true, x: here.map((h) => h[0]), y: here.map((h) => h[1]) });
  draw('plot-locus', 'RH', '', 'F', 'N', locusCurves, [], typeof rh === 'number' ? rh : null);
}

function invalid(message) {
  const box = $('message');
  box.hidden = false;
  // What is shown is the last valid view's, not this one's.
  $('results').classList.add('stale');
  $('results').setAttribute('data-stale', 'true');
  box.textContent = message;
  // The field the message names (its last path segment, or the field a study's message names
  // after it: "studies[1]: stiffness = …"), marked.
  const named = /^invalid scene: ([\w.[\]]+)(?:: (\w+) = )?/.exec(message);
  document.querySelectorAll('.invalid').forEach((e) => e.classList.remove('invalid'));
  if (named) {
    // "model.molecular_film.thickness" is the box molecular_film_thickness.
    const parts = named[1].split('.').map((p) => p.replace(/\[\d+\]$/, ''));
    const el = [named[2], parts.slice(-2).join('_'), parts[parts.length - 1]].map((id) => id && $(id)).find((e) => e);
    if (el) el.classList.add('invalid');
  }
}

const timings = [];
// The pull-off locus over humidity depends on neither the humidity shown nor the cantilever: it
// is computed again only when what it depends on changes (the scene without those two).
let locusCache = { key: null, out: null };

// The scene run in two parts, the path and force curve and the locus, merged into one output.
function compute(full) {
  const local = { ...full, studies: full.studies.filter((s) => s.kind !== 'pulloff_locus') };
  const locusScene = { ...full, studies: full.studies.filter((s) => s.kind === 'pulloff_locus') };
  const out = execute(local);
  if (out.error) return { ...out, locus: false };
  const key = JSON.stringify({ ...locusScene, relative_humidity: null });
  const fresh = locusCache.key !== key;
  if (fresh) {
    const l = execute(locusScene);
    if (l.error) return { ...l, locus: true };
    locusCache = { key, out: l };
  }
  const l = locusCache.out;
  return {
    files: { ...l.files, ...out.files },
    results: { ...out.results, runs: [...out.results.runs, ...l.results.runs] },
    locus: fresh,
  };
}

// Recomputes and redraws the view; `continuous` when a slider is moving (see saveView).
function update(continuous = false) {
  saveView(continuous);
  const t0 = performance.now();
  let out;
  try {
    out = compute(scene());
  } catch (e) {
    out = { error: `the engine stopped: ${e}`, kind: 'failed' };
  }
  if (out.error) {
    invalid(out.error);
    return;
  }
  const t1 = performance.now();
  $('message').hidden = true;
  $('results').classList.remove('stale');
  $('results').removeAttribute('data-stale');
  document.querySelectorAll('.invalid').forEach((e) => e.classList.remove('invalid'));
  last = out;
  render(out);
  const t2 = performance.now();
  timings.push({ engine: t1 - t0, draw: t2 - t1, total: t2 - t0, locus: out.locus });
  show('timing', t2 - t0, '', `${(t2 - t0).toFixed(1)} ms (engine ${(t1 - t0).toFixed(1)} ms)`);
}

// ------------------------------------------------------------------------------------------
// Inputs

function toSlider(f, v) {
  if (typeof v !== 'number') return null;
  const t = f.log ? (Math.log10(v) - Math.log10(f.lo)) / (Math.log10(f.hi) - Math.log10(f.lo)) : (v - f.lo) / (f.hi - f.lo);
  return Math.round(Math.min(1, Math.max(0, t)) * 1000);
}
function fromSlider(f, s) {
  const t = s / 1000;
  const v = f.log ? 10 ** (Math.log10(f.lo) + t * (Math.log10(f.hi) - Math.log10(f.lo))) : f.lo + t * (f.hi - f.lo);
  return Number(v.toPrecision(4));
}

// `el`'s value into state[key] when committed (the change event) and, `asTyped`, as it is typed
// (a value half typed shows its message until it is whole), then `also()` and the view
// recomputed; a commit of what is already shown computes nothing again.
function takeTyped(el, key, asTyped, also = () => {}) {
  const typed = () => {
    const v = el.value.trim();
    if (v === state[key]) return;
    state[key] = v;
    also();
    update();
  };
  if (asTyped) el.addEventListener('input', typed);
  el.addEventListener('change', typed);
}

function buildInputs() {
  for (const f of FIELDS) {
    const row = document.createElement('div');
    row.className = 'row';
    const label = document.createElement('label');
    label.htmlFor = f.id;
    label.textContent = f.unit && f.unit !== '°' ? `${f.label} (${f.unit})` : f.unit === '°' ? `${f.label} (°)` : f.label;
    const box = document.createElement('input');
    box.id = f.id;
    box.type = 'text';
    box.inputMode = 'decimal';
    box.autocomplete = 'off';
    box.value = state[f.id];
    row.append(label);
    if (!f.optional) {
      const slider = document.createElement('input');
      slider.type = 'range';
      slider.id = `${f.id}-slider`;
      slider.min = 0;
      slider.max = 1000;
      slider.step = 1;
      slider.setAttribute('aria-label', `${f.label}${f.log ? ' (log scale)' : ''}`);
      const s = toSlider(f, value(state[f.id]));
      if (s !== null) slider.value = s;
      slider.addEventListener('input', () => {
        state[f.id] = String(fromSlider(f, Number(slider.value)));
        box.value = state[f.id];
        update(true);
      });
      // Let go of the slider: its URL is written now (the last input may have been held back).
      slider.addEventListener('change', () => saveView(false));
      row.append(slider);
    }
    takeTyped(box, f.id, true, () => {
      const slider = $(`${f.id}-slider`);
      const s = toSlider(f, value(state[f.id]));
      if (slider && s !== null) slider.value = s;
    });
    row.append(box);
    $(`${f.group}-fields`).append(row);
  }
  const model = $('model');
  model.value = state.model;
  model.addEventListener('change', () => {
    state.model = model.value;
    state.compare = state.compare.filter((m) => m !== state.model);
    buildModelOptions();
    update();
  });
  $('unstable').value = state.unstable;
  $('unstable').addEventListener('change', () => { state.unstable = $('unstable').value; update(); });
  buildModelOptions();
}

function buildModelOptions() {
  const box = $('model-options');
  box.replaceChildren();
  for (const key of MODELS[state.model].options) {
    const o = OPTIONS[key];
    const row = document.createElement('label');
    row.className = 'row';
    row.textContent = o.label;
    let el;
    if (o.choices) {
      el = document.createElement('select');
      for (const c of o.choices) el.append(new Option(c, c));
    } else {
      el = document.createElement('input');
      el.type = 'text';
      el.inputMode = 'decimal';
    }
    el.id = key;
    el.value = state[key];
    // A select commits on change; a text box as it is typed too.
    takeTyped(el, key, !o.choices);
    row.append(el);
    box.append(row);
  }
  const compare = $('compare');
  compare.replaceChildren();
  for (const [kind, m] of Object.entries(MODELS)) {
    if (kind === state.model) continue;
    const label = document.createElement('label');
    const box2 = document.createElement('input');
    box2.type = 'checkbox';
    box2.id = `compare-${kind}`;
    box2.checked = state.compare.includes(kind);
    box2.addEventListener('change', () => {
      state.compare = Object.keys(MODELS).filter((k) => k !== state.model && $(`compare-${k}`) && $(`compare-${k}`).checked);
      update();
    });
    label.append(box2, ` ${m.label}`);
    compare.append(label);
  }
}

// ------------------------------------------------------------------------------------------
// Downloads

function download(name, text, type) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function shownCsv() {
  const lines = ['plot,series,x_quantity,x,y_quantity,y'];
  for (const [id, p] of Object.entries(plots)) {
    const { xName, xUnit, yName, yUnit, curves } = p.shown;
    const q = (n, u) => (u ? `${n} (${u})` : n);
    for (const c of curves) {
      for (let i = 0; i < c.x.length; i++) {
        if (c.x[i] === null || c.y[i] === null) continue;
        lines.push(`${id.slice(5)},"${c.label.replace(/"/g, '""')}",${q(xName, xUnit)},${c.x[i]},${q(yName, yUnit)},${c.y[i]}`);
      }
    }
  }
  return `${lines.join('\n')}\n`;
}

// ------------------------------------------------------------------------------------------
// Fitting a measured force curve dropped on the page

// The most measured points the page fits (about 0.3 s a 1,000 on this page's machine; a larger
// file is for `pulloff run`, which fits it the same way without holding up a page).
const MAX_FIT_POINTS = 20000;

// The rows of a measured curve's CSV (its header, then one object a row), each row's line in
// the file (1-based, comments and blank lines counted) in `rows.lines`.
function curveRows(text) {
  const unquote = (c) => c.trim().replace(/^"(.*)"$/, '$1').trim();
  const all = text.split(/\r?\n/);
  const kept = all.map((l, i) => i).filter((i) => all[i].trim() && !all[i].startsWith('#'));
  const lines = kept.map((i) => all[i]);
  if (lines.length === 0) throw new Error('the file is empty');
  const header = lines[0].split(',').map(unquote);
  if (lines.length - 1 > MAX_FIT_POINTS) {
    throw new Error(`${lines.length - 1} rows: the page fits at most ${MAX_FIT_POINTS}; run the scene (Download scene, add the data) with pulloff run for more`);
  }
  const rows = lines.slice(1).map((l) => {
    const cells = l.split(',');
    const row = Object.create(null);
    header.forEach((h, j) => {
      const c = unquote(cells[j] || '');
      row[h] = h === 'segment' ? c : value(c);
    });
    return row;
  });
  rows.lines = kept.slice(1).map((i) => i + 1);
  return rows;
}

// A message about the dropped file `name`: one that names a data row (`studies[0].data[K]`,
// counted from the first row after the header) is led by that row's line in the file.
function aboutFile(name, message, lines) {
  const m = /studies\[0\]\.data\[(\d+)\]/.exec(message);
  const line = m && lines ? lines[Number(m[1])] : undefined;
  return line === undefined ? `${name}: ${message}` : `${name}, line ${line}: ${message}`;
}

function fitCurve(text, name) {
  const box = $('fit');
  box.hidden = false;
  let rows;
  try {
    rows = curveRows(text);
  } catch (e) {
    box.textContent = `${name}: not read: ${e.message || e}`;
    return;
  }
  const s = scene();
  s.name = 'explorer_fit';
  s.compare = [];
  s.studies = [{
    kind: 'fit',
    observable: { stiffness: value(state.stiffness), quantity: 'force_curve' },
    data: rows,
    // θ, and E where the sphere is elastic; each curve's contact point, baseline and tilt.
    parameters: {
      contact_angle_deg: { min: 0, max: 89 },
      // E within four decades below and one above the value set (the fit's bounds map linearly,
      // so a range of ten decades would leave no room near its lower end).
      ...(['bradley', 'lennard_jones'].includes(state.model) ? {} : {
        youngs_modulus: { min: Math.max(1e3, value(state.youngs_modulus) / 1e4), max: Math.min(1e13, value(state.youngs_modulus) * 10) },
      }),
      z_offset: {},
      force_offset: {},
      baseline_slope: {},
    },
  }];
  lastFitScene = s;
  const t0 = performance.now();
  const out = execute(s);
  const ms = performance.now() - t0;
  if (out.error) {
    box.textContent = aboutFile(name, out.error, rows.lines);
    return;
  }
  const fit = out.results.runs.find((r) => r.study === 'fit');
  const cf = fit && fit.curve_fit;
  const theta = cf && cf.parameters && cf.parameters.contact_angle_deg;
  if (!theta) {
    box.textContent = `${name}: the fit failed: ${(fit && fit.error) || 'no result'}`;
    return;
  }
  const fitted = Object.entries(cf.parameters).filter(([k]) => k in FITTED);
  const parts = fitted.map(([k, p]) => {
    const se = p.standard_error === null || p.standard_error === undefined ? '' : ` ± ${format(p.standard_error, FITTED[k]).trim()}`;
    return `${k} = ${format(p.value, FITTED[k]).trim()}${se}`;
  });
  box.replaceChildren();
  const p = document.createElement('p');
  p.id = 'fit-summary';
  p.setAttribute('data-value', String(theta.value));
  p.textContent = `${name}: ${rows.length} points fitted with the ${MODELS[state.model].label} model under k = ${state.stiffness} N/m in ${ms.toFixed(0)} ms: ${parts.join(', ')}.`;
  const warn = document.createElement('ul');
  warn.replaceChildren(...(cf.warnings || []).map((w) => Object.assign(document.createElement('li'), { textContent: w })));
  const use = document.createElement('button');
  use.type = 'button';
  use.textContent = 'Use the fitted values';
  use.addEventListener('click', () => {
    for (const [k, p2] of fitted) {
      state[k] = String(Number(p2.value.toPrecision(6)));
      $(k).value = state[k];
      const f = FIELDS.find((x) => x.id === k);
      const sl = toSlider(f, p2.value);
      if (sl !== null) $(`${k}-slider`).value = sl;
    }
    update();
  });
  const plot = document.createElement('div');
  plot.id = 'plot-fit';
  plot.className = 'plot';
  const readout = document.createElement('div');
  readout.id = 'readout-fit';
  readout.className = 'readout';
  box.append(p, warn, use, plot, readout);
  const t = table(out.files[fit.csv]);
  const pick = (seg, col) => t[col].filter((_, i) => t.segment[i] === seg);
  draw('plot-fit', 'Z', 'm', 'F', 'N', [
    { label: 'measured approach', color: '#999', x: pick('approach', 'piezo_m'), y: pick('approach', 'force_N') },
    { label: 'measured retract', color: '#000', x: pick('retract', 'piezo_m'), y: pick('retract', 'force_N') },
    { label: 'fitted approach', color: MODELS[state.model].color, dash: true, x: pick('approach', 'piezo_m'), y: pick('approach', 'model_force_N') },
    { label: 'fitted retract', color: MODELS[state.model].color, x: pick('retract', 'piezo_m'), y: pick('retract', 'model_force_N') },
  ]);
}

function readFile(file) {
  file.text().then((text) => fitCurve(text, file.name));
}

// ------------------------------------------------------------------------------------------

async function main() {
  await init();
  defaults();
  fromQuery();
  buildInputs();
  $('download-scene').addEventListener('click', () => download('explorer.json', `${JSON.stringify(scene(), null, 2)}\n`, 'application/json'));
  $('download-csv').addEventListener('click', () => download('explorer.csv', shownCsv(), 'text/csv'));
  $('curve-file').addEventListener('change', (e) => { if (e.target.files[0]) readFile(e.target.files[0]); });
  document.addEventListener('dragover', (e) => e.preventDefault());
  document.addEventListener('drop', (e) => {
    e.preventDefault();
    if (e.dataTransfer.files[0]) readFile(e.dataTransfer.files[0]);
  });
  update();
  // For scripts and the browser tests: the state, the last output and every update's time.
  window.explorer = { state, scene, timings, update, fitCurve, get last() { return last; }, get lastFitScene() { return lastFitScene; } };
  document.body.setAttribute('data-ready', 'true');
}

main().catch((e) => invalid(`the explorer could not start: ${e}`));
