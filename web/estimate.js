// estimate.js — the sex estimate of the search's query, shown above its results: the
// class, its probability, the model's cross-validated AUC with its interval, the counts
// per class it stands on, and an "atypical" badge (with the daemon's words) when the
// query lies farther from the labelled skulls than they lie from each other. When no
// model can exist (too few labelled records) it says so in the API's words; a link
// leads to the model's own screen (#/models, models.js).
import {api} from './api.js';
import {h, put, fmtNumber} from './dom.js';

const pct = (v) => `${fmtNumber(100 * v, 0)} %`;

function counts(m) {
  return Object.entries(m.counts || {}).map(([k, v]) => `${v} ${k}`).join(', ');
}

function shown(res) {
  const m = res.model, t = res.typicality;
  return h('div.estimate-body', {},
    h('div.estimate-class', {},
      h('strong', {id: 'estimate-class', dataset: {cls: res.class}}, res.class),
      ' ', h('span', {id: 'estimate-probability'}, `probability ${fmtNumber(res.probability, 2)}`),
      t.atypical ? h('span.badge.atypical', {id: 'estimate-atypical', title: res.message || ''}, 'atypical') : null),
    h('div.hint', {id: 'estimate-model'},
      `model version ${m.version} · reading ${m.reading} · cross-validated AUC ${fmtNumber(m.auc, 3)} `,
      `(95 % interval ${fmtNumber(m.auc_interval[0], 3)}–${fmtNumber(m.auc_interval[1], 3)}) · trained on ${counts(m)} · `,
      `typicality percentile ${fmtNumber(t.percentile, 0)}`),
    res.message ? h('div.note', {id: 'estimate-message'}, res.message) : null,
    h('a', {href: '#/models'}, 'the model: ROC, confusion matrix'));
}

// The section for query q ({kind: 'mesh', file} or {kind: 'id', id}); filled when the
// answer comes.
export function estimateSection(q) {
  const box = h('section.estimate', {id: 'estimate', 'aria-live': 'polite'},
    h('h2', {}, 'Sex estimate'), h('p.hint', {}, 'estimating…'));
  const req = q.kind === 'mesh'
    ? api('POST', '/v1/estimate?attribute=sex', {body: q.file, headers: {'Content-Type': 'application/octet-stream'}})
    : api('POST', '/v1/estimate', {json: {id: q.id, attribute: 'sex'}});
  req.then((res) => put(box, h('h2', {}, 'Sex estimate'), shown(res)))
    .catch((err) => put(box, h('h2', {}, 'Sex estimate'),
      h('p.note', {id: 'estimate-none', dataset: {code: err.code || ''}},
        err.code === 'no_model' ? `No estimate: ${err.message}` : `No estimate (${err.message})`)));
  return box;
}
