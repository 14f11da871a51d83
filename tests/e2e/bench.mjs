// Benchmark (not a test): one check in headless Chromium (the page's worker, wasm) against the
// native CLI, same model, formula, precision and solver seed. Prints the totals, the ratio, where
// the time went (per stage, medians) and the command that made it.
//   node tests/e2e/bench.mjs [spec] [formula] [precision] [runs]
// Needs www/pkg (bash scripts/build-wasm.sh) and target/release/pomcheck (cargo build --release).
//
// What is timed, like for like:
// - browser: from the page, `load_model` (the built-in spec) then `check` until its result, on a
//   fresh page whose own start-up (catalog, default model, Graphviz, the core's warm-up, the
//   service worker) is over; the same again on pages opened with `?nowarm` (no core warm-up: the
//   wasm runs in V8's baseline tier until it is hot); and a second check on the same page (the
//   model and the product are then reused from the session, the code is optimised).
// - native: the wall time of the CLI process `pomcheck check SPEC FORMULA --precision P --json`
//   (process start, model generation, product, solve, JSON), and the stages it reports.
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import os from 'node:os';
import { startSession, within } from './harness.mjs';

const [spec = 'rocksample:5:3', formula = 'F good & F exit & G !bad', precision = '1e-3', runsArg = '5'] = process.argv.slice(2);
const runs = Number(runsArg);

function median(xs) { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; }

/** Opens the page, waits until its start-up is over, runs load_model + check twice. */
async function browserRun(session, query) {
  const page = await session.browser.newPage({ viewport: { width: 1400, height: 1000 } });
  await page.goto(session.base + query);
  await page.getByTestId('core-status').and(page.locator('[data-ready]')).waitFor({ timeout: 60000 });
  await within(20000, page.evaluate(() => navigator.serviceWorker?.ready), 'service worker');
  const out = await within(600000, page.evaluate(async ([spec, formula, precision]) => {
    const { request, state } = window.pomcheck;
    const clock = () => performance.timeOrigin + performance.now();
    const once = async () => {
      const t0 = clock();
      const info = await request('load_model', { source: { kind: 'builtin', spec } });
      const t1 = clock();
      let startedAt = 0;
      const r = await request('check', { formula, solver: 'sarsop', precision: Number(precision), timeout_ms: 600000 },
        (m) => { if (m.phase === 'started') startedAt = clock(); }).catch((e) => { throw new Error(JSON.stringify(e)); });
      const t2 = clock();
      return { t0, t1, t2, startedAt, load: { timings: info.timings, worker: info.worker_timing }, check: { timings: r.timings, worker: r.worker_timing, product: r.product }, progress: r.progress };
    };
    const first = await once();
    const again = await once();
    return { first, again, warmUp: state.warmUp };
  }, [spec, formula, precision]), 'browser check');
  await page.close();
  return out;
}

/** The per-stage breakdown of one browser load_model + check, in milliseconds. */
function stages(x) {
  const lw = x.load.worker;
  const cw = x.check.worker;
  const ct = x.check.timings;
  const lt = x.load.timings;
  const core = ct.parse_ms + ct.translate_ms + ct.automaton_view_ms + ct.product_ms + ct.solver_init_ms;
  return {
    total: x.t2 - x.t0,
    'load: page → worker': lw.received - x.t0,
    'load: generate + validate': lt.build_ms + lt.validate_ms,
    'load: serialise + glue': lw.handle_ms - lt.build_ms - lt.validate_ms,
    'load: worker → page': x.t1 - lw.posted,
    'check: page → worker': cw.received - x.t1,
    'check: parse + translate + view': ct.parse_ms + ct.translate_ms + ct.automaton_view_ms,
    'check: product': ct.product_ms,
    'check: solver init': ct.solver_init_ms,
    'check: serialise + glue': cw.check_ms - core,
    [`solve: ${cw.slices} slice(s)`]: cw.step_ms,
    'check: yields between slices': cw.yield_ms,
    'check: worker rest (posts)': (cw.posted - cw.received) - cw.check_ms - cw.step_ms - cw.yield_ms,
    'check: worker → page': x.t2 - cw.posted,
  };
}

const session = await startSession();
const warm = [];
const cold = [];
for (let i = 0; i < runs; i++) {
  warm.push(await browserRun(session, ''));
  cold.push(await browserRun(session, '?nowarm'));
}
await session.close();

