// The two uPlot charts of a check (bounds against time; the gap UB − LB on a log scale, the look of
// the paper's Figure 1) and the Monte Carlo chart (estimate against episodes with its 95% interval
// and the two bounds as lines, the paper's Figure 2). Data arrive at up to 25 progress messages a
// second; redraws are batched to one per animation frame.
//
// Reading right at every scale: a run of one or two progress points draws them as marks, and the
// last bounds as dashed lines across the whole plot, so a check done in one slice still shows
// where its bounds are; the gap axis labels its ticks `1e-13`-style below 0.01 (uPlot's default
// prints them all as `0`); a long run keeps at most MAX_POINTS points per series by dropping
// every other old point when it reaches the cap (halving the density, never the last point), so
// a 10-minute run costs a redraw what a 1-minute one does.
import uPlot from '../vendor/uPlot.esm.js';

const LB = '#1a7f37';
const UB = '#cf222e';
const EST = '#0b5fff';
// At most this often while solving: each redraw repaints two canvases, and on a loaded machine
// that is tens of milliseconds of main-thread time.
const REDRAW_MS = 250;
/** The most points a bound plot keeps; beyond, old points are thinned to every other one. */
export const MAX_POINTS = 1200;
/** Runs with at most this many points draw a mark at each. */
const FEW_POINTS = 12;
/** A gap of 0 cannot be drawn on a log scale: it is drawn here. */
const GAP_FLOOR = 1e-16;

function widthOf(el) { return Math.max(260, Math.floor(el.clientWidth || el.parentElement?.clientWidth || 400)); }

/** Tick labels with as many decimals as the tick spacing needs; milliseconds below 10 ms steps. */
function fmtSeconds(_u, values, _axis, _space, incr) {
  const ms = incr > 0 && incr < 0.01;
  const step = ms ? incr * 1000 : incr;
  const d = step > 0 ? Math.min(6, Math.max(0, Math.ceil(-Math.log10(step) - 1e-9))) : 2;
  return values.map((v) => (v == null ? '' : ms ? `${(v * 1000).toFixed(d)} ms` : `${v.toFixed(d)} s`));
}

/** A probability-scale tick: `1`, `0.5`, `0.01`; below 0.01 `1e-13`, `5e-7`. */
export function fmtGapValue(v) {
  if (v == null || !Number.isFinite(v) || v <= 0) return '';
  if (v >= 0.01) return String(Number(v.toPrecision(3)));
  let e = Math.floor(Math.log10(v) + 1e-9);
  let m = Math.round(v / 10 ** e);
  if (m >= 10) { m = 1; e += 1; }
  return `${m}e${e}`;
}

function fmtGap(_u, values) { return values.map(fmtGapValue); }

/**
 * A uPlot plugin: the last value of every series as a dashed line across the plot, in the
 * series' colour; and the axis tick labels of the last draw in `el.dataset.ticks` (JSON, per
 * axis), which the tests read (uPlot draws them on the canvas).
 */
function lastValuePlugin(el) {
  return {
    hooks: {
      draw: (u) => {
        const { ctx } = u;
        const n = u.data[0].length;
        if (n > 0) {
          ctx.save();
          ctx.setLineDash([6, 4]);
          ctx.lineWidth = 1;
          for (let si = 1; si < u.series.length; si++) {
            const v = u.data[si][n - 1];
            if (v == null || !u.series[si].show) continue;
            const y = Math.round(u.valToPos(v, u.series[si].scale, true)) + 0.5;
            ctx.strokeStyle = u.series[si].stroke();
            ctx.beginPath();
            ctx.moveTo(u.bbox.left, y);
            ctx.lineTo(u.bbox.left + u.bbox.width, y);
            ctx.stroke();
          }
          ctx.restore();
        }
        el.dataset.ticks = JSON.stringify(u.axes.map((a) => (a._values ?? []).map(String)));
      },
    },
  };
}

/** Whole decades around the gaps, never above 1 (a gap is a difference of probabilities). */
function gapRange(_u, min, max) {
  const lo0 = Math.floor(Math.log10(min > 0 ? min : GAP_FLOOR));
  let hi = Math.min(0, Math.ceil(Math.log10(max > 0 ? max : 1)));
  if (hi < 0 && 10 ** hi <= max) hi += 1; // a gap of exactly 1e-12 is not drawn on the edge
  let lo = lo0;
  if (hi <= lo) { lo = hi - 1; if (lo0 < lo) lo = lo0; }
  if (hi <= lo) hi = lo + 1;
  return [10 ** lo, 10 ** hi];
}

