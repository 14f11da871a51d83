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
import { groupFiles, kindOf, refuseModel, sizeText, formulaLines, SHOW_TEXT_BYTES, LINK_MODEL_BYTES } from './files.js';
import { Batch, defaultWorkers, toCsv, toJson } from './batch.js';
import { BatchTable } from './views/batch.js';
import { renderController, ControllerTable } from './views/controller.js';
import { constantsSpec, missingConstants, parseConstantsSpec, renderConstants } from './constants.js';
import { renderPlay } from './views/play.js';
import { readTask, taskFields, parseThreshold, describeTask, gradeFiles, GRADE_COLUMNS } from './teach.js';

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
  ownProps: $('own-props'), ownNote: $('own-file-note'), modelError: $('model-error'), propsError: $('props-error'),
  propertyPick: $('property-pick'), property: $('property-select'), formulaNote: $('formula-note'),
  batchFiles: $('batch-files'), batchFilesNote: $('batch-files-note'), batchFormulas: $('batch-formulas'),
  batchRun: $('batch-run'), batchStop: $('batch-stop'), batchError: $('batch-error'), batchCsv: $('batch-csv'),
  batchJson: $('batch-json'), batchWorkers: $('batch-workers'), maxBackups: $('max-backups'),
  certificate: $('certificate'), controller: $('controller'), controllerCaption: $('controller-caption'),
  controllerExports: $('controller-exports'), policyFile: $('policy-file'), policyEvaluate: $('policy-evaluate'),
  policyResult: $('policy-result'), ownConstants: $('own-constants'), ownConstantsFields: $('own-constants-fields'),
  propsRefused: $('props-refused'), pmin: $('pmin-bounds'),
  playNew: $('play-new'), playSeed: $('play-seed'), playLink: $('play-link'), playError: $('play-error'),
  playBody: $('play-body'), playHint: $('play-hint'), playController: $('play-controller'), playFinish: $('play-finish'),
  playUndo: $('play-undo'),
  gradeFolder: $('grade-folder'), gradeFiles: $('grade-files'), gradeThreshold: $('grade-threshold'), gradeRun: $('grade-run'),
  gradeSummary: $('grade-summary'), gradeCsv: $('grade-csv'), gradeJson: $('grade-json'), gradeError: $('grade-error'),
  gradeTable: $('grade-table'),
  composeTheta: $('compose-theta'), composeShow: $('compose-show'), composeText: $('compose-text'), composeMake: $('compose-make'),
  composeLink: $('compose-link'), composeError: $('compose-error'),
  task: $('task'), taskText: $('task-text'), taskFacts: $('task-facts'), taskError: $('task-error'), taskDrop: $('task-drop'),
  taskFile: $('task-file'), taskPaste: $('task-paste'), taskSubmit: $('task-submit'), taskFileNote: $('task-file-note'),
  taskVerdict: $('task-verdict'),
};
const playUi = {
  canvas: $('play-view'), status: $('play-status'), options: $('play-options'), value: $('play-value'),
  ending: $('play-ending'), history: $('play-history'), means: $('play-means'), hintText: $('play-hint-text'),
};
const controllerTable = new ControllerTable({
  table: $('controller-table'), search: $('table-search'), prev: $('table-prev'), next: $('table-next'), note: $('table-note'),
}, (kind, fields) => request(kind, fields));

const state = {
  catalog: [], model: null, running: false, result: null, episode: null, t: 0, timer: null,
  automatonSvg: null, parseSerial: 0, loadSerial: 0,
  // An uploaded model file too large to show in the text area (the worker reads it), its name,
  // and the properties of the loaded model.
  ownFile: null, ownName: '', properties: [], batch: null, batchFiles: [], controllerSerial: 0,
  // A PRISM program's undefined constants (`[{ name, type, line }]`) and the values typed for them.
  constants: [], constantValues: {},
  // Play: the episode's seed and the actions played, the last reply; whether the hint is shown.
  play: null, playBusy: false,
  // Grading: the files picked, whether a grading runs; the assignment (task) of the link.
  gradeList: [], grading: false, task: null, taskText: null,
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
  state.certificate = null;
  state.play = null;
  stopPlaying();
  showError(error);
  setRunning(state.running);
});

// A documented test hook: the end-to-end tests send raw requests (e.g. `debug_panic`) through it.
window.pomcheck = { request, stop, state, takeFiles };

function showError(e) {
  const text = e ? (typeof e === 'string' ? e : `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}`) : '';
  ui.error.textContent = text;
  ui.error.hidden = !text;
}

function setRunning(running) {
  state.running = running;
  const batching = state.batch !== null;
  ui.check.disabled = running || batching;
  ui.check.title = batching ? 'a batch is running: stop it or wait for it' : 'Ctrl+Enter';
  ui.batchRun.disabled = running || batching || state.batchFiles.length === 0;
  ui.batchStop.disabled = !batching;
  ui.stop.disabled = !running;
  const haveResult = !running && state.result && !state.result.restarted;
  ui.rolloutNew.disabled = !haveResult;
  ui.mcRun.disabled = !haveResult;
  ui.play.disabled = !state.episode || running;
  ui.step.disabled = !state.episode || running;
  const canPlay = haveResult && !!state.certificate;
  ui.playNew.disabled = !canPlay || state.playBusy;
  for (const b of [ui.playHint, ui.playController, ui.playFinish, ui.playUndo]) b.disabled = !canPlay || !state.play || state.playBusy;
  if (state.play) {
    const ended = state.play.reply?.ending !== null;
    ui.playController.disabled ||= ended;
    ui.playFinish.disabled ||= ended;
    ui.playHint.disabled ||= ended;
    ui.playUndo.disabled ||= state.play.actions.length === 0;
  }
  ui.gradeRun.disabled = running || batching || state.grading || !state.model || state.gradeList.length === 0;
  ui.taskSubmit.disabled = running || state.grading || !state.model || !(state.taskText?.text);
  for (const b of ui.controllerExports.querySelectorAll('button')) b.disabled = running || !state.controllerSvg;
  ui.policyEvaluate.disabled = running || batching || !state.model || !ui.policyFile.files?.length;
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
  own.textContent = 'paste, upload or drop a model (.pomdp, JSON, PRISM, DRN)…';
  g.append(own);
  ui.model.append(g);
}

function catalogEntry(spec) { return state.catalog.find((e) => e.spec === spec); }

