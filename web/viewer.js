// viewer.js — skulls in 3D (three.js, vendored): the query and a candidate side by side
// with linked cameras (rotate, zoom or pan one and the other follows), a reset, and the
// variants' similarities from POST /v1/compare.
//
// What is drawn is always the daemon's simplified preview (binary PLY, at most a few
// tens of thousands of faces): GET /v1/skulls/{id}/preview for a record, POST
// /v1/preview for the query file. Each mesh is centred, scaled to a unit sphere and
// turned so that its bounding box's shortest axis faces the camera, the rule the
// thumbnails follow (server/thumbnail.c), so the two start in comparable poses.
//
// Structure: a LinkedViews holds any number of Panes sharing one camera pose. The
// "Aligned" pane is one more Pane holding both meshes in the fixed one's frame (below).
// A focused pane also moves by keyboard: arrow keys turn it, + and - zoom, 0 or Home
// resets (LinkedViews.key).
//
// three.js (1.3 MB) is loaded by loadThree() when a 3D view first opens, not with the
// page: most visits never draw one.
//
// The aligned overlay. POST /v1/compare?align=true aligns a (moving: the query, or the
// left record) onto b (fixed: the candidate) and gives one deviation per vertex of a *as
// the daemon read a*. The page draws a's simplified preview, whose vertices are not the
// original's, so it sends that preview itself as a (the PLY bytes it already holds) and b
// by id (its stored original): the answer's deviations then index exactly the vertices
// drawn, under the transform that produced them. If the counts still disagree nothing is
// painted (the mesh is drawn plain, with a note). The figures shown are that alignment's;
// the download (deviations=ply) aligns the originals as sent (the query file, or the
// record's stored original).
import {api} from './api.js';
import {button, fmtPercent, h, put, text, warningBadges} from './dom.js';

let THREE = null, OrbitControls = null, PLYLoader = null;

// Loads three.js and its two add-ons once; every function below that draws needs it.
export async function loadThree() {
  if (THREE) return;
  const [three, orbit, ply] = await Promise.all([import('./vendor/three/three.module.js'),
    import('./vendor/three/OrbitControls.js'), import('./vendor/three/PLYLoader.js')]);
  ({OrbitControls} = orbit);
  ({PLYLoader} = ply);
  THREE = three;
}

const BONE = 0xe2d6be, OTHER = 0xb9c9e0;
const previews = new Map(); // 'id:ID' → ArrayBuffer; File → ArrayBuffer

export async function loadPreview(side, onUpload) {
  const key = side.kind === 'mesh' ? side.file : 'id:' + side.id;
  if (previews.has(key)) return previews.get(key);
  const buf = side.kind === 'mesh'
    ? await api('POST', '/v1/preview?name=' + encodeURIComponent(side.file.name), {
      body: side.file, headers: {'Content-Type': 'application/octet-stream'}, as: 'arraybuffer', onUpload})
    : await api('GET', `/v1/skulls/${encodeURIComponent(side.id)}/preview`, {as: 'arraybuffer'});
  previews.set(key, buf);
  return buf;
}

// A geometry centred, in a unit sphere, shortest bounding-box axis towards +z (a proper
// rotation: the depth axis is flipped when the axis permutation is odd).
export function normalise(geometry) {
  geometry.applyMatrix4(normalisingMatrix(geometry));
  geometry.computeBoundingSphere();
  geometry.computeVertexNormals();
  return geometry;
}

// The matrix normalise() applies, so that another mesh can be moved with it.
export function normalisingMatrix(geometry) {
  geometry.computeBoundingBox();
  const b = geometry.boundingBox, ext = [b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z];
  const shortest = ext.indexOf(Math.min(...ext));
  const a = (shortest + 1) % 3, c = (shortest + 2) % 3;
  const across = ext[a] >= ext[c] ? a : c, up = across === a ? c : a;
  const even = (up - across + 3) % 3 === 1;
  const m = new THREE.Matrix4(), rows = [across, up, shortest].map((i, k) => {
    const r = [0, 0, 0];
    r[i] = k === 2 && !even ? -1 : 1;
    return r;
  });
  m.set(...rows[0], 0, ...rows[1], 0, ...rows[2], 0, 0, 0, 0, 1);
  geometry.computeBoundingSphere(); // centred on the box's centre; turning keeps the radius
  const s = 1 / (geometry.boundingSphere.radius || 1), mid = b.getCenter(new THREE.Vector3());
  return new THREE.Matrix4().makeScale(s, s, s).multiply(m)
    .multiply(new THREE.Matrix4().makeTranslation(-mid.x, -mid.y, -mid.z));
}

