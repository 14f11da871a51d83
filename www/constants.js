// A PRISM program's undefined constants (`const int N;`) as fields on the page: the page asks the
// core which constants the program leaves without a value (`model_constants`), draws one field per
// constant, and loads the program with the values typed (`N=6,R=2`, as the command line's
// `--const`). The values live in a plain object keyed by name, so a field keeps its value when the
// same program is loaded again, and a share link carries them (hash.js).

/** `N=6,R=2` from the constants `list` (`[{ name }]`) and `values` (`{ N: '6' }`); '' when none. */
export function constantsSpec(list, values) {
  return list.map((c) => `${c.name}=${(values[c.name] ?? '').trim()}`).join(',');
}

/** The constants of `list` without a value in `values`. */
export function missingConstants(list, values) {
  return list.filter((c) => !(values[c.name] ?? '').trim());
}

/** `N=6,R=2` → `{ N: '6', R: '2' }` (what a share link carries; commas inside parentheses kept). */
export function parseConstantsSpec(spec) {
  const out = {};
  let depth = 0;
  let start = 0;
  const parts = [];
  for (let i = 0; i < spec.length; i += 1) {
    if (spec[i] === '(') depth += 1;
    else if (spec[i] === ')') depth -= 1;
    else if (spec[i] === ',' && depth === 0) { parts.push(spec.slice(start, i)); start = i + 1; }
  }
  parts.push(spec.slice(start));
  for (const part of parts) {
    const eq = part.indexOf('=');
    if (eq > 0) out[part.slice(0, eq).trim()] = part.slice(eq + 1).trim();
  }
  return out;
}

/**
 * One field per constant of `list` (`[{ name, type, line }]`) in `container`, filled from and
 * writing to `values`; `onEnter` runs when Enter is pressed in a field. Hides `fieldset` when the
 * program has none.
 */
export function renderConstants(fieldset, container, list, values, onEnter) {
  container.innerHTML = '';
  fieldset.hidden = list.length === 0;
  for (const c of list) {
    const label = document.createElement('label');
    label.textContent = `${c.name} (${c.type}, line ${c.line}) `;
    const input = document.createElement('input');
    input.dataset.testid = `const-${c.name}`;
    input.dataset.const = c.name;
    input.spellcheck = false;
    input.autocomplete = 'off';
    input.placeholder = c.type === 'double' ? '0.1' : c.type === 'bool' ? 'true' : '5';
    input.value = values[c.name] ?? '';
    input.addEventListener('input', () => { values[c.name] = input.value; });
    input.addEventListener('keydown', (e) => { if (e.key === 'Enter') { e.preventDefault(); onEnter(); } });
    label.append(input);
    container.append(label);
  }
}
