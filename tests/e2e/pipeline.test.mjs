// One pipeline behind both front ends, end to end in headless Chromium: the page and
// `pomcheck check` give the identical result — bounds, backups, stop reason, the controller behind
// the lower bound — for the same model, formula and work budget, on a guarantee formula, on one
// whose lower bound is a controller evaluated on φ, and on a PRISM model with its property; and
// the batch table with two workers gives the rows of one worker, in the same order. Outcomes
// only: the wall times are printed, never asserted.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { startSession, openPage, cliBinary, dropFiles, screenshot } from './harness.mjs';

const PEER = '/work/shared/benchmarks/peer';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

async function freshPage() {
  const page = await openPage(session);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 30000 });
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 30000 });
  return page;
}

function cli(args) {
  const bin = cliBinary();
  assert.ok(existsSync(bin), `${bin} is missing: cargo build --release (scripts/test.sh does)`);
  return execFileSync(bin, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], timeout: 300000 });
}

/** The check on the page's worker, as the page runs it: slices, then the certificate. */
async function pageCheck(page, source, propsText, formula, maxBackups) {
  return page.evaluate(async ({ source, propsText, formula, maxBackups }) => {
    const { request } = window.pomcheck;
    await request('load_model', { source });
    let ltl = formula;
    if (propsText) ltl = (await request('load_props', { text: propsText })).properties[0].ltl;
    const result = await request('check', { formula: ltl, solver: 'sarsop', precision: 1e-9, timeout_ms: 3600000, max_backups: maxBackups });
    const cert = await request('certify');
    const fsc = await request('export', { what: 'controller_fsc' });
    return { progress: result.progress, cert, fsc: fsc.text };
  }, { source, propsText, formula, maxBackups });
}

const CASES = [
  { name: 'gridworld:3, a guarantee formula', spec: 'gridworld:3', formula: '!C U A & !C U B', backups: 400 },
  { name: 'drone:5, a formula whose proxy is not exact', spec: 'drone:5', formula: 'GF b & FG !det', backups: 300 },
  { name: 'refuel-06.prism with its property', file: 'refuel-06.prism', props: 'refuel-06.props', backups: 300 },
];

for (const c of CASES) {
  test(`the page and the command line give the same result: ${c.name}`, async () => {
    const dir = mkdtempSync(path.join(os.tmpdir(), 'pomcheck-e2e-'));
    const fscFile = path.join(dir, 'c.fsc.json');
    const budget = ['--max-backups', String(c.backups), '--precision', '1e-9', '--timeout', '3600', '--json', '--controller-out', fscFile];
    const native = c.file
      ? JSON.parse(cli(['check', `${PEER}/${c.file}`, '--props', `${PEER}/${c.props}`, ...budget]))
      : JSON.parse(cli(['check', c.spec, c.formula, ...budget]));
    const page = await freshPage();
    const source = c.file
      ? { kind: 'file', name: c.file, text: await readFile(`${PEER}/${c.file}`, 'utf8') }
      : { kind: 'builtin', spec: c.spec };
    const propsText = c.props ? await readFile(`${PEER}/${c.props}`, 'utf8') : null;
    const web = await pageCheck(page, source, propsText, c.formula, c.backups);
    assert.equal(web.progress.backups, native.backups, 'backups');
    assert.equal(web.progress.reason, native.stop, 'stop reason');
    assert.equal(web.cert.upper, native.upper, 'upper bound');
    assert.equal(web.cert.lower, native.lower, 'lower bound');
    assert.equal(web.cert.source, native.lower_source, 'the controller behind the lower bound');
    assert.equal(web.fsc, readFileSync(fscFile, 'utf8'), 'the controller, as pomcheck-fsc/1');
    console.log(`# ${c.name}: [${native.lower}, ${native.upper}] after ${native.backups} backups (${native.stop}), by \`${native.lower_source}\`, on both`);
    assert.deepEqual(page.errors, []);
    await page.close();
  });
}

test('the batch with two workers gives the rows of one worker, in the same order', async () => {
  const page = await freshPage();
  const files = [];
  for (const m of ['nrp-8', 'grid-10', 'refuel-06', 'crypt-4']) {
    files.push({ name: `${m}.prism`, text: await readFile(`${PEER}/${m}.prism`, 'utf8') });
    files.push({ name: `${m}.props`, text: await readFile(`${PEER}/${m}.props`, 'utf8') });
  }
  await page.getByTestId('max-backups-input').fill('300');
  await page.getByTestId('precision-input').fill('1e-9');
  const run = async (workers) => {
    await dropFiles(page, files, '#batch-panel');
    await page.getByTestId('batch-files-note').filter({ hasText: '4 models' }).waitFor({ timeout: 10000 });
    await page.getByTestId('batch-workers').fill(String(workers));
    const t0 = Date.now();
    await page.getByTestId('batch-run').click();
    await page.waitForFunction(() => {
      const t = document.getElementById('batch-table');
      return t.dataset.rows === '4' && t.dataset.done === '4' && !document.getElementById('batch-json').disabled;
    }, null, { timeout: 300000 });
    const wall = (Date.now() - t0) / 1000;
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId('batch-json').click()]);
    const rows = JSON.parse(await readFile(await download.path(), 'utf8'));
    const sum = rows.reduce((s, r) => s + r.seconds, 0);
    console.log(`# batch of 4 peer models at 300 backups with ${workers} worker(s): ${wall.toFixed(1)} s wall, row seconds sum ${sum.toFixed(1)} s`);
    return rows.map(({ seconds: _s, ...r }) => r);
  };
  const one = await run(1);
  const two = await run(2);
  assert.equal(one.length, 4);
  assert.ok(one.every((r) => r.error === null && r.lower !== null), JSON.stringify(one));
  assert.deepEqual(two, one);
  await screenshot(page, 'pipeline-batch');
  assert.deepEqual(page.errors, []);
  await page.close();
});
