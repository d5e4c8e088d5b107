// enrol.js — enrolment (writer keys): one mesh with its metadata form (POST /v1/skulls,
// multipart: the file and a JSON metadata part), or a bulk archive (tar, tar.gz, zip
// with an optional top-level manifest.csv / manifest.json) as a job (POST /v1/jobs),
// followed live: done / failed / duplicates / remaining, rate, time left, and each
// failed entry with its error. Also the list of recent jobs.
import {api} from './api.js';
import {button, field, fmtBytes, fmtNumber, fmtSeconds, h, put, text, warningBadges} from './dom.js';

export async function render(main, ctx) {
  if (!ctx.who.may.enrol) return put(main, h('p.error', {}, `Your key's role (${ctx.who.role}) may not enrol.`));
  put(main, h('h1', {}, 'Enrol'), h('div.columns', {}, singleForm(ctx), bulkForm(ctx)));
}

// A submit the browser refuses (a required file missing, a number out of range) fires
// "invalid" on the refused fields and no submit: the last answer's message goes then
// too, so that nothing on screen speaks of a submit that was not made.
function clearOnBlockedSubmit(form, out) {
  form.addEventListener('invalid', () => put(out), true);
}

function singleForm(ctx) {
  const file = h('input', {type: 'file', id: 'enrol-file', name: 'mesh', accept: '.obj,.ply,.stl,.off', required: true});
  const inp = (name, attrs = {}) => h('input', {type: 'text', name, id: 'enrol-' + name, ...attrs});
  const f = {label: inp('label'), case_number: inp('case_number'),
    sex: h('select', {name: 'sex', id: 'enrol-sex'}, ['', 'female', 'male', 'unknown'].map((v) => h('option', {value: v}, v || '(not given)'))),
    age: inp('age', {type: 'number', min: 0, max: 150, step: 'any'}), population: inp('population'),
    tags: inp('tags', {placeholder: 'comma-separated'}), notes: h('textarea', {name: 'notes', id: 'enrol-notes', rows: 3})};
  const bar = h('progress', {max: 1, value: 0, hidden: true, id: 'enrol-progress'});
  const out = h('div', {id: 'enrol-out', 'aria-live': 'polite'});
  const form = h('form.card', {id: 'enrol-form', onsubmit: async (ev) => {
    ev.preventDefault();
    const mesh = file.files[0];
    if (!mesh) return put(out, h('div.error', {role: 'alert'}, 'Choose a mesh file.'));
    const meta = {};
    for (const [k, el] of Object.entries(f)) {
      const v = el.value.trim();
      if (!v) continue;
      meta[k] = k === 'age' ? Number(v) : k === 'tags' ? v.split(/[,;]/).map((t) => t.trim()).filter(Boolean) : v;
    }
    const body = new FormData();
    body.append('mesh', mesh, mesh.name);
    body.append('metadata', new Blob([JSON.stringify(meta)], {type: 'application/json'}));
    bar.hidden = false;
    put(out, 'uploading…');
    try {
      const rec = await api('POST', '/v1/skulls', {body,
        onUpload: (l, t) => { bar.max = t || 1; bar.value = l; },
        onUploaded: () => put(out, h('span.phase.busy', {}, 'computing descriptor…'))});
      put(out, h('div.ok', {}, 'Enrolled ', h('a', {href: `#/skull/${encodeURIComponent(rec.id)}`}, text(rec.label, rec.id)),
        ` (${rec.id})`), warningBadges(rec.warnings));
      form.reset();
    } catch (err) {
      put(out, ctx.errorBox(err), err.code === 'duplicate' && err.detail && err.detail.id
        ? h('a', {href: `#/skull/${encodeURIComponent(err.detail.id)}`}, 'the record it is already enrolled as') : null);
    } finally { bar.hidden = true; }
  }},
  h('h2', {}, 'One mesh'),
  field('Mesh file (OBJ, PLY, STL, OFF)', file),
  h('div.grid', {}, field('Label', f.label), field('Case number', f.case_number), field('Sex', f.sex),
    field('Age (years)', f.age), field('Population', f.population), field('Tags', f.tags)),
  field('Notes', f.notes),
  h('button', {type: 'submit'}, 'Enrol'), bar, out);
  clearOnBlockedSubmit(form, out);
  return form;
}

function bulkForm(ctx) {
  const file = h('input', {type: 'file', id: 'bulk-file', name: 'archive', accept: '.tar,.tgz,.gz,.tar.gz,.zip', required: true});
  const bar = h('progress', {max: 1, value: 0, hidden: true, id: 'bulk-upload'});
  const out = h('div', {id: 'bulk-out'});
  const form = h('form.card', {id: 'bulk-form', onsubmit: async (ev) => {
    ev.preventDefault();
    const archive = file.files[0];
    if (!archive) return put(out, h('div.error', {role: 'alert'}, 'Choose an archive.'));
    const body = new FormData();
    body.append('archive', archive, archive.name);
    bar.hidden = false;
    put(out, 'uploading and checking the archive…');
    try {
      const job = await api('POST', '/v1/jobs', {body, onUpload: (l, t) => { bar.max = t || 1; bar.value = l; }});
      ctx.go(`#/jobs/${encodeURIComponent(job.id)}`);
    } catch (err) {
      put(out, ctx.errorBox(err));
    } finally { bar.hidden = true; }
  }},
  h('h2', {}, 'A bulk archive'),
  h('p', {}, 'A tar, tar.gz or zip of meshes, with an optional top-level manifest.csv or manifest.json giving each file\'s metadata (columns file, label, case_number, sex, age, population, tags). Everything is checked before the job starts.'),
  field('Archive', file), h('button', {type: 'submit'}, 'Start the job'), bar, out);
  clearOnBlockedSubmit(form, out);
  return form;
}

