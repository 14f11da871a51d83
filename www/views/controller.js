// The controller view: the finite-state controller behind the certified lower bound (or a
// policy file the user evaluated), as the core draws it — nodes with their action (or action
// distribution), edges labelled by observations, only the part a run reaches — laid out by
// Graphviz in the same draw worker as the automaton, and inserted as inline SVG. What was cut
// (nodes beyond the drawing's limit) is said below the drawing, never silently dropped.
import { layoutDot } from './automaton.js';

/**
 * Draws `reply` ({dot, drawn_nodes, reachable_nodes, hidden_nodes, total_nodes, exact_edges})
 * into `container` and describes it in `caption`; resolves with the SVG text.
 */
export async function renderController(container, caption, reply, what) {
  const svg = await layoutDot(reply.dot);
  container.innerHTML = svg;
  const el = container.querySelector('svg');
  el.setAttribute('data-testid', 'controller-svg');
  el.dataset.nodes = String(reply.drawn_nodes);
  const cut = reply.hidden_nodes > 0
    ? ` Only ${reply.drawn_nodes} of its ${reply.reachable_nodes} reachable nodes are drawn (breadth first from the initial one); the DOT export has up to 500, the pomcheck-fsc/1 export all of them.`
    : '';
  const edges = reply.exact_edges
    ? 'edges are the moves that occur with positive probability on the model'
    : 'edges are every move of a played action';
  container.classList.remove('zoomed');
  container.onclick = () => container.classList.toggle('zoomed');
  caption.textContent = `${what}: ${reply.reachable_nodes} reachable node${reply.reachable_nodes === 1 ? '' : 's'}`
    + ` of ${reply.total_nodes} (bold: the initial node; ${edges}).${cut} Click the drawing to zoom.`;
  return svg;
}
