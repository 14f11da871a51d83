// Benchmark (not a test): model checks the 55 Dwyer–Avrunin–Corbett specification patterns
// (../shared/reference/dac-patterns.ltl) on one model, each at the same work budget, and prints
// one row per pattern (certified bounds, gap, where the lower bound comes from, wall time) and the
// command that made the table.
//   node scripts/dac-sweep.mjs [model] [p0,p1,…] [extra CLI args…]
// The patterns' propositions p0…p5 are replaced, in order, by the names given; the default is
// gridworld:3 with its labels A, B, C and three more (D the bottom row, E the top row, Z the left
// column). Needs target/release/pomcheck (cargo build --release).
import { execFileSync } from 'node:child_process';
import { readFileSync, existsSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const cli = path.join(root, 'target/release/pomcheck');
const patterns = path.resolve(root, '../shared/reference/dac-patterns.ltl');
const args = process.argv.slice(2);
const model = args[0] ?? 'gridworld:3';
const names = (args[1] ?? 'A,B,C,D,E,Z').split(',');
const extra = args.length > 2 ? args.slice(2)
  : ['--label', 'D=0,1,2', '--label', 'E=6,7,8', '--label', 'Z=0,3,6'];
const budget = ['--max-backups', '3000', '--precision', '1e-3'];
if (!existsSync(cli)) throw new Error(`${cli} is missing: cargo build --release`);

const substitute = (f) => f.replace(/p([0-9])/g, (m, i) => names[Number(i)] ?? m);
const lines = readFileSync(patterns, 'utf8').split('\n').map((l) => l.trim()).filter(Boolean);
console.log(`command: node scripts/dac-sweep.mjs ${model} ${names.join(',')} ${extra.join(' ')}`);
console.log(`each:    pomcheck check ${model} PATTERN ${extra.join(' ')} ${budget.join(' ')} --json`);
console.log('| # | pattern | lower | upper | gap | lower bound from | s |');
console.log('|---|---|---|---|---|---|---|');
let failed = 0;
for (const [i, line] of lines.entries()) {
  const formula = substitute(line);
  const t0 = process.hrtime.bigint();
  let row;
  try {
    const out = execFileSync(cli, ['check', model, formula, ...extra, ...budget, '--json'],
      { encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], maxBuffer: 1 << 28 });
    const r = JSON.parse(out);
    const s = Number(process.hrtime.bigint() - t0) / 1e9;
    row = [r.lower.toFixed(6), r.upper.toFixed(6), (r.upper - r.lower).toExponential(1), r.lower_source, s.toFixed(2)];
  } catch (e) {
    failed += 1;
    row = ['error', '', '', String(e.stderr ?? e.message).split('\n')[0], ''];
  }
  console.log(`| ${i + 1} | \`${formula.replace(/\|/g, '\\|')}\` | ${row.join(' | ')} |`);
}
console.log(`${lines.length} patterns, ${failed} failed`);
