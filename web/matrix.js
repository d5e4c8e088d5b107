// matrix.js — the similarity matrix as a heat map (the paper's Figures 7–8): rows and
// columns labelled, each cell coloured by its similarity and showing its value on hover
// or keyboard focus. Every value is POST /v1/compare's for the pair, in the variant the
// search used; the diagonal is a skull with itself (distance 0, similarity 1). A query
// mesh is sent once per pair it is in (the daemon keeps nothing of a query), so its row
// costs one descriptor computation per column; pairs of records cost no computation.
//
// The colour scale is fixed: similarity 0 to 1, the same in every matrix, so that a colour
// means one similarity wherever it is seen (a scale stretched over each matrix's own range
// would paint its largest value like the diagonal's 1). The legend says so.
import {api} from './api.js';
import {button, h, put} from './dom.js';

// A viridis-like ramp (the one cli/heatmap.c draws), t in [0, 1].
const ANCHORS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(t) {
  t = Math.max(0, Math.min(1, t));
  const f = t * 4, i = Math.min(3, Math.floor(f)), u = f - i;
  return ANCHORS[i].map((c, k) => Math.round(c * (1 - u) + ANCHORS[i + 1][k] * u));
}

function comparePair(a, b) {
  if (a.kind === 'id' && b.kind === 'id') return api('POST', '/v1/compare', {json: {a: a.id, b: b.id}});
  const [mesh, other] = a.kind === 'mesh' ? [a, b] : [b, a];
  const form = new FormData();
  form.append('a', mesh.file, mesh.file.name);
  form.append('b', other.id);
  return api('POST', '/v1/compare', {body: form});
}

// Runs jobs with at most `width` in flight.
async function pool(jobs, width) {
  let next = 0;
  const worker = async () => { while (next < jobs.length) await jobs[next++](); };
  await Promise.all(Array.from({length: Math.min(width, jobs.length)}, worker));
}

export async function matrixView(main, ctx, items, variant, back) {
  const n = items.length;
  const values = Array.from({length: n}, (_, i) => Array.from({length: n}, (_, j) => (i === j ? 1 : null)));
  const bar = h('progress', {id: 'matrix-progress', max: (n * (n - 1)) / 2, value: 0});
  const status = h('div.status', {id: 'matrix-status'}, 'comparing… ', bar);
  const out = h('div', {id: 'matrix-out'});
  put(main,
    h('div.view-head', {}, back ? button('← Back', back, 'secondary') : null,
      h('h1', {}, `Similarity matrix (${variant})`)),
    status, out);
  const jobs = [];
  let failed = null;
  for (let i = 0; i < n; i++)
    for (let j = i + 1; j < n; j++)
      jobs.push(async () => {
        try {
          const res = await comparePair(items[i], items[j]);
          values[i][j] = values[j][i] = res.variants[variant].similarity;
        } catch (err) { failed = failed || err; }
        bar.value += 1;
      });
  const meshJobs = jobs.filter((_, k) => k < n - 1 && items[0].kind === 'mesh');
  await pool(meshJobs, 2);
  await pool(jobs.filter((j) => !meshJobs.includes(j)), 4);
  put(status, failed ? ctx.errorBox(failed) : null);
  put(out, heatmap(items, values));
}

function heatmap(items, values) {
  const readout = h('div.readout', {id: 'matrix-readout', 'aria-live': 'polite'}, 'Point at a cell to read its value.');
  const say = (i, j) => put(readout, `${items[i].label} × ${items[j].label}: `,
    h('strong', {}, values[i][j] === null ? 'not computed' : values[i][j].toFixed(4)));
  const table = h('table.heatmap', {id: 'heatmap'},
    h('thead', {}, h('tr', {}, h('th', {}), items.map((it) => h('th.col', {scope: 'col', title: it.label}, h('span', {}, it.label))))),
    h('tbody', {}, items.map((row, i) => h('tr', {},
      h('th.row', {scope: 'row', title: row.label}, row.label),
      items.map((col, j) => {
        const v = values[i][j];
        const t = v === null ? 0 : v;
        const [r, g, b] = v === null ? [200, 200, 200] : colour(t);
        const cell = h('td.cell', {tabindex: 0, title: `${row.label} × ${col.label}: ${v === null ? '—' : v.toFixed(4)}`,
          dataset: {i, j, value: v === null ? '' : String(v)},
          'aria-label': `${row.label} and ${col.label}: ${v === null ? 'not computed' : v.toFixed(4)}`,
          style: {backgroundColor: `rgb(${r}, ${g}, ${b})`, color: v !== null && t > 0.6 ? '#111' : '#fff'},
          onmouseenter: () => say(i, j), onfocus: () => say(i, j)},
        v === null ? '—' : v.toFixed(2));
        return cell;
      })))));
  const legend = h('div.legend', {id: 'heatmap-legend'},
    h('span.legend-min', {}, '0'), h('span.ramp', {'aria-hidden': 'true'}), h('span.legend-max', {}, '1'),
    h('span.hint', {}, ' similarity, on one fixed scale for every matrix (a skull with itself is 1)'));
  return h('div.heatmap-wrap', {}, readout, h('div.table-wrap', {}, table), legend);
}
