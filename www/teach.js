// Teaching: assignment links and grading a folder of submissions.
//
// An assignment is the page's ordinary link (model — a pasted or uploaded one travels inside it,
// compressed, as hash.js does — formula and solver settings) plus the task:
// `task=threshold&theta=0.75` ("submit a controller worth at least θ") or `task=best` ("find the
// best controller you can"), `show=1` when the optimum's certified bounds are shown, `note=…`
// the teacher's instructions. Opened, the page shows the task and grades what the student submits
// with the core's rule (the worker's `grade_start`/`grade`: pipeline::evaluate's Grader and
// verdict, never a rule of the page's own). Nothing leaves the browser.
//
// Grading a folder: the files are graded in the order `pomcheck evaluate --policy DIR` reads a
// directory — by their path inside it, compared as bytes, hidden files (a path part starting
// with `.`) skipped — and named `DIR/path/inside` (the folder picker's webkitRelativePath), so
// the rows are the command line's when it is run from the folder's parent.

/** The task fields of the hash → `{kind, theta, show, note, error}` (null without a task). */
export function readTask(hash = location.hash) {
  const params = new URLSearchParams(hash.replace(/^#/, ''));
  const kind = params.get('task');
  if (!kind) return null;
  const task = { kind, theta: null, show: params.get('show') === '1', note: params.get('note') ?? '', error: null };
  if (kind === 'threshold') {
    const raw = params.get('theta') ?? '';
    const theta = Number(raw);
    if (raw.trim() === '' || !Number.isFinite(theta)) task.error = `the link's threshold '${raw}' is not a number`;
    else if (theta < 0 || theta > 1) task.error = `the link's threshold ${raw} is not in [0, 1] (it bounds a probability)`;
    task.theta = Number.isFinite(theta) ? theta : null;
  } else if (kind !== 'best') {
    task.error = `unknown task '${kind}' in the link (expected threshold or best)`;
  }
  return task;
}

/** The task's hash fields. */
export function taskFields(task) {
  return {
    task: task.kind,
    theta: task.kind === 'threshold' ? String(task.theta) : undefined,
    show: task.show ? '1' : undefined,
    note: task.note ? task.note : undefined,
  };
}

/** A threshold typed by a person: `{theta}` or `{error}` (empty: no threshold). */
export function parseThreshold(text) {
  const t = text.trim();
  if (!t) return { theta: null };
  const theta = Number(t);
  if (!Number.isFinite(theta)) return { error: `the threshold '${t}' is not a number` };
  if (theta < 0 || theta > 1) return { error: `the threshold ${t} is not in [0, 1]: it bounds a probability` };
  return { theta };
}

/** The task in one sentence. */
export function describeTask(task, formula, modelName) {
  const what = task.kind === 'threshold'
    ? `Submit a finite-state controller that satisfies φ = ${formula} on ${modelName} with probability at least θ = ${task.theta}.`
    : `Find the best controller you can: one that satisfies φ = ${formula} on ${modelName} with as high a probability as possible.`;
  return `${what}${task.note ? `\n${task.note}` : ''}`;
}

/** Whether `path` (a/b/c) has a hidden part. */
function hidden(path) {
  return path.split('/').some((part) => part.startsWith('.'));
}

const bytewise = (a, b) => (a < b ? -1 : a > b ? 1 : 0);

/**
 * The files to grade, `[{name, file}]`: a folder's files (those with a webkitRelativePath) by
 * their path, hidden ones skipped; files picked one by one in name order after them.
 */
export function gradeFiles(files) {
  const list = [...files].map((file) => ({ name: file.webkitRelativePath || file.name, file, folder: !!file.webkitRelativePath }));
  const folder = list.filter((f) => f.folder && !hidden(f.name)).sort((a, b) => bytewise(a.name, b.name));
  const loose = list.filter((f) => !f.folder && !hidden(f.name)).sort((a, b) => bytewise(a.name, b.name));
  return [...folder, ...loose];
}

/** The command line's columns, in order (docs/controller-format.md, "Grading"). */
export const GRADE_COLUMNS = ['file', 'verdict', 'lower', 'upper', 'exact', 'kind', 'nodes', 'chain_states', 'chain_transitions', 'error'];
