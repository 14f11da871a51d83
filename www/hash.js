// Shareable state: model, formula and settings in the URL hash, as URL-encoded key=value pairs
// (`#model=rocksample:5:3&formula=F%20good&solver=sarsop&precision=0.001&timeout_ms=60000`).

/** The fields present in the current hash (numbers parsed). */
export function readHash(hash = location.hash) {
  const params = new URLSearchParams(hash.replace(/^#/, ''));
  const out = {};
  for (const key of ['model', 'formula', 'solver']) if (params.has(key)) out[key] = params.get(key);
  for (const key of ['precision', 'timeout_ms']) {
    const v = Number(params.get(key));
    if (params.has(key) && Number.isFinite(v) && v > 0) out[key] = v;
  }
  return out;
}

/** Replaces the hash (without a history entry per check). */
export function writeHash(fields) {
  const params = new URLSearchParams();
  for (const [k, v] of Object.entries(fields)) params.set(k, String(v));
  history.replaceState(null, '', `#${params.toString().replace(/\+/g, '%20')}`);
}
