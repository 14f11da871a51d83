// Shareable state: model, formula and settings in the URL hash, as URL-encoded key=value pairs
// (`#model=rocksample:5:3&formula=F%20good&solver=sarsop&precision=0.001&timeout_ms=60000`).
// A pasted or uploaded model travels in the hash too: `model=custom&own=…`, where `own` is the
// model text (any format: .pomdp, JSON, PRISM, DRN), its labels, its properties, its file name
// and the values given to a PRISM program's undefined constants (`N=6,R=2`) as JSON, compressed with the browser's CompressionStream
// (deflate-raw) and written in base64url; links longer than OWN_LIMIT characters are not made.

/** The longest `own` field we put in a link (Chromium accepts 2 MB URLs; mail clients less). */
export const OWN_LIMIT = 100_000;

/** The fields present in the current hash (numbers parsed). */
export function readHash(hash = location.hash) {
  const params = new URLSearchParams(hash.replace(/^#/, ''));
  const out = {};
  for (const key of ['model', 'formula', 'solver', 'own']) if (params.has(key)) out[key] = params.get(key);
  for (const key of ['precision', 'timeout_ms', 'max_backups']) {
    const v = Number(params.get(key));
    if (params.has(key) && Number.isFinite(v) && v > 0) out[key] = v;
  }
  return out;
}

/** Replaces the hash (without a history entry per check). */
export function writeHash(fields) {
  const params = new URLSearchParams();
  for (const [k, v] of Object.entries(fields)) if (v !== undefined) params.set(k, String(v));
  history.replaceState(null, '', `#${params.toString().replace(/\+/g, '%20')}`);
}

async function pipe(bytes, stream) {
  const out = new Blob([bytes]).stream().pipeThrough(stream);
  return new Uint8Array(await new Response(out).arrayBuffer());
}

function toBase64Url(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function fromBase64Url(text) {
  const s = atob(text.replace(/-/g, '+').replace(/_/g, '/'));
  return Uint8Array.from(s, (c) => c.charCodeAt(0));
}

/** `{ text, labels, props, name, constants }` of an own model → the `own` hash field. */
export async function encodeOwn(model) {
  const fields = { text: model.text, labels: model.labels ?? '' };
  // Properties and the file name only when there are any, so older links stay as they were.
  if (model.props) fields.props = model.props;
  if (model.name) fields.name = model.name;
  if (model.constants) fields.constants = model.constants;
  const json = new TextEncoder().encode(JSON.stringify(fields));
  return toBase64Url(await pipe(json, new CompressionStream('deflate-raw')));
}

/** The `own` hash field → `{ text, labels, props, name, constants }`; throws a readable error on a damaged link. */
export async function decodeOwn(field) {
  try {
    const json = await pipe(fromBase64Url(field), new DecompressionStream('deflate-raw'));
    const { text, labels, props, name, constants } = JSON.parse(new TextDecoder().decode(json));
    if (typeof text !== 'string') throw new Error('no model text');
    const str = (v) => (typeof v === 'string' ? v : '');
    return { text, labels: str(labels), props: str(props), name: str(name), constants: str(constants) };
  } catch (e) {
    throw { stage: 'link', message: `the model in the link cannot be read (${e.message ?? e}); was the link cut short?` };
  }
}