// ---- #/jobs and #/jobs/ID ----
let polling = null;

export async function renderJobs(main, ctx) {
  clearTimeout(polling);
  const id = ctx.params[0];
  if (id) return jobPage(main, ctx, id);
  const res = await api('GET', '/v1/jobs');
  put(main, h('h1', {}, 'Bulk jobs'),
    res.jobs && res.jobs.length ? h('div.table-wrap', {}, h('table.results', {id: 'jobs-table'},
      h('thead', {}, h('tr', {}, ['Job', 'Archive', 'Status', 'Entries', 'Created', 'Finished'].map((t) => h('th', {scope: 'col'}, t)))),
      h('tbody', {}, res.jobs.map((j) => h('tr', {},
        h('td', {}, h('a', {href: `#/jobs/${encodeURIComponent(j.id)}`}, j.id)), h('td', {}, text(j.archive_name)),
        h('td', {}, h('span.status-' + j.status, {}, j.status)), h('td.num', {}, text(j.total)),
        h('td', {}, text(j.created_at)), h('td', {}, text(j.finished_at)))))))
      : h('p', {}, 'No jobs yet.'));
}

function jobPage(main, ctx, id) {
  const out = h('div', {id: 'job-out'});
  put(main, h('div.view-head', {}, button('← Jobs', () => ctx.go('#/jobs'), 'secondary'), h('h1', {}, 'Job ', h('code', {}, id))), out);
  let duplicates = [], named = 0, ticks = 0;
  const tick = async () => {
    if (!document.body.contains(out)) return;
    try {
      const job = await api('GET', `/v1/jobs/${encodeURIComponent(id)}`);
      const active = ['queued', 'running', 'paused'].includes(job.status);
      // the duplicates by name (?entries=all): when their count changed, and while the
      // job runs at most every tenth tick (the list grows with the archive)
      if (job.duplicates !== named && (!active || ticks++ % 10 === 0)) {
        const all = await api('GET', `/v1/jobs/${encodeURIComponent(id)}?entries=all`);
        duplicates = (all.entries || []).filter((e) => e.status === 'duplicate');
        named = job.duplicates;
      }
      showJob(out, job, ctx, duplicates);
      if (['queued', 'running', 'paused'].includes(job.status)) polling = setTimeout(tick, 1000);
    } catch (err) {
      put(out, ctx.errorBox(err));
    }
  };
  tick();
}

function showJob(out, job, ctx, duplicates) {
  const processed = job.done + job.duplicates + job.failed + job.cancelled;
  const active = ['queued', 'running', 'paused'].includes(job.status);
  put(out,
    h('div.job-head', {},
      h('span.job-status.status-' + job.status, {id: 'job-status'}, job.status),
      job.archive ? h('span', {}, ` ${text(job.archive.name)} · ${job.archive.format} · ${fmtBytes(job.archive.size)}`) : null,
      job.manifest ? h('span', {}, ` · manifest ${job.manifest}`) : null,
      active ? button('Cancel job', async () => {
        try { await api('DELETE', `/v1/jobs/${encodeURIComponent(job.id)}`); } catch (err) { put(out, ctx.errorBox(err)); }
      }, 'danger small') : null),
    h('progress', {id: 'job-progress', max: job.total || 1, value: processed}),
    h('dl.facts.job-counts', {},
      ['total', 'done', 'duplicates', 'failed', 'cancelled', 'pending'].map((k) => [h('dt', {}, k === 'pending' ? 'remaining' : k),
        h('dd', {id: 'job-' + k}, String(job[k] ?? 0))]),
      h('dt', {}, 'rate'), h('dd', {}, job.rate_per_s ? `${fmtNumber(job.rate_per_s, 2)} /s` : '—'),
      h('dt', {}, 'time left'), h('dd', {}, fmtSeconds(job.eta_s)),
      h('dt', {}, 'with warnings'), h('dd', {}, String(job.warned ?? 0))),
    job.paused_reason ? h('div.busy', {}, `Paused (${job.paused_reason}): ${text(job.paused_detail, '')}`) : null,
    job.error ? h('div.error', {}, text(job.error)) : null,
    job.errors && job.errors.length ? h('section', {}, h('h2', {}, 'Failed entries'),
      h('table.results', {id: 'job-errors'},
        h('thead', {}, h('tr', {}, ['#', 'File', 'Error', 'Message'].map((t) => h('th', {scope: 'col'}, t)))),
        h('tbody', {}, job.errors.map((e) => h('tr', {},
          h('td.num', {}, String(e.seq)), h('td', {}, text(e.file)),
          h('td', {}, h('code', {}, text(e.error && e.error.code))), h('td', {}, text(e.error && e.error.message)))))))
      : null,
    duplicates.length ? h('section', {}, h('h2', {}, 'Duplicates (enrolled already, not again)'),
      h('table.results', {id: 'job-duplicates'},
        h('thead', {}, h('tr', {}, ['#', 'File', 'Enrolled as'].map((t) => h('th', {scope: 'col'}, t)))),
        h('tbody', {}, duplicates.map((e) => h('tr', {},
          h('td.num', {}, String(e.seq)), h('td', {}, text(e.file)),
          h('td', {}, e.id ? h('a', {href: `#/skull/${encodeURIComponent(e.id)}`}, e.id) : '—'))))))
      : null,
    job.warnings && job.warnings.length ? h('section', {}, h('h2', {}, 'Enrolled with warnings'),
      h('ul', {}, job.warnings.map((w) => h('li', {}, h('a', {href: `#/skull/${encodeURIComponent(w.id)}`}, text(w.file)), warningBadges(w.warnings)))))
      : null);
}
