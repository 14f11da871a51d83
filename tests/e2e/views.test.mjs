// The page's views on hand-written data (no core involved): the automaton drawing (Graphviz in its
// own worker), the live bound plots, the rollout canvas for a grid, a two-agent grid and a bar chart,
// and the Monte Carlo plot. Screenshots go to target/screenshots/views-*.png.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startSession, openPage, screenshot, within } from './harness.mjs';

let session;
let page;
before(async () => {
  session = await startSession();
  page = await openPage(session, 'tests/e2e/fixtures/views.html');
});
after(async () => { await page?.close(); await session?.close(); });

const DOT = `digraph dra { rankdir=LR; node [shape=circle];
  init [shape=point]; init -> q0; q0 -> q0 [label="!a"]; q0 -> q1 [label="a"]; q1 [shape=doublecircle]; q1 -> q1 [label="true"]; }`;

test('the automaton is drawn by graphviz and a state can be highlighted', async () => {
  const nodes = await within(20000, page.evaluate(async (dot) => {
    const { renderAutomaton, highlightState } = await import('/www/views/automaton.js');
    const el = document.getElementById('automaton');
    await renderAutomaton(el, dot);
    highlightState(el, 1);
    return [...el.querySelectorAll('g.node')].map((n) => [n.querySelector('title').textContent, n.classList.contains('current')]);
  }, DOT), 'graphviz');
  assert.deepEqual(nodes.filter(([, cur]) => cur), [['q1', true]]);
  assert.ok(nodes.some(([name]) => name === 'q0'));
});

test('a bad DOT text is a readable error, not a hang', async () => {
  const message = await within(20000, page.evaluate(async () => {
    const { renderAutomaton } = await import('/www/views/automaton.js');
    try { await renderAutomaton(document.createElement('div'), 'digraph { a -> }'); return 'no error'; } catch (e) { return e.message; }
  }), 'graphviz');
  assert.match(message, /syntax error/i);
});

test('the bound plots take live points, the gap on a log scale', async () => {
  const points = await page.evaluate(async () => {
    const { BoundPlots } = await import('/www/views/plots.js');
    const plots = new BoundPlots(document.getElementById('bound-plot'), document.getElementById('gap-plot'));
    for (let i = 1; i <= 60; i++) {
      const t = i * 0.1;
      plots.update({ elapsed: t, lower: 0.875 * (1 - Math.exp(-t)), upper: 0.875 + 0.125 * Math.exp(-2 * t) });
    }
    const el = document.getElementById('bound-plot');
    for (let i = 0; i < 100 && el.dataset.points !== '60'; i++) await new Promise((ok) => setTimeout(ok, 20));
    return Number(el.dataset.points);
  });
  assert.equal(points, 60);
  assert.equal(await page.locator('#gap-plot canvas').count(), 1);
});

test('a long run is thinned but keeps its last point; gap ticks read at every magnitude', async () => {
  const out = await page.evaluate(async () => {
    const { BoundPlots, MAX_POINTS, fmtGapValue } = await import('/www/views/plots.js');
    const plots = new BoundPlots(document.getElementById('bound-plot'), document.getElementById('gap-plot'));
    const n = 15000; // a 10-minute run at 25 progress messages a second
    for (let i = 1; i <= n; i++) plots.update({ elapsed: i * 0.04, lower: 0.5 - 0.5 / i, upper: 0.5 + 1e-13 + 0.5 / i });
    plots.redraw();
    await new Promise((ok) => requestAnimationFrame(() => requestAnimationFrame(ok)));
    const el = document.getElementById('bound-plot');
    return {
      kept: plots.t.length, max: MAX_POINTS, lastT: plots.t.at(-1), lastLower: plots.lb.at(-1), received: Number(el.dataset.received),
      ticks: [1, 0.5, 0.01, 1e-3, 2e-5, 1e-13, 3e-13].map(fmtGapValue),
      drawn: JSON.parse(document.getElementById('gap-plot').dataset.ticks ?? '[[],[]]')[1],
    };
  });
  assert.ok(out.kept <= out.max && out.kept >= out.max / 2, JSON.stringify(out));
  assert.equal(out.lastT, 15000 * 0.04);
  assert.equal(out.lastLower, 0.5 - 0.5 / 15000);
  assert.equal(out.received, 15000);
  assert.deepEqual(out.ticks, ['1', '0.5', '0.01', '1e-3', '2e-5', '1e-13', '3e-13']);
  const labelled = out.drawn.filter(Boolean);
  assert.ok(labelled.length >= 2 && labelled.every((t) => /^(\d+(\.\d+)?|\de-\d+)$/.test(t) && t !== '0'), JSON.stringify(out.drawn));
  assert.ok(labelled.includes('1e-3') || labelled.includes('1e-4'), JSON.stringify(out.drawn));
  assert.ok(!labelled.includes('10'), `the gap axis goes above 1: ${JSON.stringify(out.drawn)}`);
});

