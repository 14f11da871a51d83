// The application end to end in headless Chromium, through its controls (data-testid hooks):
// each paper domain checks a formula and shows bounds that bracket the reference values (and the
// CLI's, when `pomcheck check` answers); the plots update while solving and the main thread never
// stalls more than 50 ms (a long-task observer for the wall clock, Chrome's trace for each task's
// CPU time, so that a loaded machine is told apart from a page that stalls); Stop stops at the
// next slice boundary (the worker runs no slice after the stop arrives, or is replaced when it
// does not answer within its grace: asserted on the run, not on the clock); a bad formula and a bad
// model show their errors; a worker panic is reported and the next check works; a shared URL
// reproduces its run; rollout, Monte Carlo and exports work; the site loads offline.
// Screenshots of each view go to target/screenshots/app-*.png.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import os from 'node:os';
import { existsSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import { startSession, openPage, screenshot, within, traceMainThread, cliBinary } from './harness.mjs';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

const hashOf = (fields) => `#${new URLSearchParams(fields).toString().replace(/\+/g, '%20')}`;

/** Installs a long-task observer before the page's scripts run; entries land in window.__longTasks. */
async function observedPage(path = '') {
  const page = await session.browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.errors = [];
  page.on('console', (m) => { if (m.type() === 'error') page.errors.push(m.text()); });
  page.on('pageerror', (e) => page.errors.push(String(e)));
  await page.addInitScript(() => {
    window.__longTasks = [];
    new PerformanceObserver((list) => {
      for (const e of list.getEntries()) window.__longTasks.push({ start: e.startTime, duration: e.duration });
    }).observe({ type: 'longtask', buffered: true });
  });
  await page.goto(session.base + path);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  // The page's own start-up (catalog, default model) is over before a test drives it.
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  return page;
}

async function waitIdle(page, ms = 60000) {
  await page.waitForFunction(() => !document.getElementById('check-button').disabled
    && !/solving|loading/.test(document.getElementById('run-state').textContent), null, { timeout: ms });
}

async function bounds(page) {
  return {
    lower: Number(await page.getByTestId('lower-bound').textContent()),
    upper: Number(await page.getByTestId('upper-bound').textContent()),
    state: await page.getByTestId('run-state').textContent(),
  };
}

async function checkVia(page, spec, formula, precision) {
  await page.getByTestId('model-select').selectOption(spec);
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill(formula);
  await page.getByTestId('precision-input').fill(String(precision));
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  return bounds(page);
}

/** The native CLI's bounds for the same check (`make test` builds the release binary first). */
function cliBounds(spec, formula, precision) {
  const bin = cliBinary();
  assert.ok(existsSync(bin), `${bin} is missing: run cargo build --release (scripts/test.sh does)`);
  const out = execFileSync(bin, ['check', spec, formula, '--precision', String(precision), '--json'], { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], timeout: 120000 });
  const j = JSON.parse(out);
  return { lower: j.lower, upper: j.upper };
}

// Reference intervals from /work/shared/reference/domains.md: the true discount-1 value lies in
// [low, high] (a discount-0.999 certified lower bound of the reference is a lower bound here; the
// fully observable MDP value, or the chance that some rock is good, is an upper bound).
const DOMAINS = [
  { spec: 'gridworld:10', formula: '!C U A & !C U B', precision: 1e-2, low: 0.900412, high: 0.955498 },
  { spec: 'drone:5', formula: '!det U b', precision: 1e-2, low: 0.0, high: 1.0 },
  { spec: 'rocksample:5:3', formula: 'F good & F exit & G !bad', precision: 1e-3, low: 0.874038, high: 0.875 },
];

