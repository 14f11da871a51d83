// The module Web Worker that runs the Rust core (wasm-bindgen --target web output in ./pkg).
//
// Protocol (the request and response types are defined in Rust, src/wasm/protocol.rs):
//   in:  {id, kind, ...fields}   — any `Request` of the core, plus {kind: 'stop'} for the running
//        check and {id, kind: 'warm_up'} (below), which the worker answers itself
//   out: {id, kind: 'result', value} | {id, kind: 'progress', value} | {id, kind: 'error', stage, message, …}
//        and one {kind: 'ready', version} once the wasm is loaded.
// `onmessage` is attached before any await, so a request sent while the module loads is queued.
//
// A check is a job: `check` prepares the problem and starts the core's check (the pipeline's
// `Check`, the object `pomcheck check` loops), the worker runs a 1 ms slice and a SLICE_MS slice
// at once (so the plot has a start even when one slice finishes the check), then posts the
// progress after each slice (its `stage`: solving, certifying, done) and yields to its own event
// loop between slices (a MessageChannel task: setTimeout would be clamped to 4 ms), so a `stop`
// message is seen within one slice. Stop ends the solving stage (`stop_check`); the certificate
// still follows in its own bounded steps, and the result says `stopped`. A Rust panic leaves the wasm instance unusable: the
// worker reports it as a fatal error and the page starts a fresh worker.
//
// Timings: the answers of `load_model` and `check` carry `worker_timing` — when the request
// arrived and the answer left (epoch milliseconds, performance.timeOrigin + now(), comparable with
// the page's clock), the core calls' durations and the slices — so the page and the benchmark
// (tests/e2e/bench.mjs) can say where a check's time went; `load_model`'s also carries the core's
// linear memory (`memory_bytes`, its peak so far: wasm memory never shrinks); a stopped check adds
// `slices_after_stop`, the slices it ran once the stop message had arrived (0: the flag is read
// before every slice, and a message can only arrive between two).
//
// Sessions: requests go to the page's session, or with `session: 'batch'` to a second one that
// the batch table uses (so a batch leaves the model and check on the page alone);
// {kind: 'end_session', session: 'batch'} frees it.
//
// Files: a request may carry File or Blob objects instead of text (`source.file`, `file`); the
// worker reads them itself (posting a File costs the page nothing, reading a 20 MB one there
// would cost it its text in memory and a copy), in order: a request waits for the reads of the
// requests before it, so `load_model` then `load_props` then `check` still run in that order.
//
// Warm-up: WebAssembly starts in V8's baseline compiler (Liftoff) and a function is recompiled by
// the optimising one (TurboFan) only once it is hot, in the background; a check on a fresh page
// ran 3–5 times slower than the same check a second time. `warm_up` runs a few short checks of
// the paper's domains on a private session, in slices of WARM_SLICE_MS between which any request
// is served first; a `check` cancels it. The page sends it once its own start-up is over.
import init, * as core from './pkg/pomcheck.js';

/** The wasm instance's memory (set once it is loaded). */
let wasmMemory = null;

/** The core's linear memory now, in bytes: it only grows, so this is its peak so far. */
const memoryBytes = () => wasmMemory?.buffer.byteLength ?? null;

const SLICE_MS = 40;
const WARM_SLICE_MS = 8;
// Short checks on two of the paper's domains (not the benchmark's RockSample), each stopped by
// its timeout: together they run the translator, the product, the guide and SARSOP's backups.
// The grid is the small one: SARSOP's creation (its initial bounds, capped by work, and the
// memoryless plan's evaluation) is one call that no slice interrupts, and on gridworld:10 at
// this precision it took ~10 s in a cold tab, during which the page's requests waited.
const WARM_UP = [
  { spec: 'gridworld:3', formula: '!C U A & !C U B', timeout_ms: 60 },
  { spec: 'drone:5', formula: '!det U b', timeout_ms: 60 },
];
const queue = [];
let session = null;
let batchSession = null;
let job = null;
let warm = null;
const tick = new MessageChannel();
const waiting = [];
tick.port1.onmessage = () => waiting.shift()?.();
const yieldNow = () => new Promise((ok) => { waiting.push(ok); tick.port2.postMessage(null); });
const clock = () => performance.timeOrigin + performance.now();

