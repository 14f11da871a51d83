// The controller view: the finite-state controller behind the certified lower bound (or a
// policy file the user evaluated), as the core draws it — its equivalent nodes merged first
// (controller::merge: the same value, exactly), then the nodes a run reaches, the most visited
// first (controller::occupation), each with its action (or action distribution), edges labelled
// by observations — laid out by Graphviz in the same draw worker as the automaton, and inserted
// as inline SVG. What was cut (nodes beyond the drawing's limit, and the probability that a run
// ever visits one of them) is said below the drawing, never silently dropped. The table view
// pages through every reachable node in the worker (controller::table), searched by name.
import { layoutDot } from './automaton.js';

const plural = (n, word) => `${n} ${word}${n === 1 ? '' : 's'}`;

/** What the drawing shows and what it cuts, in words. */
export function describeController(reply, what) {
  const merged = reply.unmerged_nodes > reply.reachable_nodes
    ? ` after merging its equivalent nodes (same action, successors in the same classes: the value is the same), of the ${reply.unmerged_nodes} of the controller as evaluated`
    : ' (no two are equivalent: merging leaves them all)';
  const order = reply.order === 'reach'
    ? 'most visited first (by the probability that a run ever visits the node; ≤ marks an upper bound)'
    : 'breadth first from the initial node (the chain over model states and nodes is too large to compute how often a run visits them)';
  let cut = ` All are drawn, ${order}.`;
  if (reply.hidden_nodes > 0) {
    const p = reply.hidden_reach_text;
    cut = ` Drawn: the ${reply.drawn_nodes} ${order} (a drawing keeps to ${reply.budget[0]} nodes and ${reply.budget[1]} edges: a denser one is neither read nor laid out in seconds); cut: ${plural(reply.hidden_nodes, 'node')}`
      + (p !== null && p !== undefined ? `, which a run ever visits with probability about ${p}` : '')
      + ' (dashed edges lead to them; the table below lists every node, the DOT export draws up to 500, the pomcheck-fsc/1 exports have all).';
  }
  const edges = reply.exact_edges
    ? 'edges are the moves that occur with positive probability on the model'
    : 'edges are every move of a played action';
  return `${what}: ${plural(reply.reachable_nodes, 'reachable node')}${merged}.${cut} Bold: the initial node; ${edges}. Click the drawing to zoom.`;
}

/**
 * Draws `reply` ({dot, drawn_nodes, reachable_nodes, hidden_nodes, total_nodes, exact_edges,
 * unmerged_nodes, order, hidden_reach, hidden_reach_text, budget}) into `container` and describes it in
 * `caption`; resolves with the SVG text.
 */
export async function renderController(container, caption, reply, what) {
  const svg = await layoutDot(reply.dot);
  container.innerHTML = svg;
  const el = container.querySelector('svg');
  el.setAttribute('data-testid', 'controller-svg');
  el.dataset.nodes = String(reply.drawn_nodes);
  container.classList.remove('zoomed');
  container.onclick = () => container.classList.toggle('zoomed');
  caption.textContent = describeController(reply, what);
  caption.dataset.reachable = String(reply.reachable_nodes);
  caption.dataset.unmerged = String(reply.unmerged_nodes);
  return svg;
}

const PAGE = 50;

/**
 * The controller's table, a page at a time from the worker (`controller_table`): `request` is
 * the page's api request function; `ui` = {table, search, prev, next, note}.
 */
export class ControllerTable {
  constructor(ui, request) {
    this.ui = ui;
    this.request = request;
    this.offset = 0;
    this.serial = 0;
    this.timer = 0;
    const head = ui.table.tHead ?? ui.table.createTHead();
    head.innerHTML = '<tr><th>node</th><th>reach</th><th>action</th><th>successors (observation → node)</th></tr>';
    ui.search.addEventListener('input', () => { clearTimeout(this.timer); this.timer = setTimeout(() => { this.offset = 0; this.load(); }, 150); });
    ui.prev.addEventListener('click', () => { this.offset = Math.max(0, this.offset - PAGE); this.load(); });
    ui.next.addEventListener('click', () => { this.offset += PAGE; this.load(); });
    this.clear('');
  }

  /** Empties the table (no controller shown). */
  clear(text) {
    this.serial += 1;
    this.ui.table.tBodies[0]?.replaceChildren();
    this.ui.note.textContent = text;
    this.ui.search.disabled = true;
    this.ui.prev.disabled = true;
    this.ui.next.disabled = true;
  }

  /** Shows the first page of the controller the worker holds now. */
  reset() {
    this.offset = 0;
    this.ui.search.value = '';
    this.ui.search.disabled = false;
    return this.load();
  }

  async load() {
    const serial = ++this.serial;
    let page;
    try {
      page = await this.request('controller_table', { search: this.ui.search.value, offset: this.offset, limit: PAGE });
    } catch (e) {
      if (serial === this.serial) this.ui.note.textContent = `no table: ${e.message ?? e}`;
      return;
    }
    if (serial !== this.serial) return;
    const body = this.ui.table.tBodies[0] ?? this.ui.table.createTBody();
    const frag = document.createDocumentFragment();
    for (const row of page.rows) {
      const tr = document.createElement('tr');
      tr.dataset.node = String(row.node);
      const one = row.act.length === 1;
      const cells = [
        `${row.node}${row.initial ? ' (initial)' : ''}`,
        row.reach === null ? '–' : `${row.reach_exact ? '' : '≤ '}${formatReach(row.reach)}`,
        row.act.map(([a, p]) => (one ? a : `${a} ${+p.toFixed(4)}`)).join(', '),
        row.next.map((m) => `${one ? '' : `${m.action}: `}${m.observations.join(', ')} → ${m.node}`).join('; '),
      ];
      for (const text of cells) tr.insertCell().textContent = text;
      frag.append(tr);
    }
    body.replaceChildren(frag);
    const shown = page.rows.length ? `rows ${page.offset + 1}–${page.offset + page.rows.length}` : 'no rows';
    this.ui.note.textContent = `${shown} of ${page.matching} matching (${page.total} reachable nodes)`;
    this.ui.table.dataset.matching = String(page.matching);
    this.ui.table.dataset.total = String(page.total);
    this.ui.prev.disabled = page.offset === 0;
    this.ui.next.disabled = page.offset + page.rows.length >= page.matching;
  }
}

/** A visit probability as the drawing writes it (controller::view::format_probability). */
function formatReach(p) {
  if (p > 0.999 && p < 1) return `1 − ${(1 - p).toExponential(1)}`;
  if (p === 0 || p >= 0.001) return p.toFixed(3);
  return p.toExponential(1);
}
