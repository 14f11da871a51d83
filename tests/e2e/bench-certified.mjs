// Benchmark (not a test): one check at the page's defaults (SARSOP, precision 1e-3, timeout 60 s)
// in headless Chromium's worker, then its certificate: the certified bounds on φ, the controller
// behind the lower one, and the wall times. Prints a line and the command that made it.
//   node tests/e2e/bench-certified.mjs [spec] [formula]
// Needs www/pkg (bash scripts/build-wasm.sh).
import os from 'node:os';
import { startSession, within } from './harness.mjs';

const [spec = 'drone:7:unrestricted', formula = 'G !det & GF b'] = process.argv.slice(2);
const session = await startSession();
try {
  const page = await session.browser.newPage();
  await page.goto(`${session.base}?nowarm`);
  await page.getByTestId('core-status').and(page.locator('[data-ready]')).waitFor({ timeout: 60000 });
  const r = await within(600000, page.evaluate(async ([spec, formula]) => {
    const { request } = window.pomcheck;
    await request('load_model', { source: { kind: 'builtin', spec } });
    const t0 = performance.now();
    const check = await request('check', { formula, solver: 'sarsop', precision: 1e-3, timeout_ms: 60000 });
    const t1 = performance.now();
    const cert = await request('certify');
    return { check: check.progress, cert, checkMs: t1 - t0, certifyMs: performance.now() - t1 };
  }, [spec, formula]), 'browser check');
  console.log(`\n${spec} '${formula}' in the browser (load ${os.loadavg()[0].toFixed(2)}): certified [${r.cert.lower}, ${r.cert.upper}] by '${r.cert.source}'`
    + ` (chain ${r.cert.chain_states} states); solver stopped '${r.check.reason}' after ${r.check.backups} backups;`
    + ` check ${(r.checkMs / 1000).toFixed(2)} s (certificate included), certify request ${(r.certifyMs / 1000).toFixed(2)} s`);
  console.log(`command: node tests/e2e/bench-certified.mjs '${spec}' '${formula}'`);
} finally {
  await session.close();
}
