// search.js — search with a mesh (or an enrolled record), the ranked list, and from it
// the 3D comparison (#/view/ID, viewer.js) and the similarity matrix (#/matrix, matrix.js).
//
// The query stays in this module while the tab lives: the File the user picked (a
// browser File is a handle, not a copy) or the record's id, the options and the last
// answer, so that going to the 3D view and back does not search again.
import {api, queryString} from './api.js';
import {button, field, fmtNumber, fmtPercent, h, put, similarityCell, tagChips, text, warningBadges} from './dom.js';
import {openViewer} from './viewer.js';
import {matrixView} from './matrix.js';
import {estimateSection} from './estimate.js';

// the API's default first (docs/api.md: spectrum), so the form asks what the API would
const VARIANTS = ['spectrum', 'swkdd', 'wkdd_cdf', 'wkdd_svd'];
const OPTION_KEYS = ['k', 'variant', 'min_similarity', 'sex', 'tag', 'label_prefix',
  'population', 'case_number', 'age_min', 'age_max', 'verify'];
const NUMERIC_KEYS = ['k', 'min_similarity', 'age_min', 'age_max', 'verify'];
const MAX_VERIFY = 20; // the API's limit (docs/api.md, verify=N)

const state = {
  query: null,   // {kind: 'mesh', file} or {kind: 'id', id, label}
  options: {k: 10, variant: 'spectrum'},
  result: null,
};
const thumbs = new Map(); // id → object URL (or null: no preview)
const meshes = new Map(); // id → promise of whether the record has a stored mesh

export function forget() {
  state.query = null;
  state.result = null;
  for (const url of thumbs.values()) if (url) URL.revokeObjectURL(url);
  thumbs.clear();
  meshes.clear();
}

// Whether record id has a stored mesh (its record's mesh.has_original), so that nothing is
// asked of a record enrolled from a descriptor alone: `known` when the caller has the
// record (a list row, a record page, a verification's no_mesh), else its record is read.
export function hasMesh(id, known) {
  if (typeof known === 'boolean') meshes.set(id, Promise.resolve(known));
  if (!meshes.has(id))
    meshes.set(id, api('GET', `/v1/skulls/${encodeURIComponent(id)}`)
      // unreadable now (busy, gone): ask again next time, and offer what the row would
      // offer, so that the thumbnail or the 3D view says what went wrong in its own words
      .then((rec) => !!(rec.mesh && rec.mesh.has_original), () => { meshes.delete(id); return true; }));
  return meshes.get(id);
}

export const currentQuery = () => state.query;

// ---- thumbnails: fetched with the key (an <img src> cannot send it), two at a time ----
const thumbQueue = [];
let thumbActive = 0;

// thumbnail(id, known): known is the record's mesh.has_original when the caller has it.
export function thumbnail(id, known) {
  const box = h('div.thumb', {'aria-hidden': 'true'}, h('span.thumb-wait', {}, '…'));
  const show = (url) => put(box, url ? h('img', {src: url, alt: '', width: 64, height: 64})
    : h('span.thumb-none', {title: 'no preview: the stored mesh cannot be read'}, 'no preview'));
  hasMesh(id, known).then((has) => {
    if (!has) put(box, h('span.thumb-none', {title: 'enrolled from a descriptor alone: no mesh is stored'}, 'no mesh'));
    else if (thumbs.has(id)) show(thumbs.get(id));
    else { thumbQueue.push({id, show}); pumpThumbs(); }
  });
  return box;
}

function pumpThumbs() {
  while (thumbActive < 2 && thumbQueue.length) {
    const {id, show} = thumbQueue.shift();
    if (thumbs.has(id)) { show(thumbs.get(id)); continue; }
    thumbActive++;
    api('GET', `/v1/skulls/${encodeURIComponent(id)}/thumbnail`, {as: 'blob'})
      .then((blob) => { const u = URL.createObjectURL(blob); thumbs.set(id, u); show(u); })
      .catch(() => { thumbs.set(id, null); show(null); })
      .finally(() => { thumbActive--; pumpThumbs(); });
  }
}

