// Every format in the page, the batch table and the plots at every scale, end to end in headless
// Chromium: a dropped PRISM benchmark with its property file gives the bounds `pomcheck check`
// gives; a PRISM construct the reader refuses shows the CLI's message with its line, column and a
// caret under the text; a batch of three models (one broken) is three rows, the broken one with
// its error, exported as CSV and JSON with `pomcheck bench --json`'s keys and parsed back; batches
// over the file limit and models over the size limit are refused in words, a 20 MB model loads in
// the worker; a check done in one slice still draws its points, with readable gap ticks.
// Screenshots go to target/screenshots/formats-*.png. Outcomes only: no wall-time assertion.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import { startSession, openPage, screenshot, cliBinary, dropFiles } from './harness.mjs';

const PEER = '/work/shared/benchmarks/peer';
const peer = (name) => readFile(`${PEER}/${name}`, 'utf8');

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

async function freshPage(path = '') {
  const page = await openPage(session, path);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 30000 });
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 30000 });
  return page;
}

async function waitIdle(page, ms = 180000) {
  await page.waitForFunction(() => !document.getElementById('check-button').disabled
    && !/solving|loading/.test(document.getElementById('run-state').textContent), null, { timeout: ms });
}

function cli(args) {
  const bin = cliBinary();
  assert.ok(existsSync(bin), `${bin} is missing: cargo build --release (with the same CARGO_TARGET_DIR)`);
  return execFileSync(bin, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], timeout: 300000 });
}

/** Whether this build has the deterministic work budget (`--max-backups`). */
function cliHasBudget() {
  return cli(['check', '--help']).includes('--max-backups');
}

const BROKEN = 'pomdp\n\nobservables o endobservables\n\nmodule m\n  s : [0..1] init 0;\n  o : [0..1] init 0;\n'
  + "  [a] s=0 -> (s'=1) & (o'=1);\n  [a] s=1 -> (s'=1);\nendmodule\n\nsystem \"r\"\n  m\nendsystem\nlabel \"goal\" = s=1;\n";

