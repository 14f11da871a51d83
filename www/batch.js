// A batch: several models with their properties (or one model and a list of formulas), checked
// in a pool of workers, one row per (model, property) — the page's `pomcheck bench`.
//
// The pool has `workers` workers of its own (a setting; by default all cores but one), so the
// page's worker — its model, its check — is left alone. Each worker takes the next model, loads it
// with its properties and checks them in order, as `pomcheck bench --jobs N` gives each thread a
// model; files travel to the workers as File handles and are read there. Rows keep the order of
// the models whichever worker finishes first, and at a work budget (max backups) they are the
// rows of a one-worker run: every check is the same deterministic pipeline. A row that fails (the
// model does not parse, a property is refused, the solver gives up, even a worker crashing) is a
// row with its error; the batch goes on with the next. Stop stops the running checks (their rows
// keep their last bounds, marked stopped) and skips the rest.
//
// A row's `lower` is certified on φ itself (the check's certificate, the core's
// pipeline::certify, as `pomcheck bench` reports it), `upper` the check's certified upper bound.
//
// Rows export with the keys of `pomcheck bench --json` (src/cli/bench.rs: model, states,
// actions, observations, product_states, lower, upper, gap, seconds, converged, error), plus the
// row's `formula`, which bench's rows leave implicit in their property file.
import { CoreWorker } from './api.js';
import { encodeOwn, OWN_LIMIT } from './hash.js';
import { LINK_MODEL_BYTES, refuseModel } from './files.js';

/** The export keys, in order: bench's, with `formula` after `model`. */
export const BATCH_KEYS = ['model', 'formula', 'states', 'actions', 'observations', 'product_states',
  'lower', 'upper', 'gap', 'seconds', 'converged', 'error'];

