// A batch: several models with their properties (or one model and a list of formulas), checked
// one after the other in the worker, one row per (model, property) — the page's `pomcheck bench`.
//
// Every request goes to the worker's second session (`session: 'batch'`), so the model and check
// on the page stay as they are; files travel to the worker as File handles and are read there.
// A row that fails (the model does not parse, a property is refused, the solver gives up, even
// the worker crashing) is a row with its error; the batch goes on with the next. Stop stops the
// running check (its row keeps its last bounds, marked stopped) and skips the rest.
//
// A row's `lower` is certified on φ itself (the worker's `certify`, the core's pipeline::certify,
// as `pomcheck bench` reports it), `upper` the check's certified upper bound.
//
// Rows export with the keys of `pomcheck bench --json` (src/cli/bench.rs: model, states,
// actions, observations, product_states, lower, upper, gap, seconds, converged, error), plus the
// row's `formula`, which bench's rows leave implicit in their property file.
import { request, stop } from './api.js';
import { encodeOwn, OWN_LIMIT } from './hash.js';
import { LINK_MODEL_BYTES, refuseModel } from './files.js';

/** The export keys, in order: bench's, with `formula` after `model`. */
export const BATCH_KEYS = ['model', 'formula', 'states', 'actions', 'observations', 'product_states',
  'lower', 'upper', 'gap', 'seconds', 'converged', 'error'];

const BATCH = { session: 'batch' };

/** A row before it runs. */
function row(model, entry, fields = {}) {
  return {
    model, formula: null, states: null, actions: null, observations: null, product_states: null,
    lower: null, upper: null, gap: null, seconds: 0, converged: false, error: null,
    status: 'waiting', link: null, entry, ...fields,
  };
}

export class Batch {
  /**
   * `models`: [{file, props, labels}] (files.js's groupFiles); `formulas`: the formula list for
   * models without properties; `settings`: {solver, precision, timeout_ms}; `onChange(rows,
   * changed)` is called with the rows and the index of the row that changed (-1: the list).
   */
  constructor({ models, formulas, settings, onChange }) {
    this.settings = settings;
    this.formulas = formulas;
    this.onChange = onChange;
    this.stopped = false;
    this.rows = models.map((m) => row(m.file.name, m));
    /** The entry whose model (and properties) the batch session holds. */
    this.loaded = null;
  }

  /** Rows done (or failed, or skipped) out of rows known so far. */
  progress() {
    const done = this.rows.filter((r) => !['waiting', 'running'].includes(r.status)).length;
    return { done, total: this.rows.length };
  }

  /** Stops the running row and skips the rest. */
  stop() {
    this.stopped = true;
    return stop();
  }

  /** Runs every row; resolves with the rows once the batch is over. */
  async run() {
    try {
      for (let k = 0; k < this.rows.length; k++) {
        const r = this.rows[k];
        if (this.stopped) { this.skip(k); continue; }
        if (r.status !== 'waiting') continue;
        if (r.pending === undefined) await this.expand(k);
        const now = this.rows[k];
        if (now.status === 'waiting' && !this.stopped) await this.check(k);
        else if (this.stopped && now.status === 'waiting') this.skip(k);
      }
    } finally {
      await request('end_session', BATCH).catch(() => {});
    }
    return this.rows;
  }

  skip(k) {
    const r = this.rows[k];
    if (r.status !== 'waiting') return;
    r.status = 'skipped';
    r.error = 'not run: the batch was stopped';
    this.onChange(this.rows, k);
  }

  /** Loads row k's model and properties, replacing the row by one row per property. */
  async expand(k) {
    const first = this.rows[k];
    const { file, props, labels } = first.entry;
    const t0 = performance.now();
    const fail = (error, fields = {}) => {
      Object.assign(first, fields, { error, status: 'failed', seconds: (performance.now() - t0) / 1000, pending: false });
      this.onChange(this.rows, k);
    };
    const refused = refuseModel(file);
    if (refused) { fail(refused); return; }
    first.status = 'running';
    this.onChange(this.rows, k);
    let info;
    try {
      info = await request('load_model', { ...BATCH, source: { kind: 'file', name: file.name, file, labels_file: labels ?? undefined } });
    } catch (e) { fail(message(e)); return; }
    const sizes = { states: info.states, actions: info.actions, observations: info.observations };
    let formulas;
    if (props) {
      try {
        const reply = await request('load_props', { ...BATCH, file: props, name: props.name });
        formulas = reply.properties.map((p) => ({ name: p.name, ltl: p.ltl }));
      } catch (e) { fail(message(e), sizes); return; }
    } else if (this.formulas.length) {
      formulas = this.formulas.map((ltl, i) => ({ name: String(i + 1), ltl }));
    } else {
      fail(`no property file ${file.name.replace(/\.[^.]*$/, '')}.props and no formula in the list`, sizes);
      return;
    }
    this.loaded = first.entry;
    const several = formulas.length > 1;
    const rows = formulas.map((f) => row(several ? `${file.name}#${f.name}` : file.name, first.entry,
      { ...sizes, formula: f.ltl, pending: false }));
    this.rows.splice(k, 1, ...rows);
    this.onChange(this.rows, -1);
  }

