// A second module worker that only lays out graphs: Graphviz compiled to WebAssembly (@viz-js/viz,
// served from ./vendor, no CDN). Layout takes tens of milliseconds (hundreds on first use, when the
// Graphviz module compiles), which would stall the page if done on the main thread and delay the
// solver if done in the core's worker. In: {id, dot}. Out: {id, svg} or {id, error}.
import { instance } from './vendor/viz.js';

const viz = instance();

self.onmessage = async (event) => {
  const { id, dot } = event.data;
  try {
    const result = (await viz).render(dot, { format: 'svg' });
    if (result.status === 'success') self.postMessage({ id, svg: result.output });
    else self.postMessage({ id, error: result.errors.map((e) => e.message).join('; ') || 'graphviz failed' });
  } catch (e) {
    self.postMessage({ id, error: String(e?.message ?? e) });
  }
};