export class Pane {
  constructor(canvas) {
    this.canvas = canvas;
    this.renderer = new THREE.WebGLRenderer({canvas, antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0x20242b);
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 100);
    this.scene.add(this.camera, new THREE.HemisphereLight(0xffffff, 0x404040, 1.2));
    const head = new THREE.DirectionalLight(0xffffff, 1.6);
    head.position.set(0.5, 0.6, 1);
    this.camera.add(head);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.enableDamping = false;
  }
  add(geometry, colour = BONE, extra = {}) {
    const mat = new THREE.MeshStandardMaterial({color: colour, roughness: 0.85, metalness: 0, side: THREE.DoubleSide, ...extra});
    this.scene.add(new THREE.Mesh(geometry, mat));
  }
  resize() {
    const w = this.canvas.clientWidth || 400, ht = this.canvas.clientHeight || 400;
    this.renderer.setSize(w, ht, false);
    this.camera.aspect = w / ht;
    this.camera.updateProjectionMatrix();
  }
  render() { this.renderer.render(this.scene, this.camera); }
  dispose() { this.controls.dispose(); this.renderer.dispose(); }
}

export class LinkedViews {
  constructor() { this.panes = []; this.syncing = false; }
  addPane(pane) {
    this.panes.push(pane);
    pane.controls.addEventListener('change', () => this.follow(pane));
    pane.canvas.addEventListener('keydown', (ev) => {
      if (!ev.altKey && !ev.ctrlKey && !ev.metaKey && this.key(pane, ev)) ev.preventDefault();
    });
    return pane;
  }
  // Every other pane takes the moved pane's camera pose and target.
  follow(from) {
    if (this.syncing) return;
    this.syncing = true;
    for (const p of this.panes) {
      if (p === from) continue;
      p.camera.position.copy(from.camera.position);
      p.camera.quaternion.copy(from.camera.quaternion);
      p.camera.up.copy(from.camera.up);
      p.camera.zoom = from.camera.zoom;
      p.camera.updateProjectionMatrix();
      p.controls.target.copy(from.controls.target);
    }
    this.syncing = false;
    this.renderAll();
  }
  // The keyboard of a focused pane: true when the key moved the views.
  key(pane, ev) {
    const step = Math.PI / 18; // 10 degrees a press
    switch (ev.key) {
      case 'ArrowLeft': this.turn(pane, -step, 0); return true;
      case 'ArrowRight': this.turn(pane, step, 0); return true;
      case 'ArrowUp': this.turn(pane, 0, -step); return true;
      case 'ArrowDown': this.turn(pane, 0, step); return true;
      case '+': case '=': this.zoom(pane, 1 / 1.2); return true;
      case '-': case '_': this.zoom(pane, 1.2); return true;
      case '0': case 'Home': this.reset(); return true;
      default: return false;
    }
  }
  // Orbits the pane's camera about its target: theta around the camera's up, phi towards it.
  turn(pane, theta, phi) {
    const cam = pane.camera, target = pane.controls.target;
    const toUp = new THREE.Quaternion().setFromUnitVectors(cam.up, new THREE.Vector3(0, 1, 0));
    const offset = cam.position.clone().sub(target).applyQuaternion(toUp);
    const s = new THREE.Spherical().setFromVector3(offset);
    s.theta += theta;
    s.phi = Math.max(0.01, Math.min(Math.PI - 0.01, s.phi + phi));
    offset.setFromSpherical(s).applyQuaternion(toUp.invert());
    cam.position.copy(target).add(offset);
    cam.lookAt(target);
    pane.controls.update();
    this.follow(pane);
  }
  zoom(pane, factor) {
    const cam = pane.camera, target = pane.controls.target, c = pane.controls;
    const offset = cam.position.clone().sub(target);
    const d = Math.max(c.minDistance, Math.min(c.maxDistance, offset.length() * factor));
    cam.position.copy(target).add(offset.setLength(d));
    pane.controls.update();
    this.follow(pane);
  }
  reset() {
    for (const p of this.panes) {
      p.controls.target.set(0, 0, 0);
      p.camera.position.set(0, 0, 3.4);
      p.camera.up.set(0, 1, 0);
      p.camera.zoom = 1;
      p.camera.lookAt(0, 0, 0);
      p.camera.updateProjectionMatrix();
      this.syncing = true;
      p.controls.update();
      this.syncing = false;
    }
    this.renderAll();
  }
  renderAll() { for (const p of this.panes) p.render(); }
  resize() { for (const p of this.panes) p.resize(); this.renderAll(); }
  dispose() { for (const p of this.panes) p.dispose(); this.panes = []; }
}

