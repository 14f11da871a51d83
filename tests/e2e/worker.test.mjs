// The worker protocol through the page's api.js: a Rust panic is reported as a readable error and
// a fresh worker answers the next request; Stop replaces a worker busy with a request that cannot
// stop by itself; a malformed request is an error, not a crash; the
// core's warm-up is answered once and does not get in the way of a check.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startSession, openPage, within } from './harness.mjs';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

test('a worker panic is reported and the next request works', async () => {
  const page = await openPage(session);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  const out = await within(20000, page.evaluate(async () => {
    const { request } = window.pomcheck;
    let error = null;
    try { await request('debug_panic'); } catch (e) { error = e; }
    const version = await request('version');
    return { error, version };
  }), 'panic round trip');
  assert.equal(out.error.stage, 'panic');
  assert.equal(out.error.fatal, true);
  assert.match(out.error.message, /debug_panic: a deliberate panic/);
  assert.match(out.error.message, /fresh worker/);
  assert.match(out.version, /^\d+\.\d+\.\d+/);
  // The only console errors are the panic's own report.
  assert.ok(page.errors.every((e) => /debug_panic|panicked|unreachable/i.test(e)), page.errors.join('\n'));
  await page.close();
});

test('Stop ends a request that cannot stop by itself: the worker is replaced and answers again', async () => {
  const page = await openPage(session);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  const out = await within(30000, page.evaluate(async () => {
    const { request, stop } = window.pomcheck;
    // 60 s of work in one piece, as a long certification is; stopped after 300 ms.
    const busy = request('debug_busy', { ms: 60000 }).then(() => null, (e) => e);
    await new Promise((ok) => setTimeout(ok, 300));
    const t0 = performance.now();
    await stop();
    const error = await busy;
    const stopMs = performance.now() - t0;
    return { error, stopMs, version: await request('version') };
  }), 'stop a busy worker');
  // Rejected as stopped, not answered: the request did not run its 60 s.
  assert.equal(out.error?.stage, 'stopped', JSON.stringify(out.error));
  assert.match(out.error.message, /debug busy stopped/);
  assert.match(out.version, /^\d+\.\d+\.\d+/);
  console.log(`# stop ended the busy worker in ${out.stopMs.toFixed(0)} ms`);
  await page.close();
});

test('a malformed request is a protocol error and the worker survives', async () => {
  const page = await openPage(session);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  const out = await within(20000, page.evaluate(async () => {
    const { request } = window.pomcheck;
    let error = null;
    try { await request('step', { budget_ms: 'soon' }); } catch (e) { error = e; }
    return { error, version: await request('version') };
  }), 'malformed round trip');
  assert.equal(out.error.stage, 'protocol');
  assert.match(out.error.message, /malformed request/);
  assert.match(out.version, /^\d+\.\d+\.\d+/);
  await page.close();
});

test('the warm-up runs once and a check during it works; answers carry their timings', async () => {
  const page = await openPage(session, '?nowarm');
  // The page's own start-up (which loads its default model) is over before the test loads one.
  await page.getByTestId('core-status').and(page.locator('[data-ready]')).waitFor({ timeout: 60000 });
  const out = await within(60000, page.evaluate(async () => {
    const { request } = window.pomcheck;
    const warm = request('warm_up').catch((e) => { throw new Error(`warm_up: ${JSON.stringify(e)}`); });
    const info = await request('load_model', { source: { kind: 'builtin', spec: 'rocksample:4:2' } });
    // A budget of backups (it converges after 12), so that the convergence asserted below does not
    // depend on the machine's speed; the default timeout (60 s) is only a safety.
    const r = await request('check', { formula: 'F good & F exit & G !bad', precision: 1e-3, max_backups: 1000 }).catch((e) => { throw new Error(JSON.stringify(e)); });
    return { warm: await warm, again: await request('warm_up'), info, r };
  }), 'warm-up and check');
  assert.equal(out.again.repeated, true);
  assert.ok(out.warm.ms >= 0 && typeof out.warm.cancelled === 'boolean', JSON.stringify(out.warm));
  assert.equal(out.r.stopped, false);
  assert.equal(out.r.progress.done, true);
  assert.ok(out.r.progress.upper - out.r.progress.lower <= 1e-3 + 1e-12, JSON.stringify(out.r.progress));
  const t = out.r.worker_timing;
  assert.ok(t.slices >= 1 && t.check_ms >= 0 && t.step_ms >= 0 && t.received <= t.posted, JSON.stringify(t));
  assert.ok(out.info.worker_timing.received <= out.info.worker_timing.posted, JSON.stringify(out.info.worker_timing));
  assert.equal(out.info.timings.reused, false);
  assert.ok(out.r.timings.product_ms >= 0 && out.r.timings.reused_product === false, JSON.stringify(out.r.timings));
  await page.close();
});
