// The page's doors to the core: module Web Workers, requests as promises.
//
// A `CoreWorker` owns one worker. `request(kind, fields, onProgress)` posts {id, kind, ...fields}
// and resolves with the result (or rejects with {stage, message, column?, caret?}). If the worker
// dies (a Rust panic, out of memory, a load failure), every pending request is rejected with a
// readable message and a fresh worker is started for the next one. `stop()` asks the running
// check to stop; if the worker does not answer within its grace it is terminated, and the check
// resolves with its last progress. While a check certifies (stage `certifying`: the certificate
// runs in bounded units the worker cannot interrupt) the grace is CERTIFY_GRACE_MS, so a Stop then
// waits for the unit instead of killing the worker. With no check running, Stop ends the pending
// requests the same way, rejecting them with stage `stopped`: Stop always ends what the worker is
// doing.
//
// The page's own worker is the default instance behind the module's functions (`request`,
// `stop`, `ready`, `onRestart`, `restart`); the batch table makes its own pool of workers.

const STOP_GRACE_MS = 150;
const CERTIFY_GRACE_MS = 30000;

export class CoreWorker {
  constructor() {
    this.worker = null;
    this.nextId = 1;
    this.pending = new Map();
    this.readyPromise = null;
    this.generation = 0;
    this.restartListeners = [];
  }

  /** Calls `listener(error)` whenever a crashed worker is replaced (its state is gone). */
  onRestart(listener) { this.restartListeners.push(listener); }

  spawn() {
    this.generation += 1;
    const me = this.generation;
    this.worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
    let markReady;
    let markFailed;
    this.readyPromise = new Promise((ok, fail) => { markReady = ok; markFailed = fail; });
    this.readyPromise.catch(() => {});
    this.worker.onmessage = (event) => {
      if (me !== this.generation) return;
      const msg = event.data;
      if (msg.kind === 'ready') { markReady(msg.version); return; }
      if (msg.kind === 'error' && msg.id === undefined) {
        markFailed(msg);
        this.failAll(msg);
        return;
      }
      const entry = this.pending.get(msg.id);
      if (!entry) return;
      if (msg.kind === 'progress') {
        if (msg.value?.phase === 'started') entry.started = msg.value;
        else entry.last = msg.value;
        if (msg.value?.stage === 'certifying') entry.certifying?.();
        entry.onProgress?.(msg.value);
        return;
      }
      this.pending.delete(msg.id);
      if (msg.kind === 'result') entry.resolve(msg.value);
      else {
        const { kind: _kind, id: _id, ...error } = msg;
        entry.reject(error);
        if (msg.fatal) this.failAll(error);
      }
    };
    this.worker.onerror = (event) => {
      event.preventDefault?.();
      if (me !== this.generation) return;
      this.failAll({ stage: 'worker', fatal: true, message: `the solver worker crashed: ${event.message || 'unknown error'}; a fresh worker was started` });
    };
  }

  failAll(error) {
    for (const entry of this.pending.values()) entry.reject(error);
    this.pending.clear();
    this.restart();
    for (const listener of this.restartListeners) listener(error);
  }

  /** Terminates the worker (cancelling whatever it runs) and starts a fresh one. */
  restart() {
    this.worker?.terminate();
    this.spawn();
  }

  /** Terminates the worker for good (a pool's worker at the end of its batch). */
  terminate() {
    this.generation += 1;
    this.worker?.terminate();
    this.worker = null;
    for (const entry of this.pending.values()) entry.reject({ stage: 'worker', message: 'the worker was closed' });
    this.pending.clear();
  }

  /** Resolves with the core's version once the wasm has loaded. */
  ready() {
    if (!this.worker) this.spawn();
    return this.readyPromise;
  }

  /** Sends one request to the worker; `onProgress` receives each progress value of a check. */
  request(kind, fields = {}, onProgress = null) {
    if (!this.worker) this.spawn();
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { kind, resolve, reject, onProgress, last: null });
      this.worker.postMessage({ id, kind, ...fields });
    });
  }

  /**
   * Stops the running check, or, when there is none, whatever else the worker is busy with.
   * Resolves once it has answered: with its own final message if the worker answers within the
   * grace (STOP_GRACE_MS, CERTIFY_GRACE_MS while a check certifies), otherwise after terminating
   * the worker, a check resolving with its last progress marked `stopped` and `restarted` (the
   * solver is then gone), any other pending request rejected with stage `stopped`.
   */
  stop() {
    // A running check is what Stop is for; only when there is none does it end the other requests,
    // so a quick request that happens to be pending beside a check that stops in time never costs
    // the worker.
    const all = [...this.pending.entries()].filter(([, e]) => e.kind !== 'warm_up');
    const checks = all.filter(([, e]) => e.kind === 'check');
    const running = checks.length > 0 ? checks : all;
    if (running.length === 0) return Promise.resolve();
    this.worker.postMessage({ kind: 'stop' });
    const settled = running.map(([, entry]) => new Promise((ok) => {
      const { resolve, reject } = entry;
      entry.resolve = (v) => { resolve(v); ok(); };
      entry.reject = (e) => { reject(e); ok(); };
    }));
    const kill = () => {
      for (const [id, entry] of checks) {
        if (!this.pending.has(id)) continue;
        this.pending.delete(id);
        const started = entry.started ?? {};
        entry.resolve({ ...started, progress: entry.last, stopped: true, restarted: true });
      }
      for (const [id, entry] of running) {
        if (!this.pending.has(id)) continue;
        this.pending.delete(id);
        entry.reject({ stage: 'stopped', message: `${entry.kind.replace(/_/g, ' ')} stopped: it cannot stop by itself, so the solver worker was replaced (its model and check are gone)` });
      }
      for (const entry of this.pending.values()) entry.reject({ stage: 'worker', message: 'cancelled by stop' });
      this.pending.clear();
      this.restart();
      for (const listener of this.restartListeners) listener(null);
    };
    // A check that is (or, once stopped, starts) certifying gets the longer grace: its
    // certificate runs in bounded units and answers when the unit is done.
    let timer = 0;
    const arm = (ms) => { clearTimeout(timer); timer = setTimeout(kill, ms); };
    const certifying = checks.some(([, e]) => e.last?.stage === 'certifying');
    arm(certifying ? CERTIFY_GRACE_MS : STOP_GRACE_MS);
    for (const [, entry] of checks) entry.certifying = () => arm(CERTIFY_GRACE_MS);
    return Promise.all(settled).finally(() => clearTimeout(timer));
  }
}

/** The page's own worker. */
const page = new CoreWorker();

/** Calls `listener(error)` whenever the page's crashed worker is replaced (its state is gone). */
export function onRestart(listener) { page.onRestart(listener); }

/** Terminates the page's worker (cancelling whatever it runs) and starts a fresh one. */
export function restart() { page.restart(); }

/** Resolves with the core's version once the page's worker has loaded the wasm. */
export function ready() { return page.ready(); }

/** Sends one request to the page's worker (see `CoreWorker.request`). */
export function request(kind, fields = {}, onProgress = null) { return page.request(kind, fields, onProgress); }

/** Stops what the page's worker is doing (see `CoreWorker.stop`). */
export function stop() { return page.stop(); }
