// The module Web Worker that runs the Rust core (wasm-bindgen --target web output in ./pkg).
//
// Protocol (the request and response types are defined in Rust, src/wasm/protocol.rs):
//   in:  {id, kind, ...fields}   — any `Request` of the core, plus {kind: 'stop'} for the running check
//   out: {id, kind: 'result', value} | {id, kind: 'progress', value} | {id, kind: 'error', stage, message, …}
//        and one {kind: 'ready', version} once the wasm is loaded.
// `onmessage` is attached before any await, so a request sent while the module loads is queued.
//
// A check is a job: `check` builds automaton, product and solver in one call, then the worker calls
// `step` in slices of SLICE_MS, posts the progress after each, and yields to its own event loop
// between slices (a MessageChannel task, not setTimeout, which is clamped), so a `stop` message is
// seen within one slice. A Rust panic leaves the wasm instance unusable: the worker reports it as a
// fatal error and the page starts a fresh worker.
import init, * as core from './pkg/pomcheck.js';

const SLICE_MS = 40;
const queue = [];
let session = null;
let job = null;
const tick = new MessageChannel();
const waiting = [];
tick.port1.onmessage = () => waiting.shift()?.();
const yieldNow = () => new Promise((ok) => { waiting.push(ok); tick.port2.postMessage(null); });

self.onmessage = (event) => {
  if (session) dispatch(event.data);
  else queue.push(event.data);
};

function dispatch(msg) {
  const { id, kind } = msg ?? {};
  if (kind === 'stop') {
    if (job) job.stopRequested = true;
    return;
  }
  if (kind === 'check') {
    if (job) job.stopRequested = true;
    runCheck(msg);
    return;
  }
  const out = call(msg);
  if (out.ok) self.postMessage({ id, kind: 'result', value: out.value });
}

/** Calls the core; on an error posts it (and dies on a panic), returning {ok, value}. */
function call(msg) {
  const { id, kind } = msg ?? {};
  try {
    return { ok: true, value: session.handle(msg) };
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
  const { id } = msg;
  const me = { id, stopRequested: false };
  await yieldNow(); // let an older job see its stop flag and finish first
  job = me;
  const started = call(msg);
  if (!started.ok) { if (job === me) job = null; return; }
  self.postMessage({ id, kind: 'progress', value: { phase: 'started', ...started.value } });
  let last = null;
  for (;;) {
    await yieldNow();
    if (me.stopRequested) {
      self.postMessage({ id, kind: 'result', value: { ...started.value, progress: last, stopped: true } });
      break;
    }
    const step = call({ id, kind: 'step', budget_ms: msg.slice_ms ?? SLICE_MS });
    if (!step.ok) break;
    last = step.value;
    self.postMessage({ id, kind: 'progress', value: { phase: 'solving', ...last } });
    if (last.done) {
      self.postMessage({ id, kind: 'result', value: { ...started.value, progress: last, stopped: false } });
      break;
    }
  }
  if (job === me) job = null;
}

init().then(
  () => {
    session = new core.Session();
    self.postMessage({ kind: 'ready', version: core.version() });
    for (const request of queue.splice(0)) dispatch(request);
  },
  (e) => self.postMessage({ kind: 'error', stage: 'load', fatal: true, message: `could not load the wasm core: ${e}` }),
);