// ---- the form ----
function optionsForm(onSubmit, submitLabel) {
  const o = state.options;
  const num = (name, attrs) => h('input', {type: 'number', name, id: 'opt-' + name, value: o[name] ?? '', ...attrs});
  const txt = (name) => h('input', {type: 'text', name, id: 'opt-' + name, value: o[name] ?? ''});
  const variant = h('select', {name: 'variant', id: 'opt-variant'},
    VARIANTS.map((v) => h('option', {value: v, selected: o.variant === v}, v)));
  const sex = h('select', {name: 'sex', id: 'opt-sex'},
    ['', 'female', 'male', 'unknown'].map((v) => h('option', {value: v, selected: (o.sex || '') === v}, v || 'any')));
  // rank by verified is offered only when something is verified (the API refuses it otherwise)
  const rankBy = h('input', {type: 'checkbox', name: 'rank_by', id: 'opt-rank_by', checked: o.rank_by === 'verified'});
  const verify = num('verify', {min: 0, max: MAX_VERIFY, step: 1, placeholder: '0–20'});
  const syncRankBy = () => { rankBy.disabled = !(Number(verify.value) >= 1); };
  verify.addEventListener('input', syncRankBy);
  syncRankBy();
  const form = h('form.options', {id: 'search-options', onsubmit: (ev) => { ev.preventDefault(); onSubmit(); }},
    h('fieldset', {}, h('legend', {}, 'Options'),
      h('div.grid', {},
        field('k (results)', num('k', {min: 1, max: 1000, step: 1})),
        field('Variant', variant),
        field('Min. similarity', num('min_similarity', {min: 0, max: 1, step: 0.01, placeholder: '0–1'})),
        field('Sex', sex),
        field('Tag', txt('tag')),
        field('Label starts with', txt('label_prefix')),
        field('Population', txt('population')),
        field('Case number', txt('case_number')),
        field('Age from', num('age_min', {min: 0, max: 150, step: 'any'})),
        field('Age to', num('age_max', {min: 0, max: 150, step: 'any'})),
        field('Verify a shortlist of N by alignment', verify),
        h('div.field.check', {}, h('label', {for: 'opt-rank_by'}, 'Rank by verified'),
          h('span', {}, rankBy, ' alignment score (p90 distance), smallest first')))),
    // a submit button in the form: Enter in any of its fields searches
    h('div.actions', {}, h('button', {type: 'submit', id: 'search-submit'}, submitLabel)));
  return form;
}

function readOptions(form) {
  const o = {};
  for (const k of OPTION_KEYS) {
    const el = form.elements[k];
    if (el && el.value !== '') o[k] = el.value.trim();
  }
  if (o.verify === '0') delete o.verify;
  if (o.verify && form.elements.rank_by.checked) o.rank_by = 'verified';
  state.options = o;
  return o;
}

export async function render(main, ctx) {
  const recordId = ctx.params[0];
  const status = h('div.status', {id: 'search-status', 'aria-live': 'polite'});
  const results = h('section', {id: 'results'});
  const input = h('input', {type: 'file', id: 'mesh-file', accept: '.obj,.ply,.stl,.off', class: 'file-input'});
  const chosen = h('span.chosen', {id: 'chosen'}, state.query && state.query.kind === 'mesh' ? state.query.file.name : 'no file chosen');
  const drop = h('label.drop', {for: 'mesh-file', id: 'drop'}, input,
    h('strong', {}, 'Drop a mesh here, or choose a file'), h('span', {}, 'OBJ, PLY, STL or OFF — the unknown skull'), chosen);
  let form;
  const run = () => {
    const opts = readOptions(form);
    if (!state.query) return put(status, h('div.error', {role: 'alert'}, 'Choose a mesh file first.'));
    doSearch(opts, status, results, ctx).then(() => {
      const b = form.querySelector('#search-submit');
      if (b && state.result) b.textContent = 'Search again';
    });
  };
  const pick = (file) => {
    if (!file) return;
    state.query = {kind: 'mesh', file};
    put(chosen, file.name);
    run();
  };
  input.addEventListener('change', () => pick(input.files[0]));
  for (const ev of ['dragenter', 'dragover']) drop.addEventListener(ev, (e) => { e.preventDefault(); drop.classList.add('over'); });
  for (const ev of ['dragleave', 'drop']) drop.addEventListener(ev, () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); pick(e.dataTransfer.files[0]); });
  form = optionsForm(run, state.result ? 'Search again' : 'Search');
  // a field the browser refuses (out of range) blocks the submit: the old answer's
  // messages go, so that nothing on screen speaks of a search that was not made
  form.addEventListener('invalid', () => put(status), true);
  put(main,
    h('h1', {}, 'Search'),
    h('div.search-top', {}, drop, form),
    status, results);
  if (recordId) {
    const rec = await api('GET', `/v1/skulls/${encodeURIComponent(recordId)}`);
    state.query = {kind: 'id', id: rec.id, label: rec.label || rec.id};
    put(chosen, `record ${rec.label || rec.id}`);
    run();
  } else if (state.result) {
    showResults(results, state.result, ctx);
  }
}

