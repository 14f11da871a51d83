// Benchmark (not a test): parsing and exploring a PRISM program in the browser's worker (wasm)
// and natively, the same program and constants. Prints a table and the command that made it.
//   node tests/e2e/bench-prism.mjs [file] [constants] [runs]
// Default: ../shared/benchmarks/prism-src/drone/drone.prism with N=8,R=2 (13,042 states as Storm
// counts them), 7 runs. Needs www/pkg (bash scripts/build-wasm.sh) and target/release/pomcheck.
//
// What is timed: in the browser, `load_model` of the program's text with the constants, on a page
// opened with `?nowarm` whose start-up is over — the core's own build time (parse + explore +
// the POMDP, `timings.build_ms`) and validation, and the request's time inside the worker
// (`worker_timing.handle_ms`, with the (de)serialisation); memory is the wasm instance's linear
// memory (its peak so far: wasm memory never shrinks) after a two-state model and after the
// program. Natively, `pomcheck info FILE --const C` as a process (wall time and peak resident
// memory from /usr/bin/time), which also validates and counts.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import os from 'node:os';
import { startSession, within, cliBinary } from './harness.mjs';

const [file = '/work/shared/benchmarks/prism-src/drone/drone.prism', constants = 'N=8,R=2', runsArg = '7'] = process.argv.slice(2);
const runs = Number(runsArg);
const median = (xs) => { const s = [...xs].sort((a, b) => a - b); return s[Math.floor(s.length / 2)]; };
const MiB = (b) => (b / 1024 / 1024).toFixed(1);

const text = readFileSync(file, 'utf8');
const name = file.split('/').pop();
const session = await startSession();
let browser;
try {
  const page = await session.browser.newPage();
  await page.goto(`${session.base}?nowarm`);
  await page.getByTestId('core-status').and(page.locator('[data-ready]')).waitFor({ timeout: 60000 });
  browser = await within(600000, page.evaluate(async ([name, text, constants, runs]) => {
    const { request } = window.pomcheck;
    const tiny = await request('load_model', { source: { kind: 'builtin', spec: 'gridworld:3' } });
    const out = { before: tiny.worker_timing.memory_bytes, loads: [] };
    for (let i = 0; i < runs; i += 1) {
      const info = await request('load_model', { source: { kind: 'file', name, text, constants } });
      out.loads.push({ build: info.timings.build_ms, validate: info.timings.validate_ms, handle: info.worker_timing.handle_ms, memory: info.worker_timing.memory_bytes, states: info.states, observations: info.observations });
    }
    return out;
  }, [name, text, constants, runs]), 'browser loads');
  await page.close();
} finally {
  await session.close();
}

const bin = cliBinary();
const native = [];
if (existsSync(bin) && existsSync('/usr/bin/time')) {
  for (let i = 0; i < runs; i += 1) {
    const t0 = process.hrtime.bigint();
    const out = execFileSync('/usr/bin/time', ['-v', bin, 'info', file, '--const', constants], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
    const wall = Number(process.hrtime.bigint() - t0) / 1e6;
    native.push({ wall, out });
  }
}
// /usr/bin/time -v writes to stderr; execFileSync returns stdout only, so run once more for it.
let rss = null;
if (native.length) {
  const r = execFileSync('bash', ['-c', `/usr/bin/time -v '${bin}' info '${file}' --const '${constants}' 2>&1 >/dev/null`], { encoding: 'utf8' });
  const m = r.match(/Maximum resident set size \(kbytes\): (\d+)/);
  if (m) rss = Number(m[1]) * 1024;
}

const l = browser.loads;
const last = l[l.length - 1];
console.log(`\n${name} ${constants}: ${last.states} states (with the __disabled sink, if any), ${last.observations} observations; ${runs} runs, load ${os.loadavg()[0].toFixed(2)}\n`);
console.log('| where | median ms | min ms | memory |');
console.log('|---|---|---|---|');
console.log(`| browser, core build (parse + explore) | ${median(l.map((x) => x.build)).toFixed(1)} | ${Math.min(...l.map((x) => x.build)).toFixed(1)} | wasm memory ${MiB(browser.before)} → ${MiB(l[0].memory)} MiB after the first load, ${MiB(last.memory)} MiB after ${runs} |`);
console.log(`| browser, validation | ${median(l.map((x) => x.validate)).toFixed(1)} | ${Math.min(...l.map((x) => x.validate)).toFixed(1)} | |`);
console.log(`| browser, the request in the worker | ${median(l.map((x) => x.handle)).toFixed(1)} | ${Math.min(...l.map((x) => x.handle)).toFixed(1)} | |`);
if (native.length) {
  console.log(`| native, \`pomcheck info\` process | ${median(native.map((x) => x.wall)).toFixed(1)} | ${Math.min(...native.map((x) => x.wall)).toFixed(1)} | peak RSS ${rss === null ? '?' : `${MiB(rss)} MiB`} |`);
}
console.log(`\ncommand: node tests/e2e/bench-prism.mjs ${file} ${constants} ${runs}`);