let reading = Promise.resolve();
let pendingReads = 0;
self.onmessage = (event) => {
  const msg = event.data;
  if (msg && typeof msg === 'object') msg.received = clock();
  if (msg?.kind === 'stop' || (!carriesFile(msg) && pendingReads === 0)) { deliver(msg); return; }
  // Behind a file read (its own or an earlier request's): keep the order of arrival.
  pendingReads += 1;
  reading = reading.then(() => readFiles(msg)).then(
    () => { pendingReads -= 1; deliver(msg); },
    (e) => { pendingReads -= 1; self.postMessage({ id: msg.id, kind: 'error', stage: 'file', message: `cannot read the file: ${e?.message ?? e}` }); },
  );
};

function deliver(msg) {
  if (session) dispatch(msg);
  else queue.push(msg);
}

const isFile = (v) => typeof Blob !== 'undefined' && v instanceof Blob;
function carriesFile(msg) { return [msg, msg?.source].some((h) => isFile(h?.file) || isFile(h?.labels_file)); }

/** Replaces `file` and `labels_file` (of the request and of its `source`) by `text`, `labels`. */
async function readFiles(msg) {
  for (const holder of [msg, msg.source]) {
    for (const [from, to] of [['file', 'text'], ['labels_file', 'labels']]) {
      if (holder && isFile(holder[from])) holder[to] = await holder[from].text();
      if (holder) delete holder[from];
    }
  }
}

/** The core session a request addresses (`session: 'batch'`: the batch table's own). */
function sessionOf(msg) {
  if (msg?.session !== 'batch') return session;
  if (!batchSession) batchSession = new core.Session();
  return batchSession;
}

function dispatch(msg) {
  const { id, kind } = msg ?? {};
  if (kind === 'stop') {
    if (job && !job.stopRequested) { job.stopRequested = true; job.slicesAtStop = job.timing?.slices ?? 0; }
    return;
  }
  if (kind === 'warm_up') {
    warmUp(id);
    return;
  }
  if (kind === 'end_session') {
    if (msg.session === 'batch' && batchSession) { batchSession.free(); batchSession = null; }
    self.postMessage({ id, kind: 'result', value: null });
    return;
  }
  if (kind === 'check') {
    if (warm) warm.cancelled = true;
    if (job) job.stopRequested = true;
    runCheck(msg);
    return;
  }
  const t0 = performance.now();
  const out = call(msg, sessionOf(msg));
  if (!out.ok) return;
  if (kind === 'load_model' && out.value) {
    out.value.worker_timing = {
      received: msg.received, handle_ms: performance.now() - t0, posted: clock(), memory_bytes: memoryBytes(),
    };
  }
  self.postMessage({ id, kind: 'result', value: out.value });
}

/** Calls the core; on an error posts it (and dies on a panic), returning {ok, value}. */
function call(msg, target = session) {
  const { id, kind } = msg ?? {};
  try {
    return { ok: true, value: target.handle(msg) };
  } catch (e) {
    const panic = self.__pomcheck_panic;
    if (panic !== undefined || e instanceof WebAssembly.RuntimeError) {
      self.postMessage({
        id, kind: 'error', stage: 'panic', fatal: true,
        message: panic !== undefined
          ? `the core crashed (${panic}); a fresh worker was started`
          : `the core crashed or ran out of memory (${e.message}); a fresh worker was started`,
      });
      self.close();
    } else {
      // A typed error from Rust: {stage, message, column?, caret?}.
      const err = (e && typeof e === 'object' && 'message' in e) ? e : { stage: kind, message: String(e) };
      self.postMessage({ id, kind: 'error', ...err, stage: err.stage ?? kind });
    }
    return { ok: false };
  }
}

