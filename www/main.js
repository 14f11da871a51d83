// The page: draws what the worker computes. No computation happens on the main thread.
//
// State that matters for sharing (model, formula, solver, precision, timeout) lives in the URL hash;
// opening a URL with a formula in its hash loads the model and runs the check.
import { ready, request, stop } from './api.js';
import { renderAutomaton, highlightState, describePairs } from './views/automaton.js';
import { BoundPlots, MonteCarloPlot } from './views/plots.js';
import { drawStep, describeStep } from './views/rollout.js';
import { readHash, writeHash } from './hash.js';
import { floorTo, ceilTo, download } from './format.js';

const $ = (id) => document.getElementById(id);
const ui = {
  status: $('core-status'), model: $('model-select'), modelInfo: $('model-info'), own: $('own-model'),
  ownText: $('own-text'), ownLabels: $('own-labels'), ownFile: $('own-file'), ownLoad: $('own-load'),
  formula: $('formula-input'), formulaError: $('formula-error'), examples: $('examples'), atoms: $('atoms'),
  solver: $('solver'), precision: $('precision'), timeout: $('timeout'), check: $('check-button'),
  stop: $('stop-button'), share: $('share-link'), error: $('error-message'), lower: $('lower-bound'),
  upper: $('upper-bound'), runState: $('run-state'), facts: $('result-facts'), automaton: $('automaton'),
  pairs: $('pairs'), canvas: $('belief-view'), rolloutNew: $('rollout-new'), play: $('rollout-play'),
  step: $('rollout-step'), seed: $('rollout-seed'), rolloutText: $('rollout-text'), mcEpisodes: $('mc-episodes'),
  mcRun: $('mc-run'), mcSummary: $('mc-summary'), exports: $('exports'),
};

const state = {
  catalog: [], model: null, running: false, result: null, episode: null, t: 0, timer: null,
  automatonSvg: null, parseSerial: 0, loadSerial: 0,
};
const plots = new BoundPlots($('bound-plot'), $('gap-plot'));
const mcPlot = new MonteCarloPlot($('mc-plot'));
window.addEventListener('resize', () => { plots.resize(); mcPlot.resize(); });

// A documented test hook: the end-to-end tests send raw requests (e.g. `debug_panic`) through it.
window.pomcheck = { request, stop, state };

function showError(e) {
  const text = e ? (typeof e === 'string' ? e : `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}`) : '';
  ui.error.textContent = text;
  ui.error.hidden = !text;
}

function setRunning(running) {
  state.running = running;
  ui.check.disabled = running;
  ui.stop.disabled = !running;
  const haveResult = !running && state.result && !state.result.restarted;
  ui.rolloutNew.disabled = !haveResult;
  ui.mcRun.disabled = !haveResult;
  ui.play.disabled = !state.episode || running;
  ui.step.disabled = !state.episode || running;
  for (const b of ui.exports.querySelectorAll('button')) {
    const needsSolver = ['policy_json', 'policy_xml', 'result_json', 'product'].includes(b.dataset.export);
    b.disabled = running || (needsSolver ? !haveResult : !state.automatonSvg);
  }
}

// ---- models ---------------------------------------------------------------------------------

function fillCatalog(catalog) {
  state.catalog = catalog;
  ui.model.innerHTML = '';
  const groups = new Map();
  for (const entry of catalog) {
    const name = entry.group ?? 'Models';
    if (!groups.has(name)) {
      const g = document.createElement('optgroup');
      g.label = name;
      groups.set(name, g);
      ui.model.append(g);
    }
    const opt = document.createElement('option');
    opt.value = entry.spec;
    opt.textContent = `${entry.spec} — ${entry.description} (|S| = ${entry.states})`;
    groups.get(name).append(opt);
  }
  const g = document.createElement('optgroup');
  g.label = 'Your own';
  const own = document.createElement('option');
  own.value = 'custom';
  own.textContent = 'paste or upload a .pomdp / JSON model…';
  g.append(own);
  ui.model.append(g);
}

function catalogEntry(spec) { return state.catalog.find((e) => e.spec === spec); }

async function loadModel(source) {
  const serial = ++state.loadSerial;
  state.model = null;
  ui.modelInfo.textContent = 'loading…';
  try {
    const info = await request('load_model', { source });
    if (serial !== state.loadSerial) return null;
    state.model = info;
    ui.modelInfo.textContent = `${info.name}: ${info.states} states, ${info.actions} actions, ${info.observations} observations`;
    ui.atoms.textContent = info.aps.length ? info.aps.join(', ') : '(the model has no labels)';
    showError(null);
    return info;
  } catch (e) {
    if (serial !== state.loadSerial) return null;
    ui.modelInfo.textContent = '';
    ui.atoms.textContent = '—';
    showError(e);
    return null;
  }
}

function showExamples(spec) {
  ui.examples.innerHTML = '';
  for (const f of catalogEntry(spec)?.formulas ?? []) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = `${f.name}: ${f.text}`;
    b.addEventListener('click', () => { ui.formula.value = f.text; parseFormula(); });
    ui.examples.append(b);
  }
}

