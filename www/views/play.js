// The play view: the student is the agent. It draws what the agent knows at the last step of a
// played episode (the core's `play` reply, src/service/play.rs): the belief as the rollout
// view's heat map, the observation just received, the belief over automaton states, and a row
// per action with its certified bounds on Pr^max(φ) from here — the lower bound as an exact
// fraction where the core has one, else rounded down, the upper bound rounded up (the core
// prints both; the page never rounds a bound itself). The true state stays hidden until the
// episode ends (or the student asks to see it).
import { drawStep } from './rollout.js';

const name = (list, i) => (i === null || i === undefined ? '—' : (list?.[i] ?? String(i)));

/** `q0 (50%), q2 (50%)`. */
function automatonText(belief) {
  return belief.map(([q, p]) => `q${q}${belief.length > 1 ? ` (${(100 * p).toFixed(p < 0.01 ? 2 : 0)}%)` : ''}`).join(', ');
}

/**
 * Draws `reply` into the play panel's elements `ui` ({canvas, status, options, value, ending,
 * history, means, hintText}); `onAction(name)` is called when the student picks an action.
 * `reveal`: draw the true state too (always once the episode has ended).
 */
export function renderPlay(ui, reply, { names, layout, reveal, hint, onAction }) {
  const steps = reply.steps;
  const t = steps.length - 1;
  const last = steps[t];
  const ended = reply.ending !== null;
  const show = reveal || ended;
  // The rollout view draws a step: without the true state unless it is revealed.
  drawStep(ui.canvas, { steps: steps.map((s) => (show ? s : { ...s, model_state: null })) }, t, layout, names.states);
  const prev = t > 0 ? steps[t - 1] : null;
  const seen = prev
    ? `You played ${name(names.actions, prev.action)} and observed ${name(names.observations, last.observation)}.`
    : 'The episode starts: you have observed nothing yet; the belief is the initial one.';
  const truth = show ? ` The true state is ${name(names.states, last.model_state)}, the automaton in q${last.automaton_state}.` : '';
  ui.status.textContent = `Step ${t}. ${seen}\nThe automaton is in ${automatonText(last.automaton_belief)} as far as you can tell.${truth}`;
  ui.status.dataset.step = String(t);
  const body = ui.options.tBodies[0];
  body.innerHTML = '';
  const suggested = new Set(hint ? reply.controller_choice.filter(([, p]) => p > 0).map(([a]) => a) : []);
  for (const o of reply.options) {
    const tr = body.insertRow();
    tr.dataset.action = o.name;
    if (suggested.has(o.name)) tr.className = 'suggested';
    tr.insertCell().textContent = o.name;
    const lo = tr.insertCell();
    lo.textContent = o.lower_exact ?? o.lower_text;
    if (o.lower_exact) {
      lo.className = 'exact';
      lo.title = `exactly ${o.lower_exact} (certified: at least ${o.lower_text})`;
    } else {
      lo.title = `certified, rounded down (${o.lower})`;
    }
    lo.dataset.testid = 'play-lower';
    const hi = tr.insertCell();
    hi.textContent = o.upper_text;
    hi.title = `certified, rounded up (${o.upper})`;
    const cell = tr.insertCell();
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = `play ${o.name}`;
    b.dataset.testid = 'play-action';
    b.dataset.action = o.name;
    b.addEventListener('click', () => onAction(o.name));
    cell.append(b);
  }
  ui.options.hidden = ended;
  ui.value.textContent = ended ? ''
    : `From here, Pr^max(φ | what you have seen) lies in [${reply.value_exact ?? reply.value_text[0]}, ${reply.value_text[1]}]: the best action's bounds.`;
  ui.means.textContent = `At least: ${reply.lower_means} At most: ${reply.upper_means}`;
  ui.hintText.hidden = !hint || ended || !reply.controller_choice.length;
  if (hint && reply.controller_choice.length) {
    const choice = reply.controller_choice;
    ui.hintText.textContent = choice.length === 1
      ? `The controller would play ${choice[0][0]}${last.node !== null && last.node !== undefined ? ` (it is in node ${last.node})` : ''}.`
      : `The controller would pick at random: ${choice.map(([a, p]) => `${a} with probability ${+p.toFixed(4)}`).join(', ')}.`;
  }
  ui.ending.hidden = !ended;
  if (ended) {
    const e = reply.ending;
    ui.ending.className = `ending ${e.kind === 'cut' ? 'cut' : e.satisfied ? 'satisfied' : 'violated'}`;
    ui.ending.dataset.kind = e.kind;
    ui.ending.dataset.satisfied = String(e.satisfied);
    const verdict = e.kind === 'cut' ? 'Undecided' : e.satisfied ? 'Satisfied' : 'Violated';
    ui.ending.textContent = `${verdict} — ${e.reason}.`;
  }
  ui.history.innerHTML = '';
  steps.forEach((s, k) => {
    if (k === 0) return;
    const li = document.createElement('li');
    const by = steps[k - 1].by === 'controller' ? ' (controller)' : '';
    li.textContent = `${name(names.actions, steps[k - 1].action)}${by} → ${name(names.observations, s.observation)}`;
    ui.history.append(li);
  });
}
