// Small presentation helpers. Bounds are rounded outward, so a printed lower bound is never above
// the computed one and a printed upper bound never below: the page prints only certified digits.

/** `x` rounded down to `digits` decimals. */
export function floorTo(x, digits) {
  const f = 10 ** digits;
  return (Math.floor(x * f) / f).toFixed(digits);
}

/** `x` rounded up to `digits` decimals. */
export function ceilTo(x, digits) {
  const f = 10 ** digits;
  return (Math.ceil(x * f) / f).toFixed(digits);
}

/** Saves `text` as a file named `name`. */
export function download(name, mime, text) {
  const url = URL.createObjectURL(new Blob([text], { type: mime }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
