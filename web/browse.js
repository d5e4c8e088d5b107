// browse.js — the database: the paginated, filtered list of GET /v1/skulls (with a
// selection for a similarity matrix), and a record's page: metadata, mesh statistics,
// warnings, descriptor parameters, SHA-256, download of the original, 3D view, search
// with it, editing (writer), deleting with a confirmation naming the record (admin) and
// its audit trail (admin).
import {api, queryString} from './api.js';
import {button, field, fmtBytes, fmtNumber, h, put, tagChips, text, warningBadges} from './dom.js';
import {thumbnail} from './search.js';
import {matrixView} from './matrix.js';
import {openViewer} from './viewer.js';

const FILTERS = ['sex', 'tag', 'label_prefix', 'population', 'case_number'];
const list = {filters: {}, cursors: [null], page: 0, selected: new Map()};

export async function renderList(main, ctx) {
  const out = h('section', {id: 'browse-out'});
  const f = list.filters;
  const sex = h('select', {name: 'sex'}, ['', 'female', 'male', 'unknown'].map((v) => h('option', {value: v, selected: (f.sex || '') === v}, v || 'any')));
  const inputs = {sex};
  for (const k of FILTERS.slice(1)) inputs[k] = h('input', {type: 'text', name: k, value: f[k] || ''});
  const form = h('form.options', {id: 'browse-filters', onsubmit: (ev) => {
    ev.preventDefault();
    list.filters = {};
    for (const k of FILTERS) if (inputs[k].value.trim()) list.filters[k] = inputs[k].value.trim();
    list.cursors = [null];
    list.page = 0;
    loadPage(out, ctx);
  }},
  h('fieldset', {}, h('legend', {}, 'Filters'), h('div.grid', {},
    field('Sex', sex), field('Tag', inputs.tag), field('Label starts with', inputs.label_prefix),
    field('Population', inputs.population), field('Case number', inputs.case_number),
    h('div.field', {}, h('button', {type: 'submit'}, 'Apply')))));
  put(main, h('h1', {}, 'Enrolled skulls'), form, out);
  await loadPage(out, ctx);
}

async function loadPage(out, ctx) {
  put(out, h('p.loading', {}, 'Loading…'));
  try {
    const res = await api('GET', '/v1/skulls' + queryString({...list.filters, limit: 50, cursor: list.cursors[list.page]}));
    list.cursors[list.page + 1] = res.next_cursor;
    showPage(out, res, ctx);
  } catch (err) {
    put(out, ctx.errorBox(err));
  }
}

function showPage(out, res, ctx) {
  const sel = list.selected;
  const selCount = h('span', {id: 'selected-count'}, `${sel.size} selected`);
  const rows = res.skulls.map((s) => {
    const box = h('input', {type: 'checkbox', checked: sel.has(s.id), 'aria-label': `select ${text(s.label, s.id)}`,
      onchange: (ev) => { if (ev.target.checked) sel.set(s.id, text(s.label, s.id)); else sel.delete(s.id); put(selCount, `${sel.size} selected`); }});
    return h('tr', {dataset: {id: s.id}},
      h('td', {}, box), h('td', {}, thumbnail(s.id, !!(s.mesh && s.mesh.has_original))),
      h('td', {}, h('a.label', {href: `#/skull/${encodeURIComponent(s.id)}`}, text(s.label, s.id))),
      h('td', {}, text(s.case_number)), h('td', {}, text(s.sex)),
      h('td.num', {}, s.age === null ? '—' : String(s.age)), h('td', {}, text(s.population)),
      h('td', {}, tagChips(s.tags)), h('td', {}, warningBadges(s.warnings) || ''),
      h('td', {}, text(s.created_at).slice(0, 16).replace('T', ' ')));
  });
  const first = list.page * 50 + 1;
  put(out,
    h('div.actions', {},
      h('span', {}, res.total ? `${first}–${first + res.skulls.length - 1} of ${res.total}` : 'No records match.'),
      button('← Previous', () => { list.page--; loadPage(out, ctx); }, 'secondary'),
      button('Next →', () => { list.page++; loadPage(out, ctx); }, 'secondary'),
      selCount,
      button('Similarity matrix of the selection', () => selectionMatrix(out, ctx), 'matrix-selection'),
      button('Clear selection', () => { sel.clear(); showPage(out, res, ctx); }, 'secondary')),
    h('div.table-wrap', {}, h('table.results', {id: 'browse-table'},
      h('thead', {}, h('tr', {}, ['', '', 'Label', 'Case', 'Sex', 'Age', 'Population', 'Tags', 'Warnings', 'Enrolled']
        .map((t) => h('th', {scope: 'col'}, t)))),
      h('tbody', {}, rows))));
  out.querySelectorAll('.actions button')[0].disabled = list.page === 0;
  out.querySelectorAll('.actions button')[1].disabled = !res.next_cursor;
}

