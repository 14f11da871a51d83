// The module Web Worker that runs the Rust core (wasm-bindgen --target web output in ./pkg).
//
// Protocol: requests {id, kind, ...} in; {id, kind: 'result' | 'progress' | 'error', ...} out,
// plus one {kind: 'ready', version} once the wasm is loaded. `onmessage` is attached before any
// await, so a request sent while the module loads is queued, not lost.
import init, * as core from './pkg/pomcheck.js';

const queue = [];
let ready = false;

self.onmessage = (event) => {
  if (ready) handle(event.data);
  else queue.push(event.data);
};

function handle(request) {
  const { id, kind } = request ?? {};
  try {
    switch (kind) {
      case 'version':
        self.postMessage({ id, kind: 'result', value: core.version() });
        break;
      default:
        self.postMessage({ id, kind: 'error', stage: 'protocol', message: `unknown request kind '${kind}'` });
    }
  } catch (e) {
    self.postMessage({ id, kind: 'error', stage: kind, message: String(e?.message ?? e) });
  }
}

init().then(
  () => {
    ready = true;
    self.postMessage({ kind: 'ready', version: core.version() });
    for (const request of queue.splice(0)) handle(request);
  },
  (e) => self.postMessage({ kind: 'error', stage: 'load', message: `could not load the wasm core: ${e}` }),
);