let current = null; // the LinkedViews on screen, disposed when the view is left

function compareRequest(left, right) {
  if (left.kind === 'id') return api('POST', '/v1/compare', {json: {a: left.id, b: right.id}});
  const form = new FormData();
  form.append('a', left.file, left.file.name);
  form.append('b', right.id);
  return api('POST', '/v1/compare', {body: form});
}

function compareTable(res) {
  return h('div', {id: 'compare-result'},
    h('table.compare', {},
      h('thead', {}, h('tr', {}, h('th', {scope: 'col'}, 'Variant'), h('th', {scope: 'col'}, 'Similarity'), h('th', {scope: 'col'}, 'Distance'))),
      h('tbody', {}, ['spectrum', 'swkdd', 'wkdd_cdf', 'wkdd_svd'].filter((v) => res.variants[v]).map((v) => h('tr', {dataset: {variant: v}},
        h('th', {scope: 'row'}, v),
        h('td.num.cmp-sim', {}, res.variants[v].similarity.toFixed(4)),
        h('td.num', {}, res.variants[v].distance.toFixed(4)))))),
    warningBadges((res.a && res.a.warnings) || []), warningBadges((res.b && res.b.warnings) || []));
}

// Fills main with the 3D view: left and right are {kind: 'id', id, label} or
// {kind: 'mesh', file, label}; right may be null (one skull alone).
export async function openViewer(main, ctx, left, right, back) {
  if (current) { current.dispose(); current = null; }
  put(main, h('p.loading', {id: 'viewer-loading'}, 'Loading the 3D viewer…'));
  await loadThree();
  if (current) current.dispose();
  const views = current = new LinkedViews();
  const sides = right ? [left, right] : [left];
  const cells = sides.map((s, i) => {
    const canvas = h('canvas.view3d-canvas', {id: i ? 'canvas-right' : 'canvas-left', tabindex: 0,
      'aria-label': `3D view of ${s.label}: drag or arrow keys to rotate, wheel or + and - to zoom, right-drag to pan, 0 to reset`});
    const status = h('div.pane-status', {}, 'loading preview…');
    return {side: s, canvas, status, el: h('figure.pane', {}, h('figcaption', {}, s.label), canvas, status)};
  });
  const compareOut = h('div.compare-out', {}, right ? 'comparing…' : null);
  const alignedSection = h('section.aligned-panel', {id: 'aligned-panel', hidden: true});
  let alignedOpened = false;
  const alignButton = right ? button('Aligned overlay', () => {
    alignedSection.hidden = !alignedSection.hidden;
    alignButton.setAttribute('aria-pressed', String(!alignedSection.hidden));
    if (!alignedOpened) { alignedOpened = true; openAligned(alignedSection, views, ctx, left, right); }
  }, 'secondary align-view') : null;
  if (alignButton) alignButton.setAttribute('aria-pressed', 'false');
  put(main,
    h('div.view-head', {},
      back ? button('← Back', back, 'secondary') : null,
      h('h1', {}, right ? 'Side by side' : '3D view'),
      button('Reset view', () => views.reset(), 'reset-view'),
      alignButton,
      h('span.hint', {}, 'Drag or arrow keys to rotate · wheel or + / − to zoom · right-drag to pan · 0 resets',
        right ? ' · the views move together' : '')),
    h('div.panes' + (right ? '.two' : ''), {}, cells.map((c) => c.el)),
    alignedSection,
    right ? h('section.compare-panel', {}, h('h2', {}, 'Similarity (POST /v1/compare)'), compareOut) : null);
  for (const c of cells) c.pane = views.addPane(new Pane(c.canvas));
  const ro = new ResizeObserver(() => views.resize());
  for (const c of cells) ro.observe(c.canvas);
  views.resize();
  views.reset();
  const loader = new PLYLoader();
  await Promise.all([
    ...cells.map(async (c, i) => {
      try {
        const buf = await loadPreview(c.side, (l, t) => put(c.status, `uploading ${t ? Math.round(100 * l / t) : 0} %…`));
        c.pane.add(normalise(loader.parse(buf)), i ? OTHER : BONE);
        put(c.status);
        c.el.classList.add('drawn');
        views.renderAll();
      } catch (err) {
        put(c.status, ctx.errorBox(err));
      }
    }),
    right ? compareRequest(left, right).then((res) => put(compareOut, compareTable(res)))
      .catch((err) => put(compareOut, ctx.errorBox(err))) : null,
  ]);
}

