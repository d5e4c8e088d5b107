// models.js — #/models: the sex model's own screen, from GET /v1/models/sex: the nested
// cross-validated ROC curves (an SVG drawn here: one polyline per reading, the chance
// diagonal), the AUC of each reading with its bootstrap interval, the confusion matrix
// at posterior 0.5, the counts per class, the reading used, when and on how many records
// it was trained. Colours come from app.css classes, not inline style (the CSP).
import {api} from './api.js';
import {h, put, fmtNumber} from './dom.js';

const SVG = 'http://www.w3.org/2000/svg';
function s(tag, attrs, ...kids) {
  const el = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, String(v));
  for (const k of kids) el.appendChild(k instanceof Node ? k : document.createTextNode(String(k)));
  return el;
}

const SIZE = 320, PAD = 40;
function rocSvg(readings) {
  const x = (f) => PAD + f * SIZE, y = (t) => PAD + (1 - t) * SIZE;
  const svg = s('svg', {id: 'roc-svg', viewBox: `0 0 ${SIZE + 2 * PAD} ${SIZE + 2 * PAD}`,
    width: SIZE + 2 * PAD, height: SIZE + 2 * PAD, role: 'img', 'aria-label': 'ROC curves'});
  svg.appendChild(s('rect', {x: PAD, y: PAD, width: SIZE, height: SIZE, class: 'roc-frame'}));
  svg.appendChild(s('line', {x1: x(0), y1: y(0), x2: x(1), y2: y(1), class: 'roc-chance'}));
  for (const t of [0, 0.5, 1]) {
    svg.appendChild(s('text', {x: x(t), y: y(0) + 16, 'text-anchor': 'middle', class: 'roc-tick'}, t));
    svg.appendChild(s('text', {x: PAD - 6, y: y(t) + 4, 'text-anchor': 'end', class: 'roc-tick'}, t));
  }
  svg.appendChild(s('text', {x: x(0.5), y: y(0) + 32, 'text-anchor': 'middle', class: 'roc-axis'}, 'false positive rate'));
  svg.appendChild(s('text', {x: 12, y: y(0.5), transform: `rotate(-90 12 ${y(0.5)})`, 'text-anchor': 'middle', class: 'roc-axis'}, 'true positive rate'));
  readings.forEach((r, i) => svg.appendChild(s('polyline', {
    class: `roc-curve roc-c${i}`, 'data-reading': r.reading,
    points: r.roc.map((p) => `${x(p[0]).toFixed(1)},${y(p[1]).toFixed(1)}`).join(' ')})));
  return svg;
}

function aucTable(ev, chosen) {
  const row = (r, i, name) => h('tr', {dataset: {reading: name}},
    h('td', {}, i === null ? '' : h('span.roc-key.roc-k' + i, {}, '■')),
    h('td', {}, name === 'selected' ? 'reading chosen in each outer fold' : r.reading),
    h('td.num', {}, fmtNumber(r.auc, 3)),
    h('td.num', {}, `${fmtNumber(r.auc_interval[0], 3)}–${fmtNumber(r.auc_interval[1], 3)}`),
    h('td', {}, name === chosen ? 'final model' : ''));
  return h('table.results', {id: 'roc-table'},
    h('thead', {}, h('tr', {}, ['', 'Reading', 'AUC', '95 % interval', ''].map((t) => h('th', {scope: 'col'}, t)))),
    h('tbody', {}, ev.readings.map((r, i) => row(r, i, r.reading)), row(ev.selected, null, 'selected')));
}

function confusion(ev, classes) {
  const c = ev.selected.confusion;
  return h('table.results', {id: 'confusion'},
    h('thead', {}, h('tr', {}, h('th', {}, 'true \\ estimated'), classes.map((k) => h('th', {scope: 'col'}, k)))),
    h('tbody', {}, classes.map((k, i) => h('tr', {}, h('th', {scope: 'row'}, k),
      h('td.num', {}, String(c[i][0])), h('td.num', {}, String(c[i][1]))))));
}

export async function render(main) {
  put(main, h('h1', {}, 'Sex model'), h('p.hint', {}, 'loading…'));
  let m;
  try {
    m = await api('GET', '/v1/models/sex');
  } catch (err) {
    put(main, h('h1', {}, 'Sex model'), h('p.note', {id: 'model-none'}, err.message));
    return;
  }
  const ev = m.evaluation, classes = Object.keys(m.counts).sort();
  put(main, h('h1', {}, 'Sex model'),
    h('p', {id: 'model-summary'},
      `Version ${m.version}, reading ${m.reading} (C ${m.C}, γ ${fmtNumber(m.gamma, 4)}), trained ${m.trained_at} on `,
      classes.map((k) => `${m.counts[k]} ${k}`).join(' and '), ` (${m.records.length} records, seed ${m.seed}). `,
      `Nested cross-validated AUC ${fmtNumber(m.auc, 3)}, 95 % bootstrap interval ${fmtNumber(m.auc_interval[0], 3)}–${fmtNumber(m.auc_interval[1], 3)}.`),
    h('div.roc-wrap', {}, rocSvg(ev.readings), aucTable(ev, m.reading)),
    h('h2', {}, 'Confusion matrix (posterior 0.5, out of fold)'), confusion(ev, classes),
    h('p.hint', {}, 'Each reading\'s curve is out of fold: C and γ were chosen inside each training fold. ',
      'The final model\'s reading was chosen by the same inner cross-validation on all records.'));
}