async function runCheck(msg) {
  const { id, received } = msg;
  const me = { id, stopRequested: false };
  // An older job, if any, is parked between two slices: it sees its stop flag when it wakes and
  // answers with its own last progress, never touching the core's (now replaced) check again.
  job = me;
  const target = sessionOf(msg);
  const t0 = performance.now();
  const started = call(msg, target);
  const timing = { received, check_ms: performance.now() - t0, slices: 0, step_ms: 0, yield_ms: 0, posted: 0 };
  me.timing = timing;
  if (!started.ok) { if (job === me) job = null; return; }
  self.postMessage({ id, kind: 'progress', value: { phase: 'started', ...started.value } });
  const finish = (progress, stopped) => {
    timing.posted = clock();
    self.postMessage({ id, kind: 'result', value: { ...started.value, progress, stopped, worker_timing: timing } });
  };
  let last = null;
  let stopped = false;
  for (;;) {
    // The first slice is 1 ms, so that even a check done in one slice plots a start and an end;
    // the second follows at once.
    if (timing.slices > 1) {
      const y = performance.now();
      await yieldNow();
      timing.yield_ms += performance.now() - y;
    }
    // A newer check replaced this one's core state: answer with the last progress, never
    // touching the core's check again.
    if (job !== me) { finish(last, true); break; }
    if (me.stopRequested && !stopped) {
      // Stop ends the solving stage; the certificate still follows (its units are bounded), so
      // the lower bound on φ is certified for a stopped check too and Stop never costs the worker.
      timing.slices_after_stop = timing.slices - (me.slicesAtStop ?? timing.slices);
      stopped = true;
      if (!call({ id, kind: 'stop_check' }, target).ok) break;
    }
    const s = performance.now();
    const step = call({ id, kind: 'step', budget_ms: timing.slices === 0 ? 1 : (msg.slice_ms ?? SLICE_MS) }, target);
    timing.step_ms += performance.now() - s;
    timing.slices += 1;
    if (!step.ok) break;
    last = step.value;
    self.postMessage({ id, kind: 'progress', value: { phase: last.stage, ...last } });
    if (last.done) { finish(last, stopped); break; }
  }
  if (job === me) job = null;
}

/** Runs WARM_UP on a private session, slice by slice; answers {ms, backups, cancelled}. */
async function warmUp(id) {
  if (warm) { self.postMessage({ id, kind: 'result', value: { ms: 0, backups: 0, cancelled: false, repeated: true } }); return; }
  const me = { cancelled: job !== null };
  warm = me;
  const t0 = performance.now();
  let backups = 0;
  const own = new core.Session();
  try {
    for (const w of WARM_UP) {
      await yieldNow();
      if (me.cancelled) break;
      if (!call({ id, kind: 'load_model', source: { kind: 'builtin', spec: w.spec } }, own).ok) return;
      await yieldNow();
      if (me.cancelled) break;
      if (!call({ id, kind: 'check', formula: w.formula, solver: 'sarsop', precision: 1e-9, timeout_ms: w.timeout_ms }, own).ok) return;
      for (;;) {
        await yieldNow();
        if (me.cancelled) break;
        const step = call({ id, kind: 'step', budget_ms: WARM_SLICE_MS }, own);
        if (!step.ok) return;
        if (step.value.done) { backups += step.value.backups; break; }
      }
    }
    self.postMessage({ id, kind: 'result', value: { ms: performance.now() - t0, backups, cancelled: me.cancelled } });
  } finally {
    own.free();
  }
}

init().then(
  (exports) => {
    wasmMemory = exports.memory;
    session = new core.Session();
    self.postMessage({ kind: 'ready', version: core.version() });
    for (const request of queue.splice(0)) dispatch(request);
  },
  (e) => self.postMessage({ kind: 'error', stage: 'load', fatal: true, message: `could not load the wasm core: ${e}` }),
);