async function selectModel(spec, keepFormula = false) {
  ui.own.hidden = spec !== 'custom';
  showExamples(spec);
  if (spec === 'custom') {
    state.model = null;
    ui.modelInfo.textContent = 'paste a model below and load it';
    return;
  }
  await loadModel({ kind: 'builtin', spec });
  if (!keepFormula) {
    const first = catalogEntry(spec)?.formulas?.[0];
    if (first) ui.formula.value = first.text;
  }
  parseFormula();
}

ui.model.addEventListener('change', () => selectModel(ui.model.value));
ui.ownFile.addEventListener('change', async () => {
  const file = ui.ownFile.files[0];
  if (file) ui.ownText.value = await file.text();
});
ui.ownLoad.addEventListener('click', () => loadOwn().then(parseFormula));

function loadOwn() {
  const text = ui.ownText.value;
  const isJson = text.trimStart().startsWith('{');
  const labels = ui.ownLabels.value.trim();
  return loadModel(isJson ? { kind: 'json', text } : { kind: 'cassandra', text, labels: labels || null });
}

// ---- formula --------------------------------------------------------------------------------

let parseTimer = 0;
ui.formula.addEventListener('input', () => { clearTimeout(parseTimer); parseTimer = setTimeout(parseFormula, 120); });
ui.formula.addEventListener('keydown', (e) => { if (e.key === 'Enter' && !e.ctrlKey) check(); });
document.addEventListener('keydown', (e) => { if (e.key === 'Enter' && (e.ctrlKey || e.metaKey)) { e.preventDefault(); check(); } });

async function parseFormula() {
  const serial = ++state.parseSerial;
  const text = ui.formula.value;
  try {
    const parsed = await request('parse_formula', { text });
    if (serial !== state.parseSerial) return parsed;
    ui.formulaError.hidden = true;
    const aps = state.model?.aps ?? [];
    const unknown = parsed.atoms.filter((a) => !aps.includes(a));
    if (state.model && unknown.length) {
      ui.formulaError.textContent = `the model has no proposition ${unknown.map((a) => `'${a}'`).join(', ')}; it offers ${aps.join(', ') || 'none'}`;
      ui.formulaError.hidden = false;
    }
    return parsed;
  } catch (e) {
    if (serial !== state.parseSerial) return null;
    ui.formulaError.textContent = e.caret ?? e.message;
    ui.formulaError.hidden = false;
    return null;
  }
}

// ---- check ----------------------------------------------------------------------------------

function settings() {
  return {
    solver: ui.solver.value,
    precision: Number(ui.precision.value),
    timeout_ms: Math.round(Number(ui.timeout.value) * 1000),
  };
}

function fact(name, value) {
  const div = document.createElement('div');
  const dt = document.createElement('dt');
  const dd = document.createElement('dd');
  dt.textContent = name;
  dd.textContent = value;
  div.append(dt, dd);
  return div;
}

function showFacts(started, progress, extra = {}) {
  ui.facts.innerHTML = '';
  const p = started?.product;
  const rows = [];
  if (progress) {
    rows.push(['ε = UB − LB', (progress.upper - progress.lower).toExponential(2)]);
    rows.push(['|Γ| (α-vectors)', progress.alpha_vectors]);
    rows.push(['belief points', progress.belief_points]);
    rows.push(['backups', progress.backups]);
    rows.push(['solve time', `${progress.elapsed.toFixed(2)} s`]);
  }
  if (p) {
    rows.push(['automaton states', p.automaton_states]);
    rows.push(['product states', p.product_states]);
    rows.push(['MECs', p.mecs]);
    rows.push(['success states', p.success_states]);
    rows.push(['product time', `${(p.product_seconds + p.mec_seconds).toFixed(3)} s`]);
  }
  for (const [k, v] of Object.entries(extra)) rows.push([k, v]);
  for (const [k, v] of rows) ui.facts.append(fact(k, String(v)));
}

function showBounds(lower, upper) {
  ui.lower.textContent = floorTo(lower, 6);
  ui.upper.textContent = ceilTo(upper, 6);
}

async function check() {
  if (state.running) return;
  showError(null);
  const spec = ui.model.value;
  if (!state.model) {
    if (spec === 'custom') await loadOwn();
    else await loadModel({ kind: 'builtin', spec });
    if (!state.model) return;
  }
  const formula = ui.formula.value;
  const config = settings();
  if (spec !== 'custom') writeHash({ model: spec, formula, ...config });
  ui.share.href = location.href;
  state.result = null;
  state.episode = null;
  stopPlaying();
  plots.reset();
  ui.lower.textContent = '…';
  ui.upper.textContent = '…';
  ui.runState.textContent = 'solving';
  ui.runState.className = 'badge';
  ui.facts.innerHTML = '';
  setRunning(true);
  let started = null;
  try {
    const result = await request('check', { formula, ...config }, (msg) => {
      if (msg.phase === 'started') {
        started = msg;
        showFacts(started, null);
        drawAutomaton(msg.automaton);
      } else {
        plots.update(msg);
        showBounds(msg.lower, msg.upper);
        showFacts(started, msg);
      }
    });
    state.result = result;
    const p = result.progress;
    if (p) { showBounds(p.lower, p.upper); showFacts(result.product ? result : started, p); }
    ui.runState.textContent = result.stopped ? (result.restarted ? 'stopped (worker restarted)' : 'stopped') : (p?.reason ?? 'done');
    ui.runState.className = result.stopped ? 'badge stopped' : 'badge';
    if (!started && result.automaton) drawAutomaton(result.automaton);
  } catch (e) {
    ui.lower.textContent = '—';
    ui.upper.textContent = '—';
    ui.runState.textContent = 'failed';
    ui.runState.className = 'badge failed';
    if (e.stage === 'formula') { ui.formulaError.textContent = e.caret ?? e.message; ui.formulaError.hidden = false; }
    showError(e);
    if (e.fatal) state.model = null; // the fresh worker has no model loaded
  } finally {
    setRunning(false);
  }
}