// ---- the aligned overlay (see the comment at the top) ----
const sig3 = (v) => (typeof v === 'number' && isFinite(v) ? Number(v.toPrecision(3)).toString() : '—');

// colour_scale: value → [r, g, b] in 0..1, linear through its colours from min to max.
function colourRamp(scale) {
  const cols = scale.colours.map((c) => new THREE.Color(c));
  const span = (scale.max - scale.min) || 1;
  return (v) => {
    const t = Math.max(0, Math.min(1, (v - scale.min) / span)) * (cols.length - 1);
    const i = Math.min(cols.length - 2, Math.floor(t));
    return new THREE.Color().lerpColors(cols[i], cols[i + 1], t - i);
  };
}

function paint(geometry, values, scale) {
  const ramp = colourRamp(scale), rgb = new Float32Array(values.length * 3);
  values.forEach((v, i) => { const c = ramp(v); rgb.set([c.r, c.g, c.b], 3 * i); });
  geometry.setAttribute('color', new THREE.BufferAttribute(rgb, 3));
}

function legend(al) {
  const sc = al.colour_scale, ramp = h('div.dev-ramp', {'aria-hidden': 'true',
    style: {background: `linear-gradient(90deg, ${sc.colours.join(', ')})`}});
  const ticks = [0, 0.25, 0.5, 0.75, 1].map((f) => h('span.dev-tick', {},
    sig3(sc.min + f * (sc.max - sc.min)), h('br'), `${sig3(100 * f * sc.max_relative)} %`));
  return h('div.dev-legend', {id: 'aligned-legend'},
    h('div.hint', {}, `Deviation of each moving vertex from the fixed surface, in the skulls' units and as % of the fixed skull's RMS radius (${sig3(al.fixed_radius)}); red is ${sig3(100 * sc.max_relative)} % and above`),
    ramp, h('div.dev-ticks', {}, ticks));
}

function figuresTable(al) {
  const row = (name, key) => h('tr', {dataset: {figure: key}}, h('th', {scope: 'row'}, name),
    h('td.num.fig-abs', {dataset: {value: al.distances[key]}}, sig3(al.distances[key])),
    h('td.num.fig-rel', {dataset: {value: 100 * al.relative[key]}}, fmtPercent(100 * al.relative[key]).replace(/ %$/, '')));
  const one = (name, id, v, shown) => h('tr', {}, h('th', {scope: 'row'}, name),
    h('td.num', {id, dataset: {value: v}, colspan: 2}, shown));
  return h('table.compare.figures', {id: 'aligned-figures'},
    h('thead', {}, h('tr', {}, h('th', {scope: 'col'}, 'Distance'), h('th', {scope: 'col'}, 'skull units'), h('th', {scope: 'col'}, '% of RMS radius'))),
    h('tbody', {}, row('RMS', 'rms'), row('Trimmed RMS', 'rms_trimmed'), row('Median', 'median'), row('90th percentile', 'p90'),
      one('Overlap', 'fig-overlap', 100 * al.overlap, fmtPercent(100 * al.overlap)),
      one('Scale', 'fig-scale', al.transform.scale, sig3(al.transform.scale)),
      one('Moving vertices', 'fig-vertices', al.vertices, String(al.vertices))));
}

function originalSide(form, name, side) {
  if (side.kind === 'mesh') form.append(name, side.file, side.file.name);
  else form.append(name, side.id);
}

// The originals aligned, as a vertex-coloured PLY (deviations=ply), saved by the browser.
async function downloadPly(left, right, out, ctx) {
  put(out, 'aligning the originals…');
  try {
    const form = new FormData();
    originalSide(form, 'a', left);
    originalSide(form, 'b', right);
    const blob = await api('POST', '/v1/compare?align=true&deviations=ply', {body: form, as: 'blob'});
    const url = URL.createObjectURL(blob);
    const a = h('a', {href: url, download: 'aligned-deviations.ply', id: 'aligned-ply-link'}, 'aligned-deviations.ply');
    put(out, 'Ready: ', a);
    a.click();
  } catch (err) {
    put(out, ctx.errorBox(err));
  }
}

