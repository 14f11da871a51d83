// The page: draws what the worker computes. No computation happens on the main thread.
//
// State that matters for sharing (model, formula, solver, precision, timeout) lives in the URL hash;
// opening a URL with a formula in its hash loads the model and runs the check.
import { ready, request, stop, onRestart } from './api.js';
import { renderAutomaton, inlineAutomaton, highlightState, describePairs, warmUp } from './views/automaton.js';
import { BoundPlots, MonteCarloPlot } from './views/plots.js';
import { drawStep, describeStep, drawPlaceholder } from './views/rollout.js';
import { readHash, writeHash, encodeOwn, decodeOwn, OWN_LIMIT } from './hash.js';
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

const warmUpCore = () => (new URLSearchParams(location.search).has('nowarm')
  ? Promise.resolve({ skipped: true })
  : request('warm_up').catch((e) => ({ error: e })));

// A crashed worker was replaced: it has no model, no check. Say so, and reload the model lazily;
// the fresh worker's code is cold again, so warm it up (the next check cancels that).
onRestart((error) => {
  warmUpCore();
  state.model = null;
  state.result = null;
  state.episode = null;
  state.automatonSvg = null;
  stopPlaying();
  showError(error);
  setRunning(state.running);
});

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

/** The load request of a catalog entry: a core built-in, or a classic benchmark file of the site. */
async function sourceOf(spec) {
  const entry = catalogEntry(spec);
  if (!entry?.model) return { kind: 'builtin', spec };
  const base = new URL('./models/', import.meta.url);
  const [text, labels] = await Promise.all([entry.model, entry.labels].map((f) => (f ? fetch(new URL(f, base)).then((r) => r.text()) : null)));
  return { kind: 'cassandra', text, labels };
}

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
  await loadModel(await sourceOf(spec));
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

// The result facts are updated in place (one text node each), not rebuilt: during a solve they
// change up to 25 times a second and a rebuild would re-lay-out the page each time.
const factCells = new Map();
function setFact(name, value) {
  let dd = factCells.get(name);
  if (!dd) {
    const div = document.createElement('div');
    const dt = document.createElement('dt');
    dd = document.createElement('dd');
    dt.textContent = name;
    div.append(dt, dd);
    ui.facts.append(div);
    factCells.set(name, dd);
  }
  if (dd.textContent !== value) dd.textContent = value;
}

const FACT_ORDER = ['ε = UB − LB', '|Γ| (α-vectors)', 'belief points', 'backups', 'solve time', 'automaton states',
  'product states', 'MECs', 'success states', 'product + MEC time', 'MDP value (upper)'];

function clearFacts() {
  ui.facts.innerHTML = '';
  factCells.clear();
  for (const name of FACT_ORDER) setFact(name, '—');
}

function showFacts(started, progress) {
  const p = started?.product;
  if (progress) {
    setFact('ε = UB − LB', Math.max(0, progress.upper - progress.lower).toExponential(2));
    setFact('|Γ| (α-vectors)', String(progress.alpha_vectors));
    setFact('belief points', String(progress.belief_points));
    setFact('backups', String(progress.backups));
    setFact('solve time', `${progress.elapsed.toFixed(2)} s`);
  }
  if (p) {
    setFact('automaton states', String(p.automaton_states));
    setFact('product states', String(p.product_states));
    setFact('MECs', String(p.mecs));
    setFact('success states', String(p.success_states));
    setFact('product + MEC time', `${(p.product_seconds + p.mec_seconds).toFixed(3)} s`);
    if (p.mdp_value) setFact('MDP value (upper)', ceilTo(Math.min(1, p.mdp_value[1]), 6));
  }
}

function showBounds(lower, upper) {
  ui.lower.textContent = floorTo(Math.max(0, lower), 6);
  ui.upper.textContent = ceilTo(Math.min(1, upper), 6);
}