async function drawAutomaton(automaton) {
  state.automaton = automaton;
  ui.pairs.textContent = `${automaton.view.states.length} states, initial q${automaton.view.initial}; ${describePairs(automaton.view.pairs)}`;
  try {
    state.automatonSvg = await renderAutomaton(ui.automaton, automaton.dot);
  } catch (e) {
    ui.automaton.textContent = `could not draw the automaton: ${e.message}`;
  }
  setRunning(state.running);
}

ui.check.addEventListener('click', check);
ui.stop.addEventListener('click', () => { ui.stop.disabled = true; stop(); });

// ---- rollout --------------------------------------------------------------------------------

function names() { return state.model?.names ?? {}; }

function showStep() {
  const ep = state.episode;
  drawStep(ui.canvas, ep, state.t, state.model?.layout ?? null, names().states);
  ui.rolloutText.textContent = describeStep(ep, state.t, names());
  highlightState(ui.automaton, ep.steps[state.t].automaton_state);
}

function stopPlaying() {
  clearInterval(state.timer);
  state.timer = null;
  ui.play.textContent = 'Play';
}

ui.rolloutNew.addEventListener('click', async () => {
  stopPlaying();
  try {
    state.episode = await request('simulate', { seed: Number(ui.seed.value) || 0, max_steps: 200 });
    state.t = 0;
    showStep();
    setRunning(false);
  } catch (e) { showError(e); }
});
ui.play.addEventListener('click', () => {
  if (state.timer) { stopPlaying(); return; }
  if (state.t >= state.episode.steps.length - 1) state.t = 0;
  ui.play.textContent = 'Pause';
  state.timer = setInterval(() => {
    if (state.t >= state.episode.steps.length - 1) { stopPlaying(); return; }
    state.t += 1;
    showStep();
  }, 350);
});
ui.step.addEventListener('click', () => {
  stopPlaying();
  if (state.t < state.episode.steps.length - 1) state.t += 1;
  showStep();
});

// ---- Monte Carlo and exports ----------------------------------------------------------------

ui.mcRun.addEventListener('click', async () => {
  ui.mcRun.disabled = true;
  try {
    const episodes = Math.max(1, Math.min(100000, Number(ui.mcEpisodes.value) || 1000));
    const mc = await request('monte_carlo', { episodes, seed: Number(ui.seed.value) || 0, max_steps: 500 });
    const p = state.result.progress;
    mcPlot.show(mc, p.lower, p.upper);
    ui.mcSummary.textContent = `estimate ${mc.estimate.toFixed(4)}, 95% CI [${mc.low.toFixed(4)}, ${mc.high.toFixed(4)}] over ${mc.episodes} episodes`;
  } catch (e) { showError(e); } finally { ui.mcRun.disabled = false; }
});

ui.exports.addEventListener('click', async (event) => {
  const what = event.target?.dataset?.export;
  if (!what) return;
  try {
    if (what === 'svg') { download('automaton.svg', 'image/svg+xml', state.automatonSvg); return; }
    const out = await request('export', { what });
    download(out.filename, out.mime, out.text);
  } catch (e) { showError(e); }
});

// ---- start ----------------------------------------------------------------------------------

async function start() {
  try {
    const version = await ready();
    ui.status.textContent = `pomcheck ${version} (wasm, in a Web Worker)`;
    fillCatalog(await request('catalog'));
    const hash = readHash();
    if (hash.solver) ui.solver.value = hash.solver;
    if (hash.precision) ui.precision.value = hash.precision;
    if (hash.timeout_ms) ui.timeout.value = String(hash.timeout_ms / 1000);
    const spec = hash.model && catalogEntry(hash.model) ? hash.model : state.catalog[0]?.spec ?? 'custom';
    ui.model.value = spec;
    if (hash.formula !== undefined) ui.formula.value = hash.formula;
    await selectModel(spec, hash.formula !== undefined);
    setRunning(false);
    if (hash.formula !== undefined && hash.model) check();
  } catch (e) {
    if (!ui.status.textContent.startsWith('pomcheck')) ui.status.textContent = 'error';
    showError(e);
  }
}

if ('serviceWorker' in navigator && location.protocol.startsWith('http')) {
  navigator.serviceWorker.register(new URL('../sw.js', import.meta.url)).catch(() => {});
}
start();
