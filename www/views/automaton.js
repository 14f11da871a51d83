// The automaton view: the DOT text from the core, laid out by Graphviz in the draw worker, inserted
// as inline SVG (so states can be highlighted during a rollout), with the Rabin pairs listed below.
let drawWorker = null;
let nextId = 1;
const waiting = new Map();

/** Starts the draw worker and compiles Graphviz ahead of the first check. */
export function warmUp() {
  return draw('digraph { }').catch(() => {});
}

/** Lays out DOT text in the draw worker: resolves with the SVG text (shared with other views). */
export function layoutDot(dot) { return draw(dot); }

function draw(dot) {
  if (!drawWorker) {
    drawWorker = new Worker(new URL('../draw-worker.js', import.meta.url), { type: 'module' });
    drawWorker.onmessage = (event) => {
      const { id, svg, error } = event.data;
      const entry = waiting.get(id);
      waiting.delete(id);
      if (error) entry?.reject(new Error(error)); else entry?.resolve(svg);
    };
  }
  const id = nextId++;
  return new Promise((resolve, reject) => {
    waiting.set(id, { resolve, reject });
    drawWorker.postMessage({ id, dot });
  });
}

/**
 * Renders DOT into `container`; resolves with the SVG text. Rejects on a Graphviz error. While a
 * solve runs the drawing is shown as an image (decoded off the main thread, no DOM to lay out);
 * `inlineAutomaton` swaps in the inline SVG afterwards, whose nodes a rollout can highlight.
 */
export async function renderAutomaton(container, dot, { inline = true } = {}) {
  const svg = await draw(dot);
  if (inline) inlineAutomaton(container, svg);
  else {
    const img = new Image();
    img.alt = 'the automaton';
    img.dataset.testid = 'automaton-svg';
    img.src = URL.createObjectURL(new Blob([svg], { type: 'image/svg+xml' }));
    img.decoding = 'async';
    container.replaceChildren(img);
  }
  return svg;
}

/** Replaces `container`'s content by the inline SVG `svg`. */
export function inlineAutomaton(container, svg) {
  const old = container.querySelector('img');
  if (old) URL.revokeObjectURL(old.src);
  container.innerHTML = svg;
  container.querySelector('svg').setAttribute('data-testid', 'automaton-svg');
}

/** Marks automaton state `q` (an index into the view's states) as the current one. */
export function highlightState(container, q) {
  for (const node of container.querySelectorAll('g.node')) {
    const id = node.querySelector('title')?.textContent ?? '';
    node.classList.toggle('current', q !== null && q !== undefined && stateIndex(id) === q);
  }
}

/** The state index a Graphviz node name stands for: `3`, `q3`, `s3`. */
function stateIndex(name) {
  const m = /^[a-z]*(\d+)$/i.exec(name.trim());
  return m ? Number(m[1]) : null;
}

/** One line per Rabin pair: (Fin, Inf) as state sets. */
export function describePairs(pairs) {
  if (!pairs?.length) return 'No acceptance pair: the language is empty.';
  return pairs.map((p, i) => `pair ${i + 1}: Fin {${(p.fin ?? []).join(', ')}} · Inf {${(p.inf ?? []).join(', ')}}`).join('   ');
}
