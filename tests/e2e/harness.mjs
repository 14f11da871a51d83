// Shared set-up for the browser end-to-end tests: the project's own static server on 127.0.0.1,
// Debian's Chromium driven by playwright-core (never a downloaded browser), console-error capture,
// screenshots under target/screenshots/, and a timeout race so a dead worker cannot hang CI.
import { chromium } from 'playwright-core';
import { mkdir } from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer } from '../../scripts/serve.mjs';

export const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
  '--disable-component-update', '--disable-sync', '--no-first-run',
];

export async function startSession() {
  const server = await startServer(0);
  const base = `http://127.0.0.1:${server.address().port}/`;
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: CHROMIUM_ARGS,
  });
  return {
    base,
    browser,
    async close() {
      await browser.close();
      await new Promise((ok) => server.close(ok));
    },
  };
}

/** A new page that records console errors and page errors in `page.errors`. */
export async function openPage(session, path = '') {
  const page = await session.browser.newPage({ viewport: { width: 1400, height: 1000 } });
  page.errors = [];
  page.on('console', (m) => { if (m.type() === 'error') page.errors.push(m.text()); });
  page.on('pageerror', (e) => page.errors.push(String(e)));
  await page.goto(session.base + path);
  return page;
}

export async function screenshot(page, name) {
  await mkdir('target/screenshots', { recursive: true });
  await page.screenshot({ path: `target/screenshots/${name}.png`, fullPage: true });
}

/** Rejects if `promise` does not settle within `ms`. */
export function within(ms, promise, what = 'operation') {
  let timer;
  return Promise.race([
    promise,
    new Promise((_, fail) => { timer = setTimeout(() => fail(new Error(`${what} timed out after ${ms} ms`)), ms); }),
  ]).finally(() => clearTimeout(timer));
}

/**
 * Runs `fn()` while Chrome traces `page`'s browser (category `toplevel`) and resolves with
 * `{value, tasks}`: fn's value and every task the renderer's main thread ran meanwhile, as
 * `{wall, cpu}` in milliseconds — the wall time a long-task observer sees, and the CPU time the
 * thread actually got (the trace's thread time; `null` where Chrome does not record it). On a
 * machine loaded beyond its cores a task's wall time stretches while its CPU time does not, so
 * the two together tell the page's own stalls from the machine's.
 */
export async function traceMainThread(session, page, fn) {
  await session.browser.startTracing(page, { categories: ['toplevel'] });
  let value;
  let buffer;
  try {
    value = await fn();
  } finally {
    buffer = await session.browser.stopTracing();
  }
  const events = JSON.parse(buffer.toString()).traceEvents ?? [];
  const main = new Set(events.filter((e) => e.name === 'thread_name' && e.args?.name === 'CrRendererMain').map((e) => `${e.pid}:${e.tid}`));
  const tasks = events
    .filter((e) => e.ph === 'X' && e.name === 'ThreadControllerImpl::RunTask' && main.has(`${e.pid}:${e.tid}`))
    .map((e) => ({ wall: e.dur / 1000, cpu: typeof e.tdur === 'number' ? e.tdur / 1000 : null }));
  return { value, tasks };
}

/**
 * The native CLI the tests compare with: $POMCHECK_BIN, else `release/pomcheck` under
 * $CARGO_TARGET_DIR (or `target/`), which `make test` builds first.
 */
export function cliBinary() {
  // Absolute, so that callers may run it with another working directory.
  const root = fileURLToPath(new URL('../..', import.meta.url));
  return path.resolve(root, process.env.POMCHECK_BIN ?? `${process.env.CARGO_TARGET_DIR ?? 'target'}/release/pomcheck`);
}

/**
 * Drops files on `selector` of `page` as a user would: a `drop` event whose DataTransfer holds
 * File objects built in the page from `files` = [{name, text}] (or {name, size} for a file of
 * `size` spaces, e.g. to try a size limit).
 */
export async function dropFiles(page, files, selector = 'body') {
  await page.evaluate(({ files, selector }) => {
    const dt = new DataTransfer();
    for (const f of files) dt.items.add(new File([f.text ?? ' '.repeat(f.size)], f.name, { type: 'text/plain' }));
    const target = document.querySelector(selector);
    for (const type of ['dragenter', 'dragover', 'drop']) {
      target.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, { files, selector });
}

/** Waits until the page's check is over: the Check button enabled, no run state in progress. */
export async function waitIdle(page, ms = 180000) {
  await page.waitForFunction(() => !document.getElementById('check-button').disabled
    && !/solving|loading|certifying/.test(document.getElementById('run-state').textContent), null, { timeout: ms });
}

/**
 * A new page of `session` at `path` whose start-up is over: the core has started (its status names
 * the version) and the page's own start-up (the model of the link or the default one, the
 * warm-up) is done, so what the test does next is not undone by it.
 */
export async function corePage(session, path = '') {
  const page = await openPage(session, path);
  await page.getByTestId('core-status').filter({ hasText: 'pomcheck' }).waitFor({ timeout: 30000 });
  await page.locator('[data-testid="core-status"][data-ready]').waitFor({ timeout: 60000 });
  return page;
}
