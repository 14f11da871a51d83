// Benchmark (not a test): one check in headless Chromium (the page's worker, wasm) against the
// native CLI, same model, formula and precision. Prints a table and the command that made it.
//   node tests/e2e/bench.mjs [spec] [formula] [precision] [runs]
// Needs www/pkg (bash scripts/build-wasm.sh) and target/release/pomcheck (cargo build --release).
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import os from 'node:os';
import { startSession, openPage, within } from './harness.mjs';

const [spec = 'rocksample:5:3', formula = 'F good & F exit & G !bad', precision = '1e-3', runsArg = '3'] = process.argv.slice(2);
const runs = Number(runsArg);

function median(xs) { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; }

const session = await startSession();
const browser = [];
for (let i = 0; i < runs; i++) {
  const page = await openPage(session);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 }); // the page's own start-up is over
  browser.push(await within(600000, page.evaluate(async ([spec, formula, precision]) => {
    const { request } = window.pomcheck;
    const t0 = performance.now();
    await request('load_model', { source: { kind: 'builtin', spec } });
    const r = await request('check', { formula, solver: 'sarsop', precision: Number(precision), timeout_ms: 600000 }).catch((e) => { throw new Error(JSON.stringify(e)); });
    return { seconds: (performance.now() - t0) / 1000, lower: r.progress.lower, upper: r.progress.upper, reason: r.progress.reason, solve: r.progress.elapsed };
  }, [spec, formula, precision]), 'browser check'));
  await page.close();
}
await session.close();

const native = [];
const bin = 'target/release/pomcheck';
let nativeNote = '';
for (let i = 0; i < runs && existsSync(bin); i++) {
  const t0 = process.hrtime.bigint();
  try {
    const out = execFileSync(bin, ['check', spec, formula, '--precision', precision, '--json'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
    const j = JSON.parse(out);
    native.push({ seconds: Number(process.hrtime.bigint() - t0) / 1e9, lower: j.lower ?? j.bounds?.lower, upper: j.upper ?? j.bounds?.upper, reason: j.stop ?? j.reason ?? '' });
  } catch (e) {
    nativeNote = String(e.stderr ?? e.message).trim().split('\n')[0];
    break;
  }
}
if (!existsSync(bin)) nativeNote = `${bin} not built (cargo build --release)`;

const row = (name, xs) => xs.length
  ? `| ${name.padEnd(22)} | ${median(xs.map((x) => x.seconds)).toFixed(3).padStart(9)} | ${xs.map((x) => x.seconds.toFixed(3)).join(' ').padEnd(24)} | [${xs[0].lower?.toFixed(6)}, ${xs[0].upper?.toFixed(6)}] ${xs[0].reason} |`
  : `| ${name.padEnd(22)} | ${'n/a'.padStart(9)} | ${nativeNote.slice(0, 60)} |`;
console.log(`\n${spec}  ${formula}  precision ${precision}, SARSOP, ${runs} runs, ${os.cpus().length} cores, load ${os.loadavg()[0].toFixed(1)}`);
console.log('| where                  | median s  | runs (s)                 | bounds, stop |');
console.log('|------------------------|-----------|--------------------------|--------------|');
console.log(row('Chromium (wasm worker)', browser));
console.log(row('native CLI', native));
if (browser.length && native.length) console.log(`ratio browser / native: ${(median(browser.map((x) => x.seconds)) / median(native.map((x) => x.seconds))).toFixed(2)}`);
console.log(`command: node tests/e2e/bench.mjs '${spec}' '${formula}' ${precision} ${runs}`);
