// dom.js — building the page's elements. Every piece of text, and above all what a
// user typed (labels, notes, tags, file names), goes in as a text node or textContent:
// nothing here ever assigns innerHTML, so a label like <img src=x onerror=alert(1)>
// is shown as those characters.

// h('tag.class', {attr: value, onclick: fn, ...}, child, ...): children are nodes,
// strings (made text nodes), numbers, arrays of children, or null/false (skipped).
export function h(spec, props, ...children) {
  const [tag, ...classes] = spec.split('.');
  const el = document.createElement(tag || 'div');
  if (classes.length) el.className = classes.join(' ');
  for (const [k, v] of Object.entries(props || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'class') el.className += (el.className ? ' ' : '') + v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    // through the CSSOM: a style attribute would be refused by the CSP (no inline style)
    else if (k === 'style') Object.assign(el.style, v);
    else if (k === 'value' || k === 'checked' || k === 'disabled' || k === 'selected') el[k] = v;
    else el.setAttribute(k, v === true ? '' : String(v));
  }
  append(el, children);
  return el;
}

export function append(el, children) {
  for (const c of children.flat(Infinity)) {
    if (c === null || c === undefined || c === false) continue;
    el.appendChild(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export function clear(el) {
  while (el.firstChild) el.removeChild(el.firstChild);
  return el;
}

// Replaces the children of el.
export function put(el, ...children) {
  return append(clear(el), children);
}

export const text = (v, empty = '—') =>
  v === null || v === undefined || v === '' ? empty : String(v);

export function fmtNumber(v, digits = 1) {
  return typeof v === 'number' && isFinite(v) ? v.toFixed(digits) : '—';
}

// A percentage: three significant digits; below 0.001 % (an identical copy aligns to
// rounding error, 1e-14 %) "< 0.001 %", which says as much and no more.
export function fmtPercent(v) {
  if (typeof v !== 'number' || !isFinite(v)) return '—';
  if (v === 0) return '0 %';
  if (Math.abs(v) < 0.001) return '< 0.001 %';
  return `${Number(v.toPrecision(3))} %`;
}

export function fmtSeconds(s) {
  if (typeof s !== 'number' || !isFinite(s)) return '—';
  if (s < 90) return `${Math.round(s)} s`;
  if (s < 5400) return `${Math.round(s / 60)} min`;
  return `${(s / 3600).toFixed(1)} h`;
}

export function fmtBytes(n) {
  if (typeof n !== 'number') return '—';
  if (n < 1024) return `${n} B`;
  if (n < 1 << 20) return `${(n / 1024).toFixed(1)} KB`;
  return `${(n / (1 << 20)).toFixed(1)} MB`;
}

// The warnings of a record, query or result row as badges, each with its message shown.
export function warningBadges(warnings) {
  if (!Array.isArray(warnings) || !warnings.length) return null;
  return h('div.warnings', {}, warnings.map((w) =>
    h('div.warning', {title: text(w.message, '')},
      h('span.badge.badge-warn', {}, text(w.code)),
      ' ', h('span.warning-message', {}, text(w.message, '')))));
}

export function tagChips(tags) {
  if (!Array.isArray(tags) || !tags.length) return '—';
  return h('span.tags', {}, tags.map((t) => h('span.tag', {}, String(t))));
}

// A labelled form field: label text, then the control.
export function field(label, control, hint) {
  const id = control.id || (control.id = 'f-' + Math.random().toString(36).slice(2, 9));
  return h('div.field', {}, h('label', {for: id}, label), control,
    hint ? h('small.hint', {}, hint) : null);
}

export function button(label, onclick, cls = '') {
  return h('button' + (cls ? '.' + cls : ''), {type: 'button', onclick}, label);
}

// A similarity as a number and a bar (0..1).
export function similarityCell(s) {
  const v = typeof s === 'number' ? s : NaN;
  return h('div.sim', {},
    h('span.sim-value', {}, isFinite(v) ? v.toFixed(4) : '—'),
    h('span.sim-bar', {'aria-hidden': 'true'},
      h('span.sim-fill', {style: {width: `${Math.max(0, Math.min(1, v || 0)) * 100}%`}})));
}