/**
 * The load request of a catalog entry — a core built-in, or a benchmark file of the site (a
 * classic `.pomdp`, a peer benchmark in PRISM) — and the text of its property file, if any.
 */
async function sourceOf(spec) {
  const entry = catalogEntry(spec);
  if (!entry?.model) return { source: { kind: 'builtin', spec }, props: null };
  const base = new URL('./models/', import.meta.url);
  const [text, labels, props] = await Promise.all([entry.model, entry.labels, entry.props].map((f) => (f ? fetch(new URL(f, base)).then((r) => {
    if (!r.ok) throw { stage: 'model', message: `${f} is missing from the site (was the wasm built with scripts/build-wasm.sh?)` };
    return r.text();
  }) : null)));
  return { source: { kind: 'file', name: entry.model, text, labels }, props: props ? { text: props, name: entry.props } : null };
}

/** Shows `e` (an error reply) under `el` — the caret when it has one — or hides `el`. */
function showUnder(el, e) {
  el.textContent = e ? `${e.message ?? String(e)}${e.caret ? `\n${e.caret}` : ''}` : '';
  el.hidden = !e;
}

/** Loads a model (and its properties, `{text, name}`) into the worker's session. */
async function loadModel(source, props = null) {
  const serial = ++state.loadSerial;
  state.model = null;
  state.properties = [];
  showProperties();
  ui.modelInfo.textContent = 'loading…';
  showUnder(ui.modelError, null);
  showUnder(ui.propsError, null);
  try {
    const info = await request('load_model', { source });
    if (serial !== state.loadSerial) return null;
    state.model = info;
    const sink = info.disabled_sink ? '; actions disabled in a state lead to a sink that every formula avoids (G !"__disabled")' : '';
    ui.modelInfo.textContent = `${info.name}: ${info.states} states, ${info.actions} actions, ${info.observations} observations${sink}`;
    showAtoms(info.aps);
    showError(null);
  } catch (e) {
    if (serial !== state.loadSerial) return null;
    ui.modelInfo.textContent = '';
    ui.atoms.textContent = '—';
    if (source.kind !== 'builtin') showUnder(ui.modelError, e);
    showError(e);
    return null;
  }
  if (props && props.text.trim()) await loadProps(props, serial);
  return state.model;
}

function showAtoms(aps) {
  ui.atoms.textContent = aps.length ? aps.join(', ') : '(the model has no labels)';
}

/** Reads a property file against the loaded model: its formulas go to the picker. */
async function loadProps(props, serial = state.loadSerial) {
  try {
    const reply = await request('load_props', { text: props.text, name: props.name || undefined });
    if (serial !== state.loadSerial) return;
    state.properties = reply.properties;
    if (state.model) state.model.aps = reply.aps;
    showAtoms(reply.aps);
    showUnder(ui.propsError, null);
    ui.propsRefused.hidden = !reply.refused.length;
    ui.propsRefused.textContent = reply.refused.length
      ? `Not computed here (the others are): ${reply.refused.map((r) => r.message).join('; ')}` : '';
  } catch (e) {
    if (serial !== state.loadSerial) return;
    state.properties = [];
    showUnder(ui.propsError, e);
    showError(e);
  }
  showProperties();
}

/** The property picker: shown when the loaded properties are more than one. */
function showProperties() {
  const list = state.properties;
  ui.property.innerHTML = '';
  for (const [k, p] of list.entries()) {
    const opt = document.createElement('option');
    opt.value = String(k);
    opt.textContent = p.negated ? `${p.name}: Pmin, as 1 − Pmax of ${p.ltl}` : `${p.name}: ${p.ltl}`;
    ui.property.append(opt);
  }
  ui.propertyPick.hidden = list.length < 2;
}

ui.property.addEventListener('change', () => {
  const p = state.properties[Number(ui.property.value)];
  if (p) { ui.formula.value = p.ltl; parseFormula(); }
});

/** Puts the first property (or the one matching the formula field) into the formula field. */
function pickProperty(keepFormula) {
  const list = state.properties;
  if (!list.length) return false;
  const same = list.findIndex((p) => p.ltl === ui.formula.value);
  if (same >= 0) { ui.property.value = String(same); return true; }
  if (keepFormula) return false;
  ui.property.value = '0';
  ui.formula.value = list[0].ltl;
  return true;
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
  let source;
  try { source = await sourceOf(spec); } catch (e) { showError(e); return; }
  const serial = state.loadSerial + 1;
  await loadModel(source.source, source.props);
  // A model loaded meanwhile (a drop) keeps its own formula.
  if (serial !== state.loadSerial) return;
  if (!pickProperty(keepFormula) && !keepFormula) {
    const first = catalogEntry(spec)?.formulas?.[0];
    if (first) ui.formula.value = first.text;
  }
  parseFormula();
}

ui.model.addEventListener('change', () => selectModel(ui.model.value));
ui.ownFile.addEventListener('change', () => { takeFiles([...ui.ownFile.files], 'own'); ui.ownFile.value = ''; });
ui.ownLoad.addEventListener('click', () => loadOwn().then(afterOwnLoad));
// Editing the text replaces an uploaded file that was too large to show.
ui.ownText.addEventListener('input', () => { if (state.ownFile) setOwnFile(null); });

/** An uploaded model kept as a File (too large for the text area), or none. */
function setOwnFile(file) {
  state.ownFile = file;
  ui.ownNote.hidden = !file;
  ui.ownNote.textContent = file ? `${file.name} (${sizeText(file.size)}) is loaded from the file; it is not shown here, `
    + `to keep the page fast (files up to ${sizeText(SHOW_TEXT_BYTES)} are). Typing here replaces it.` : '';
}

function afterOwnLoad() {
  pickProperty(false);
  parseFormula();
}

/**
 * Loads the own model. A PRISM program's undefined constants come first: a field each, and the
 * program loads once every one has a value (an error in the program itself shows at the load).
 */
