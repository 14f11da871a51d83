// Teaching with the page (issue 26), end to end in headless Chromium: a student plays the agent
// of "guess" (ltl-semantics.md §5) with certified bounds per action — both first actions worth
// exactly 1/2 — and the episode, played by the controller, ends as `pomcheck simulate` judges the
// same seed; a teacher composes an assignment link that a fresh page opens and grades a passing
// and a failing submission with, and bad links and thresholds say what is wrong and keep the
// task; a folder of 20 submissions (two broken) graded on the page gives the rows of
// `pomcheck evaluate --policy DIR --threshold θ --csv`; and the merged drone [5,5] controller is
// worth what the unmerged one is. Screenshots: target/screenshots/teach-*.png. Outcomes only:
// no wall-time assertion.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, mkdirSync, writeFileSync, readFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { startSession, openPage, cliBinary, screenshot } from './harness.mjs';

const GUESS = readFileSync('tests/data/ltl/guess.json', 'utf8');
const LISTEN = 'tests/data/ltl/listen.json';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

function cli(args, cwd = undefined) {
  const bin = cliBinary();
  assert.ok(existsSync(bin), `${bin} is missing: cargo build --release --bin pomcheck`);
  try {
    return execFileSync(bin, args, { cwd, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], timeout: 300000 });
  } catch (e) {
    // `evaluate` exits 1 when a row did not pass; its output is still the answer.
    if (e.status === 1 && e.stdout) return e.stdout;
    throw e;
  }
}

async function ready(page) {
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 30000 });
}

async function freshPage(hash = '') {
  const page = await openPage(session, hash);
  await ready(page);
  return page;
}

async function waitIdle(page, ms = 240000) {
  await page.waitForFunction(() => !document.getElementById('check-button').disabled
    && !/solving|loading|certifying/.test(document.getElementById('run-state').textContent), null, { timeout: ms });
}

/** Pastes `text` as the page's own model and loads it. */
async function ownModel(page, text) {
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 30000 });
  await page.getByTestId('model-select').selectOption('custom');
  await page.getByTestId('own-text').fill(text);
  await page.getByTestId('own-load').click();
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
}

/** Checks `formula` at a work budget and waits for the certificate. */
async function checkAndCertify(page, formula, backups) {
  await page.getByTestId('formula-input').fill(formula);
  await page.getByTestId('max-backups-input').fill(String(backups));
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  await page.waitForFunction(() => !!window.pomcheck.state.certificate, null, { timeout: 120000 });
  await page.waitForFunction(() => !document.getElementById('play-new').disabled, null, { timeout: 30000 });
}

/** The play view's rows: {action, lower, upper}. */
async function options(page) {
  return page.$$eval('[data-testid="play-options"] tbody tr', (rows) => rows.map((r) => ({
    action: r.dataset.action, lower: r.cells[1].textContent, upper: r.cells[2].textContent,
  })));
}

async function waitPlay(page) {
  await page.waitForFunction(() => !window.pomcheck.state.playBusy && window.pomcheck.state.play, null, { timeout: 60000 });
}

async function saved(page, locator) {
  const [download] = await Promise.all([page.waitForEvent('download'), locator.click()]);
  return readFileSync(await download.path(), 'utf8');
}

