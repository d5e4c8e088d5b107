// api.js — every call the page makes goes through here: the daemon's public /v1 API and
// the preview routes, with the key as "Authorization: Bearer".
//
// The key lives in this module's memory and in sessionStorage (this tab only, gone when
// the tab closes); never in a cookie or localStorage. A 401 forgets it and sends the user
// back to the sign-in (onUnauthorized). A 503 busy / unavailable is shown (onBusy) and the
// request is sent again after the Retry-After the daemon gave. Errors are thrown as
// ApiError with the API's own code, message and detail, for the page to show as worded.

const KEY_SLOT = 'swkdd.key';
let key = sessionStorage.getItem(KEY_SLOT) || '';
const handlers = {unauthorized: () => {}, busy: () => {}, idle: () => {}};

export const MAX_BUSY_RETRIES = 20;

export class ApiError extends Error {
  constructor(status, code, message, detail, requestId) {
    super(message);
    this.status = status;
    this.code = code;
    this.detail = detail;
    this.requestId = requestId;
  }
}

export function setKey(k) {
  key = k || '';
  if (key) sessionStorage.setItem(KEY_SLOT, key);
  else sessionStorage.removeItem(KEY_SLOT);
}
export const hasKey = () => !!key;
export function on(event, fn) { handlers[event] = fn; }

export function queryString(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params || {}))
    if (v !== undefined && v !== null && v !== '') q.set(k, String(v));
  const s = q.toString();
  return s ? '?' + s : '';
}

function errorOf(xhr) {
  let body = null;
  try {
    body = xhr.responseType === 'arraybuffer' || xhr.responseType === 'blob'
      ? null : JSON.parse(xhr.responseText);
  } catch (_) { body = null; }
  const e = body && body.error;
  const rid = xhr.getResponseHeader('X-Request-Id');
  if (e && e.message) return new ApiError(xhr.status, e.code, e.message, e.detail, rid);
  if (xhr.status === 0)
    return new ApiError(0, 'network', 'the daemon could not be reached (network error or it stopped)', null, null);
  return new ApiError(xhr.status, 'http_' + xhr.status, `HTTP ${xhr.status} ${xhr.statusText}`, null, rid);
}

// A binary error body (preview, thumbnail, mesh) is JSON text all the same.
async function binaryError(xhr) {
  try {
    const raw = xhr.response instanceof Blob ? await xhr.response.text()
      : new TextDecoder().decode(xhr.response);
    const e = JSON.parse(raw).error;
    if (e && e.message)
      return new ApiError(xhr.status, e.code, e.message, e.detail, xhr.getResponseHeader('X-Request-Id'));
  } catch (_) { /* not JSON: the generic error below */ }
  return errorOf({status: xhr.status, statusText: xhr.statusText, responseType: 'json',
    responseText: '', getResponseHeader: (n) => xhr.getResponseHeader(n)});
}

function sendOnce(method, path, opts) {
  return new Promise((resolve, reject) => {
    const xhr = new XMLHttpRequest();
    xhr.open(method, path);
    xhr.responseType = opts.as === 'arraybuffer' ? 'arraybuffer' : opts.as === 'blob' ? 'blob' : 'text';
    if (key) xhr.setRequestHeader('Authorization', 'Bearer ' + key);
    for (const [k, v] of Object.entries(opts.headers || {})) xhr.setRequestHeader(k, v);
    let body = opts.body;
    if (opts.json !== undefined) {
      xhr.setRequestHeader('Content-Type', 'application/json');
      body = JSON.stringify(opts.json);
    }
    if (opts.onUpload) {
      xhr.upload.onprogress = (ev) => opts.onUpload(ev.loaded, ev.lengthComputable ? ev.total : 0);
      xhr.upload.onload = () => opts.onUploaded && opts.onUploaded();
    }
    if (opts.signal) opts.signal.addEventListener('abort', () => xhr.abort());
    xhr.onabort = () => reject(new ApiError(0, 'aborted', 'cancelled', null, null));
    xhr.onerror = () => reject(errorOf(xhr));
    xhr.onload = () => resolve(xhr);
    xhr.send(body === undefined ? null : body);
  });
}

// api(method, path, {json, body, headers, as: 'json'|'arraybuffer'|'blob'|'xhr',
// onUpload(loaded, total), onUploaded(), signal, signingIn}) → the parsed answer.
// signingIn: a 401 is the answer to a key being tried, not a session ending, so it is
// thrown to the caller without signing out.
export async function api(method, path, opts = {}) {
  for (let attempt = 0; ; attempt++) {
    const xhr = await sendOnce(method, path, opts);
    if (xhr.status === 401) {
      const err = xhr.responseType === 'text' ? errorOf(xhr) : await binaryError(xhr);
      setKey('');
      if (!opts.signingIn) handlers.unauthorized(err);
      throw err;
    }
    if (xhr.status === 503 && attempt < MAX_BUSY_RETRIES) {
      const err = xhr.responseType === 'text' ? errorOf(xhr) : await binaryError(xhr);
      if (err.code === 'busy' || err.code === 'unavailable' || err.code === 'shutting_down') {
        const after = Math.min(30, Math.max(1, parseInt(xhr.getResponseHeader('Retry-After'), 10) || 1));
        handlers.busy(err, after, attempt + 1);
        await new Promise((r) => setTimeout(r, after * 1000));
        continue;
      }
    }
    if (attempt) handlers.idle();
    if (xhr.status >= 400) throw xhr.responseType === 'text' ? errorOf(xhr) : await binaryError(xhr);
    if (opts.as === 'xhr') return xhr;
    if (opts.as === 'arraybuffer' || opts.as === 'blob') return xhr.response;
    if (xhr.status === 204 || !xhr.responseText) return null;
    return JSON.parse(xhr.responseText);
  }
}

export const get = (path, opts) => api('GET', path, opts);

// What to do about an error, when the API's message does not already say it.
export function advice(err) {
  const d = err.detail || {};
  if (d.limit) return `This is the daemon's limit --${d.limit} (${d.value}); whoever runs it can raise it.`;
  switch (err.code) {
    case 'forbidden': return `Your key's role (${d.role || '?'}) may not do this; it needs ${d.required_role || 'another role'}.`;
    case 'parse': return d.line ? `The file is broken near line ${d.line}.` : 'The file could not be read.';
    case 'duplicate': return 'This exact file is enrolled already.';
    case 'too_large': case 'mesh_too_large': return 'The file is over the daemon\'s limits.';
    case 'network': return 'Check that the daemon is running, then try again.';
    case 'out_of_memory': return 'The daemon is short of memory; try again shortly.';
    case 'disk_full': return 'The daemon\'s disk is full; tell whoever runs it.';
    default: return '';
  }
}
