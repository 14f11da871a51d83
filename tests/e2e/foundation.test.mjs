// The browser path end to end: page → module worker → wasm → exported Rust function → page.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import { startSession, openPage, screenshot } from './harness.mjs';

let session;
before(async () => { session = await startSession(); });
after(async () => { await session?.close(); });

test('the worker loads the wasm core and the page shows its answer', async () => {
  const cargo = await readFile('Cargo.toml', 'utf8');
  const version = cargo.match(/^version = "([^"]+)"/m)[1];
  const page = await openPage(session);
  const status = page.getByTestId('core-status');
  await status.filter({ hasText: 'pomcheck' }).waitFor({ timeout: 20000 });
  assert.equal(await status.textContent(), `pomcheck ${version} (wasm, in a Web Worker)`);
  await screenshot(page, 'foundation');
  assert.deepEqual(page.errors, []);
  await page.close();
});