async function check() {
  if (state.running) return;
  showError(null);
  const spec = ui.model.value;
  if (!state.model) {
    ui.runState.textContent = 'loading the model';
    setRunning(true);
    if (spec === 'custom') await loadOwn();
    else await loadModel(await sourceOf(spec));
    setRunning(false);
    if (!state.model) { ui.runState.textContent = 'failed'; ui.runState.className = 'badge failed'; return; }
  }
  const formula = ui.formula.value;
  const config = settings();
  if (!(config.precision >= 0) || !(config.timeout_ms > 0)) {
    showError({ stage: 'settings', message: 'precision must be a number ≥ 0 and the timeout a number of seconds > 0' });
    return;
  }
  if (spec !== 'custom') writeHash({ model: spec, formula, ...config });
  else {
    // The pasted model goes into the link when it is small enough to share that way.
    const own = await encodeOwn({ text: ui.ownText.value, labels: ui.ownLabels.value.trim() }).catch(() => null);
    const fits = own !== null && own.length <= OWN_LIMIT;
    writeHash({ model: 'custom', own: fits ? own : undefined, formula, ...config });
    ui.share.title = fits ? '' : 'the model is too large for a link: the link has the formula and settings only';
  }
  ui.share.href = location.href;
  state.result = null;
  state.episode = null;
  state.automatonSvg = null;
  stopPlaying();
  plots.reset();
  drawPlaceholder(ui.canvas, 'solving…');
  ui.rolloutText.textContent = '';
  ui.lower.textContent = '…';
  ui.upper.textContent = '…';
  ui.runState.textContent = 'solving';
  ui.runState.className = 'badge';
  clearFacts();
  setRunning(true);
  let started = null;
  let latest = null;
  let frame = 0;
  try {
    const result = await request('check', { formula, ...config }, (msg) => {
      if (msg.phase === 'started') {
        started = msg;
        showFacts(started, null);
        drawAutomaton(msg.automaton);
      } else {
        plots.update(msg);
        latest = msg;
        if (!frame) {
          frame = setTimeout(() => requestAnimationFrame(() => {
            frame = 0;
            if (!latest) return;
            showBounds(latest.lower, latest.upper);
            showFacts(started, latest);
          }), 200);
        }
      }
    });
    latest = null;
    state.result = result;
    const p = result.progress;
    if (p) { showBounds(p.lower, p.upper); showFacts(result.product ? result : started, p); }
    ui.runState.textContent = result.stopped ? (result.restarted ? 'stopped (worker restarted)' : 'stopped') : (p?.reason ?? 'done');
    ui.runState.className = result.stopped ? 'badge stopped' : 'badge';
    if (!started && result.automaton) drawAutomaton(result.automaton);
    drawPlaceholder(ui.canvas, result.restarted ? 'the solver was stopped hard: check again for a policy' : 'press “New episode” to simulate the policy');
  } catch (e) {
    ui.lower.textContent = '—';
    ui.upper.textContent = '—';
    ui.runState.textContent = 'failed';
    ui.runState.className = 'badge failed';
    drawPlaceholder(ui.canvas, 'the check failed: see the message on the left');
    if (e.stage === 'formula') { ui.formulaError.textContent = e.caret ?? e.message; ui.formulaError.hidden = false; }
    showError(e);
    if (e.fatal) state.model = null; // the fresh worker has no model loaded
  } finally {
    setRunning(false);
    // The inline SVG (whose states a rollout highlights) replaces the image in a task of its own,
    // not in the one that shows the result: each main-thread task stays a few milliseconds.
    setTimeout(() => {
      if (!state.running && state.automatonSvg && ui.automaton.querySelector('img')) inlineAutomaton(ui.automaton, state.automatonSvg);
    }, 0);
  }
}

async function drawAutomaton(automaton) {
  state.automaton = automaton;
  ui.pairs.textContent = `${automaton.view.states.length} states, initial q${automaton.view.initial}; ${describePairs(automaton.view.pairs)}`;
  try {
    state.automatonSvg = await renderAutomaton(ui.automaton, automaton.dot, { inline: !state.running });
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
    state.episode = await request('simulate', { seed: Number(ui.seed.value) || 0, max_steps: 2000 });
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
    const mc = await request('monte_carlo', { episodes, seed: Number(ui.seed.value) || 0, max_steps: 10000 });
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
    const classic = await fetch(new URL('./models/index.json', import.meta.url)).then((r) => r.json()).catch(() => []);
    fillCatalog([...(await request('catalog')), ...classic]);
    const hash = readHash();
    if (hash.solver) ui.solver.value = hash.solver;
    if (hash.precision) ui.precision.value = hash.precision;
    if (hash.timeout_ms) ui.timeout.value = String(hash.timeout_ms / 1000);
    let own = null;
    let linkError = null;
    if (hash.model === 'custom' && hash.own) {
      own = await decodeOwn(hash.own).catch((e) => { linkError = e; return null; });
      if (own) { ui.ownText.value = own.text; ui.ownLabels.value = own.labels; }
    }
    const known = hash.model && (catalogEntry(hash.model) || (hash.model === 'custom' && own));
    const spec = known ? hash.model : state.catalog[0]?.spec ?? 'custom';
    if (hash.model && !known && hash.model !== 'custom') linkError = { stage: 'link', message: `unknown model '${hash.model}' in the link` };
    ui.model.value = spec;
    if (hash.formula !== undefined) ui.formula.value = hash.formula;
    await selectModel(spec, hash.formula !== undefined);
    if (spec === 'custom' && own) { await loadOwn(); parseFormula(); }
    // Shown once the start-up's own model loading (which clears errors) is over.
    if (linkError) showError(linkError);
    setRunning(false);
    // Warm both workers up now the page is usable: Graphviz compiles, and the core runs a few
    // short checks so that its hot code is optimised before the first real one (a check cancels
    // it). `?nowarm` in the URL skips the core's warm-up (the benchmark measures both).
    const coreWarmUp = warmUpCore();
    await warmUp();
    if (hash.formula !== undefined && known) check();
    state.warmUp = await coreWarmUp;
    ui.status.dataset.ready = 'true';
  } catch (e) {
    if (!ui.status.textContent.startsWith('pomcheck')) ui.status.textContent = 'error';
    showError(e);
  }
}

if ('serviceWorker' in navigator && location.protocol.startsWith('http')) {
  navigator.serviceWorker.register(new URL('../sw.js', import.meta.url)).catch(() => {});
}
drawPlaceholder(ui.canvas, 'check a formula, then simulate its policy here');
start();