test('playing guess: both first actions are worth exactly 1/2, and the controller\'s episode ends as simulate judges it', async () => {
  const page = await freshPage();
  await ownModel(page, GUESS);
  await checkAndCertify(page, 'G p', 1000);
  await page.getByTestId('play-seed').fill('1');
  await page.getByTestId('play-new').click();
  await waitPlay(page);
  const first = await options(page);
  assert.deepEqual(first.map((o) => o.action), ['a', 'b']);
  for (const o of first) {
    assert.equal(o.lower, '1/2', `the lower bound of ${o.action} is exactly 1/2: ${JSON.stringify(o)}`);
    assert.ok(Number(o.upper) >= 0.5 && Number(o.upper) <= 1, JSON.stringify(o));
  }
  assert.match(await page.getByTestId('play-status').textContent(), /Step 0\./);
  assert.match(await page.getByTestId('play-means').textContent(), /controller “always a”/);
  // What would the controller do: one click.
  await page.getByTestId('play-hint').click();
  assert.match(await page.getByTestId('play-hint-text').textContent(), /would play a/);
  assert.equal(await page.locator('[data-testid="play-options"] tr.suggested').getAttribute('data-action'), 'a');
  await page.getByTestId('play-panel').scrollIntoViewIfNeeded();
  await screenshot(page, 'teach-play-guess-start');

  // The student plays b: the page samples, the belief is {x, y} again (or the run is decided).
  await page.locator('[data-testid="play-action"][data-action="b"]').click();
  await waitPlay(page);
  assert.match(await page.getByTestId('play-history').textContent(), /b → o/);

  // Let the controller play whole episodes: the verdict is simulate's for the same seed.
  for (const seed of [1, 2, 3, 4, 5, 6]) {
    await page.getByTestId('play-seed').fill(String(seed));
    await page.getByTestId('play-new').click();
    await waitPlay(page);
    await page.getByTestId('play-finish').click();
    await page.getByTestId('play-ending').waitFor({ timeout: 30000 });
    const satisfied = await page.getByTestId('play-ending').getAttribute('data-satisfied');
    const kind = await page.getByTestId('play-ending').getAttribute('data-kind');
    const sim = JSON.parse(cli(['simulate', 'tests/data/ltl/guess.json', 'G p', '--episodes', '1', '--seed', String(seed),
      '--max-backups', '1000', '--json']));
    assert.equal(sim.controller, 'always a');
    assert.equal(satisfied, String(sim.successes === 1), `seed ${seed}: page ${kind}/${satisfied}, simulate ${sim.successes}`);
    assert.ok(['accepting_bscc', 'rejecting_bscc', 'sink'].includes(kind), kind);
    if (seed === 4) await screenshot(page, 'teach-play-guess-end');
  }

  // The episode's link replays it on a fresh page.
  const href = await page.getByTestId('play-link').getAttribute('href');
  const ending = await page.getByTestId('play-ending').textContent();
  const history = await page.getByTestId('play-history').textContent();
  const again = await freshPage(href.replace(/^\//, ''));
  await again.getByTestId('play-ending').waitFor({ timeout: 120000 });
  assert.equal(await again.getByTestId('play-ending').textContent(), ending);
  assert.equal(await again.getByTestId('play-history').textContent(), history);
  assert.deepEqual(page.errors, []);
  assert.deepEqual(again.errors, []);
  await again.close();
  await page.close();
});

const ALWAYS_A = '{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 1}, "next": {"*": {"*": 0}}}]}';
const UNIFORM = '{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 0.5, "b": 0.5}, "next": {"*": {"*": 0}}}]}';
const DRONE = '{"format": "pomcheck-fsc/1", "nodes": [{"act": {"N": 1}, "next": {"N": {"OUT": 0, "*": 0}}}]}';

async function submit(page, how, text) {
  if (how === 'paste') {
    await page.getByTestId('task-paste').fill(text);
  } else {
    const dir = mkdtempSync(path.join(os.tmpdir(), 'pomcheck-task-'));
    const file = path.join(dir, 'my-controller.json');
    writeFileSync(file, text);
    await page.getByTestId('task-file').setInputFiles(file);
    await page.getByTestId('task-file-note').filter({ hasText: 'my-controller.json' }).waitFor({ timeout: 10000 });
  }
  await page.waitForFunction(() => !document.getElementById('task-submit').disabled, null, { timeout: 30000 });
  await page.getByTestId('task-submit').click();
  await page.waitForFunction(() => document.getElementById('task-verdict').dataset.done === 'true', null, { timeout: 60000 });
  return page.getByTestId('task-verdict');
}

test('an assignment link: composed, opened in a fresh page, a passing and a failing controller graded; bad input is said and keeps the task', async () => {
  const teacher = await freshPage();
  await ownModel(teacher, GUESS);
  await teacher.getByTestId('formula-input').fill('G p');
  // A threshold outside [0, 1] makes no link.
  await teacher.getByTestId('compose-theta').fill('1.5');
  await teacher.getByTestId('compose-make').click();
  await teacher.getByTestId('compose-error').filter({ hasText: 'not in [0, 1]' }).waitFor({ timeout: 10000 });
  assert.equal(await teacher.getByTestId('compose-link').isHidden(), true);
  await teacher.getByTestId('compose-theta').fill('0.5');
  await teacher.getByTestId('compose-text').fill('Stay where p holds for ever.');
  await teacher.getByTestId('compose-make').click();
  // The link is made once the formula has been parsed in the worker.
  await teacher.getByTestId('compose-link').waitFor({ timeout: 30000 });
  const link = await teacher.getByTestId('compose-link').getAttribute('href');
  assert.match(link, /task=threshold/);
  assert.match(link, /own=/);
  assert.deepEqual(teacher.errors, []);
  await teacher.close();

  const student = await freshPage(link.replace(/^\//, ''));
  await student.getByTestId('task-panel').waitFor({ timeout: 30000 });
  await student.getByTestId('model-info').filter({ hasText: '4 states' }).waitFor({ timeout: 30000 });
  const task = await student.getByTestId('task-text').textContent();
  assert.match(task, /at least θ = 0\.5/);
  assert.match(task, /G p/);
  assert.match(task, /Stay where p holds for ever/);
  // The optimum's bounds are not shown: no check runs, the result panel is hidden.
  assert.equal(await student.getByTestId('check-button').isHidden(), true);
  // Passing: "always a" is worth exactly 1/2 ≥ θ (the interval alone could not say).
  let verdict = await submit(student, 'paste', ALWAYS_A);
  assert.equal(await verdict.getAttribute('data-verdict'), 'pass', await verdict.textContent());
  assert.match(await verdict.textContent(), /exactly 1\/2/);
  assert.match(await verdict.textContent(), /4 states/);
  await screenshot(student, 'teach-assignment-pass');
  // Failing: the uniform random controller is worth 0.
  verdict = await submit(student, 'upload', UNIFORM);
  assert.equal(await verdict.getAttribute('data-verdict'), 'fail', await verdict.textContent());
  // A controller for another model: its foreign names, nothing lost.
  verdict = await submit(student, 'paste', DRONE);
  assert.equal(await verdict.getAttribute('data-verdict'), 'error');
  assert.match(await verdict.textContent(), /names the model does not have: actions `N`.*a controller for another model/);
  assert.match(await student.getByTestId('task-text').textContent(), /at least θ = 0\.5/);
  await screenshot(student, 'teach-assignment-foreign');
  assert.deepEqual(student.errors, []);

  // A link whose threshold is out of range: said, the task and the evaluation still there.
  const bad = await freshPage(link.replace(/^\//, '').replace('theta=0.5', 'theta=1.5'));
  await bad.getByTestId('task-error').filter({ hasText: 'not in [0, 1]' }).waitFor({ timeout: 30000 });
  await bad.getByTestId('model-info').filter({ hasText: '4 states' }).waitFor({ timeout: 30000 });
  verdict = await submit(bad, 'paste', ALWAYS_A);
  assert.match(await verdict.textContent(), /exactly 1\/2/);
  assert.deepEqual(bad.errors, []);
  await bad.close();

  // A link whose model no longer parses: said, the task kept, the model's text on the page.
  const own = await student.evaluate(async () => {
    const { encodeOwn } = await import('./www/hash.js');
    return encodeOwn({ text: '{"format": "pomcheck-pomdp/1", "states": [', labels: '' });
  });
  const broken = link.replace(/own=[^&]*/, `own=${own}`);
  const b = await freshPage(broken.replace(/^\//, ''));
  await b.getByTestId('task-error').filter({ hasText: 'does not load' }).waitFor({ timeout: 30000 });
  assert.match(await b.getByTestId('task-text').textContent(), /at least θ = 0\.5/);
  assert.match(await b.getByTestId('own-text').inputValue(), /pomcheck-pomdp/);
  assert.equal(await b.getByTestId('model-error').isHidden(), false);
  await screenshot(b, 'teach-assignment-broken-model');
  await b.close();
  await student.close();
});

/** `pomcheck-fsc/1`: a memoryless controller playing `act`. */
function memoryless(act) {
  return `{"format": "pomcheck-fsc/1", "nodes": [{"act": ${act}, "next": {"*": {"*": 0}}}]}`;
}

/** Listens `k` times, then plays a if ox was heard more often than oy, else b (`swap`: the other). */
function listenK(k, swap) {
  const id = (i, d) => i * (2 * k + 1) + d;
  const [ax, ay] = swap ? ['b', 'a'] : ['a', 'b'];
  const nodes = [];
  for (let i = 0; i <= k; i++) {
    for (let d = 0; d <= 2 * k; d++) {
      if (i < k) {
        nodes.push(`{"act": {"listen": 1}, "next": {"listen": {"ox": ${id(i + 1, Math.min(d + 1, 2 * k))}, "oy": ${id(i + 1, Math.max(d - 1, 0))}, "*": ${id(i, d)}}}}`);
      } else {
        nodes.push(`{"act": {"${d > k ? ax : ay}": 1}, "next": {"*": {"*": ${id(i, d)}}}}`);
      }
    }
  }
  return `{"format": "pomcheck-fsc/1", "initial": ${id(0, k)},\n "nodes": [${nodes.join(',\n  ')}]}`;
}

/** 20 submissions (two broken, one for another model), one subfolder, and a hidden file. */
function submissions() {
  const root = mkdtempSync(path.join(os.tmpdir(), 'pomcheck-grades-'));
  const dir = path.join(root, 'subs');
  const write = (name, text) => {
    mkdirSync(path.dirname(path.join(dir, name)), { recursive: true });
    writeFileSync(path.join(dir, name), text);
  };
  write('01-always-a.json', memoryless('{"a": 1}'));
  write('02-always-b.json', memoryless('{"b": 1}'));
  write('03-always-listen.json', memoryless('{"listen": 1}'));
  write('04-uniform.json', memoryless('{"listen": 0.5, "a": 0.25, "b": 0.25}'));
  for (let k = 1; k <= 5; k++) write(`0${4 + k}-listen-${k}.json`, listenK(k, false));
  write('10-listen-1-swapped.json', listenK(1, true));
  write('11-listen-3-swapped.json', listenK(3, true));
  write('12-random.json', memoryless('{"listen": 0.7, "a": 0.2, "b": 0.1}'));
  write('13-broken.json', '{"format": "pomcheck-fsc/1", "nodes": [{"act": {"a": 1},');
  write('14-drone.json', DRONE);
  write('15-listen-2.json', listenK(2, false));
  write('16-always-a-again.json', memoryless('{"a": 1.0}'));
  // The solver's own policies, in both α-vector formats.
  for (const name of ['17-plan.policy.json', '18-sarsop.policy']) cli(['check', LISTEN, 'F g', '--policy-out', path.join(dir, name)]);
  write('late/19-listen-4.json', listenK(4, false));
  write('late/20-always-b.json', memoryless('{"b": 1}'));
  write('.hidden.json', 'not a submission');
  return { root, dir };
}

test('grading a folder of 20 submissions on the page gives the command line\'s rows', async () => {
  const { root, dir } = submissions();
  // Run from the folder's parent, so that its rows name the files as the folder picker does.
  const expected = cli(['evaluate', path.resolve(LISTEN), 'F g', '--policy', 'subs', '--threshold', '0.75', '--csv'], root);
  const page = await freshPage();
  await ownModel(page, readFileSync(LISTEN, 'utf8'));
  await page.getByTestId('formula-input').fill('F g');
  // A threshold outside [0, 1]: said, nothing graded.
  await page.getByTestId('grade-folder').setInputFiles(dir);
  await page.getByTestId('grade-summary').filter({ hasText: '20 files' }).waitFor({ timeout: 10000 });
  await page.getByTestId('grade-threshold').fill('-0.2');
  await page.getByTestId('grade-run').click();
  assert.match(await page.getByTestId('grade-error').textContent(), /not in \[0, 1\]/);
  await page.getByTestId('grade-threshold').fill('0.75');
  await page.getByTestId('grade-run').click();
  await page.waitForFunction(() => document.getElementById('grade-table').dataset.rows === '20'
    && !document.getElementById('grade-csv').disabled, null, { timeout: 120000 });
  assert.equal(await page.getByTestId('grade-error').isHidden(), true);
  const csv = await saved(page, page.getByTestId('grade-csv'));
  assert.equal(csv, expected);
  const json = JSON.parse(await saved(page, page.getByTestId('grade-json')));
  const cliJson = JSON.parse(cli(['evaluate', LISTEN, 'F g', '--policy', dir, '--threshold', '0.75', '--json']));
  assert.deepEqual(json.summary, cliJson.summary);
  assert.deepEqual(json.summary, { total: 20, pass: 9, fail: 9, undecided: 0, error: 2 });
  assert.deepEqual(json.rows.map((r) => ({ ...r, file: r.file.replace(/^subs\//, '') })),
    cliJson.rows.map((r) => ({ ...r, file: r.file.slice(dir.length + 1) })));
  const verdicts = await page.$$eval('[data-testid="grade-table"] tbody tr', (rows) => rows.map((r) => r.dataset.verdict));
  assert.deepEqual(verdicts, json.rows.map((r) => r.verdict));
  assert.match(await page.getByTestId('grade-summary').textContent(), /9 pass, 9 fail, 0 undecided, 2 error/);
  await page.getByTestId('grade-panel').scrollIntoViewIfNeeded();
  await screenshot(page, 'teach-grades');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('the merged drone [5,5] controller is worth what the unmerged one is, and its table pages and searches', async () => {
  const page = await freshPage();
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 30000 });
  await page.getByTestId('model-select').selectOption('drone:5');
  await page.getByTestId('model-info').filter({ hasText: 'drone:5' }).waitFor({ timeout: 30000 });
  await checkAndCertify(page, 'GF b & FG !det', 3000);
  await page.getByTestId('controller-svg').waitFor({ timeout: 120000 });
  const caption = page.getByTestId('controller-caption');
  const merged = Number(await caption.getAttribute('data-reachable'));
  const unmerged = Number(await caption.getAttribute('data-unmerged'));
  assert.ok(merged < unmerged, `merging left ${merged} of ${unmerged}`);
  const text = await caption.textContent();
  assert.match(text, new RegExp(`${merged} reachable nodes after merging`));
  assert.match(text, /most visited first/);
  assert.match(text, /cut: \d+ nodes, which a run ever visits with probability about/);
  assert.doesNotMatch(text, /breadth first/);
  // The table: every merged node, paged, searched.
  await page.waitForFunction((n) => document.getElementById('controller-table').dataset.total === String(n), merged, { timeout: 60000 });
  assert.equal(await page.locator('[data-testid="controller-table"] tbody tr').count(), 50);
  assert.match(await page.getByTestId('table-note').textContent(), new RegExp(`rows 1–50 of ${merged} matching`));
  await page.getByTestId('table-next').click();
  await page.getByTestId('table-note').filter({ hasText: 'rows 51–100' }).waitFor({ timeout: 20000 });
  await page.getByTestId('table-search').fill('hover');
  await page.waitForFunction((n) => {
    const t = document.getElementById('controller-table');
    return Number(t.dataset.matching) < n && /rows 1–/.test(document.getElementById('table-note').textContent);
  }, merged, { timeout: 20000 });
  const rows = await page.$$eval('[data-testid="controller-table"] tbody tr', (tr) => tr.map((r) => r.cells[2].textContent + r.cells[3].textContent));
  assert.ok(rows.length > 0 && rows.every((r) => /hover/i.test(r)), rows.slice(0, 3).join(' | '));
  await page.getByTestId('controller-panel').scrollIntoViewIfNeeded();
  await screenshot(page, 'teach-drone-controller');

  // Both exports, evaluated exactly through the page: the same value.
  const dir = mkdtempSync(path.join(os.tmpdir(), 'pomcheck-merge-'));
  const values = [];
  for (const what of ['controller_fsc', 'controller_fsc_merged']) {
    const file = path.join(dir, `${what}.json`);
    writeFileSync(file, await saved(page, page.locator(`[data-cexport="${what}"]`)));
    await page.getByTestId('policy-file').setInputFiles(file);
    await page.getByTestId('policy-evaluate').click();
    await page.getByTestId('policy-result').filter({ hasText: `${what}.json` }).waitFor({ timeout: 120000 });
    values.push(await page.evaluate(() => ({
      lower: Number(document.getElementById('policy-result').dataset.lower),
      text: document.getElementById('policy-result').textContent,
      chain: Number(document.getElementById('policy-result').dataset.chainStates),
    })));
  }
  const [full, small] = values;
  assert.ok(Math.abs(full.lower - small.lower) <= 1e-9, `${full.text} | ${small.text}`);
  assert.ok(small.chain < full.chain, `the merged chain is smaller: ${small.chain} < ${full.chain}`);
  const cert = await page.evaluate(() => window.pomcheck.state.certificate.lower);
  assert.ok(Math.abs(full.lower - cert) <= 1e-9, `${full.lower} vs the certificate's ${cert}`);
  assert.deepEqual(page.errors, []);
  await page.close();
});