async function loadOwn() {
  const labels = ui.ownLabels.value.trim() || null;
  const props = { text: ui.ownProps.value, name: state.ownPropsName || '' };
  const text = state.ownFile ? { name: state.ownFile.name, file: state.ownFile } : { name: state.ownName, text: ui.ownText.value };
  state.constants = await request('model_constants', text).catch(() => []);
  renderConstants(ui.ownConstants, ui.ownConstantsFields, state.constants, state.constantValues, () => loadOwn().then(afterOwnLoad));
  const missing = missingConstants(state.constants, state.constantValues);
  if (missing.length) {
    state.model = null;
    ui.modelInfo.textContent = '';
    const names = missing.map((c) => c.name).join(', ');
    showUnder(ui.modelError, { message: `the program leaves ${names} undefined: give ${missing.length === 1 ? 'it a value' : 'them values'} above, then load (the command line's --const ${missing.map((c) => `${c.name}=…`).join(',')})` });
    ui.ownConstantsFields.querySelector(`[data-const="${missing[0].name}"]`)?.focus();
    return null;
  }
  const constants = constantsSpec(state.constants, state.constantValues) || null;
  return loadModel({ kind: 'file', ...text, labels, constants }, props);
}

/**
 * Files picked or dropped. `where` = 'own' (the model's upload) or 'batch' (the batch's); a drop
 * on the page decides: several models, or one model with a formula list, make a batch; one model
 * (with its .props and .labels.json) is loaded on the page; a .props alone applies to the model.
 */
async function takeFiles(files, where) {
  if (!files.length) return;
  const kinds = files.map((f) => kindOf(f.name));
  const models = kinds.filter((k) => k === 'model').length;
  // A model the person brings wins over the start-up's default (a drop before start() got there
  // was undone by its selection of the default model).
  if (where !== 'batch' && models === 1) state.ownChosen = true;
  if (where === 'batch' || models > 1 || (models === 1 && kinds.includes('formulas'))) {
    setBatchFiles(files);
    ui.batchFiles.closest('.panel').scrollIntoView({ behavior: 'smooth', block: 'start' });
    return;
  }
  const { models: [m], refused } = groupFiles(files);
  showError(refused.length ? { stage: 'files', message: refused.map((r) => `${r.name}: ${r.why}`).join('; ') } : null);
  if (!m) {
    const props = files.find((f) => kindOf(f.name) === 'props');
    if (props) {
      ui.ownProps.value = await props.text();
      state.ownPropsName = props.name;
      if (state.model) { await loadProps({ text: ui.ownProps.value, name: props.name }); afterOwnLoad(); }
    }
    return;
  }
  const refusal = refuseModel(m.file);
  if (refusal) { showError({ stage: 'model', message: refusal }); return; }
  ui.model.value = 'custom';
  ui.own.hidden = false;
  showExamples('custom');
  if (m.file.name !== state.ownName) state.constantValues = {};
  state.ownName = m.file.name;
  if (m.file.size <= SHOW_TEXT_BYTES) { ui.ownText.value = await m.file.text(); setOwnFile(null); } else { ui.ownText.value = ''; setOwnFile(m.file); }
  ui.ownLabels.value = m.labels ? await m.labels.text() : '';
  ui.ownProps.value = m.props ? await m.props.text() : '';
  state.ownPropsName = m.props?.name ?? '';
  await loadOwn();
  afterOwnLoad();
}

// Drag and drop anywhere on the page.
let dragDepth = 0;
document.addEventListener('dragenter', (e) => { if (e.dataTransfer?.types?.includes('Files')) { dragDepth += 1; document.body.classList.add('dragging'); } });
document.addEventListener('dragleave', () => { dragDepth = Math.max(0, dragDepth - 1); if (!dragDepth) document.body.classList.remove('dragging'); });
document.addEventListener('dragover', (e) => { if (e.dataTransfer?.types?.includes('Files')) e.preventDefault(); });
document.addEventListener('drop', (e) => {
  dragDepth = 0;
  document.body.classList.remove('dragging');
  const files = [...(e.dataTransfer?.files ?? [])];
  if (!files.length) return;
  e.preventDefault();
  const inBatch = e.target instanceof Element && e.target.closest('#batch-panel');
  takeFiles(files, inBatch ? 'batch' : 'page');
});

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

/** The solver settings; `max_backups` (a work budget, so a run is reproducible) only when set. */
function settings() {
  const backups = Math.round(Number(ui.maxBackups.value));
  return {
    solver: ui.solver.value,
    precision: Number(ui.precision.value),
    timeout_ms: Math.round(Number(ui.timeout.value) * 1000),
    ...(ui.maxBackups.value.trim() && backups > 0 ? { max_backups: backups } : {}),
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
    setFact('product states', p.shortcut ? `${p.product_states} (shortcut)` : String(p.product_states));
    setFact('MECs', String(p.mecs));
    setFact('success states', String(p.success_states));
    setFact('product + MEC time', `${(p.product_seconds + p.mec_seconds).toFixed(3)} s`);
    if (p.mdp_value) setFact('MDP value (upper)', ceilTo(Math.min(1, p.mdp_value[1]), 6));
  }
}

function showBounds(lower, upper) {
  ui.lower.textContent = floorTo(Math.max(0, lower), 6);
  ui.lower.title = '';
  ui.upper.textContent = ceilTo(Math.min(1, upper), 6);
  showPmin(lower, upper);
}

/**
 * For a `Pmin=? [ φ ]` property (checked as Pmax(¬φ)): Pmin(φ) = 1 − Pmax(¬φ) over the same
 * observation-based strategies, so its bounds are [1 − UB, 1 − LB], each rounded outward (1 − x
 * in floating point is off by at most half an ulp of 1). `lower` null: no sound lower bound on ¬φ
 * yet, so no upper bound on Pmin either.
 */
function showPmin(lower, upper) {
  const p = state.checkedProperty;
  ui.pmin.hidden = !p;
  if (!p) return;
  const lo = floorTo(Math.max(0, 1 - Math.min(1, upper) - 2 * Number.EPSILON), 6);
  const hi = lower === null ? '…' : ceilTo(Math.min(1, 1 - Math.max(0, lower) + 2 * Number.EPSILON), 6);
  ui.pmin.textContent = `${lo} ≤ Pmin(b₀ ⊨ φ) ≤ ${hi} for property ${p.name}, Pmin=? [ φ ]: it is 1 − Pmax(¬φ), and the bounds above are on Pmax(¬φ) = Pmax(${p.ltl})`;
  ui.pmin.dataset.lower = lo;
  ui.pmin.dataset.upper = hi;
}

/**
 * The solver's bounds in the headline. Where the proxy is not exact its lower bound is no bound on
 * φ, so the headline waits for the certificate's.
 */
