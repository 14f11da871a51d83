// The page's only door to the core: one module Web Worker, requests as promises.
//
// `request(kind, fields, onProgress)` posts {id, kind, ...fields} and resolves with the result (or
// rejects with {stage, message, column?, caret?}). If the worker dies (a Rust panic, out of memory,
// a load failure), every pending request is rejected with a readable message and a fresh worker is
// started for the next one. `stop()` asks the running check to stop; if the worker does not answer
// within STOP_GRACE_MS it is terminated, and the check resolves with its last progress. With no
// check running, Stop ends the pending requests the same way (a certification runs in one piece),
// rejecting them with stage `stopped`: Stop always ends what the worker is doing.

const STOP_GRACE_MS = 150;
let worker = null;
let nextId = 1;
const pending = new Map();
let readyPromise = null;
let generation = 0;
const restartListeners = [];

/** Calls `listener(error)` whenever a crashed worker is replaced (its state is gone). */
export function onRestart(listener) { restartListeners.push(listener); }

function spawn() {
  generation += 1;
  const me = generation;
  worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  let markReady;
  let markFailed;
  readyPromise = new Promise((ok, fail) => { markReady = ok; markFailed = fail; });
  readyPromise.catch(() => {});
  worker.onmessage = (event) => {
    if (me !== generation) return;
    const msg = event.data;
    if (msg.kind === 'ready') { markReady(msg.version); return; }
    if (msg.kind === 'error' && msg.id === undefined) {
      markFailed(msg);
      failAll(msg);
      return;
    }
    const entry = pending.get(msg.id);
    if (!entry) return;
    if (msg.kind === 'progress') {
      if (msg.value?.phase === 'started') entry.started = msg.value;
      else entry.last = msg.value;
      entry.onProgress?.(msg.value);
      return;
    }
    pending.delete(msg.id);
    if (msg.kind === 'result') entry.resolve(msg.value);
    else {
      const { kind: _kind, id: _id, ...error } = msg;
      entry.reject(error);
      if (msg.fatal) failAll(error);
    }
  };
  worker.onerror = (event) => {
    event.preventDefault?.();
    if (me !== generation) return;
    failAll({ stage: 'worker', fatal: true, message: `the solver worker crashed: ${event.message || 'unknown error'}; a fresh worker was started` });
  };
}

function failAll(error) {
  for (const entry of pending.values()) entry.reject(error);
  pending.clear();
  restart();
  for (const listener of restartListeners) listener(error);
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

/** Sends one request to the worker; `onProgress` receives each progress value of a check. */
export function request(kind, fields = {}, onProgress = null) {
  if (!worker) spawn();
  const id = nextId++;
  return new Promise((resolve, reject) => {
    pending.set(id, { kind, resolve, reject, onProgress, last: null });
    worker.postMessage({ id, kind, ...fields });
  });
}

/**
 * Stops the running check, or, when there is none, whatever else the worker is busy with. Resolves
 * once it has answered:
 * with its own final message if the worker answers within STOP_GRACE_MS, otherwise after
 * terminating the worker, a check resolving with its last progress marked `stopped` and
 * `restarted` (the solver is then gone), any other pending request rejected with stage `stopped`.
 */
export function stop() {
  // A running check is what Stop is for; only when there is none does it end the other requests
  // (a certification), so a quick request that happens to be pending beside a check that stops in
  // time never costs the worker.
  const all = [...pending.entries()].filter(([, e]) => e.kind !== 'warm_up');
  const checks = all.filter(([, e]) => e.kind === 'check');
  const running = checks.length > 0 ? checks : all;
  if (running.length === 0) return Promise.resolve();
  worker.postMessage({ kind: 'stop' });
  const settled = running.map(([, entry]) => new Promise((ok) => {
    const { resolve, reject } = entry;
    entry.resolve = (v) => { resolve(v); ok(); };
    entry.reject = (e) => { reject(e); ok(); };
  }));
  const timer = setTimeout(() => {
    for (const [id, entry] of checks) {
      if (!pending.has(id)) continue;
      pending.delete(id);
      const started = entry.started ?? {};
      entry.resolve({ ...started, progress: entry.last, stopped: true, restarted: true });
    }
    for (const [id, entry] of running) {
      if (!pending.has(id)) continue;
      pending.delete(id);
      entry.reject({ stage: 'stopped', message: `${entry.kind.replace(/_/g, ' ')} stopped: it cannot stop by itself, so the solver worker was replaced (its model and check are gone)` });
    }
    for (const entry of pending.values()) entry.reject({ stage: 'worker', message: 'cancelled by stop' });
    pending.clear();
    restart();
    for (const listener of restartListeners) listener(null);
  }, STOP_GRACE_MS);
  return Promise.all(settled).finally(() => clearTimeout(timer));
}
