// The worker protocol through the page's api.js: a Rust panic is reported as a readable error and
// a fresh worker answers the next request; a malformed request is an error, not a crash.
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
