// The two uPlot charts of a check (bounds against time; the gap UB − LB on a log scale, the look of
// the paper's Figure 1) and the Monte Carlo chart (estimate against episodes with its 95% interval
// and the two bounds as lines, the paper's Figure 2). Data arrive at up to 25 progress messages a
// second; redraws are batched to one per animation frame.
import uPlot from '../vendor/uPlot.esm.js';

const LB = '#1a7f37';
const UB = '#cf222e';
const EST = '#0b5fff';
// At most this often while solving: each redraw repaints two canvases, and on a loaded machine
// that is tens of milliseconds of main-thread time.
const REDRAW_MS = 250;

function widthOf(el) { return Math.max(260, Math.floor(el.clientWidth || el.parentElement?.clientWidth || 400)); }

/** Tick labels with as many decimals as the tick spacing needs; milliseconds below 10 ms steps. */
function fmtSeconds(_u, values, _axis, _space, incr) {
  const ms = incr > 0 && incr < 0.01;
  const step = ms ? incr * 1000 : incr;
  const d = step > 0 ? Math.min(6, Math.max(0, Math.ceil(-Math.log10(step) - 1e-9))) : 2;
  return values.map((v) => (v == null ? '' : ms ? `${(v * 1000).toFixed(d)} ms` : `${v.toFixed(d)} s`));
}

/** The live bound plots. `update(progress)` appends a point; `reset()` clears. */
export class BoundPlots {
  constructor(boundEl, gapEl) {
    this.t = []; this.lb = []; this.ub = []; this.gap = [];
    this.frame = 0;
    const common = { height: 230, cursor: { drag: { x: true, y: false } }, legend: { live: true } };
    this.bounds = new uPlot({
      ...common,
      title: 'Lower and upper bound',
      width: widthOf(boundEl),
      scales: { x: { time: false }, y: { range: (_u, min, max) => [Math.max(0, Math.min(min, 0.95) - 0.05), Math.min(1, Math.max(max, 0.05) + 0.05)] } },
      axes: [{ label: 'time', values: fmtSeconds }, { label: 'probability' }],
      series: [{ label: 'time (s)' }, { label: 'lower', stroke: LB, width: 2 }, { label: 'upper', stroke: UB, width: 2 }],
      bands: [{ series: [2, 1], fill: 'rgba(11,95,255,0.08)' }],
    }, [[], [], []], boundEl);
    this.gapPlot = new uPlot({
      ...common,
      title: 'Gap UB − LB (log scale)',
      width: widthOf(gapEl),
      scales: { x: { time: false }, y: { distr: 3, log: 10 } },
      axes: [{ label: 'time', values: fmtSeconds }, { label: 'gap' }],
      series: [{ label: 'time (s)' }, { label: 'gap', stroke: '#6f42c1', width: 2 }],
    }, [[], []], gapEl);
    this.boundEl = boundEl; this.gapEl = gapEl;
  }

  reset() {
    clearTimeout(this.frame);
    this.frame = 0;
    this.t = []; this.lb = []; this.ub = []; this.gap = [];
    this.redraw();
  }

  /** Appends `{elapsed (s), lower, upper}`. */
  update(p) {
    this.t.push(p.elapsed); this.lb.push(p.lower); this.ub.push(p.upper);
    this.gap.push(Math.max(p.upper - p.lower, 1e-12));
    // One chart per frame, so no single task paints both.
    if (!this.frame) {
      this.frame = setTimeout(() => requestAnimationFrame(() => {
        this.bounds.setData([this.t, this.lb, this.ub]);
        requestAnimationFrame(() => {
          this.frame = 0;
          this.gapPlot.setData([this.t, this.gap]);
          this.boundEl.dataset.points = String(this.t.length);
        });
      }), REDRAW_MS);
    }
  }

  redraw() {
    this.bounds.setData([this.t, this.lb, this.ub]);
    this.gapPlot.setData([this.t, this.gap]);
    this.boundEl.dataset.points = String(this.t.length);
  }

  resize() {
    this.bounds.setSize({ width: widthOf(this.boundEl), height: 230 });
    this.gapPlot.setSize({ width: widthOf(this.gapEl), height: 230 });
  }
}

/** The Monte Carlo chart: `show(mc, lower, upper)` with mc.points = [{episodes, estimate, low, high}]. */
export class MonteCarloPlot {
  constructor(el) {
    this.el = el;
    this.plot = new uPlot({
      title: 'Monte Carlo estimate of Pr(b₀ ⊨ φ) under the policy',
      width: widthOf(el),
      height: 260,
      scales: { x: { time: false }, y: { range: (_u, min, max) => [Math.max(0, min - 0.05), Math.min(1, max + 0.05)] } },
      axes: [{ label: 'episodes' }, { label: 'probability' }],
      series: [
        { label: 'episodes' },
        { label: 'estimate', stroke: EST, width: 2 },
        { label: '95% low', stroke: 'rgba(11,95,255,0.4)', dash: [4, 4] },
        { label: '95% high', stroke: 'rgba(11,95,255,0.4)', dash: [4, 4] },
        { label: 'lower bound', stroke: LB, width: 1.5, dash: [8, 4] },
        { label: 'upper bound', stroke: UB, width: 1.5, dash: [8, 4] },
      ],
      bands: [{ series: [3, 2], fill: 'rgba(11,95,255,0.12)' }],
    }, [[], [], [], [], [], []], el);
  }

  show(mc, lower, upper) {
    const pts = mc.points;
    this.plot.setData([
      pts.map((p) => p.episodes), pts.map((p) => p.estimate), pts.map((p) => p.low), pts.map((p) => p.high),
      pts.map(() => lower), pts.map(() => upper),
    ]);
    this.el.dataset.points = String(pts.length);
  }

  resize() { this.plot.setSize({ width: widthOf(this.el), height: 260 }); }
}
