// The page's only door to the core: one module Web Worker, requests as promises.
//
// `request(kind, fields, onProgress)` posts {id, kind, ...fields} and resolves with the result (or
// rejects with {stage, message}). If the worker dies (a Rust panic, out of memory), every pending
// request is rejected with a readable message and a fresh worker is started for the next one.

let worker = null;
let nextId = 1;
const pending = new Map();
let readyPromise = null;

function spawn() {
  worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  let markReady;
  readyPromise = new Promise((ok) => { markReady = ok; });
  worker.onmessage = (event) => {
    const msg = event.data;
    if (msg.kind === 'ready') { markReady(msg.version); return; }
    const entry = pending.get(msg.id);
    if (msg.kind === 'error' && msg.id === undefined) { failAll(msg); return; }
    if (!entry) return;
    if (msg.kind === 'progress') entry.onProgress?.(msg);
    else {
      pending.delete(msg.id);
      if (msg.kind === 'result') entry.resolve(msg.value);
      else entry.reject({ stage: msg.stage, message: msg.message });
    }
  };
  worker.onerror = (event) => {
    event.preventDefault?.();
    failAll({ stage: 'worker', message: `the solver worker crashed: ${event.message || 'unknown error'}; a fresh worker was started` });
  };
}

function failAll(error) {
  for (const entry of pending.values()) entry.reject(error);
  pending.clear();
  restart();
}

/** Terminates the worker (cancelling whatever it runs) and starts a fresh one. */
export function restart() {
  worker?.terminate();
  spawn();
}

/** Resolves with the core's version once the wasm has loaded. */
export function ready() {
  if (!worker) spawn();
  return readyPromise;
}

/** Sends one request to the worker. */
export function request(kind, fields = {}, onProgress = null) {
  if (!worker) spawn();
  const id = nextId++;
  return new Promise((resolve, reject) => {
    pending.set(id, { resolve, reject, onProgress });
    worker.postMessage({ id, kind, ...fields });
  });
}