  /** Checks row k (its model is the batch session's loaded model). */
  async check(k) {
    const r = this.rows[k];
    const { precision } = this.settings;
    r.status = 'running';
    this.onChange(this.rows, k);
    const t0 = performance.now();
    let productStates = null;
    const bounds = (p) => {
      r.lower = Math.max(0, p.lower);
      r.upper = Math.min(1, p.upper);
      r.gap = r.upper - r.lower;
    };
    try {
      if (this.loaded !== r.entry) await this.reload(r);
      const result = await request('check', { ...BATCH, formula: r.formula, ...this.settings }, (msg) => {
        if (msg.phase === 'started') productStates = msg.product?.product_states ?? null;
        else { bounds(msg); r.live = true; this.onChange(this.rows, k); }
      });
      r.product_states = result.product?.product_states ?? productStates;
      if (result.progress) bounds(result.progress);
      if (result.stopped) {
        r.status = 'stopped';
        r.error = 'stopped (its lower bound is the reachability proxy\'s, not certified on φ)';
      } else {
        // `lower` is certified on φ itself, as bench's is (pipeline::certify).
        const cert = await request('certify', BATCH);
        r.lower = Math.max(0, Math.min(cert.lower, r.upper));
        r.gap = r.upper - r.lower;
        r.status = 'done';
      }
      r.converged = r.gap !== null && r.gap <= precision;
    } catch (e) {
      if (e?.fatal) this.loaded = null; // a fresh worker: its batch session is empty
      r.product_states = productStates;
      r.error = message(e);
      r.status = 'failed';
    }
    r.live = false;
    r.seconds = (performance.now() - t0) / 1000;
    r.link = await this.linkOf(r).catch(() => null);
    this.onChange(this.rows, k);
  }

  /** Loads row r's model (and properties) again: a worker crash in an earlier row lost them. */
  async reload(r) {
    const { file, props, labels } = r.entry;
    await request('load_model', { ...BATCH, source: { kind: 'file', name: file.name, file, labels_file: labels ?? undefined } });
    if (props) await request('load_props', { ...BATCH, file: props, name: props.name });
    this.loaded = r.entry;
  }

  /** A link that reproduces row r on the page: its model, labels and properties in the hash. */
  async linkOf(r) {
    const e = r.entry;
    if (!r.formula || e.file.size > LINK_MODEL_BYTES) return null;
    if (e.own === undefined) {
      const [text, labels, props] = await Promise.all([e.file, e.labels, e.props].map((f) => (f ? f.text() : '')));
      const own = await encodeOwn({ text, labels, props, name: e.file.name });
      e.own = own.length <= OWN_LIMIT ? own : null;
    }
    if (!e.own) return null;
    const params = new URLSearchParams({ model: 'custom', own: e.own, formula: r.formula, ...this.settings });
    return `#${params.toString().replace(/\+/g, '%20')}`;
  }
}

function message(e) {
  if (!e || typeof e !== 'object') return String(e);
  return `${e.stage ? `${e.stage}: ` : ''}${e.message ?? String(e)}`;
}

/** The rows as plain objects with BATCH_KEYS (null where a row has no value). */
export function exportRows(rows) {
  return rows.map((r) => Object.fromEntries(BATCH_KEYS.map((k) => [k, r[k] ?? (k === 'converged' ? false : null)])));
}

/** The rows as CSV (RFC 4180: a header line, fields with commas, quotes or breaks quoted). */
export function toCsv(rows) {
  const cell = (v) => {
    const s = v === null || v === undefined ? '' : String(v);
    return /[",\r\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
  };
  const lines = [BATCH_KEYS.join(',')];
  for (const r of exportRows(rows)) lines.push(BATCH_KEYS.map((k) => cell(r[k])).join(','));
  return `${lines.join('\r\n')}\r\n`;
}

/** The rows as the JSON array `pomcheck bench --json` prints (plus `formula`). */
export function toJson(rows) {
  return `${JSON.stringify(exportRows(rows), null, 2)}\n`;
}