function selectionMatrix(out, ctx) {
  if (list.selected.size < 2)
    return put(out.querySelector('.actions') || out, h('div.error', {role: 'alert'}, 'Select at least two records.'));
  const items = [...list.selected].map(([id, label]) => ({kind: 'id', id, label}));
  matrixView(document.getElementById('main'), ctx, items, 'spectrum', () => ctx.go('#/browse'));
}

// ---- a record ----
function dl(pairs) {
  return h('dl.facts', {}, pairs.filter(Boolean).map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]));
}

export async function renderRecord(main, ctx) {
  const id = ctx.params[0];
  const rec = await api('GET', `/v1/skulls/${encodeURIComponent(id)}`);
  const may = ctx.who.may;
  const m = rec.mesh || {}, st = m.stats || {};
  const side = h('div.record-side', {});
  const edit = h('section', {id: 'edit'});
  const audit = h('section', {id: 'audit'});
  put(main,
    h('div.view-head', {}, h('h1', {id: 'record-title'}, text(rec.label, rec.id))),
    h('div.actions', {},
      button('Search with this skull', () => ctx.go(`#/search/${encodeURIComponent(rec.id)}`), 'search-with'),
      m.has_original ? button('3D view', () => openViewer(main, ctx, {kind: 'id', id: rec.id, label: text(rec.label, rec.id)}, null,
        () => renderRecord(main, ctx)), 'secondary') : null,
      m.has_original ? button('Download original', () => download(rec, side, ctx), 'secondary') : null,
      may.edit ? button('Edit metadata', () => editForm(edit, rec, ctx), 'secondary edit') : null,
      may.delete ? button('Delete…', () => confirmDelete(rec, ctx), 'danger delete') : null),
    warningBadges(rec.warnings),
    h('div.record', {},
      h('div', {}, thumbnail(rec.id, !!m.has_original), side),
      h('div', {}, h('h2', {}, 'Metadata'), dl([
        ['Id', h('code', {}, rec.id)], ['Label', text(rec.label)], ['Case number', text(rec.case_number)],
        ['Sex', text(rec.sex)], ['Age', rec.age === null ? '—' : String(rec.age)],
        ['Population', text(rec.population)], ['Tags', tagChips(rec.tags)], ['Notes', h('span.notes', {}, text(rec.notes))],
        ['Enrolled', text(rec.created_at)], ['Updated', text(rec.updated_at)], ['Source', text(rec.source)]])),
      h('div', {}, h('h2', {}, 'Mesh'), dl([
        ['File', text(m.name)], ['Format', text(m.format)], ['Size', fmtBytes(m.size)],
        ['SHA-256', h('code.sha', {}, text(m.sha256))],
        ['Vertices in → used', `${text(st.vertices_in)} → ${text(st.vertices)}`],
        ['Faces used', text(st.faces)], ['Components', text(st.components)],
        ['Boundary loops', text(st.boundary_loops)], ['Non-manifold edges', text(st.nonmanifold_edges)],
        ['Kept area', typeof st.kept_area_fraction === 'number' ? `${fmtNumber(100 * st.kept_area_fraction, 1)} %` : '—'],
        ['Simplified', st.simplified ? 'yes' : 'no']])),
      h('div', {}, h('h2', {}, 'Descriptor'), dl([['Format version', text(rec.descriptor_version)],
        // the parameters' own "version" is the format version above
        ...Object.entries(rec.params || {}).filter(([k]) => k !== 'version')
          .map(([k, v]) => [k, typeof v === 'object' ? JSON.stringify(v) : String(v)])]))),
    edit, audit);
  if (may.audit) loadAudit(audit, rec.id, ctx);
}

async function download(rec, where, ctx) {
  try {
    const blob = await api('GET', `/v1/skulls/${encodeURIComponent(rec.id)}/mesh`, {as: 'blob'});
    const a = h('a', {href: URL.createObjectURL(blob), download: (rec.mesh && rec.mesh.name) || `${rec.id}.${rec.mesh.format}`}, 'save');
    document.body.appendChild(a);
    a.click();
    a.remove();
  } catch (err) {
    put(where, ctx.errorBox(err));
  }
}