async function doSearch(opts, status, results, ctx) {
  put(results);
  const q = state.query;
  const bar = h('progress', {id: 'upload-progress', max: 1, value: 0});
  const phase = h('span.phase', {id: 'search-phase'}, q.kind === 'mesh' ? 'uploading…' : 'searching…');
  put(status, h('div.progress-line', {}, phase, q.kind === 'mesh' ? bar : null));
  try {
    let res;
    if (q.kind === 'mesh') {
      res = await api('POST', '/v1/search' + queryString({...opts, name: q.file.name}), {
        body: q.file, headers: {'Content-Type': 'application/octet-stream'},
        onUpload: (loaded, total) => { bar.max = total || 1; bar.value = loaded; },
        onUploaded: () => { bar.value = bar.max; put(phase, 'computing descriptor…'); phase.classList.add('busy'); },
      });
    } else {
      const body = {id: q.id};
      for (const [k, v] of Object.entries(opts))
        body[k] = NUMERIC_KEYS.includes(k) ? Number(v) : v;
      res = await api('POST', '/v1/search', {json: body});
    }
    state.result = res;
    put(status);
    showResults(results, res, ctx);
  } catch (err) {
    put(status, ctx.errorBox(err));
  }
}

function queryLine(res) {
  const q = state.query, m = (res.query && res.query.mesh) || {};
  return h('div.query-line', {id: 'query-summary'},
    h('div', {}, h('strong', {}, 'Query: '), q.kind === 'mesh' ? q.file.name : `record ${q.label}`,
      m.vertices ? ` · ${m.vertices} vertices used` : '',
      ` · ${res.results.length} of ${res.enrolled} enrolled · variant ${res.variant}`,
      res.verified ? ` · a shortlist of ${res.verified} verified by alignment, ranked by ${res.rank_by === 'verified' ? 'p90 distance' : 'similarity'}` : '',
      typeof res.took_ms === 'number' ? ` · ${fmtNumber(res.took_ms / 1000, 2)} s` : ''),
    warningBadges(res.query && res.query.warnings));
}

// A result's verification (POST /v1/search?verify=N): the distances of the aligned query
// to the record's surface as % of its RMS radius, first the 90th percentile (the
// verification score that rank_by=verified sorts by and the decision reads), then the
// median, and the overlap; or why not, in the API's words (no_mesh: enrolled from a
// descriptor alone).
const rankNote = (r) => (typeof r.descriptor_rank === 'number' && r.descriptor_rank !== r.rank
  ? h('span.hint.ver-rank', {}, ` (descriptor rank ${r.descriptor_rank})`) : null);
function verificationCell(r) {
  const v = r.verification;
  if (!v) return h('span.hint', {}, 'not verified');
  if (v.error) return h('span.verification-none', {dataset: {error: v.error}}, text(v.message));
  return h('span.verification', {dataset: {p90: 100 * v.relative.p90, median: 100 * v.relative.median, overlap: 100 * v.overlap}},
    decisionBadge(v),
    h('span.ver-score', {title: 'The verification score: 90 % of the query lies within this distance of the record (% of its RMS radius)'},
      `p90 ${fmtPercent(100 * v.relative.p90)}`), ' · ',
    h('span.ver-median', {}, `median ${fmtPercent(100 * v.relative.median)}`), ' · ',
    h('span.ver-overlap', {}, `overlap ${fmtPercent(100 * v.overlap)}`),
    rankNote(r));
}

// The open-set decision of a verified row (docs/api.md "Open-set decisions") as a badge:
// the word itself is visible (never colour alone), its meaning with the threshold's rates
// is the badge's tooltip and, for screen readers, its accessible name.
const pctRate = (x) => fmtPercent(100 * x);
const DECISIONS = {
  match: {label: 'match', meaning: (v) => 'Match: the alignment passes the strict threshold, at which at most 0.1 % of ' +
    `searches for a skull that is not in the database are wrongly accepted (FPIR ${pctRate(v.decision_fpir)}; ` +
    `FNIR ${pctRate(v.decision_fnir)}). Strong support for identity, for the examiner to confirm.`},
  possible: {label: 'possible', meaning: (v) => 'Possible: closer than nearly all strangers (FPIR at most 1 %, here ' +
    `${pctRate(v.decision_fpir)}; FNIR ${pctRate(v.decision_fnir)}) but not close enough for a match. Worth examining.`},
  no_match: {label: 'no match', meaning: (v) => 'No match: fails even the looser threshold (FPIR ' +
    `${pctRate(v.decision_fpir)}, where FNIR is ${pctRate(v.decision_fnir)}). Not evidence of identity.`},
};
function decisionBadge(v) {
  if (!('decision' in v)) return null; // a daemon without open-set decisions
  const d = DECISIONS[v.decision];
  const uncalibrated = !d && /calibration/.test(v.decision_reason || '');
  const label = d ? d.label : uncalibrated ? 'no decision (uncalibrated)' : 'no decision';
  const meaning = d ? d.meaning(v) : `No decision: ${v.decision_reason || 'none was made'}.`;
  return h('span.decision', {class: `decision-${v.decision || 'none'}`, title: meaning, 'aria-label': `${label}. ${meaning}`,
    role: 'img', dataset: {decision: v.decision || 'none'}}, label);
}

