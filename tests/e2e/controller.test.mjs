// The controller behind the lower bound, end to end in headless Chromium: after a check the page
// says which controller certifies the lower bound on φ and draws it with Graphviz (the drawn
// nodes are the exported pomcheck-fsc/1 controller's reachable part); when the reachability
// proxy overstates φ the page says so in words; "Evaluate a policy" runs the exact evaluation of
// an uploaded controller in the worker and shows its certified probability and chain size.
// Screenshots go to target/screenshots/controller-*.png. Outcomes only: no wall-time assertion.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFile, writeFile, mkdtemp } from 'node:fs/promises';
import { startSession, openPage, screenshot } from './harness.mjs';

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
    && !/solving|loading|certifying/.test(document.getElementById('run-state').textContent), null, { timeout: ms });
}

/** The nodes of a pomcheck-fsc/1 controller reachable from its initial node along played actions. */
function reachableNodes(fsc) {
  const seen = new Set([fsc.initial]);
  const queue = [fsc.initial];
  while (queue.length) {
    const node = fsc.nodes[queue.shift()];
    for (const action of Object.keys(node.act)) {
      for (const next of Object.values(node.next?.[action] ?? {})) {
        if (!seen.has(next)) { seen.add(next); queue.push(next); }
      }
    }
  }
  return seen;
}

async function saved(page, locator) {
  const [download] = await Promise.all([page.waitForEvent('download'), locator.click()]);
  return readFile(await download.path(), 'utf8');
}