for (const d of DOMAINS) {
  test(`${d.spec}: ${d.formula} gives bounds that bracket the known value`, async (t) => {
    const page = await observedPage();
    const b = await checkVia(page, d.spec, d.formula, d.precision);
    assert.ok(b.lower <= b.upper, JSON.stringify(b));
    assert.ok(b.lower <= d.high + 1e-6, `lower ${b.lower} above the known ceiling ${d.high}`);
    assert.ok(b.upper >= d.low - 1e-6, `upper ${b.upper} below the known floor ${d.low}`);
    await page.getByTestId('automaton-svg').waitFor({ timeout: 20000 });
    await screenshot(page, `app-${d.spec.replace(/:/g, '-')}`);
    const cli = cliBounds(d.spec, d.formula, d.precision);
    assert.ok(b.lower <= cli.upper + 1e-6 && cli.lower <= b.upper + 1e-6, `page ${JSON.stringify(b)} and CLI ${JSON.stringify(cli)} do not overlap`);
    assert.deepEqual(page.errors, []);
    await page.close();
  });
}

/**
 * Judges the main thread's stalls while solving against the 50 ms bound: `longTasks` from the
 * page's long-task observer (wall time), `tasks` from Chrome's trace (wall and CPU time of every
 * main-thread task). Enforced whatever the machine's load: no task uses more than 50 ms of CPU,
 * and every task longer than 50 ms on the wall clock ran less than half of that time (the thread
 * was descheduled: the machine stalled it, not the page). The observer's wall-clock long tasks are
 * reported, not asserted: a shared 2-core machine stalls a thread at random (CI once saw 62 ms
 * wall for a task of 18 ms CPU at a one-minute load of 0.9 per core). Returns the summary line the
 * test prints.
 */
function assertNoStalls(longTasks, tasks, what) {
  const load = os.loadavg()[0] / os.cpus().length;
  const longest = Math.max(0, ...longTasks.map((e) => e.duration));
  const cpus = tasks.map((t) => t.cpu ?? t.wall);
  const longestCpu = Math.max(0, ...cpus);
  const slow = tasks.filter((t) => t.wall > 50);
  const summary = `${what}: ${longTasks.length} long tasks (observer), longest ${longest.toFixed(0)} ms wall; `
    + `${tasks.length} main-thread tasks traced, longest ${Math.max(0, ...tasks.map((t) => t.wall)).toFixed(0)} ms wall, `
    + `most CPU ${longestCpu.toFixed(1)} ms; load ${load.toFixed(1)} per core`;
  assert.ok(tasks.length > 0, `the trace recorded no main-thread task (${summary})`);
  assert.ok(longestCpu <= 50, `a main-thread task used ${longestCpu.toFixed(1)} ms of CPU (${summary})`);
  for (const t of slow) {
    assert.ok(t.cpu !== null && t.cpu <= t.wall / 2,
      `a ${t.wall.toFixed(0)} ms main-thread task ran ${t.cpu?.toFixed(1)} ms of it: the page stalled itself (${summary})`);
  }
  return summary;
}

