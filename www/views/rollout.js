// The rollout view: one simulated episode of the policy, drawn step by step on a canvas.
// Grid domains (a `layout` from the core: grid size, each state's agent positions, labelled cells):
// the grid with its labels, the true positions as discs, and the belief as a heat map per agent
// (the marginal probability of each cell). Other models: a bar chart of the belief's top states.
const HEAT = [[11, 95, 255], [230, 120, 0]];
const TOP = 10;

/** Draws step `t` of `episode` on `canvas`; `layout` may be null. */
export function drawStep(canvas, episode, t, layout, names) {
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const step = episode.steps[t];
  if (layout) drawGrid(ctx, canvas, step, layout);
  else drawBars(ctx, canvas, step, names);
  canvas.dataset.step = String(t);
}

function drawGrid(ctx, canvas, step, layout) {
  const { width: w, height: h } = layout;
  const pad = 24;
  const size = Math.min((canvas.width - 2 * pad) / w, (canvas.height - 2 * pad) / h);
  const ox = (canvas.width - size * w) / 2;
  const oy = (canvas.height - size * h) / 2;
  const cell = (x, y) => [ox + (x - 1) * size, oy + (h - y) * size]; // 1-based, y up
  const agents = layout.agents?.length ?? 1;
  // Belief marginals per agent.
  const mass = [];
  for (let k = 0; k < agents; k++) mass.push(new Float64Array(w * h));
  let terminal = 0;
  for (const [s, p] of step.belief) {
    const pos = layout.positions[s];
    if (!pos) { terminal += p; continue; }
    for (let k = 0; k < agents && k < pos.length; k++) {
      const [x, y] = pos[k];
      mass[k][(y - 1) * w + (x - 1)] += p;
    }
  }
  ctx.strokeStyle = '#d0d7de';
  ctx.lineWidth = 1;
  for (let y = 1; y <= h; y++) {
    for (let x = 1; x <= w; x++) {
      const [px, py] = cell(x, y);
      ctx.fillStyle = '#fff';
      ctx.fillRect(px, py, size, size);
      for (let k = agents - 1; k >= 0; k--) {
        const m = mass[k][(y - 1) * w + (x - 1)];
        if (m <= 0) continue;
        const [r, g, b] = HEAT[k % HEAT.length];
        ctx.fillStyle = `rgba(${r},${g},${b},${Math.min(1, 0.08 + 0.92 * Math.sqrt(m))})`;
        ctx.fillRect(px, py, size, size);
      }
      ctx.strokeRect(px, py, size, size);
    }
  }
  ctx.font = `${Math.max(10, Math.floor(size * 0.32))}px ui-monospace, monospace`;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  for (const { x, y, label } of layout.cells ?? []) {
    const [px, py] = cell(x, y);
    ctx.fillStyle = '#1f2328';
    ctx.strokeStyle = '#1f2328';
    ctx.lineWidth = 2;
    ctx.strokeRect(px + 2, py + 2, size - 4, size - 4);
    ctx.fillText(label, px + size / 2, py + size * 0.22);
  }
  // RockSample: each rock as a disc filled by its probability of being good under the belief,
  // labelled with its number and (small) its true state.
  if (layout.rocks?.length) {
    const good = new Float64Array(layout.rocks.length);
    // rock_bits[s]: bit k set when rock k is good in state s; null off the grid.
    const bit = (mask, k) => ((mask >>> k) & 1) === 1;
    for (const [s, p] of step.belief) {
      const mask = layout.rock_bits[s];
      if (mask !== null && mask !== undefined) for (let k = 0; k < good.length; k++) if (bit(mask, k)) good[k] += p;
    }
    const mask = layout.rock_bits[step.model_state];
    const truth = mask === null || mask === undefined ? [] : layout.rocks.map((_, k) => bit(mask, k));
    layout.rocks.forEach(([x, y], k) => {
      const [px, py] = cell(x, y);
      const r = size * 0.3;
      const cx = px + size / 2;
      const cy = py + size * 0.42;
      ctx.beginPath();
      ctx.arc(cx, cy, r, 0, 2 * Math.PI);
      ctx.fillStyle = `rgba(26,127,55,${0.1 + 0.8 * good[k]})`;
      ctx.fill();
      ctx.lineWidth = 1.5;
      ctx.strokeStyle = '#1a7f37';
      ctx.stroke();
      ctx.fillStyle = '#1f2328';
      ctx.font = `bold ${Math.max(9, Math.floor(size * 0.22))}px system-ui, sans-serif`;
      ctx.fillText(`R${k + 1}`, cx, cy);
      ctx.font = `${Math.max(8, Math.floor(size * 0.16))}px system-ui, sans-serif`;
      ctx.fillText(`${(100 * good[k]).toFixed(0)}%${truth.length ? ` · ${truth[k] ? 'good' : 'bad'}` : ''}`, cx, py + size * 0.88);
    });
  }
  const truePos = layout.positions[step.model_state];
  if (truePos) {
    truePos.forEach(([x, y], k) => {
      const [px, py] = cell(x, y);
      const [r, g, b] = HEAT[k % HEAT.length];
      ctx.beginPath();
      ctx.arc(px + size / 2, py + size * 0.6, size * 0.2, 0, 2 * Math.PI);
      ctx.fillStyle = '#fff';
      ctx.fill();
      ctx.lineWidth = 3;
      ctx.strokeStyle = `rgb(${r},${g},${b})`;
      ctx.stroke();
    });
  }
  ctx.fillStyle = '#656d76';
  ctx.font = '12px system-ui, sans-serif';
  ctx.textAlign = 'left';
  const legend = (layout.agents ?? ['agent']).map((a, k) => `${a}: ${k === 0 ? 'blue' : 'orange'}`).join('   ');
  const rocks = layout.rocks?.length ? '   rock: P(good) under the belief · true state' : '';
  ctx.fillText(`${legend}   ○ true position${rocks}${terminal > 0 ? `   terminal: ${(100 * terminal).toFixed(1)}%` : ''}`, 6, canvas.height - 10);
}

