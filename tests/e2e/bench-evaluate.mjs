// Benchmark (not a test): the exact evaluation of a controller in headless Chromium (the page's
// worker, wasm) against the native CLI, for the same model, formula and controller file.
//   node tests/e2e/bench-evaluate.mjs [spec] [formula] [precision]
// The controller is the plan behind `pomcheck check SPEC FORMULA --precision P`, written by
// `--controller-out`; both sides then run `evaluate` on it (chain construction, bottom SCCs,
// interval iteration). Needs www/pkg and target/release/pomcheck.
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync } from 'node:fs';
import os from 'node:os';
import { startSession, within, cliBinary } from './harness.mjs';

const [spec = 'rocksample:7:8', formula = 'F good & F exit & G !bad', precision = '1e-3'] = process.argv.slice(2);
const dir = mkdtempSync(`${os.tmpdir()}/pomcheck-bench-`);
const file = `${dir}/plan.fsc.json`;
execFileSync(cliBinary(), ['check', spec, formula, '--precision', precision, '--controller-out', file]);
const policy = readFileSync(file, 'utf8');
const t0 = Date.now();
const native = JSON.parse(execFileSync(cliBinary(), ['evaluate', spec, formula, '--policy', file, '--json'], { encoding: 'utf8' }));
const nativeWall = (Date.now() - t0) / 1000;

const session = await startSession();
try {
  const page = await session.browser.newPage();
  await page.goto(session.base);
  await page.getByTestId('core-status').and(page.locator('[data-ready]')).waitFor({ timeout: 60000 });
  const out = await within(600000, page.evaluate(async ([spec, formula, policy]) => {
    const { request } = window.pomcheck;
    await request('load_model', { source: { kind: 'builtin', spec } });
    const t = performance.now();
    const r = await request('evaluate', { formula, policy, name: 'plan.fsc.json' });
    return { r, ms: performance.now() - t };
  }, [spec, formula, policy]), 'evaluate');
  console.log(`command: node tests/e2e/bench-evaluate.mjs ${spec} '${formula}' ${precision}   (load ${os.loadavg()[0].toFixed(2)})`);
  console.log('| where | controller nodes | chain states | transitions | value | seconds |');
  console.log('|---|---|---|---|---|---|');
  console.log(`| native (evaluate, its own clock) | ${native.nodes} | ${native.chain_states} | ${native.chain_transitions} | ${native.lower.toFixed(6)} | ${native.seconds.toFixed(3)} (process ${nativeWall.toFixed(3)}) |`);
  console.log(`| browser (worker request) | ${out.r.nodes} | ${out.r.chain_states} | ${out.r.chain_transitions ?? ''} | ${out.r.lower.toFixed(6)} | ${(out.ms / 1000).toFixed(3)} |`);
} finally {
  await session.close();
}
