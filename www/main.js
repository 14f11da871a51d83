// The page: draws what the worker computes. No computation happens on the main thread.
import { ready, request } from './api.js';

const status = document.getElementById('core-status');

ready()
  .then(() => request('version'))
  .then((version) => { status.textContent = `pomcheck ${version} (wasm, in a Web Worker)`; })
  .catch((e) => { status.textContent = `error: ${e.message}`; });