test('RockSample [4,4] φ3: the drawn controller is the part of the exported one a run reaches', async () => {
  const page = await freshPage();
  await page.getByTestId('model-select').selectOption('rocksample:4:2');
  await page.getByTestId('model-info').filter({ hasText: 'rocksample:4:2' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('F good & F exit & G !bad');
  // A budget of backups (the run converges after 12), so that the plan, hence the controller
  // drawn, does not depend on the machine's speed.
  await page.getByTestId('max-backups-input').fill('1000');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  await page.getByTestId('controller-svg').waitFor({ timeout: 30000 });
  const certificate = await page.getByTestId('certificate').textContent();
  assert.match(certificate, /certified on φ/);
  assert.equal(await page.getByTestId('certificate').getAttribute('data-source'), 'proxy plan');
  const drawn = await page.locator('[data-testid="controller-svg"] g.node').count();
  // The merged controller is the one drawn (the same value as the one evaluated).
  const fscText = await saved(page, page.locator('[data-cexport="controller_fsc_merged"]'));
  const fsc = JSON.parse(fscText);
  assert.equal(fsc.format, 'pomcheck-fsc/1');
  const reachable = reachableNodes(fsc);
  assert.ok(drawn >= 2, `drawn ${drawn}`);
  // The page draws the nodes a run reaches with positive probability (moves along observations
  // the model can emit); the export alone only knows its successor table, so its reachable set
  // is an over-approximation: every drawn node is in it, the initial node among them.
  const ids = await page.locator('[data-testid="controller-svg"] g.node').evaluateAll(
    (gs) => gs.map((g) => Number(g.id.replace(/^n/, ''))));
  assert.equal(ids.length, drawn);
  assert.ok(ids.includes(fsc.initial), `initial ${fsc.initial} not drawn: ${ids}`);
  for (const id of ids) assert.ok(reachable.has(id), `drawn node ${id} is not reachable in the export`);
  assert.ok(drawn <= reachable.size, `drawn ${drawn}, reachable in the export ${reachable.size} of ${fsc.nodes.length}`);
  // Nothing is cut at this size: the caption's count is the number drawn.
  assert.match(await page.getByTestId('controller-caption').textContent(), new RegExp(`\\b${drawn} reachable node`));
  // Every drawn node shows its action; edges carry observation labels.
  const labels = await page.locator('[data-testid="controller-svg"] g.node text').allTextContents();
  assert.ok(labels.some((l) => /east|north|sample|check/.test(l)), labels.join('|'));
  assert.ok(await page.locator('[data-testid="controller-svg"] g.edge text').count() >= 1);
  const dot = await saved(page, page.locator('[data-cexport="controller_dot"]'));
  assert.match(dot, /^digraph controller/);
  assert.match(await saved(page, page.locator('[data-cexport="svg"]')), /<svg/);

  // A rollout runs that controller on the model: its current node is highlighted in the drawing.
  await page.getByTestId('rollout-new').click();
  await page.getByTestId('rollout-text').filter({ hasText: 'controller node' }).waitFor({ timeout: 60000 });
  assert.equal(await page.locator('[data-testid="controller-svg"] g.node.current').count(), 1);
  await page.getByTestId('rollout-step').click();
  assert.match(await page.getByTestId('rollout-text').textContent(), /controller node \d+/);
  assert.equal(await page.locator('[data-testid="controller-svg"] g.node.current').count(), 1);

  // The exported controller, evaluated: its certified probability is at least the lower bound.
  const dir = await mkdtemp('/tmp/pomcheck-e2e-');
  await writeFile(`${dir}/plan.fsc.json`, fscText);
  await page.getByTestId('policy-file').setInputFiles(`${dir}/plan.fsc.json`);
  await page.getByTestId('policy-evaluate').click();
  await page.getByTestId('policy-result').filter({ hasText: 'certified' }).waitFor({ timeout: 60000 });
  const value = Number(await page.getByTestId('policy-result').getAttribute('data-lower'));
  const lower = Number(await page.getByTestId('lower-bound').textContent());
  const upper = Number(await page.getByTestId('upper-bound').textContent());
  assert.ok(value >= lower - 1e-6 && value <= upper + 1e-6, `evaluated ${value}, bounds [${lower}, ${upper}]`);
  assert.ok(Number(await page.getByTestId('policy-result').getAttribute('data-chain-states')) > 0);
  await page.getByTestId('controller-panel').scrollIntoViewIfNeeded();
  await screenshot(page, 'controller-rocksample');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('when the reachability proxy overstates φ the page says so, and the certified bound is lower', async () => {
  const page = await freshPage();
  await page.getByTestId('model-select').selectOption('custom');
  await page.getByTestId('own-text').fill(await readFile('tests/data/ltl/guess.json', 'utf8'));
  await page.getByTestId('own-load').click();
  await page.getByTestId('model-info').filter({ hasText: '4 states' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('G p');
  // A budget of backups: the certification's planner then runs without a clock too.
  await page.getByTestId('max-backups-input').fill('1000');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  const el = page.getByTestId('certificate');
  await el.filter({ hasText: 'overstates' }).waitFor({ timeout: 30000 });
  assert.equal(await el.getAttribute('data-overstated'), 'true');
  const lower = Number(await page.getByTestId('lower-bound').textContent());
  assert.ok(Math.abs(lower - 0.5) <= 1e-6, `certified lower ${lower}, expected 1/2`);
  assert.match(await el.textContent(), /proxy overstates φ: its lower bound is (0\.99999\d|1\.0)/);
  await screenshot(page, 'controller-overstated');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('when the belief-support analysis stops at its cap the certificate says so', async () => {
  const page = await freshPage();
  await page.getByTestId('model-select').selectOption('drone:7:unrestricted');
  await page.getByTestId('model-info').filter({ hasText: 'drone:7' }).waitFor({ timeout: 30000 });
  await page.getByTestId('formula-input').fill('G !det & GF b');
  await page.getByTestId('max-backups-input').fill('500');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  const el = page.getByTestId('certificate');
  await el.filter({ hasText: 'stopped at its cap' }).waitFor({ timeout: 60000 });
  assert.match(await el.textContent(), /stopped at its cap of 10000 supports/);
  assert.deepEqual(page.errors, []);
  await page.close();
});
