// The batch table: one <tr> per row of a Batch (www/batch.js), updated in place — a row that
// changes rewrites its own cells, a list that changes (a model's properties became rows) rebuilds
// the body — and live bounds of the running row at most REDRAW_MS apart, so a batch of hundreds
// of rows costs the page a few small tasks per second.
import { floorTo, ceilTo } from '../format.js';

const REDRAW_MS = 250;
const COLUMNS = ['model', 'formula', '|S|', '|A|', '|O|', 'product', 'lower', 'upper', 'gap', 's', 'converged', 'error'];

export class BatchTable {
  constructor(table, progress, summary) {
    this.table = table;
    this.progress = progress;
    this.summary = summary;
    this.body = table.tBodies[0] ?? table.createTBody();
    this.head = table.tHead ?? table.createTHead();
    this.head.innerHTML = '';
    const tr = this.head.insertRow();
    for (const c of COLUMNS) { const th = document.createElement('th'); th.textContent = c; tr.append(th); }
    this.timer = 0;
    this.dirty = new Set();
    this.rows = [];
  }

  /** The Batch's onChange: row `k` changed, or the whole list (k = -1). */
  update(rows, k) {
    this.rows = rows;
    if (k < 0 || this.body.rows.length !== rows.length) {
      this.rebuild();
      return;
    }
    this.dirty.add(k);
    if (rows[k].live) {
      if (!this.timer) this.timer = setTimeout(() => { this.timer = 0; this.flush(); }, REDRAW_MS);
    } else {
      this.flush();
    }
  }

  rebuild() {
    clearTimeout(this.timer);
    this.timer = 0;
    this.dirty.clear();
    const frag = document.createDocumentFragment();
    for (const r of this.rows) {
      const tr = document.createElement('tr');
      for (let c = 0; c < COLUMNS.length; c++) tr.insertCell();
      fill(tr, r);
      frag.append(tr);
    }
    this.body.replaceChildren(frag);
    this.showProgress();
  }

  flush() {
    for (const k of this.dirty) if (this.body.rows[k] && this.rows[k]) fill(this.body.rows[k], this.rows[k]);
    this.dirty.clear();
    this.showProgress();
  }

  showProgress() {
    const done = this.rows.filter((r) => !['waiting', 'running'].includes(r.status)).length;
    const failed = this.rows.filter((r) => r.error).length;
    this.progress.max = Math.max(1, this.rows.length);
    this.progress.value = done;
    this.table.dataset.rows = String(this.rows.length);
    this.table.dataset.done = String(done);
    const running = this.rows.filter((r) => r.status === 'running').map((r) => r.model);
    this.summary.textContent = `${done} of ${this.rows.length} rows done${failed ? `, ${failed} with an error` : ''}`
      + `${running.length ? ` · running ${running.join(', ')}` : ''}`;
  }
}

function fill(tr, r) {
  const cells = tr.cells;
  tr.className = r.status;
  tr.dataset.status = r.status;
  const set = (i, text) => { if (cells[i].textContent !== text) cells[i].textContent = text; };
  if (r.link) {
    const a = cells[0].querySelector('a') ?? document.createElement('a');
    a.href = r.link;
    a.target = '_blank';
    a.title = 'open this row on the page: model, formula and settings';
    a.textContent = r.model;
    if (!a.parentNode) cells[0].replaceChildren(a);
  } else {
    set(0, r.model);
    cells[0].title = r.status === 'done' ? 'no link: the model is too large to travel in a link' : '';
  }
  set(1, r.formula ?? '');
  const n = (v) => (v === null || v === undefined ? '–' : String(v));
  set(2, n(r.states));
  set(3, n(r.actions));
  set(4, n(r.observations));
  set(5, n(r.product_states));
  set(6, r.lower === null ? '–' : floorTo(r.lower, 6));
  set(7, r.upper === null ? '–' : ceilTo(r.upper, 6));
  set(8, r.gap === null ? '–' : r.gap.toExponential(2));
  set(9, r.status === 'waiting' ? '' : r.seconds.toFixed(2));
  set(10, r.status === 'done' || r.status === 'stopped' ? (r.converged ? 'yes' : 'no') : r.status === 'running' ? '…' : '');
  set(11, r.error ?? '');
}