function editForm(where, rec, ctx) {
  const inp = (name, v, attrs = {}) => h('input', {type: 'text', name, value: v ?? '', ...attrs});
  const sex = h('select', {name: 'sex'}, ['', 'female', 'male', 'unknown'].map((v) => h('option', {value: v, selected: (rec.sex || '') === v}, v || '(none)')));
  const fields = {label: inp('label', rec.label), case_number: inp('case_number', rec.case_number), sex,
    age: inp('age', rec.age, {type: 'number', min: 0, max: 150, step: 'any'}), population: inp('population', rec.population),
    tags: inp('tags', (rec.tags || []).join(', ')), notes: h('textarea', {name: 'notes', rows: 3}, rec.notes || '')};
  const out = h('div', {});
  put(where, h('form.card', {id: 'edit-form', onsubmit: async (ev) => {
    ev.preventDefault();
    const patch = {};
    for (const [k, el] of Object.entries(fields)) {
      const v = el.value.trim();
      if (k === 'tags') patch.tags = v ? v.split(/[,;]/).map((t) => t.trim()).filter(Boolean) : [];
      else if (k === 'age') patch.age = v === '' ? null : Number(v);
      else patch[k] = v === '' ? null : v;
    }
    try {
      await api('PATCH', `/v1/skulls/${encodeURIComponent(rec.id)}`, {json: patch});
      renderRecord(document.getElementById('main'), ctx);
    } catch (err) { put(out, ctx.errorBox(err)); }
  }},
  h('h2', {}, 'Edit metadata'),
  h('div.grid', {}, field('Label', fields.label), field('Case number', fields.case_number), field('Sex', fields.sex),
    field('Age (years)', fields.age), field('Population', fields.population), field('Tags (comma-separated)', fields.tags)),
  field('Notes', fields.notes),
  h('div.actions', {}, h('button', {type: 'submit'}, 'Save'), button('Cancel', () => put(where), 'secondary')), out));
  fields.label.focus();
}

function confirmDelete(rec, ctx) {
  const name = `${text(rec.label, '(no label)')} (${rec.id})`;
  const out = h('div', {});
  const dialog = h('dialog.confirm', {id: 'delete-dialog', 'aria-labelledby': 'delete-title'},
    h('h2', {id: 'delete-title'}, 'Delete this skull?'),
    h('p', {}, 'This deletes ', h('strong', {id: 'delete-name'}, name),
      ', its descriptor and its original mesh. It cannot be undone; the audit trail keeps its id.'),
    out,
    h('div.actions', {},
      button('Cancel', () => dialog.close(), 'secondary'),
      button(`Delete ${text(rec.label, rec.id)}`, async () => {
        try {
          await api('DELETE', `/v1/skulls/${encodeURIComponent(rec.id)}`);
          dialog.close();
          ctx.go('#/browse');
        } catch (err) { put(out, ctx.errorBox(err)); }
      }, 'danger confirm-delete')));
  // however it closes (Cancel, Esc, the deletion), it leaves the page
  dialog.addEventListener('close', () => dialog.remove());
  document.body.appendChild(dialog);
  dialog.showModal();
  dialog.querySelector('button').focus();
}

async function loadAudit(where, id, ctx) {
  put(where, h('h2', {}, 'Audit trail'), h('p.loading', {}, 'Loading…'));
  try {
    const res = await api('GET', '/v1/audit' + queryString({target: id, limit: 1000}));
    put(where, h('h2', {}, 'Audit trail'),
      res.audit.length ? h('div.table-wrap', {}, h('table.results', {id: 'audit-table'},
        h('thead', {}, h('tr', {}, ['Time', 'Key', 'Client', 'Action', 'Status', 'Case', 'Request'].map((t) => h('th', {scope: 'col'}, t)))),
        h('tbody', {}, res.audit.map((a) => h('tr', {},
          h('td', {}, text(a.time)), h('td', {}, text(a.key)), h('td', {}, text(a.client)),
          h('td', {}, text(a.action)), h('td.num', {}, text(a.status)), h('td', {}, text(a.case_number)),
          h('td', {}, h('code', {}, text(a.request_id))))))))
        : h('p', {}, 'No audit rows name this record.'),
      res.next_cursor ? h('p.hint', {}, 'More rows: see GET /v1/audit with cursor.') : null);
  } catch (err) {
    put(where, h('h2', {}, 'Audit trail'), ctx.errorBox(err));
  }
}