test('a dropped refuel-06.prism with its .props gives the bounds of pomcheck check', async () => {
  const page = await freshPage();
  await dropFiles(page, [
    { name: 'refuel-06.prism', text: await peer('refuel-06.prism') },
    { name: 'refuel-06.props', text: await peer('refuel-06.props') },
  ]);
  await page.getByTestId('model-info').filter({ hasText: 'refuel-06.prism' }).waitFor({ timeout: 30000 });
  assert.match(await page.getByTestId('model-info').textContent(), /209 states, 4 actions, 51 observations/);
  const formula = await page.getByTestId('formula-input').inputValue();
  assert.equal(formula, '(("notbad") U ("goal")) & G !"__disabled"');
  // With a work budget the run is the same on both sides to the last digit; without one (a build
  // before --max-backups), a loose precision ends both runs early, and SARSOP's trials, cut by the
  // clock, let the lower bounds differ in the fourth decimal.
  const budget = cliHasBudget();
  const args = ['check', `${PEER}/refuel-06.prism`, '--props', `${PEER}/refuel-06.props`, '--json'];
  if (budget) {
    await page.getByTestId('precision-input').fill('1e-9');
    // The setting is hidden until the worker takes it; the page sends it all the same.
    await page.evaluate(() => { document.getElementById('max-backups').value = '20000'; });
    args.push('--precision', '1e-9', '--max-backups', '20000');
  } else {
    await page.getByTestId('precision-input').fill('0.35');
    args.push('--precision', '0.35');
  }
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  const p = await page.evaluate(() => window.pomcheck.state.result.progress);
  const c = JSON.parse(cli(args));
  const cliLower = c.proxy_lower ?? c.lower;
  const tol = budget ? 1e-12 : 5e-3;
  assert.ok(Math.abs(p.upper - c.upper) <= 1e-9, `upper: page ${p.upper}, CLI ${c.upper}`);
  assert.ok(Math.abs(p.lower - cliLower) <= tol, `lower: page ${p.lower}, CLI ${cliLower} (budget: ${budget})`);
  assert.equal(c.formula, formula);
  await screenshot(page, 'formats-refuel');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('a PRISM construct the reader refuses shows the CLI error with line, column and caret', async () => {
  const page = await freshPage();
  await dropFiles(page, [{ name: 'broken.prism', text: BROKEN }]);
  const under = page.getByTestId('model-error');
  await under.filter({ hasText: 'line' }).waitFor({ timeout: 20000 });
  let cliMessage = '';
  try {
    execFileSync(cliBinary(), ['check', 'broken.prism', 'F goal'], { input: '', cwd: await tmpWith('broken.prism', BROKEN), encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'] });
  } catch (e) { cliMessage = e.stderr; }
  const [, core] = cliMessage.match(/`broken\.prism`: (line \d+, column \d+: .*)/) ?? [];
  assert.ok(core, `CLI said: ${cliMessage}`);
  const text = await under.textContent();
  assert.ok(text.includes(`broken.prism: ${core.trim()}`), `page: ${text}\nCLI: ${cliMessage}`);
  // The caret line: the offending source line, then a caret under column 1.
  assert.match(text, /12 \| system "r"\n\s+\| \^/);
  assert.match(await page.getByTestId('error-message').textContent(), /line 12, column 1/);
  await screenshot(page, 'formats-prism-error');
  // A property the model cannot answer: its line and column in the .props text, and a caret.
  await page.getByTestId('model-select').selectOption('peer:nrp-8');
  await page.getByTestId('model-info').filter({ hasText: 'nrp-8' }).waitFor({ timeout: 20000 });
  await page.getByTestId('model-select').selectOption('custom');
  await page.getByTestId('own-text').fill(await peer('nrp-8.prism'));
  await page.getByTestId('own-props').fill('// comment\n"x": Pmax=? [ F "nowhere" ]\n');
  await page.getByTestId('own-load').click();
  const props = page.getByTestId('props-error');
  await props.filter({ hasText: 'line' }).waitFor({ timeout: 20000 });
  assert.match(await props.textContent(), /line 2, column 17: unknown label "nowhere"[\s\S]*\^/);
  // Several properties: a picker, whose choice goes into the formula field.
  await page.getByTestId('own-props').fill('"fair": Pmax=? [ F "unfair" ]\n"two": Pmax=? [ G !"unfair" ]\n');
  await page.getByTestId('own-load').click();
  const picker = page.getByTestId('property-select');
  await picker.waitFor({ state: 'visible', timeout: 20000 });
  assert.deepEqual(await picker.locator('option').allTextContents(),
    ['fair: (F("unfair")) & G !"__disabled"', 'two: (G(!("unfair"))) & G !"__disabled"']);
  assert.equal(await page.getByTestId('formula-input').inputValue(), '(F("unfair")) & G !"__disabled"');
  await picker.selectOption('1');
  assert.equal(await page.getByTestId('formula-input').inputValue(), '(G(!("unfair"))) & G !"__disabled"');
  assert.equal(await props.isHidden(), true);
  assert.deepEqual(page.errors, []);
  await page.close();
});

async function tmpWith(name, text) {
  const { mkdtemp, writeFile } = await import('node:fs/promises');
  const dir = await mkdtemp('/tmp/pomcheck-e2e-');
  await writeFile(`${dir}/${name}`, text);
  return dir;
}

test('a batch of three models, one broken, gives three rows; CSV and JSON export parse back', async () => {
  const page = await freshPage();
  await page.getByTestId('precision-input').fill('1e-2');
  // A budget of backups: nrp-8 converges after 37 and grid-10 after 78 (pomcheck check --props
  // --precision 0.01), so the row's `converged` asserted below does not depend on the machine's
  // speed; the page's timeout is only a safety. The rows' links carry it too.
  await page.getByTestId('max-backups-input').fill('1000');
  await dropFiles(page, [
    { name: 'nrp-8.prism', text: await peer('nrp-8.prism') },
    { name: 'nrp-8.props', text: await peer('nrp-8.props') },
    { name: 'grid-10.prism', text: await peer('grid-10.prism') },
    { name: 'grid-10.props', text: await peer('grid-10.props') },
    { name: 'broken.prism', text: BROKEN },
    { name: 'broken.props', text: 'Pmax=? [ F "goal" ]\n' },
  ]);
  await page.getByTestId('batch-files-note').filter({ hasText: '3 models' }).waitFor({ timeout: 10000 });
  await page.getByTestId('batch-run').click();
  await page.waitForFunction(() => {
    const t = document.getElementById('batch-table');
    return t.dataset.rows === '3' && t.dataset.done === '3' && !document.getElementById('batch-csv').disabled;
  }, null, { timeout: 180000 });
  const rows = await page.$$eval('#batch-table tbody tr', (trs) => trs.map((tr) => [...tr.cells].map((c) => c.textContent)));
  assert.equal(rows.length, 3);
  const byName = Object.fromEntries(rows.map((r) => [r[0], r]));
  assert.match(byName['broken.prism'][11], /line 12, column 1: not supported yet: system…endsystem blocks/);
  for (const name of ['grid-10.prism', 'nrp-8.prism']) {
    assert.equal(byName[name][11], '', `${name}: ${byName[name]}`);
    assert.ok(Number(byName[name][6]) <= Number(byName[name][7]), `${name}: ${byName[name]}`);
  }
  // Each good row links to itself on the page.
  const href = await page.locator('#batch-table tbody tr a', { hasText: 'nrp-8.prism' }).getAttribute('href');
  assert.match(href, /^#model=custom&own=.+&formula=.+&max_backups=1000/);
  await page.getByTestId('batch-panel').scrollIntoViewIfNeeded();
  await screenshot(page, 'formats-batch');

  const saved = async (id) => {
    const [download] = await Promise.all([page.waitForEvent('download'), page.getByTestId(id).click()]);
    return readFile(await download.path(), 'utf8');
  };
  const json = JSON.parse(await saved('batch-json'));
  const benchKeys = ['model', 'states', 'actions', 'observations', 'product_states', 'lower', 'upper', 'gap', 'seconds', 'converged', 'error'];
  assert.equal(json.length, 3);
  for (const r of json) assert.deepEqual(Object.keys(r).filter((k) => k !== 'formula'), benchKeys);
  const nrp = json.find((r) => r.model === 'nrp-8.prism');
  assert.ok(nrp.lower <= 0.125 + 1e-9 && nrp.upper >= 0.125 - 1e-9 && nrp.converged === true, JSON.stringify(nrp));
  assert.equal(nrp.states, 126);
  const broken = json.find((r) => r.model === 'broken.prism');
  assert.ok(broken.lower === null && /system…endsystem blocks/.test(broken.error), JSON.stringify(broken));
  const csv = (await saved('batch-csv')).trim().split(/\r\n/);
  assert.equal(csv[0], ['model', 'formula', ...benchKeys.slice(1)].join(','));
  assert.equal(csv.length, 4);
  const nrpLine = csv.find((l) => l.startsWith('nrp-8.prism,'));
  assert.ok(nrpLine.includes(`,${nrp.lower},${nrp.upper},`), nrpLine);
  assert.deepEqual(page.errors, []);

  // The row's link reproduces it in a fresh page.
  const again = await freshPage(href);
  await again.getByTestId('run-state').filter({ hasText: /converged|stalled|timeout|max-backups/ }).waitFor({ timeout: 60000 });
  const p = await again.evaluate(() => window.pomcheck.state.result.progress);
  assert.ok(Math.abs(p.lower - nrp.lower) <= 1e-2 && Math.abs(p.upper - nrp.upper) <= 1e-2, `${JSON.stringify(p)} vs ${JSON.stringify(nrp)}`);
  assert.deepEqual(again.errors, []);
  await again.close();
  await page.close();
});

test('batch limits: over 1000 files is refused in words; 200 files run and Stop skips the rest', async () => {
  const page = await freshPage();
  await dropFiles(page, Array.from({ length: 1001 }, (_, i) => ({ name: `m${i}.pomdp`, text: 'x' })), '#batch-panel');
  const err = page.getByTestId('batch-error');
  await err.filter({ hasText: 'at most 1000 files' }).waitFor({ timeout: 10000 });
  assert.equal(await page.getByTestId('batch-run').isDisabled(), true);

  const nrp = await peer('nrp-8.prism');
  await dropFiles(page, Array.from({ length: 200 }, (_, i) => ({ name: `nrp-${String(i).padStart(3, '0')}.prism`, text: nrp })), '#batch-panel');
  await page.getByTestId('batch-formulas').fill('F "unfair"');
  await page.getByTestId('batch-files-note').filter({ hasText: '200 models' }).waitFor({ timeout: 10000 });
  assert.equal(await err.isHidden(), true);
  await page.getByTestId('batch-run').click();
  await page.waitForFunction(() => Number(document.getElementById('batch-table').dataset.done) >= 3, null, { timeout: 120000 });
  await page.getByTestId('batch-stop').click();
  await page.waitForFunction(() => !document.getElementById('batch-csv').disabled, null, { timeout: 60000 });
  const statuses = await page.$$eval('#batch-table tbody tr', (trs) => trs.map((tr) => tr.dataset.status));
  assert.equal(statuses.length, 200);
  assert.ok(statuses.filter((s) => s === 'done').length >= 3, statuses.slice(0, 10).join());
  assert.ok(statuses.filter((s) => s === 'skipped').length >= 150, statuses.slice(-10).join());
  assert.match(await page.locator('#batch-table tbody tr:last-child').textContent(), /not run: the batch was stopped/);
  // The page stayed usable: the check button answers once the batch is over.
  assert.equal(await page.getByTestId('check-button').isDisabled(), false);
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('a 20 MB model loads in the worker without entering the text area; a 40 MB one is refused', async () => {
  const big = '/work/shared/benchmarks/RockSample_7_8.pomdp';
  const page = await freshPage();
  await page.getByTestId('model-select').selectOption('custom');
  await page.getByTestId('own-file').setInputFiles(big);
  await page.getByTestId('model-info').filter({ hasText: '12545 states' }).waitFor({ timeout: 180000 });
  assert.match(await page.getByTestId('own-file-note').textContent(), /RockSample_7_8\.pomdp \(18\.\d MB\) is loaded from the file/);
  assert.equal(await page.getByTestId('own-text').inputValue(), '');
  await dropFiles(page, [{ name: 'huge.pomdp', size: 40 * 1024 * 1024 }]);
  await page.getByTestId('error-message').filter({ hasText: 'huge.pomdp is 40.0 MB' }).waitFor({ timeout: 20000 });
  assert.match(await page.getByTestId('error-message').textContent(), /up to 32\.0 MB/);
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('a check done in one slice draws its points, lines and readable gap ticks', async () => {
  const page = await freshPage();
  await page.getByTestId('model-select').selectOption('rocksample:4:2');
  await page.getByTestId('model-info').filter({ hasText: 'rocksample:4:2' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('F good & F exit & G !bad');
  await page.getByTestId('precision-input').fill('1e-3');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  await page.waitForFunction(() => Number(document.getElementById('bound-plot').dataset.points ?? 0) >= 1
    && document.getElementById('gap-plot').dataset.ticks, null, { timeout: 10000 });
  const points = Number(await page.getByTestId('bound-plot').getAttribute('data-points'));
  const gapTicks = JSON.parse(await page.getByTestId('gap-plot').getAttribute('data-ticks'))[1];
  const boundTicks = JSON.parse(await page.getByTestId('bound-plot').getAttribute('data-ticks'))[1];
  assert.ok(points >= 1, `points ${points}`);
  assert.ok(gapTicks.length >= 1 && gapTicks.every((t) => t === '' || /^(\d+(\.\d+)?|\d+e-?\d+)$/.test(t)), JSON.stringify(gapTicks));
  assert.ok(gapTicks.some((t) => t !== '' && t !== '0'), `all gap ticks are 0: ${JSON.stringify(gapTicks)}`);
  assert.equal(new Set(gapTicks.filter(Boolean)).size, gapTicks.filter(Boolean).length, `repeated gap ticks ${JSON.stringify(gapTicks)}`);
  assert.ok(boundTicks.length >= 2, JSON.stringify(boundTicks));
  await page.getByTestId('bound-plot').scrollIntoViewIfNeeded();
  await screenshot(page, 'formats-one-slice');
  assert.deepEqual(page.errors, []);
  await page.close();
});