// Why there is no overlay, in the API's words: the originals asked for their alignment.
async function noOverlay(left, right, err, out, ctx) {
  try {
    const form = new FormData();
    originalSide(form, 'a', left);
    originalSide(form, 'b', right);
    const res = await api('POST', '/v1/compare?align=true&deviations=none', {body: form});
    if (res.alignment && res.alignment.error)
      return put(out, h('div.error', {role: 'alert', id: 'aligned-error'}, h('strong', {}, text(res.alignment.message)), h('div.error-meta', {}, `code ${text(res.alignment.error)}`)));
  } catch (e2) {
    return put(out, ctx.errorBox(e2));
  }
  put(out, ctx.errorBox(err));
}

// Opens the "Aligned" pane: left (moving) superimposed on right (fixed), painted by
// deviation, with the figures, the legend and the PLY download.
async function openAligned(section, views, ctx, left, right) {
  const canvas = h('canvas.view3d-canvas', {id: 'canvas-aligned', tabindex: 0,
    'aria-label': `Aligned overlay of ${left.label} onto ${right.label}: drag or arrow keys to rotate, wheel or + and - to zoom, right-drag to pan, 0 to reset`});
  const status = h('div.pane-status', {}, 'aligning…');
  const fig = h('figure.pane', {id: 'aligned-pane'}, h('figcaption', {}, `${left.label} (moving, coloured) onto ${right.label} (fixed, translucent)`), canvas, status);
  const out = h('div.aligned-out', {id: 'aligned-out'}), dl = h('div.aligned-download', {'aria-live': 'polite'});
  put(section, h('h2', {}, 'Aligned (POST /v1/compare?align=true)'), h('div.aligned', {}, fig,
    h('div', {}, out, h('div.actions', {}, button('Download vertex-coloured PLY (originals)', () => downloadPly(left, right, dl, ctx), 'secondary download-ply')), dl)));
  const pane = views.addPane(new Pane(canvas));
  new ResizeObserver(() => views.resize()).observe(canvas);
  views.resize();
  let bufs;
  try {
    bufs = await Promise.all([loadPreview(left), loadPreview(right)]);
  } catch (err) {
    put(status);
    return noOverlay(left, right, err, out, ctx);
  }
  let res;
  try {
    const form = new FormData();
    form.append('a', new Blob([bufs[0]], {type: 'application/octet-stream'}), 'moving-preview.ply');
    form.append('b', right.id);
    res = await api('POST', '/v1/compare?align=true', {body: form});
  } catch (err) {
    put(status);
    return put(out, ctx.errorBox(err));
  }
  const al = res.alignment;
  if (al.error) {
    put(status);
    return put(out, h('div.error', {role: 'alert', id: 'aligned-error'}, h('strong', {}, text(al.message)), h('div.error-meta', {}, `code ${text(al.error)}`)));
  }
  const loader = new PLYLoader(), moving = loader.parse(bufs[0]), fixed = loader.parse(bufs[1]);
  const m = al.transform.matrix;
  moving.applyMatrix4(new THREE.Matrix4().set(...m[0], ...m[1], ...m[2], 0, 0, 0, 1));
  const frame = normalisingMatrix(fixed);
  for (const g of [moving, fixed]) { g.applyMatrix4(frame); g.computeVertexNormals(); }
  const n = moving.attributes.position.count, dev = al.deviations;
  const painted = dev && dev.count === n && dev.values.length === n;
  if (painted) paint(moving, dev.values, al.colour_scale);
  pane.add(moving, painted ? 0xffffff : BONE, {vertexColors: painted});
  pane.add(fixed, OTHER, {transparent: true, opacity: 0.25, depthWrite: false});
  put(status, painted ? null : `not painted: the answer has ${dev ? dev.count : 0} deviations for the ${n} vertices drawn`);
  put(out, figuresTable(al), legend(al),
    h('p.hint', {}, `Figures of the moving preview (${n} vertices) aligned onto the fixed skull's stored original; the download aligns the originals.`));
  fig.classList.add('drawn');
  views.follow(views.panes[0]);
}