const native = [];
const bin = 'target/release/pomcheck';
let nativeNote = existsSync(bin) ? '' : `${bin} not built (cargo build --release)`;
for (let i = 0; i < runs && existsSync(bin); i++) {
  const t0 = process.hrtime.bigint();
  try {
    const out = execFileSync(bin, ['check', spec, formula, '--precision', precision, '--json'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
    const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
    const j = JSON.parse(out);
    native.push({ seconds, lower: j.lower, upper: j.upper, reason: j.stop, backups: j.backups, j });
  } catch (e) {
    nativeNote = String(e.stderr ?? e.message).trim().split('\n')[0];
    break;
  }
}

const asRow = (xs) => xs.map((x) => ({ seconds: (x.t2 - x.t0) / 1000, lower: x.progress.lower, upper: x.progress.upper, reason: x.progress.reason, backups: x.progress.backups }));
const rows = [
  ['Chromium, fresh page', asRow(warm.map((w) => w.first))],
  ['Chromium, ?nowarm', asRow(cold.map((w) => w.first))],
  ['Chromium, again', asRow(warm.map((w) => w.again))],
  ['native CLI process', native],
];
const nativeMedian = native.length ? median(native.map((x) => x.seconds)) : NaN;
console.log(`\n${spec}  ${formula}  precision ${precision}, SARSOP seed 0, ${runs} runs, ${os.cpus().length} cores, load ${os.loadavg().map((l) => l.toFixed(1)).join(' ')}`);
console.log('| where                  | median s | ×native | runs (s)                            | bounds, stop, backups |');
console.log('|------------------------|----------|---------|-------------------------------------|-----------------------|');
for (const [name, xs] of rows) {
  if (!xs.length) { console.log(`| ${name.padEnd(22)} | ${'n/a'.padStart(8)} |         | ${nativeNote.slice(0, 60)} |`); continue; }
  const m = median(xs.map((x) => x.seconds));
  console.log(`| ${name.padEnd(22)} | ${m.toFixed(3).padStart(8)} | ${(m / nativeMedian).toFixed(2).padStart(7)} | ${xs.map((x) => x.seconds.toFixed(3)).join(' ').padEnd(35)} | [${xs[0].lower?.toFixed(6)}, ${xs[0].upper?.toFixed(6)}] ${xs[0].reason} ${xs[0].backups} |`);
}

console.log('\nwhere the time went, ms (medians; "again" reuses the session\'s model and product):');
const modes = [['fresh page', warm.map((w) => stages(w.first))], ['?nowarm', cold.map((w) => stages(w.first))], ['again', warm.map((w) => stages(w.again))]];
const keys = [...new Set(modes.flatMap(([, xs]) => xs.flatMap((x) => Object.keys(x))))];
const slicesKey = (k) => k.startsWith('solve: ') && k.includes('slice');
const orderedKeys = [...keys.filter((k) => !slicesKey(k)), 'solve: slices'];
const value = (x, k) => (k === 'solve: slices' ? Object.entries(x).find(([kk]) => slicesKey(kk))?.[1] : x[k]);
console.log(`| stage                              | ${modes.map(([n]) => n.padStart(10)).join(' | ')} |`);
console.log(`|------------------------------------|${modes.map(() => '------------').join('|')}|`);
for (const k of orderedKeys) {
  const cells = modes.map(([, xs]) => { const v = xs.map((x) => value(x, k)).filter((v) => v !== undefined); return v.length ? median(v).toFixed(2).padStart(10) : ''.padStart(10); });
  console.log(`| ${k.padEnd(34)} | ${cells.join(' | ')} |`);
}
const slices = (xs) => xs.map((w) => w.check.worker.slices).join(' ');
console.log(`slices per check: fresh ${slices(warm.map((w) => w.first))}; nowarm ${slices(cold.map((w) => w.first))}; again ${slices(warm.map((w) => w.again))}`);
const wu = warm.map((w) => w.warmUp).filter((w) => w && !w.skipped);
if (wu.length) console.log(`core warm-up at page start-up (not in the totals): ${median(wu.map((w) => w.ms)).toFixed(0)} ms median, ${wu.map((w) => `${w.ms.toFixed(0)} ms/${w.backups} backups${w.cancelled ? ' (cancelled)' : ''}`).join(', ')}`);
if (native.length) {
  const n = native.map((x) => x.j);
  const ms = (k) => (median(n.map((j) => j[k])) * 1000).toFixed(2);
  const rest = median(native.map((x) => x.seconds - x.j.total_seconds)) * 1000;
  console.log(`native stages, ms (medians): prepare (parse, translate, product, MEC) ${ms('prepare_seconds')}, solve (init + SARSOP) ${ms('solve_seconds')}, process start + model generation + JSON ${rest.toFixed(2)}`);
}
// Per backup: the trajectories agree while the solve fits in one slice (the same seed and RNG on
// both sides); when slices cut trials (the page's 40 ms, the CLI's 250 ms) they part ways, and
// the time per backup is the like-for-like figure of the solver's speed.
const perBackup = (xs) => median(xs.map((x) => (x.check.worker.step_ms + x.check.timings.solver_init_ms) * 1000 / Math.max(1, x.progress.backups)));
if (native.length) {
  const nb = median(native.map((x) => x.j.solve_seconds * 1e6 / Math.max(1, x.j.backups)));
  console.log(`solve µs per backup (init included; medians): fresh page ${perBackup(warm.map((w) => w.first)).toFixed(1)}, ?nowarm ${perBackup(cold.map((w) => w.first)).toFixed(1)}, again ${perBackup(warm.map((w) => w.again)).toFixed(1)}, native ${nb.toFixed(1)}; α-vectors at the end: fresh ${warm.map((w) => w.first.progress.alpha_vectors).join(' ')}, native ${native.map((x) => x.j.alpha_vectors).join(' ')}`);
}
console.log(`command: node tests/e2e/bench.mjs '${spec}' '${formula}' ${precision} ${runs}`);