/** The default pool size: every core but one (the page's own worker), at least one. */
export function defaultWorkers() {
  return Math.max(1, (navigator.hardwareConcurrency || 2) - 1);
}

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
   * models without properties; `settings`: {solver, precision, timeout_ms, max_backups?};
   * `workers`: the pool's size; `onChange(rows, changed)` is called with the rows and the index
   * of the row that changed (-1: the list).
   */
  constructor({ models, formulas, settings, workers = 1, onChange }) {
    this.settings = settings;
    this.formulas = formulas;
    this.onChange = onChange;
    this.stopped = false;
    /** One group per model: its rows (one until its properties are known). */
    this.groups = models.map((m) => ({ entry: m, rows: [row(m.file.name, m)] }));
    this.workers = Math.max(1, Math.min(Math.floor(workers) || 1, models.length || 1));
    this.pool = [];
  }

  /** Every row, in the order of the models. */
  get rows() { return this.groups.flatMap((g) => g.rows); }

  /** Rows done (or failed, or skipped) out of rows known so far. */
  progress() {
    const rows = this.rows;
    const done = rows.filter((r) => !['waiting', 'running'].includes(r.status)).length;
    return { done, total: rows.length };
  }

  /** Stops the running rows and skips the rest. */
  stop() {
    this.stopped = true;
    return Promise.all(this.pool.map((w) => w.stop()));
  }

  /** Runs every row; resolves with the rows once the batch is over. */
  async run() {
    this.pool = Array.from({ length: this.workers }, () => new CoreWorker());
    let next = 0;
    const lane = async (worker) => {
      for (;;) {
        const k = next++;
        if (k >= this.groups.length) return;
        await this.runGroup(this.groups[k], worker);
      }
    };
    try {
      await Promise.all(this.pool.map(lane));
    } finally {
      for (const w of this.pool) w.terminate();
    }
    return this.rows;
  }

  /** Tells the table that row `i` of group `g` changed (-1: the list). */
  changed(g, i) {
    if (i < 0) { this.onChange(this.rows, -1); return; }
    let k = 0;
    for (const h of this.groups) { if (h === g) break; k += h.rows.length; }
    this.onChange(this.rows, k + i);
  }

  /** Loads group g's model on `worker` and checks its properties in order. */
  async runGroup(g, worker) {
    if (!this.stopped) await this.expand(g, worker);
    for (let i = 0; i < g.rows.length; i++) {
      const r = g.rows[i];
      if (r.status !== 'waiting') continue;
      if (this.stopped) this.skip(g, i);
      else await this.check(g, i, worker);
    }
  }

  skip(g, i) {
    const r = g.rows[i];
    if (r.status !== 'waiting') return;
    r.status = 'skipped';
    r.error = 'not run: the batch was stopped';
    this.changed(g, i);
  }

  /** Loads group g's model and properties, replacing its row by one row per property. */
  async expand(g, worker) {
    const first = g.rows[0];
    const { file, props } = g.entry;
    const t0 = performance.now();
    const fail = (error, fields = {}) => {
      Object.assign(first, fields, { error, status: 'failed', seconds: (performance.now() - t0) / 1000 });
      this.changed(g, 0);
    };
    const refused = refuseModel(file);
    if (refused) { fail(refused); return; }
    first.status = 'running';
    this.changed(g, 0);
    let info;
    try {
      info = await this.load(g.entry, worker, false);
    } catch (e) { fail(message(e)); return; }
    const sizes = { states: info.states, actions: info.actions, observations: info.observations };
    let formulas;
    if (props) {
      try {
        formulas = (await this.load(g.entry, worker, true)).properties.map((p) => ({ name: p.name, ltl: p.ltl }));
      } catch (e) { fail(message(e), sizes); return; }
    } else if (this.formulas.length) {
      formulas = this.formulas.map((ltl, i) => ({ name: String(i + 1), ltl }));
    } else {
      fail(`no property file ${file.name.replace(/\.[^.]*$/, '')}.props and no formula in the list`, sizes);
      return;
    }
    const several = formulas.length > 1;
    g.rows = formulas.map((f) => row(several ? `${file.name}#${f.name}` : file.name, g.entry,
      { ...sizes, formula: f.ltl }));
    this.changed(g, -1);
  }

  /** Loads `entry`'s model on `worker` (`props`: its properties file instead); remembered. */
  async load(entry, worker, props) {
    if (props) return worker.request('load_props', { file: entry.props, name: entry.props.name });
    const { file, labels } = entry;
    const info = await worker.request('load_model', { source: { kind: 'file', name: file.name, file, labels_file: labels ?? undefined } });
    worker.loaded = entry;
    return info;
  }

  /** Checks row i of group g on `worker` (which holds g's model, or loads it again). */
  async check(g, i, worker) {
    const r = g.rows[i];
    const { precision } = this.settings;
    r.status = 'running';
    this.changed(g, i);
    const t0 = performance.now();
    let productStates = null;
    const bounds = (p) => {
      r.lower = Math.max(0, p.lower);
      r.upper = Math.min(1, p.upper);
      r.gap = r.upper - r.lower;
    };
    try {
      if (worker.loaded !== g.entry) {
        // A worker crash in an earlier row lost the model: load it (and its properties) again.
        await this.load(g.entry, worker, false);
        if (g.entry.props) await this.load(g.entry, worker, true);
      }
      const result = await worker.request('check', { formula: r.formula, ...this.settings }, (msg) => {
        if (msg.phase === 'started') productStates = msg.product?.product_states ?? null;
        else { bounds(msg); r.live = true; this.changed(g, i); }
      });
      r.product_states = result.product?.product_states ?? productStates;
      if (result.progress) bounds(result.progress);
      if (result.restarted) {
        r.status = 'stopped';
        r.error = 'stopped hard (the worker was replaced): its lower bound is the reachability proxy\'s, not certified on φ';
      } else {
        // `lower` is certified on φ itself, as bench's is: the check's own certificate.
        const cert = await worker.request('certify');
        r.lower = Math.max(0, Math.min(cert.lower, r.upper));
        r.gap = r.upper - r.lower;
        r.status = result.stopped ? 'stopped' : 'done';
        if (result.stopped) r.error = 'stopped';
      }
      r.converged = r.gap !== null && r.gap <= precision;
    } catch (e) {
      if (e?.fatal) worker.loaded = null; // a fresh worker: its session is empty
      r.product_states = productStates;
      r.error = message(e);
      r.status = 'failed';
    }
    r.live = false;
    r.seconds = (performance.now() - t0) / 1000;
    r.link = await this.linkOf(r).catch(() => null);
    this.changed(g, i);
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