// Why the answer's decisions hold only approximately, or why none could be made; and, for
// an answer without verification, that none was made.
function decisionNote(res) {
  if (res.open_set && res.open_set.note)
    return h('p.decision-note', {id: 'decision-note', dataset: {kind: 'open-set'}}, `Decisions: ${res.open_set.note}.`);
  if (res.decision === null)
    return h('p.decision-note', {id: 'decision-note', dataset: {kind: 'unverified'}},
      'No open-set decision was made: a ranking alone cannot say that a skull is absent from the database. ' +
      'Verify a shortlist of N by alignment for a decision on each verified row.');
  return null;
}

// The 3D button of a row, once the record is known to have a mesh to draw.
function viewCell(r, ctx) {
  const td = h('td.view-cell', {});
  const known = r.verification && r.verification.error === 'no_mesh' ? false : undefined;
  hasMesh(r.id, known).then((has) => put(td, has
    ? button('3D', () => ctx.go(`#/view/${encodeURIComponent(r.id)}`), 'small view3d')
    : h('span.hint', {title: 'enrolled from a descriptor alone: no mesh to draw'}, 'no mesh')));
  return td;
}

function showResults(el, res, ctx) {
  const rows = res.results.map((r) => h('tr', {dataset: {id: r.id}},
    h('td.num', {}, String(r.rank)),
    h('td', {}, thumbnail(r.id, r.verification && r.verification.error === 'no_mesh' ? false : undefined)),
    h('td', {}, h('a.label', {href: `#/skull/${encodeURIComponent(r.id)}`}, text(r.label, r.id))),
    h('td', {}, text(r.case_number)),
    h('td', {}, text(r.sex)),
    h('td.num', {}, r.age === null || r.age === undefined ? '—' : String(r.age)),
    h('td', {}, text(r.population)),
    h('td', {}, tagChips(r.tags)),
    h('td.similarity', {}, similarityCell(r.similarity)),
    h('td', {}, warningBadges(r.warnings) || ''),
    res.verified ? h('td.verification-cell', {}, verificationCell(r)) : null,
    viewCell(r, ctx)));
  put(el,
    queryLine(res),
    decisionNote(res),
    estimateSection(state.query),
    h('div.actions', {}, res.results.length
      ? button(`Similarity matrix: query + top ${res.results.length}`, () => ctx.go('#/matrix'), 'matrix-button') : null),
    res.results.length ? h('div.table-wrap', {}, h('table.results', {id: 'results-table'},
      h('thead', {}, h('tr', {}, ['Rank', '', 'Label', 'Case', 'Sex', 'Age', 'Population', 'Tags', 'Similarity', 'Warnings',
        res.verified ? 'Verification' : null, ''].filter((t) => t !== null)
        .map((t) => h('th', {scope: 'col'}, t)))),
      h('tbody', {}, rows)))
      : h('p.empty', {}, 'No enrolled skull passes these options.'));
}

// ---- #/view/ID: the query beside a candidate, in 3D ----
export async function renderViewer(main, ctx) {
  const id = ctx.params[0];
  if (!state.query) return ctx.go('#/search');
  const row = state.result && state.result.results.find((r) => r.id === id);
  const left = state.query.kind === 'mesh'
    ? {kind: 'mesh', file: state.query.file, label: `query: ${state.query.file.name}`}
    : {kind: 'id', id: state.query.id, label: `query: ${state.query.label}`};
  const right = {kind: 'id', id, label: row ? text(row.label, id) : id};
  await openViewer(main, ctx, left, right, () => ctx.go('#/search'));
}

// ---- #/matrix: the query and its top k ----
export async function renderMatrix(main, ctx) {
  if (!state.query || !state.result) return ctx.go('#/search');
  const q = state.query;
  const items = [q.kind === 'mesh'
    ? {kind: 'mesh', file: q.file, label: `query (${q.file.name})`}
    : {kind: 'id', id: q.id, label: `query (${q.label})`}];
  for (const r of state.result.results) items.push({kind: 'id', id: r.id, label: text(r.label, r.id)});
  await matrixView(main, ctx, items, state.result.variant, () => ctx.go('#/search'));
}