test('the rollout view draws a grid heat map, two agents, and a bar chart', async () => {
  const steps = await page.evaluate(async () => {
    const { drawStep } = await import('/www/views/rollout.js');
    const n = 3;
    const positions = [];
    for (let y = 1; y <= n; y++) for (let x = 1; x <= n; x++) positions.push([[x, y]]);
    positions.push(null);
    const grid = { width: n, height: n, agents: ['agent'], positions, cells: [{ x: 3, y: 3, label: 'A' }, { x: 1, y: 3, label: 'B' }, { x: 2, y: 2, label: 'C' }] };
    const ep = { steps: [{ model_state: 4, automaton_state: 0, belief: [[4, 0.5], [1, 0.2], [3, 0.2], [9, 0.1]] }] };
    drawStep(document.getElementById('grid'), ep, 0, grid, null);
    const dpos = [];
    for (let d = 0; d < 9; d++) for (let a = 0; a < 9; a++) dpos.push([[d % 3 + 1, Math.floor(d / 3) + 1], [a % 3 + 1, Math.floor(a / 3) + 1]]);
    const drone = { width: 3, height: 3, agents: ['drone', 'agent'], positions: dpos, cells: [{ x: 1, y: 1, label: 'A' }, { x: 3, y: 3, label: 'B' }] };
    const dep = { steps: [{ model_state: 5, automaton_state: 0, belief: [[5, 0.4], [7, 0.3], [8, 0.3]] }] };
    drawStep(document.getElementById('drone'), dep, 0, drone, null);
    const bars = { steps: [{ model_state: 1, automaton_state: 0, belief: [[0, 0.15], [1, 0.85]] }] };
    drawStep(document.getElementById('bars'), bars, 0, null, ['tiger-left', 'tiger-right']);
    return ['grid', 'drone', 'bars'].map((id) => document.getElementById(id).dataset.step);
  });
  assert.deepEqual(steps, ['0', '0', '0']);
});

test('the Monte Carlo plot shows the estimate, its interval and the bounds', async () => {
  const points = await page.evaluate(async () => {
    const { MonteCarloPlot } = await import('/www/views/plots.js');
    const plot = new MonteCarloPlot(document.getElementById('mc-plot'));
    const pts = [];
    let wins = 0;
    for (let n = 1; n <= 400; n++) {
      wins += (n * 7919) % 8 !== 0 ? 1 : 0;
      const p = wins / n;
      const h = 1.96 * Math.sqrt(p * (1 - p) / n);
      if (n % 10 === 0) pts.push({ episodes: n, estimate: p, low: Math.max(0, p - h), high: Math.min(1, p + h) });
    }
    plot.show({ points: pts }, 0.874, 0.8752);
    return Number(document.getElementById('mc-plot').dataset.points);
  });
  assert.equal(points, 40);
  await screenshot(page, 'views-fixtures');
  assert.deepEqual(page.errors, []);
});
