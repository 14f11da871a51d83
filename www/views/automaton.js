// The automaton view: the DOT text from the core, laid out by Graphviz in the draw worker, inserted
// as inline SVG (so states can be highlighted during a rollout), with the Rabin pairs listed below.
let drawWorker = null;
let nextId = 1;
const waiting = new Map();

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

/** Renders DOT into `container` as SVG; resolves with the SVG text. Rejects on a Graphviz error. */
export async function renderAutomaton(container, dot) {
  const svg = await draw(dot);
  container.innerHTML = svg;
  const el = container.querySelector('svg');
  el.setAttribute('data-testid', 'automaton-svg');
  return svg;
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
