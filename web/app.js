// app.js — the page's shell: sign-in with an API key, the header (key name, role, sign
// out), role-aware navigation, hash routes, and how errors and back-pressure are shown.
//
// Routes: #/search, #/browse, #/models (the sex model's ROC), #/skull/ID, #/enrol, #/jobs, #/jobs/ID, #/view (the 3D
// comparison of the current search), #/matrix. Each view module exports
// render(main, ctx) with ctx = {who, params, go, showError}.
import {api, advice, hasKey, on, setKey} from './api.js';
import {button, field, h, put} from './dom.js';
import * as search from './search.js';
import * as browse from './browse.js';
import * as enrol from './enrol.js';
import * as models from './models.js';

const main = document.getElementById('main');
const header = document.getElementById('top');
const banner = document.getElementById('banner');
let who = null;
let signInNote = '';

// An API error as the API words it: its message, what to do, the code and request id.
export function errorBox(err) {
  const tip = advice(err);
  return h('div.error', {role: 'alert'},
    h('strong', {}, err.message || String(err)),
    tip ? h('div', {}, tip) : null,
    h('div.error-meta', {},
      err.code ? `code ${err.code}` : '', err.status ? ` · HTTP ${err.status}` : '',
      err.requestId ? ` · request ${err.requestId}` : ''));
}

function showError(where, err) {
  put(where, errorBox(err));
}

function go(hash) {
  if (location.hash === hash) route();
  else location.hash = hash;
}

on('unauthorized', (err) => {
  who = null;
  signInNote = `Signed out: ${err.message}`;
  go('#/signin');
});
on('busy', (err, seconds, attempt) => {
  put(banner, h('div.busy', {role: 'status'},
    h('strong', {}, 'The daemon is busy: '), err.message,
    ` — retrying in ${seconds} s (attempt ${attempt}).`));
  banner.hidden = false;
});
on('idle', () => { banner.hidden = true; put(banner); });

function renderHeader() {
  const may = (who && who.may) || {};
  // a link to the view on screen shows it afresh (a selection's matrix has no address of
  // its own: "Browse" from it must still return to the list)
  const link = (hash, label) => h('a', {href: hash, class: location.hash.startsWith(hash) ? 'active' : '',
    onclick: (ev) => { if (location.hash === hash) { ev.preventDefault(); route(); } }}, label);
  put(header,
    h('div.brand', {}, h('span.logo', {'aria-hidden': 'true'}, '◎'), ' swkdd ', h('span.sub', {}, 'skull similarity')),
    who ? h('nav', {'aria-label': 'main'},
      link('#/search', 'Search'),
      link('#/browse', 'Browse'),
      link('#/models', 'Sex model'),
      may.enrol ? link('#/enrol', 'Enrol') : null,
      may.jobs ? link('#/jobs', 'Bulk jobs') : null) : null,
    who ? h('div.who', {},
      h('span.who-name', {id: 'who-name'}, who.name),
      h('span.role.role-' + who.role, {id: 'who-role'}, who.role),
      button('Sign out', signOut, 'secondary')) : null);
}

function signOut() {
  setKey('');
  who = null;
  search.forget();
  signInNote = 'Signed out.';
  go('#/signin');
}

function renderSignIn() {
  const input = h('input', {type: 'password', id: 'key', name: 'key', autocomplete: 'off',
    spellcheck: 'false', placeholder: 'swk_…', required: true, size: 60});
  const out = h('div', {id: 'signin-error'});
  const form = h('form.card.signin', {id: 'signin', onsubmit: async (ev) => {
    ev.preventDefault();
    setKey(input.value.trim());
    put(out);
    try {
      who = await api('GET', '/v1/whoami', {signingIn: true});
      signInNote = '';
      go('#/search');
    } catch (err) {
      setKey('');
      if (err.status !== 401) return showError(out, err);
      put(out, h('div.error', {role: 'alert'}, h('strong', {}, 'This key was not accepted.'),
        h('div', {}, `The daemon says: ${err.message}. Check that it was pasted whole.`),
        h('div.error-meta', {}, `code ${err.code} · HTTP 401`, err.requestId ? ` · request ${err.requestId}` : '')));
      input.select();
    }
  }},
  h('h1', {}, 'Sign in'),
  h('p', {}, 'Paste your API key. It is kept for this browser tab only and forgotten when you sign out or close the tab.'),
  signInNote ? h('p.note', {id: 'signin-note'}, signInNote) : null,
  field('API key', input),
  h('button', {type: 'submit'}, 'Sign in'),
  out);
  put(main, form);
  input.focus();
}

const VIEWS = {
  search: (p) => search.render(main, ctx(p)),
  view: (p) => search.renderViewer(main, ctx(p)),
  matrix: (p) => search.renderMatrix(main, ctx(p)),
  browse: (p) => browse.renderList(main, ctx(p)),
  skull: (p) => browse.renderRecord(main, ctx(p)),
  enrol: (p) => enrol.render(main, ctx(p)),
  jobs: (p) => enrol.renderJobs(main, ctx(p)),
  models: () => models.render(main),
};

function ctx(params) {
  return {who, params, go, showError, errorBox};
}

async function route() {
  const [name, ...rest] = location.hash.replace(/^#\/?/, '').split('/');
  if (!hasKey() || name === 'signin') {
    who = null;
    setKey('');
    renderHeader();
    renderSignIn();
    return;
  }
  if (!who) {
    try {
      who = await api('GET', '/v1/whoami');
    } catch (err) {
      if (!hasKey()) return; // the 401 handler has taken over
      renderHeader();
      return showError(main, err);
    }
  }
  const view = VIEWS[name] || VIEWS.search;
  renderHeader();
  main.focus({preventScroll: true});
  try {
    await view(rest.map(decodeURIComponent));
  } catch (err) {
    if (hasKey()) showError(main, err);
  }
}

window.addEventListener('hashchange', route);
route();