const fewPoints = (u) => u.data[0].length <= FEW_POINTS;
/** The x range: from 0 to a little past the last time (a one-point run is not on the edge). */
const timeRange = (_u, _min, max) => [0, max > 0 ? max * 1.05 : 0.001];

/** The live bound plots. `update(progress)` appends a point; `reset()` clears. */
export class BoundPlots {
  constructor(boundEl, gapEl) {
    this.t = []; this.lb = []; this.ub = []; this.gap = [];
    this.received = 0; this.stride = 1; this.provisional = false;
    this.frame = 0;
    const common = { height: 230, cursor: { drag: { x: true, y: false } }, legend: { live: true } };
    this.bounds = new uPlot({
      ...common,
      title: 'Lower and upper bound',
      width: widthOf(boundEl),
      scales: { x: { time: false, range: timeRange }, y: { range: (_u, min, max) => [Math.max(0, Math.min(min, 0.95) - 0.05), Math.min(1, Math.max(max, 0.05) + 0.05)] } },
      axes: [{ label: 'time', values: fmtSeconds }, { label: 'probability' }],
      series: [{ label: 'time (s)' },
        { label: 'lower', stroke: LB, width: 2, points: { show: fewPoints, size: 8, fill: LB } },
        { label: 'upper', stroke: UB, width: 2, points: { show: fewPoints, size: 8, fill: UB } }],
      bands: [{ series: [2, 1], fill: 'rgba(11,95,255,0.08)' }],
      plugins: [lastValuePlugin(boundEl)],
    }, [[], [], []], boundEl);
    this.gapPlot = new uPlot({
      ...common,
      title: 'Gap UB − LB (log scale)',
      width: widthOf(gapEl),
      scales: { x: { time: false, range: timeRange }, y: { distr: 3, log: 10, range: gapRange } },
      axes: [{ label: 'time', values: fmtSeconds }, { label: 'gap', values: fmtGap, size: 56 }],
      series: [{ label: 'time (s)' }, { label: 'gap', stroke: '#6f42c1', width: 2, points: { show: fewPoints, size: 8, fill: '#6f42c1' } }],
      plugins: [lastValuePlugin(gapEl)],
    }, [[], []], gapEl);
    this.boundEl = boundEl; this.gapEl = gapEl;
  }

  reset() {
    clearTimeout(this.frame);
    this.frame = 0;
    this.t = []; this.lb = []; this.ub = []; this.gap = [];
    this.received = 0;
    this.stride = 1;
    this.provisional = false;
    this.redraw();
  }

  /**
   * Appends `{elapsed (s), lower, upper}`. Every `stride`-th point is kept; the others replace
   * each other as the provisional last point, so the last progress is always drawn. At
   * MAX_POINTS the kept points are thinned to every other one and the stride doubles.
   */
  update(p) {
    const gap = Math.max(p.upper - p.lower, GAP_FLOOR);
    if (this.provisional) { this.t.pop(); this.lb.pop(); this.ub.pop(); this.gap.pop(); }
    this.t.push(p.elapsed); this.lb.push(p.lower); this.ub.push(p.upper); this.gap.push(gap);
    this.received += 1;
    this.provisional = this.received % this.stride !== 0;
    if (this.t.length > MAX_POINTS) {
      const keep = (a) => a.filter((_, i) => i % 2 === 0 || i === a.length - 1);
      this.t = keep(this.t); this.lb = keep(this.lb); this.ub = keep(this.ub); this.gap = keep(this.gap);
      this.stride *= 2;
      this.provisional = false;
    }
    // One chart per frame, so no single task paints both.
    if (!this.frame) {
      this.frame = setTimeout(() => requestAnimationFrame(() => {
        this.bounds.setData([this.t, this.lb, this.ub]);
        requestAnimationFrame(() => {
          this.frame = 0;
          this.gapPlot.setData([this.t, this.gap]);
          this.boundEl.dataset.points = String(this.t.length);
          this.boundEl.dataset.received = String(this.received);
        });
      }), REDRAW_MS);
    }
  }

  redraw() {
    this.bounds.setData([this.t, this.lb, this.ub]);
    this.gapPlot.setData([this.t, this.gap]);
    this.boundEl.dataset.points = String(this.t.length);
    this.boundEl.dataset.received = String(this.received);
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