test('the plots update while solving, the main thread never stalls > 50 ms, Stop stops at the next slice', async () => {
  const page = await observedPage();
  await page.getByTestId('model-select').selectOption('gridworld:10');
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('!C U A & !C U B');
  await page.getByTestId('precision-input').fill('1e-6');
  const { value: { t0, t1, first, second, stopMs }, tasks } = await traceMainThread(session, page, async () => {
    const t0 = await page.evaluate(() => performance.now());
    await page.getByTestId('check-button').click();
    const plot = page.getByTestId('bound-plot');
    await page.waitForFunction(() => Number(document.getElementById('bound-plot').dataset.points ?? 0) >= 3, null, { timeout: 30000 });
    const first = Number(await plot.getAttribute('data-points'));
    await page.waitForTimeout(1500);
    const second = Number(await plot.getAttribute('data-points'));
    const stopMs = await within(5000, page.evaluate(() => new Promise((ok) => {
      const badge = document.getElementById('run-state');
      const start = performance.now();
      new MutationObserver(() => { if (/stopped/.test(badge.textContent)) ok(performance.now() - start); })
        .observe(badge, { childList: true, characterData: true, subtree: true });
      document.getElementById('stop-button').click();
    })), 'stop');
    const t1 = await page.evaluate(() => performance.now());
    return { t0, t1, first, second, stopMs };
  });
  assert.ok(second > first, `the plot did not grow while solving (${first} → ${second} points)`);
  await screenshot(page, 'app-solving');
  // How fast Stop answers is the wall clock's business (printed below, not asserted: a loaded
  // 2-core machine is slow at random); what is asserted is that it stops the run where it is: the
  // worker ran no slice after the stop arrived, or the page replaced it after its grace.
  const stopped = await page.evaluate(() => ({ result: window.pomcheck.state.result, badge: document.getElementById('run-state').textContent }));
  if (!/restarted/.test(stopped.badge)) {
    const timing = stopped.result?.worker_timing;
    assert.ok(stopped.result?.stopped, `the result is not marked stopped: ${JSON.stringify(stopped.result?.progress)}`);
    assert.equal(timing?.slices_after_stop, 0, `the worker ran slices after the stop: ${JSON.stringify(timing)}`);
  }
  const stalls = await page.evaluate(([a, b]) => window.__longTasks.filter((e) => e.start >= a && e.start <= b), [t0, t1]);
  // The drawing (two uPlot charts and the result, at most 4 times a second) takes a few ms of
  // CPU a frame; on a machine loaded beyond its cores the same frames stretch on the wall clock,
  // which the trace's CPU times tell apart (assertNoStalls).
  console.log(`# ${assertNoStalls(stalls, tasks, 'while solving, with drawing')}`);
  const after = await bounds(page);
  assert.ok(after.lower > 0 && after.lower <= after.upper, JSON.stringify(after));
  const how = (await page.getByTestId('run-state').textContent()).includes('restarted') ? 'by replacing the worker' : 'by the worker itself';
  console.log(`# stop answered in ${stopMs.toFixed(0)} ms (${how}); ${second} plot points after ${((t1 - t0) / 1000).toFixed(1)} s of solving`);
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('progress arrives steadily and the main thread never stalls while the worker solves', async () => {
  const page = await observedPage();
  const { value: out, tasks } = await traceMainThread(session, page, () => within(60000, page.evaluate(async () => {
    const { request } = window.pomcheck;
    await request('load_model', { source: { kind: 'builtin', spec: 'gridworld:10' } });
    const t0 = performance.now();
    const seen = [];
    await request('check', { formula: '!C U A & !C U B', solver: 'sarsop', precision: 1e-6, timeout_ms: 4000 }, (m) => {
      if (m.phase !== 'started') seen.push([performance.now(), m.elapsed * 1000]);
    });
    const wall = seen.slice(1).map((s, i) => s[0] - seen[i][0]);
    const solver = seen.slice(1).map((s, i) => s[1] - seen[i][1]);
    const stalls = window.__longTasks.filter((e) => e.start >= t0);
    return { wall, solver, n: seen.length, stalls };
  }), 'progress'));
  assert.deepEqual(out.stalls, [], 'the main thread stalled while the worker solved');
  console.log(`# ${assertNoStalls(out.stalls, tasks, 'while solving, no drawing')}`);
  const overhead = out.wall.map((w, i) => w - out.solver[i]);
  const maxWall = Math.max(...out.wall);
  console.log(`# ${out.n} progress messages in 4 s; longest interval ${maxWall.toFixed(0)} ms, of which the solver's step ${out.solver[out.wall.indexOf(maxWall)].toFixed(0)} ms; worker overhead max ${Math.max(...overhead).toFixed(1)} ms`);
  // Progress streams (several messages, not one at the end). How often is a figure, printed
  // above, not an assertion: a slice ends after its unit of work (a trial, a pruning chunk, a
  // fixpoint pass), so the interval depends on the machine's speed and load.
  assert.ok(out.n >= 3, `only ${out.n} progress messages in 4 s`);
  assert.ok(Math.max(...overhead) <= 50, `worker overhead ${Math.max(...overhead)} ms`);
  await page.close();
});

test('a bad formula shows its caret; a bad model shows its error', async () => {
  const page = await observedPage();
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('F (good &');
  const caret = page.getByTestId('formula-error');
  await caret.filter({ hasText: '^' }).waitFor({ timeout: 5000 });
  assert.match(await caret.textContent(), /column \d+/);
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  assert.match(await page.getByTestId('error-message').textContent(), /formula: column \d+/);

  await page.getByTestId('model-select').selectOption('custom');
  await page.locator('#own-text').fill('discount: 0.95\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\nT: 0 : 0 : 5 1.0\n');
  await page.locator('#own-load').click();
  const err = page.getByTestId('error-message');
  await err.filter({ hasText: 'model' }).waitFor({ timeout: 5000 });
  assert.match(await err.textContent(), /line \d+/);
  await screenshot(page, 'app-errors');
  assert.deepEqual(page.errors, []);
  await page.close();
});

test('a worker panic is reported on the page and the next check works', async () => {
  const page = await observedPage();
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await page.evaluate(() => window.pomcheck.request('debug_panic').catch(() => {}));
  const err = page.getByTestId('error-message');
  await err.filter({ hasText: 'crashed' }).waitFor({ timeout: 5000 });
  assert.match(await err.textContent(), /debug_panic: a deliberate panic/);
  await page.getByTestId('formula-input').fill('G !C');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  const b = await bounds(page);
  assert.ok(b.lower <= b.upper && b.upper > 0, JSON.stringify(b));
  assert.equal(await err.isHidden(), true);
  assert.ok(page.errors.every((e) => /debug_panic|panicked|unreachable/i.test(e)), page.errors.join('\n'));
  await page.close();
});

test('a shared URL reproduces its run; rollout, Monte Carlo and exports work', async () => {
  // A budget of backups, which the link carries: the run (it converges after 7,756 backups, as
  // `pomcheck check drone:5 '!det U b' --precision 0.01` reports) and the certification's planner
  // stop at the same point in both pages whatever the machine's speed; the page's timeout (60 s)
  // is only a safety.
  const fields = { model: 'drone:5', formula: '!det U b', solver: 'sarsop', precision: '0.01', timeout_ms: '30000', max_backups: '50000' };
  const page = await observedPage();
  await page.getByTestId('max-backups-input').fill(fields.max_backups);
  const first = await checkVia(page, fields.model, fields.formula, fields.precision);
  const hash = new URL(page.url()).hash;
  assert.deepEqual(Object.fromEntries(new URLSearchParams(hash.slice(1))), { ...fields, timeout_ms: '60000' });

  // Rollout: new episode, step, play; the automaton state is highlighted.
  await page.getByTestId('rollout-new').click();
  const canvas = page.getByTestId('belief-view');
  await page.waitForFunction(() => document.getElementById('belief-view').dataset.step === '0', null, { timeout: 10000 });
  await page.getByTestId('rollout-step').click();
  assert.equal(await canvas.getAttribute('data-step'), '1');
  await page.getByTestId('rollout-play').click();
  await page.waitForTimeout(800);
  assert.ok(Number(await canvas.getAttribute('data-step')) >= 2 || /satisf/.test(await page.getByTestId('rollout-text').textContent()));
  assert.equal(await page.locator('#automaton g.node.current').count(), 1);
  await screenshot(page, 'app-rollout');

  // Monte Carlo: the interval meets the certified bounds.
  await page.getByTestId('mc-run').click();
  await page.getByTestId('mc-summary').filter({ hasText: 'estimate' }).waitFor({ timeout: 30000 });
  const mc = (await page.getByTestId('mc-summary').textContent()).match(/CI \[([\d.]+), ([\d.]+)\]/);
  const [lo, hi] = [Number(mc[1]), Number(mc[2])];
  assert.ok(hi >= first.lower - 0.01 && lo <= first.upper, `MC [${lo}, ${hi}] vs bounds [${first.lower}, ${first.upper}]`);
  assert.ok(Number(await page.getByTestId('mc-plot').getAttribute('data-points')) > 10);
  await page.getByTestId('mc-plot').scrollIntoViewIfNeeded();
  await screenshot(page, 'app-montecarlo');

  // Exports.
  const expect = { hoa: /^HOA: v1/, dot: /^digraph/, svg: /<svg/, product: /discount:/, policy_json: /"vectors"/, policy_xml: /^<\?xml/, result_json: /"formula": "!det U b"/ };
  for (const [what, pattern] of Object.entries(expect)) {
    const [download] = await Promise.all([page.waitForEvent('download'), page.locator(`[data-export="${what}"]`).click()]);
    const text = await readFile(await download.path(), 'utf8');
    assert.match(text, pattern, `${what}: ${text.slice(0, 80)}`);
  }
  assert.deepEqual(page.errors, []);
  await page.close();

  // The same URL in a fresh page runs the same check by itself.
  const again = await observedPage(hash);
  await again.getByTestId('run-state').filter({ hasText: /converged|stalled|timeout|max-backups/ }).waitFor({ timeout: 60000 });
  const second = await bounds(again);
  assert.equal(await again.getByTestId('formula-input').inputValue(), fields.formula);
  assert.equal(await again.getByTestId('model-select').inputValue(), fields.model);
  assert.equal(await again.getByTestId('max-backups-input').inputValue(), fields.max_backups);
  // What a run computes does not depend on where its slices end (src/solver/run.rs), and the
  // budget, not the clock, decides where it stops: the link gives the very same run again.
  assert.equal(second.state, first.state, `first ${JSON.stringify(first)}, shared ${JSON.stringify(second)}`);
  assert.deepEqual([second.lower, second.upper], [first.lower, first.upper],
    `first ${JSON.stringify(first)}, shared ${JSON.stringify(second)}`);
  assert.deepEqual(again.errors, []);
  await again.close();
});

test('a pasted model travels in the shared URL and reproduces its run', async () => {
  const text = await readFile('www/models/tiger.pomdp', 'utf8');
  const labels = await readFile('www/models/tiger.labels.json', 'utf8');
  const page = await observedPage();
  await page.getByTestId('model-select').selectOption('custom');
  await page.locator('#own-text').fill(text);
  await page.locator('#own-labels').fill(labels);
  await page.locator('#own-load').click();
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await page.getByTestId('formula-input').fill('!lose U win');
  await page.getByTestId('precision-input').fill('0.001');
  // A budget of backups (the run converges after 45), carried by the link: both pages stop at the
  // same point whatever the machine's speed.
  await page.getByTestId('max-backups-input').fill('1000');
  await page.getByTestId('check-button').click();
  await waitIdle(page);
  const first = await bounds(page);
  assert.ok(first.lower <= first.upper && first.upper > 0.5, JSON.stringify(first));
  const hash = new URL(page.url()).hash;
  const params = new URLSearchParams(hash.slice(1));
  assert.equal(params.get('model'), 'custom');
  assert.equal(params.get('max_backups'), '1000');
  assert.ok((params.get('own') ?? '').length > 100, `no model in the link: ${hash.slice(0, 120)}`);
  assert.deepEqual(page.errors, []);
  await page.close();

  const again = await observedPage(hash);
  await again.getByTestId('run-state').filter({ hasText: /converged|stalled|timeout|max-backups/ }).waitFor({ timeout: 60000 });
  assert.equal(await again.getByTestId('model-select').inputValue(), 'custom');
  assert.equal(await again.locator('#own-text').inputValue(), text);
  const second = await bounds(again);
  assert.equal(second.state, first.state, `first ${JSON.stringify(first)}, shared ${JSON.stringify(second)}`);
  assert.deepEqual([second.lower, second.upper], [first.lower, first.upper],
    `first ${JSON.stringify(first)}, shared ${JSON.stringify(second)}`);
  assert.deepEqual(again.errors, []);
  await again.close();

  // A damaged link says so instead of failing silently.
  const broken = await observedPage(`#model=custom&own=${params.get('own').slice(0, 40)}&formula=win`);
  await broken.getByTestId('error-message').filter({ hasText: 'link' }).waitFor({ timeout: 10000 });
  assert.match(await broken.getByTestId('error-message').textContent(), /cannot be read/);
  await broken.close();
});

test('the site works offline after the first load', async () => {
  const context = await session.browser.newContext();
  const page = await context.newPage();
  await page.goto(session.base);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  await within(20000, page.evaluate(() => navigator.serviceWorker.ready.then(() => true)), 'service worker');
  await page.waitForFunction(() => navigator.serviceWorker.controller !== null || location.reload(), null, { timeout: 20000 }).catch(() => {});
  await context.setOffline(true);
  await page.reload();
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  await page.getByTestId('model-info').filter({ hasText: 'states' }).waitFor({ timeout: 20000 });
  await context.close();
});
