// viewer.js — skulls in 3D (three.js, vendored): the query and a candidate side by side
// with linked cameras (rotate, zoom or pan one and the other follows), a reset, and the
// three variants' similarities from POST /v1/compare.
//
// What is drawn is always the daemon's simplified preview (binary PLY, at most a few
// tens of thousands of faces): GET /v1/skulls/{id}/preview for a record, POST
// /v1/preview for the query file. Each mesh is centred, scaled to a unit sphere and
// turned so that its bounding box's shortest axis faces the camera, the rule the
// thumbnails follow (server/thumbnail.c), so the two start in comparable poses.
//
// Structure: a LinkedViews holds any number of Panes sharing one camera pose. An
// "aligned overlay" (both meshes in one scene, placed by the transform a future
// /v1/compare?align=true answers) is one more Pane given two meshes: addPane() and
// Pane.add() already take that.
import * as THREE from './vendor/three/three.module.js';
import {OrbitControls} from './vendor/three/OrbitControls.js';
import {PLYLoader} from './vendor/three/PLYLoader.js';
import {api} from './api.js';
import {button, h, put, warningBadges} from './dom.js';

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
  geometry.center();
  geometry.applyMatrix4(m);
  geometry.computeBoundingSphere();
  const s = 1 / (geometry.boundingSphere.radius || 1);
  geometry.scale(s, s, s);
  geometry.computeVertexNormals();
  return geometry;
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
  add(geometry, colour = BONE) {
    const mat = new THREE.MeshStandardMaterial({color: colour, roughness: 0.85, metalness: 0, side: THREE.DoubleSide});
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
      h('tbody', {}, ['swkdd', 'wkdd_cdf', 'wkdd_svd'].map((v) => h('tr', {dataset: {variant: v}},
        h('th', {scope: 'row'}, v),
        h('td.num.cmp-sim', {}, res.variants[v].similarity.toFixed(4)),
        h('td.num', {}, res.variants[v].distance.toFixed(4)))))),
    warningBadges((res.a && res.a.warnings) || []), warningBadges((res.b && res.b.warnings) || []));
}

// Fills main with the 3D view: left and right are {kind: 'id', id, label} or
// {kind: 'mesh', file, label}; right may be null (one skull alone).
export async function openViewer(main, ctx, left, right, back) {
  if (current) current.dispose();
  const views = current = new LinkedViews();
  const sides = right ? [left, right] : [left];
  const cells = sides.map((s, i) => {
    const canvas = h('canvas.view3d-canvas', {id: i ? 'canvas-right' : 'canvas-left', tabindex: 0,
      'aria-label': `3D view of ${s.label}: drag to rotate, wheel to zoom, right-drag to pan`});
    const status = h('div.pane-status', {}, 'loading preview…');
    return {side: s, canvas, status, el: h('figure.pane', {}, h('figcaption', {}, s.label), canvas, status)};
  });
  const compareOut = h('div.compare-out', {}, right ? 'comparing…' : null);
  put(main,
    h('div.view-head', {},
      back ? button('← Back', back, 'secondary') : null,
      h('h1', {}, right ? 'Side by side' : '3D view'),
      button('Reset view', () => views.reset(), 'reset-view'),
      h('span.hint', {}, 'Drag to rotate · wheel to zoom · right-drag to pan · the views move together')),
    h('div.panes' + (right ? '.two' : ''), {}, cells.map((c) => c.el)),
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