function showSolverBounds(started, progress) {
  showBounds(progress.lower, progress.upper);
  if (started?.product?.proxy_exact === false) {
    ui.lower.textContent = '…';
    ui.lower.title = 'the solver\'s lower bound is on the reachability proxy, not on φ: the certified one comes with the certificate';
    showPmin(null, progress.upper);
  }
}

async function check() {
  if (state.running) return;
  showError(null);
  const spec = ui.model.value;
  if (!state.model) {
    ui.runState.textContent = 'loading the model';
    setRunning(true);
    if (spec === 'custom') await loadOwn();
    else {
      const source = await sourceOf(spec).catch((e) => { showError(e); return null; });
      if (source) await loadModel(source.source, source.props);
    }
    setRunning(false);
    if (!state.model) { ui.runState.textContent = 'failed'; ui.runState.className = 'badge failed'; return; }
  }
  const formula = ui.formula.value;
  const config = settings();
  if (!(config.precision >= 0) || !(config.timeout_ms > 0) || (ui.maxBackups.value.trim() && !config.max_backups)) {
    showError({ stage: 'settings', message: 'precision must be a number ≥ 0, the timeout a number of seconds > 0, backups empty or a whole number > 0' });
    return;
  }
  const task = state.task ? taskFields(state.task) : {};
  if (spec !== 'custom') writeHash({ model: spec, formula, ...config, ...task });
  else {
    // The pasted model (with its labels and properties) goes into the link when it is small
    // enough to share that way.
    const file = state.ownFile;
    const text = file ? (file.size <= LINK_MODEL_BYTES ? await file.text() : null) : ui.ownText.value;
    const constants = constantsSpec(state.constants, state.constantValues);
    const own = text === null ? null : await encodeOwn({ text, labels: ui.ownLabels.value.trim(), props: ui.ownProps.value, name: state.ownName, constants }).catch(() => null);
    const fits = own !== null && own.length <= OWN_LIMIT;
    writeHash({ model: 'custom', own: fits ? own : undefined, formula, ...config, ...task });
    ui.share.title = fits ? '' : 'the model is too large for a link: the link has the formula and settings only';
  }
  ui.share.href = location.href;
  state.result = null;
  state.episode = null;
  state.automatonSvg = null;
  state.certificate = null;
  state.checkedProperty = state.properties.find((p) => p.negated && p.ltl === formula) ?? null;
  showPmin(null, 1);
  state.play = null;
  ui.playBody.hidden = true;
  ui.playLink.hidden = true;
  clearController('the controller behind the lower bound appears here once the check is over');
  ui.certificate.textContent = '';
  stopPlaying();
  plots.reset();
  drawPlaceholder(ui.canvas, 'solving…');
  ui.rolloutText.textContent = '';
  ui.lower.textContent = '…';
  ui.upper.textContent = '…';
  ui.runState.textContent = 'solving';
  ui.runState.className = 'badge';
  ui.runState.title = '';
  clearFacts();
  setRunning(true);
  let started = null;
  let latest = null;
  let frame = 0;
  try {
    const result = await request('check', { formula, ...config }, (msg) => {
      if (msg.phase === 'started') {
        started = msg;
        showChecked(formula, msg.formula);
        showFacts(started, null);
        drawAutomaton(msg.automaton);
      } else {
        plots.update(msg);
        latest = msg;
        if (!frame) {
          frame = setTimeout(() => requestAnimationFrame(() => {
            frame = 0;
            if (!latest) return;
            showSolverBounds(started, latest);
            showFacts(started, latest);
          }), 200);
        }
      }
    });
    latest = null;
    state.result = result;
    const p = result.progress;
    if (p) { showSolverBounds(result.product ? result : started, p); showFacts(result.product ? result : started, p); }
    ui.runState.textContent = result.stopped ? (result.restarted ? 'stopped (worker restarted)' : 'stopped') : (p?.reason ?? 'done');
    ui.runState.className = result.stopped ? 'badge stopped' : 'badge';
    if (!started && result.automaton) drawAutomaton(result.automaton);
    drawPlaceholder(ui.canvas, result.restarted ? 'the solver was stopped hard: check again for a policy' : 'press “New episode” to simulate the policy');
    if (!result.restarted && p) await certify(p, (result.product ?? started?.product)?.proxy_exact !== false);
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

// ---- certificate and controller -------------------------------------------------------------

function clearController(text) {
  state.controllerSerial += 1;
  state.controllerSvg = null;
  ui.controller.innerHTML = `<p class="muted">${text}</p>`;
  ui.controllerCaption.textContent = '';
  controllerTable.clear('');
}

/**
 * Certifies the finished check's lower bound on φ itself (the worker evaluates controllers
 * exactly when the reachability proxy is not exact), shows which controller achieved it, says in
 * words when the proxy overstates φ, and draws that controller.
 */
async function certify(progress, proxyExact) {
  const badge = ui.runState.textContent;
  ui.runState.textContent = 'certifying';
  ui.certificate.textContent = 'certifying the lower bound on φ…';
  try {
    const cert = await request('certify');
    state.certificate = cert;
    showBounds(cert.lower, progress.upper);
    const lb = floorTo(Math.max(0, cert.lower), 6);
    const proxy = floorTo(Math.max(0, cert.proxy_lower), 6);
    let text;
    if (cert.proxy_exact && cert.source.includes('disabled actions replaced')) {
      text = `The lower bound ${lb} is certified on φ: it is the value of the solver's plan (${cert.source}), and reaching a success state satisfies φ as long as no disabled action is played, which this controller never does (the observation tells which actions are enabled).`;
    } else if (cert.proxy_exact) {
      text = `The lower bound ${lb} is certified on φ: it is the value of the solver's plan (${cert.source}), and reaching a success state satisfies φ whatever happens next.`;
    } else if (cert.source === 'none') {
      text = `No controller could be certified (see the candidates), so the certified lower bound on φ is ${lb}; the reachability proxy's lower bound ${proxy} is not a bound on φ here.`;
    } else {
      text = `The lower bound ${lb} is certified on φ by the controller “${cert.source}”, evaluated exactly on its Markov chain (${cert.chain_states} states).`;
    }
    if (cert.overstated) {
      text += ` The reachability proxy overstates φ: its lower bound is ${proxy}, but reaching a success state does not`
        + ' guarantee φ here (the agent may be unable to stay where φ holds without seeing the hidden state).';
    }
    const others = cert.candidates.filter((c) => c.name !== cert.source);
    if (others.length) {
      text += ` Also tried: ${others.map((c) => (c.value ? `${c.name} ≥ ${floorTo(Math.max(0, c.value[0]), 4)}` : `${c.name} (${c.error ?? 'not evaluated'})`)).join(', ')}.`;
    }
    if (cert.supports_capped) {
      text += ` The belief-support analysis stopped at its cap of ${cert.supports_capped} supports; beyond it no support`
        + ' counts as winning, so this bound may be weaker than the model allows (the command line\'s `check --max-supports N` raises the cap).';
    }
    ui.certificate.textContent = text;
    ui.certificate.dataset.source = cert.source;
    ui.certificate.dataset.overstated = String(cert.overstated);
    ui.runState.textContent = badge;
    // The gap that counts is the one on φ: the solver may have closed the proxy's gap while the
    // certified lower bound on φ stays below it.
    const gap = Math.max(0, progress.upper - cert.lower);
    setFact('ε = UB − LB', gap.toExponential(2));
    if (cert.proxy_lower - cert.lower > 1e-9) setFact('proxy LB (not on φ)', floorTo(Math.max(0, cert.proxy_lower), 6));
    if (badge === 'converged' && gap > Number(ui.precision.value)) {
      ui.runState.textContent = 'open on φ';
      ui.runState.className = 'badge stopped';
      ui.runState.title = 'the solver closed the reachability proxy\'s gap, but the certified lower bound on φ is below it';
    }
    // Drawn in the background: the result is usable before Graphviz is done.
    if (cert.controller) drawController(cert.controller, `The controller “${cert.source}”`);
    else clearController('no controller is behind the lower bound (nothing was certified)');
    setRunning(state.running);
    // A link to a played episode: replay it now that the check is certified.
    if (state.pendingPlay) {
      const { seed, actions, by } = state.pendingPlay;
      state.pendingPlay = null;
      ui.playSeed.value = String(seed);
      startPlay(seed, actions, 0, by);
    }
  } catch (e) {
    // Stopped (the worker was replaced) or failed: only what is certified without the certificate
    // stays in the headline.
    if (proxyExact) {
      ui.certificate.textContent = `The certificate did not finish (${e.message}); the lower bound is the value of the solver's plan, a bound on φ since reaching a success state satisfies φ.`;
    } else {
      showBounds(0, progress.upper);
      ui.certificate.textContent = `The certificate did not finish (${e.message}), so the certified lower bound on φ is the trivial 0: the solver's ${floorTo(Math.max(0, progress.lower), 6)} is on the reachability proxy, which need not bound φ here.`;
    }
    ui.runState.textContent = e.stage === 'stopped' ? 'stopped (worker restarted)' : badge;
    if (e.stage !== 'stopped') showError(e);
  }
}

async function drawController(reply, what) {
  const serial = ++state.controllerSerial;
  ui.controllerCaption.textContent = 'drawing the controller…';
  controllerTable.reset();
  try {
    const svg = await renderController(ui.controller, ui.controllerCaption, reply, what);
    if (serial !== state.controllerSerial) return;
    state.controllerSvg = svg;
  } catch (e) {
    if (serial === state.controllerSerial) ui.controllerCaption.textContent = `could not draw the controller: ${e.message}`;
  }
  setRunning(state.running);
}

ui.controllerExports.addEventListener('click', async (event) => {
  const what = event.target?.dataset?.cexport;
  if (!what) return;
  try {
    if (what === 'svg') { download('controller.svg', 'image/svg+xml', state.controllerSvg); return; }
    const out = await request('export', { what });
    download(out.filename, out.mime, out.text);
  } catch (e) { showError(e); }
});

ui.policyFile.addEventListener('change', () => setRunning(state.running));
ui.policyEvaluate.addEventListener('click', async () => {
  const file = ui.policyFile.files?.[0];
  if (!file || !state.model) return;
  ui.policyResult.textContent = 'evaluating…';
  setRunning(true);
  try {
    const text = await file.text();
    const r = await request('evaluate', { formula: ui.formula.value, policy: text, name: file.name });
    ui.policyResult.textContent = `${file.name} (${r.kind}, ${r.nodes} node${r.nodes === 1 ? '' : 's'}) satisfies φ with probability `
      + `in [${floorTo(Math.max(0, r.lower), 6)}, ${ceilTo(Math.min(1, r.upper), 6)}], certified on its Markov chain `
      + `(${r.chain_states} states, ${r.chain_transitions} transitions${r.converged ? '' : '; the iteration did not reach its precision'}).`;
    ui.policyResult.dataset.lower = String(r.lower);
    ui.policyResult.dataset.chainStates = String(r.chain_states);
    drawController(r.controller, `Your policy ${file.name}`);
  } catch (e) {
    ui.policyResult.textContent = '';
    showError(e);
  } finally {
    setRunning(false);
  }
});

/** Says so when the formula checked is not the one typed (the disabled-action sink's conjunct). */
function showChecked(typed, checked) {
  const differs = checked && checked !== typed;
  ui.formulaNote.hidden = !differs;
  ui.formulaNote.textContent = differs ? `checked as ${checked} (the model's disabled actions lead to a sink, which the run must avoid)` : '';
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
  // The controller's current node (the rollout runs the controller behind the lower bound).
  highlightState(ui.controller, ep.steps[state.t].node ?? null);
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

// ---- batch ----------------------------------------------------------------------------------

const batchTable = new BatchTable($('batch-table'), $('batch-progress'), $('batch-summary'));
let lastBatchRows = [];

function setBatchFiles(files) {
  const grouped = groupFiles(files);
  ui.batchError.hidden = !grouped.error;
  ui.batchError.textContent = grouped.error ?? '';
  state.batchFiles = grouped.error ? [] : files;
  state.batchGroups = grouped.error ? null : grouped;
  const n = grouped.models.length;
  const withProps = grouped.models.filter((m) => m.props).length;
  const lists = grouped.formulaFiles.map((f) => f.name);
  ui.batchFilesNote.textContent = grouped.error ? '' : `${files.length} files: ${n} model${n === 1 ? '' : 's'}, ${withProps} with properties`
    + `${lists.length ? `; formula list${lists.length > 1 ? 's' : ''} ${lists.join(', ')}` : ''}`
    + `${grouped.refused.length ? `; ignored: ${grouped.refused.map((r) => `${r.name} (${r.why})`).join(', ')}` : ''}`;
  setRunning(state.running);
}

ui.batchFiles.addEventListener('change', () => { setBatchFiles([...ui.batchFiles.files]); });

async function runBatch() {
  const grouped = state.batchGroups;
  if (!grouped || state.batch || state.running) return;
  const config = settings();
  if (!(config.precision >= 0) || !(config.timeout_ms > 0)) {
    ui.batchError.hidden = false;
    ui.batchError.textContent = 'precision must be a number ≥ 0 and the timeout a number of seconds > 0';
    return;
  }
  if (!grouped.models.length) {
    ui.batchError.hidden = false;
    ui.batchError.textContent = 'no model among the files (models are .prism, .pm, .drn, .pomdp or .json)';
    return;
  }
  const lists = await Promise.all(grouped.formulaFiles.map((f) => f.text()));
  const formulas = formulaLines([ui.batchFormulas.value, ...lists].join('\n'));
  ui.batchError.hidden = true;
  const workers = Math.round(Number(ui.batchWorkers.value));
  if (!(workers >= 1)) {
    ui.batchError.hidden = false;
    ui.batchError.textContent = 'the number of workers must be a whole number ≥ 1';
    return;
  }
  const batch = new Batch({ models: grouped.models, formulas, settings: config, workers, onChange: (rows, k) => batchTable.update(rows, k) });
  state.batch = batch;
  ui.batchCsv.disabled = true;
  ui.batchJson.disabled = true;
  setRunning(state.running);
  batchTable.update(batch.rows, -1);
  try {
    lastBatchRows = await batch.run();
  } finally {
    state.batch = null;
    batchTable.update(batch.rows, -1);
    ui.batchCsv.disabled = false;
    ui.batchJson.disabled = false;
    setRunning(state.running);
  }
}

ui.batchWorkers.value = String(defaultWorkers());
ui.batchRun.addEventListener('click', runBatch);
ui.batchStop.addEventListener('click', () => { ui.batchStop.disabled = true; state.batch?.stop(); });
ui.batchCsv.addEventListener('click', () => download('pomcheck-batch.csv', 'text/csv', toCsv(lastBatchRows)));
ui.batchJson.addEventListener('click', () => download('pomcheck-batch.json', 'application/json', toJson(lastBatchRows)));

// ---- play the agent -------------------------------------------------------------------------

function showPlayError(e) {
  ui.playError.textContent = e ? `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}` : '';
  ui.playError.hidden = !e;
}

/**
 * The link that replays the episode: the page's link with the seed and the moves, each an
 * action's name (URI-encoded, so it never starts with `:`), `:` before it when the controller
 * chose it (the core replays every move as given; who chose it is the page's to say).
 */
function playLink(seed, actions, by) {
  const params = new URLSearchParams(location.hash.replace(/^#/, ''));
  params.set('play', String(seed));
  params.set('moves', actions.map((a, i) => `${by[i] === 'controller' ? ':' : ''}${encodeURIComponent(a)}`).join(','));
  return `${location.pathname}${location.search}#${params.toString().replace(/\+/g, '%20')}`;
}

/** The link's `moves` → `{actions, by}`. */
function readMoves(text) {
  const moves = (text ?? '').split(',').filter(Boolean);
  return {
    actions: moves.map((m) => decodeURIComponent(m.replace(/^:/, ''))),
    by: moves.map((m) => (m.startsWith(':') ? 'controller' : 'you')),
  };
}

/**
 * Replays the episode of `seed` with `actions` (`by[i]`: who chose action i, when known), then
 * `controllerMoves` moves of the controller.
 */
async function startPlay(seed, actions, controllerMoves = 0, by = state.play?.by ?? []) {
  if (state.playBusy) return;
  state.playBusy = true;
  setRunning(state.running);
  showPlayError(null);
  try {
    const reply = await request('play', { seed, actions, controller_moves: controllerMoves });
    const hint = state.play?.seed === seed && state.play?.hint && reply.actions.length === (state.play?.actions.length ?? -1);
    // The core marks the moves it was given as the student's: the earlier controller moves stay
    // the controller's.
    const who = reply.actions.map((_, i) => (i < actions.length ? (by[i] ?? 'you') : reply.steps[i].by));
    reply.steps.forEach((st, i) => { if (i < who.length) st.by = who[i]; });
    state.play = { seed, actions: reply.actions, by: who, reply, hint };
    drawPlay();
    ui.playBody.hidden = false;
    ui.playLink.hidden = false;
    ui.playLink.href = playLink(seed, reply.actions, who);
  } catch (e) {
    showPlayError(e);
  } finally {
    state.playBusy = false;
    setRunning(state.running);
  }
}

function drawPlay() {
  const p = state.play;
  if (!p) return;
  renderPlay(playUi, p.reply, {
    names: names(),
    layout: state.model?.layout ?? null,
    reveal: false,
    hint: p.hint,
    onAction: (a) => { if (!state.playBusy) startPlay(p.seed, [...p.actions, a]); },
  });
  for (const b of playUi.options.querySelectorAll('button')) b.disabled = state.playBusy;
  const last = p.reply.steps[p.reply.steps.length - 1];
  highlightState(ui.automaton, p.reply.ending ? last.automaton_state : null);
}

ui.playNew.addEventListener('click', () => {
  const seed = Math.abs(Math.round(Number(ui.playSeed.value))) || 0;
  ui.playSeed.value = String(seed);
  state.play = null;
  startPlay(seed, [], 0, []);
});
ui.playHint.addEventListener('click', () => { if (state.play) { state.play.hint = true; drawPlay(); } });
ui.playController.addEventListener('click', () => { const p = state.play; if (p) startPlay(p.seed, p.actions, 1); });
ui.playFinish.addEventListener('click', () => { const p = state.play; if (p) startPlay(p.seed, p.actions, p.reply.max_steps); });
ui.playUndo.addEventListener('click', () => { const p = state.play; if (p && p.actions.length) startPlay(p.seed, p.actions.slice(0, -1)); });

// ---- grading --------------------------------------------------------------------------------

function showGradeError(e) {
  ui.gradeError.textContent = e ? `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}` : '';
  ui.gradeError.hidden = !e;
}

const gradeHead = ui.gradeTable.tHead ?? ui.gradeTable.createTHead();
gradeHead.innerHTML = `<tr>${GRADE_COLUMNS.map((c) => `<th>${c}</th>`).join('')}</tr>`;

function takeGradeFiles(files) {
  state.gradeList = gradeFiles(files);
  ui.gradeSummary.textContent = state.gradeList.length ? `${state.gradeList.length} files to grade` : 'no files (hidden files are skipped)';
  setRunning(state.running);
}
ui.gradeFolder.addEventListener('change', () => takeGradeFiles(ui.gradeFolder.files));
ui.gradeFiles.addEventListener('change', () => takeGradeFiles(ui.gradeFiles.files));

/** One row of the grades table, the command line's columns (bounds rounded outward by the core). */
function gradeRow(reply) {
  const r = reply.row;
  const tr = document.createElement('tr');
  tr.className = r.verdict ?? 'none';
  tr.dataset.verdict = r.verdict ?? '';
  const cells = {
    file: r.file, verdict: r.verdict ?? '–', lower: reply.lower_text ?? '', upper: reply.upper_text ?? '',
    exact: r.exact ?? '', kind: r.kind ?? '', nodes: r.nodes ?? '', chain_states: r.chain_states ?? '',
    chain_transitions: r.chain_transitions ?? '', error: r.error ?? '',
  };
  for (const c of GRADE_COLUMNS) tr.insertCell().textContent = String(cells[c]);
  if (r.lower !== null) tr.cells[2].title = String(r.lower);
  if (r.upper !== null) tr.cells[3].title = String(r.upper);
  return tr;
}

async function runGrading() {
  if (state.grading || !state.model) return;
  showGradeError(null);
  const t = parseThreshold(ui.gradeThreshold.value);
  if (t.error) { showGradeError({ stage: 'threshold', message: t.error }); return; }
  state.grading = true;
  ui.gradeCsv.disabled = true;
  ui.gradeJson.disabled = true;
  setRunning(state.running);
  const body = ui.gradeTable.tBodies[0] ?? ui.gradeTable.createTBody();
  body.replaceChildren();
  ui.gradeTable.dataset.rows = '0';
  let graded = 0;
  try {
    await request('grade_start', { formula: ui.formula.value, threshold: t.theta ?? undefined });
    for (const { name, file } of state.gradeList) {
      const reply = await request('grade', { name, file });
      body.append(gradeRow(reply));
      graded += 1;
      ui.gradeTable.dataset.rows = String(graded);
      const s = reply.summary;
      ui.gradeSummary.textContent = `${graded} of ${state.gradeList.length} graded`
        + (t.theta === null ? `: ${s.total - s.error} evaluated, ${s.error} error` : `, threshold ${t.theta}: ${s.pass} pass, ${s.fail} fail, ${s.undecided} undecided, ${s.error} error`);
    }
    ui.gradeCsv.disabled = false;
    ui.gradeJson.disabled = false;
  } catch (e) {
    if (e.stage === 'formula') { ui.formulaError.textContent = e.caret ?? e.message; ui.formulaError.hidden = false; }
    showGradeError(e);
  } finally {
    state.grading = false;
    ui.gradeTable.dataset.done = 'true';
    setRunning(state.running);
  }
}
ui.gradeRun.addEventListener('click', runGrading);
for (const [b, what] of [[ui.gradeCsv, 'grades_csv'], [ui.gradeJson, 'grades_json']]) {
  b.addEventListener('click', async () => {
    try {
      const out = await request('export', { what });
      download(out.filename, out.mime, out.text);
    } catch (e) { showGradeError(e); }
  });
}

// ---- assignments ----------------------------------------------------------------------------

function showComposeError(text) {
  ui.composeError.textContent = text ?? '';
  ui.composeError.hidden = !text;
}

ui.composeMake.addEventListener('click', async () => {
  showComposeError(null);
  ui.composeLink.hidden = true;
  const kind = document.querySelector('input[name="task-kind"]:checked')?.value ?? 'threshold';
  let theta = null;
  if (kind === 'threshold') {
    const t = parseThreshold(ui.composeTheta.value);
    if (t.error || t.theta === null) { showComposeError(t.error ?? 'give the threshold θ, a number in [0, 1]'); return; }
    theta = t.theta;
  }
  if (!state.model) { showComposeError('load a model first: the assignment is about the model on the left'); return; }
  const parsed = await parseFormula();
  if (!parsed) { showComposeError('the formula on the left does not parse: fix it first'); return; }
  const task = { kind, theta, show: ui.composeShow.checked, note: ui.composeText.value.trim() };
  const spec = ui.model.value;
  const fields = { model: spec, formula: ui.formula.value, ...settings(), ...taskFields(task) };
  if (spec === 'custom') {
    const file = state.ownFile;
    const text = file ? (file.size <= LINK_MODEL_BYTES ? await file.text() : null) : ui.ownText.value;
    const constants = constantsSpec(state.constants, state.constantValues);
    const own = text === null ? null : await encodeOwn({ text, labels: ui.ownLabels.value.trim(), props: ui.ownProps.value, name: state.ownName, constants }).catch(() => null);
    if (own === null || own.length > OWN_LIMIT) { showComposeError('the model is too large to travel in a link'); return; }
    fields.own = own;
  }
  const params = new URLSearchParams();
  for (const [k, v] of Object.entries(fields)) if (v !== undefined) params.set(k, String(v));
  const href = `${location.pathname}${location.search}#${params.toString().replace(/\+/g, '%20')}`;
  ui.composeLink.href = href;
  ui.composeLink.textContent = 'the assignment (open, copy or send this link)';
  ui.composeLink.hidden = false;
});

function showTaskError(e) {
  ui.taskError.textContent = e ? `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}` : '';
  ui.taskError.hidden = !e;
}

/** Shows the link's task at the top of the page (the model and formula are the link's). */
function showTask(task, formula) {
  state.task = task;
  state.taskFormula = formula;
  ui.task.hidden = false;
  const modelName = state.model?.name ?? (ui.model.value === 'custom' ? (state.ownName || 'the model in the link') : ui.model.value);
  ui.taskText.textContent = describeTask(task, formula, modelName);
  ui.taskFacts.innerHTML = '';
  const fact = (k, v) => { const d = document.createElement('div'); d.innerHTML = '<dt></dt><dd></dd>'; d.firstChild.textContent = k; d.lastChild.textContent = v; ui.taskFacts.append(d); };
  fact('model', modelName);
  fact('formula φ', formula);
  fact('question', task.kind === 'threshold' ? `worth ≥ θ = ${task.theta}` : 'the best you can');
  fact('optimum shown', task.show ? 'yes' : 'no');
  if (task.error) showTaskError({ stage: 'link', message: `${task.error}; the submission is evaluated, but no verdict can be given` });
  // The optimum's bounds are the teacher's choice: hidden, the check and its results are too.
  for (const id of ['result-panel']) $(id).hidden = !task.show;
  ui.check.hidden = !task.show;
}

function takeTaskFile(file) {
  if (!file) return;
  file.text().then((text) => {
    state.taskText = { name: file.name, text };
    ui.taskPaste.value = text.length <= 200_000 ? text : '';
    ui.taskFileNote.textContent = `${file.name} (${text.length} characters)`;
    setRunning(state.running);
  });
}
ui.taskFile.addEventListener('change', () => { takeTaskFile(ui.taskFile.files?.[0]); ui.taskFile.value = ''; });
ui.taskPaste.addEventListener('input', () => {
  state.taskText = { name: 'pasted controller', text: ui.taskPaste.value };
  ui.taskFileNote.textContent = '';
  setRunning(state.running);
});
ui.taskDrop.addEventListener('dragover', (e) => { e.preventDefault(); ui.taskDrop.classList.add('over'); });
ui.taskDrop.addEventListener('dragleave', () => ui.taskDrop.classList.remove('over'));
ui.taskDrop.addEventListener('drop', (e) => {
  ui.taskDrop.classList.remove('over');
  const file = e.dataTransfer?.files?.[0];
  if (!file) return;
  e.preventDefault();
  e.stopPropagation();
  takeTaskFile(file);
});

ui.taskSubmit.addEventListener('click', async () => {
  const sub = state.taskText;
  const task = state.task;
  if (!sub || !task || !state.model) return;
  showTaskError(task.error ? { stage: 'link', message: task.error } : null);
  state.grading = true;
  setRunning(state.running);
  ui.taskVerdict.hidden = false;
  ui.taskVerdict.className = 'verdict';
  ui.taskVerdict.dataset.done = 'false';
  ui.taskVerdict.dataset.verdict = '';
  ui.taskVerdict.textContent = 'evaluating your controller exactly…';
  try {
    const threshold = task.kind === 'threshold' && !task.error ? task.theta : undefined;
    await request('grade_start', { formula: state.taskFormula, threshold });
    const { row, lower_text: lo, upper_text: hi } = await request('grade', { name: sub.name, text: sub.text });
    const verdict = row.verdict ?? 'none';
    ui.taskVerdict.className = `verdict ${verdict}`;
    ui.taskVerdict.dataset.verdict = verdict;
    ui.taskVerdict.dataset.lower = row.lower === null ? '' : String(row.lower);
    const head = { pass: 'Pass', fail: 'Fail', undecided: 'Undecided', error: 'Not evaluated', none: 'Evaluated' }[verdict];
    const strong = document.createElement('strong');
    strong.textContent = head;
    let text;
    if (row.error) {
      text = `${sub.name}: ${row.error}`;
    } else {
      const value = row.exact ? `exactly ${row.exact} (certified in [${lo}, ${hi}])` : `in [${lo}, ${hi}] (certified)`;
      const bar = threshold === undefined ? '' : verdict === 'pass' ? ` ≥ θ = ${threshold}`
        : verdict === 'fail' ? ` < θ = ${threshold}` : `; the interval contains θ = ${threshold}, so no verdict is given`;
      text = `${sub.name} (${row.kind}, ${row.nodes} node${row.nodes === 1 ? '' : 's'}) satisfies φ with probability ${value}${bar}. `
        + `Evaluated on its Markov chain with the model: ${row.chain_states} states, ${row.chain_transitions} transitions.`;
    }
    ui.taskVerdict.replaceChildren(strong, document.createTextNode(text));
  } catch (e) {
    ui.taskVerdict.hidden = true;
    showTaskError(e);
  } finally {
    state.grading = false;
    ui.taskVerdict.dataset.done = 'true';
    setRunning(state.running);
  }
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
    if (hash.max_backups) ui.maxBackups.value = String(hash.max_backups);
    let own = null;
    let linkError = null;
    if (hash.model === 'custom' && hash.own) {
      own = await decodeOwn(hash.own).catch((e) => { linkError = e; return null; });
      if (own) {
        ui.ownText.value = own.text;
        ui.ownLabels.value = own.labels;
        ui.ownProps.value = own.props;
        state.ownName = own.name;
        state.constantValues = parseConstantsSpec(own.constants);
      }
    }
    const task = readTask();
    const playParams = new URLSearchParams(location.hash.replace(/^#/, ''));
    if (playParams.has('play')) {
      const seed = Math.abs(Math.round(Number(playParams.get('play')))) || 0;
      state.pendingPlay = { seed, ...readMoves(playParams.get('moves')) };
    }
    const known = hash.model && (catalogEntry(hash.model) || (hash.model === 'custom' && own));
    const spec = known ? hash.model : state.catalog[0]?.spec ?? 'custom';
    if (hash.model && !known && hash.model !== 'custom') linkError = { stage: 'link', message: `unknown model '${hash.model}' in the link` };
    if (!state.ownChosen) {
      ui.model.value = spec;
      if (hash.formula !== undefined) ui.formula.value = hash.formula;
      await selectModel(spec, hash.formula !== undefined);
      if (spec === 'custom' && own) { await loadOwn(); pickProperty(hash.formula !== undefined); parseFormula(); }
    }
    // Shown once the start-up's own model loading (which clears errors) is over.
    if (linkError) showError(linkError);
    if (task) {
      showTask(task, hash.formula ?? ui.formula.value);
      if (linkError) showTaskError(linkError);
      else if (!state.model) showTaskError({ stage: 'model', message: `the model of this assignment does not load (${ui.modelError.textContent || ui.error.textContent || 'see the message on the left'}); the task is kept here, and the model's text is on the left` });
    }
    setRunning(false);
    // Warm both workers up now the page is usable: Graphviz compiles, and the core runs a few
    // short checks so that its hot code is optimised before the first real one (a check cancels
    // it). `?nowarm` in the URL skips the core's warm-up (the benchmark measures both).
    const coreWarmUp = warmUpCore();
    await warmUp();
    if (hash.formula !== undefined && known && (!task || task.show || state.pendingPlay)) check();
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