function drawBars(ctx, canvas, step, names) {
  const top = [...step.belief].sort((a, b) => b[1] - a[1]).slice(0, TOP);
  const left = 150;
  const barH = Math.min(28, (canvas.height - 40) / TOP);
  ctx.font = '12px ui-monospace, monospace';
  ctx.textBaseline = 'middle';
  ctx.fillStyle = '#1f2328';
  ctx.fillText(`belief: top ${top.length} of ${step.belief.length} states with mass`, 6, 12);
  top.forEach(([s, p], i) => {
    const y = 28 + i * barH;
    const name = names?.[s] ?? `s${s}`;
    ctx.textAlign = 'right';
    ctx.fillStyle = s === step.model_state ? '#cf222e' : '#1f2328';
    ctx.fillText(name.length > 18 ? `${name.slice(0, 17)}…` : name, left - 8, y + barH / 2);
    ctx.fillStyle = s === step.model_state ? '#cf222e' : '#0b5fff';
    ctx.fillRect(left, y + 3, (canvas.width - left - 60) * p, barH - 6);
    ctx.textAlign = 'left';
    ctx.fillStyle = '#1f2328';
    ctx.fillText(p.toFixed(3), left + (canvas.width - left - 60) * p + 4, y + barH / 2);
  });
}

/** Writes a hint on an empty canvas. */
export function drawPlaceholder(canvas, text) {
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = '#656d76';
  ctx.font = '14px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.fillText(text, canvas.width / 2, canvas.height / 2);
}

/** A one-line text description of step `t`. */
export function describeStep(episode, t, names) {
  const s = episode.steps[t];
  const n = (list, i) => (i === null || i === undefined ? '—' : (list?.[i] ?? String(i)));
  return `step ${t}/${episode.steps.length - 1}: state ${n(names.states, s.model_state)}, automaton ${s.automaton_state === null ? 'done' : `q${s.automaton_state}`}`
    + `, action ${n(names.actions, s.action)}, observation ${n(names.observations, s.observation)}`
    + (s.node !== null && s.node !== undefined ? `, controller node ${s.node}` : '')
    + (t === episode.steps.length - 1 ? `\nepisode ${episode.satisfied ? 'satisfies' : 'does not satisfy'} φ` : '');
}
