// Files the user drops or picks: what each one is (by its name), and how a set of them becomes a
// batch, as `pomcheck bench` pairs them — a model `NAME.prism|pm|drn|pomdp|json` with its
// properties `NAME.props` (else a `sketch.props` of the same drop, or the drop's one `.props`
// when it has one model), a `.pomdp` with its label
// sidecar `NAME.labels.json`; a model without properties takes the formulas typed in the batch's
// formula list (one a line). Only names are looked at here: the worker reads the files.
//
// Limits (checked before anything is read): MAX_BATCH_FILES files in one batch, MAX_MODEL_BYTES
// per model file. A 20 MB model (RockSample [7,8] as .pomdp is 18.9 MB) is read and parsed in the
// worker; the page keeps only the File handle and shows the text only up to SHOW_TEXT_BYTES.

export const MAX_BATCH_FILES = 1000;
export const MAX_MODEL_BYTES = 32 * 1024 * 1024;
export const SHOW_TEXT_BYTES = 1024 * 1024;
/** Models up to this size travel inside a row's link (compressed; see hash.js's OWN_LIMIT). */
export const LINK_MODEL_BYTES = 1024 * 1024;

const MODEL_EXT = ['prism', 'pm', 'drn', 'pomdp', 'json'];

/** `model`, `props`, `labels`, `formulas` (a `.txt`/`.ltl` list, one formula a line) or `other`. */
export function kindOf(name) {
  const lower = name.toLowerCase();
  if (lower.endsWith('.labels.json')) return 'labels';
  const ext = lower.includes('.') ? lower.slice(lower.lastIndexOf('.') + 1) : '';
  if (MODEL_EXT.includes(ext)) return 'model';
  if (ext === 'props') return 'props';
  if (ext === 'txt' || ext === 'ltl') return 'formulas';
  return 'other';
}

/** The file's name without its extension (and without `.labels` for a sidecar). */
export function stem(name) {
  const base = name.replace(/\.labels\.json$/i, '');
  return base === name ? name.replace(/\.[^.]*$/, '') : base;
}

/** `"18.9 MB"`. */
export function sizeText(bytes) {
  if (bytes < 1024) return `${bytes} B`;
  if (bytes < 1024 * 1024) return `${(bytes / 1024).toFixed(1)} KB`;
  return `${(bytes / 1024 / 1024).toFixed(1)} MB`;
}

/** Why a model file is refused before it is read, or null. */
export function refuseModel(file) {
  if (file.size > MAX_MODEL_BYTES) {
    return `${file.name} is ${sizeText(file.size)}: the page reads models of up to ${sizeText(MAX_MODEL_BYTES)} `
      + '(the command line has no such limit: pomcheck check FILE)';
  }
  return null;
}

/** The non-empty, non-comment lines of a formula list. */
export function formulaLines(text) {
  return text.split(/\r?\n/).map((l) => l.trim()).filter((l) => l && !l.startsWith('//') && !l.startsWith('#'));
}

/**
 * Groups `files` into `{ models: [{file, props, labels}], formulaFiles, refused, error }`: each
 * model with its property file and label sidecar (or null), the dropped formula lists, and the
 * files that play no part (with why). `error` is set, and nothing else, when the batch is over
 * the limits.
 */
export function groupFiles(files) {
  const list = [...files];
  if (list.length > MAX_BATCH_FILES) {
    return { models: [], formulaFiles: [], refused: [], error: `${list.length} files: a batch takes at most ${MAX_BATCH_FILES} files (run larger sets with pomcheck bench DIR)` };
  }
  const byKind = { model: [], props: [], labels: [], formulas: [], other: [] };
  for (const f of list) byKind[kindOf(f.name)].push(f);
  const props = new Map(byKind.props.map((f) => [stem(f.name), f]));
  const labels = new Map(byKind.labels.map((f) => [stem(f.name), f]));
  // One model and one property file: they go together whatever their names (the published
  // families pair `crypt4.prism` with `crypt.props`).
  const only = byKind.model.length === 1 && byKind.props.length === 1 ? byKind.props[0] : null;
  const sketch = props.get('sketch') ?? only;
  const models = byKind.model
    .slice()
    .sort((a, b) => a.name.localeCompare(b.name))
    .map((file) => ({ file, props: props.get(stem(file.name)) ?? sketch, labels: labels.get(stem(file.name)) ?? null }));
  const used = new Set(models.flatMap((m) => [m.props, m.labels]).filter(Boolean));
  const refused = [
    ...byKind.other.map((f) => ({ name: f.name, why: 'not a model, property, label or formula file' })),
    ...[...byKind.props, ...byKind.labels].filter((f) => !used.has(f) && models.length > 0)
      .map((f) => ({ name: f.name, why: 'no model of the same name' })),
  ];
  return { models, formulaFiles: byKind.formulas, refused, error: null };
}
