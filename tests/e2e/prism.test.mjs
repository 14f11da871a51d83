// A PRISM program dropped on the page with its properties, as the field publishes them
// (../shared/benchmarks/prism-src): the page asks for the constants the program leaves undefined, a
// field each; with them it checks to the bounds `pomcheck check --const` gives at the same work
// budget; the share link carries the values; a `Pmin=? [ φ ]` property is reported as
// 1 − Pmax(¬φ). Outcomes only, at work budgets: no wall time is asserted.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import { startSession, corePage, cliBinary, dropFiles, screenshot, waitIdle } from './harness.mjs';

const SRC = '/work/shared/benchmarks/prism-src';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

const freshPage = (path = '') => corePage(session, path);

function cli(args) {
  const bin = cliBinary();
  assert.ok(existsSync(bin), `${bin} is missing: cargo build --release (scripts/test.sh does)`);
  return JSON.parse(execFileSync(bin, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], timeout: 300000 }));
}

// The page's rounding of a bound for display (www/format.js): down for a lower bound, up for an upper.
const floor6 = (x) => (Math.floor(Math.max(0, x) * 1e6) / 1e6).toFixed(6);
const ceil6 = (x) => (Math.ceil(Math.min(1, x) * 1e6) / 1e6).toFixed(6);

async function budget(page, backups) {
  await page.getByTestId('max-backups-input').fill(String(backups));
  await page.getByTestId('precision-input').fill('1e-9');
  await page.getByTestId('timeout-input').fill('3600');
}

test('refuel.prism asks for N, then checks to the command line\'s bounds; the link carries N', async () => {
  const text = await readFile(`${SRC}/refuel/refuel.prism`, 'utf8');
  const props = await readFile(`${SRC}/refuel/refuel.props`, 'utf8');
  const page = await freshPage();
  await budget(page, 300);
  await dropFiles(page, [{ name: 'refuel.prism', text }, { name: 'refuel.props', text: props }]);
  // No value for N yet: a field for it, and the message says what to do.
  const field = page.getByTestId('const-N');
  await field.waitFor({ timeout: 20000 });
  assert.match(await page.getByTestId('model-error').textContent(), /leaves N undefined.*--const N=/);
  assert.equal(await page.getByTestId('model-info').textContent(), '');
  await field.fill('6');
  await field.press('Enter');
  // Storm's sizes for N=6: 208 states (the page adds the sink for disabled actions).
  await page.getByTestId('model-info').filter({ hasText: 'refuel.prism: 209 states' }).waitFor({ timeout: 30000 });
  assert.equal(await page.getByTestId('model-error').isHidden(), true);
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  await page.getByTestId('certificate').filter({ hasText: 'certified on φ' }).waitFor({ timeout: 60000 });
  const native = cli(['check', `${SRC}/refuel/refuel.prism`, '--props', `${SRC}/refuel/refuel.props`, '--const', 'N=6',
    '--max-backups', '300', '--precision', '1e-9', '--timeout', '3600', '--json']);
  const lower = await page.getByTestId('lower-bound').textContent();
  const upper = await page.getByTestId('upper-bound').textContent();
  assert.equal(lower, floor6(native.lower), `page [${lower}, ${upper}], CLI [${native.lower}, ${native.upper}]`);
  assert.equal(upper, ceil6(native.upper), `page [${lower}, ${upper}], CLI [${native.lower}, ${native.upper}]`);
  console.log(`# refuel N=6 at 300 backups: page [${lower}, ${upper}], CLI [${native.lower}, ${native.upper}]`);
  assert.equal(await page.getByTestId('pmin-bounds').isHidden(), true, 'a Pmax property has no Pmin line');
  await screenshot(page, 'prism-constants');

  // The link opens the page with the program, its properties and N=6, and checks it again.
  const link = await page.getByTestId('share-link').getAttribute('href');
  assert.match(link, /model=custom&own=/);
  const again = await freshPage(link.slice(link.indexOf('#')));
  await again.getByTestId('model-info').filter({ hasText: 'refuel.prism: 209 states' }).waitFor({ timeout: 30000 });
  assert.equal(await again.getByTestId('const-N').inputValue(), '6');
  await waitIdle(again);
  await again.getByTestId('certificate').filter({ hasText: 'certified on φ' }).waitFor({ timeout: 60000 });
  assert.equal(await again.getByTestId('lower-bound').textContent(), lower);
  assert.equal(await again.getByTestId('upper-bound').textContent(), upper);
  assert.deepEqual(page.errors, []);
  assert.deepEqual(again.errors, []);
  await page.close();
  await again.close();
});

test('crypt4.prism: its Pmin property is checked as Pmax of the negation and reported as 1 − Pmax', async () => {
  const text = await readFile(`${SRC}/crypt/crypt4.prism`, 'utf8');
  const props = await readFile(`${SRC}/crypt/crypt.props`, 'utf8');
  const page = await freshPage();
  await budget(page, 50);
  await dropFiles(page, [{ name: 'crypt4.prism', text }, { name: 'crypt.props', text: props }]);
  await page.getByTestId('model-info').filter({ hasText: 'crypt4.prism' }).waitFor({ timeout: 30000 });
  // Both properties are offered (once the props file is read); the Pmin one says how it is checked.
  await page.waitForFunction(() => document.querySelectorAll('#property-select option').length > 0, null, { timeout: 30000 });
  const options = await page.getByTestId('property-select').locator('option').allTextContents();
  assert.equal(options.length, 2, options.join(' | '));
  assert.match(options[0], /^prbmin: Pmin, as 1 − Pmax of /);
  await page.getByTestId('property-select').selectOption('0');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  await page.getByTestId('certificate').filter({ hasText: 'certified on φ' }).waitFor({ timeout: 60000 });
  const native = cli(['check', `${SRC}/crypt/crypt4.prism`, '--props', `${SRC}/crypt/crypt.props`, '--property', 'prbmin',
    '--max-backups', '50', '--precision', '1e-9', '--timeout', '3600', '--json']);
  assert.equal(native.negated, true);
  // The headline is on Pmax(¬φ), as the command line's report; the Pmin line flips it outward.
  const lower = Number(await page.getByTestId('lower-bound').textContent());
  const upper = Number(await page.getByTestId('upper-bound').textContent());
  assert.equal(lower.toFixed(6), floor6(native.lower));
  assert.equal(upper.toFixed(6), ceil6(native.upper));
  const pmin = page.getByTestId('pmin-bounds');
  assert.equal(await pmin.isHidden(), false);
  assert.match(await pmin.textContent(), /Pmin\(b₀ ⊨ φ\).*prbmin.*1 − Pmax\(¬φ\)/);
  const lo = Number(await pmin.getAttribute('data-lower'));
  const hi = Number(await pmin.getAttribute('data-upper'));
  assert.ok(lo <= native.pmin.lower && native.pmin.upper <= hi && hi - lo <= (native.pmin.upper - native.pmin.lower) + 3e-6,
    `page Pmin [${lo}, ${hi}], CLI [${native.pmin.lower}, ${native.pmin.upper}]`);
  // Storm's value (prism-src/README.md): Pmin = 0.
  assert.ok(lo <= 0 && 0 <= hi, `Pmin [${lo}, ${hi}] excludes Storm's 0`);
  console.log(`# crypt4 Pmin at 50 backups: page [${lo}, ${hi}], CLI [${native.pmin.lower}, ${native.pmin.upper}]`);
  assert.deepEqual(page.errors, []);
  await page.close();
});
