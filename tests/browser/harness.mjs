// harness.mjs — what the browser tests stand on: the real `swkdd serve` ($SWKDD_BIN) on a
// free loopback port with a real SQLite file in a temporary directory and real API keys
// (made with `swkdd keys create`, as an operator would), the API spoken from node with
// fetch (to compare the page with it), Debian's chromium (/usr/bin/chromium) driven by
// playwright-core with a fresh profile, a PNG decoder for screenshots, and a tiny runner
// that prints "N passed, N failed" (tests/run.sh adds the line up).
import {execFileSync, spawn} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import {chromium} from 'playwright-core';

export const ROOT = path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
export const BIN = path.resolve(ROOT, process.env.SWKDD_BIN || 'build/swkdd');
export const DATA = path.join(ROOT, 'data/skulls');
export const SHOTS = path.join(ROOT, 'build/screenshots');
export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
export {sleep};

export class Daemon {
  constructor(name, extraArgs = []) {
    this.dir = fs.mkdtempSync(path.join(os.tmpdir(), `swkdd-browser-${name}-`));
    this.db = path.join(this.dir, 'swkdd.db');
    this.extra = extraArgs;
    this.keys = {};
  }
  key(name, role) {
    const out = execFileSync(BIN, ['keys', 'create', '--name', name, '--role', role, '--db', this.db]).toString().trim();
    this.keys[name] = out;
    return out;
  }
  revoke(name) {
    execFileSync(BIN, ['keys', 'revoke', '--name', name, '--db', this.db], {stdio: 'ignore'});
  }
  async start() {
    const portFile = path.join(this.dir, 'port');
    const log = fs.openSync(path.join(this.dir, 'daemon.log'), 'a');
    this.proc = spawn(BIN, ['serve', '--listen', '127.0.0.1:0', '--db', this.db, '--port-file', portFile,
      '--quiet', ...this.extra], {stdio: ['ignore', 'ignore', log]});
    this.exited = false;
    this.proc.on('exit', () => { this.exited = true; });
    for (let i = 0; i < 2400 && !this.exited; i++) {
      if (fs.existsSync(portFile) && fs.readFileSync(portFile, 'utf8').trim()) {
        this.url = `http://127.0.0.1:${fs.readFileSync(portFile, 'utf8').trim()}`;
        try { if ((await fetch(this.url + '/readyz')).status === 200) return; } catch (_) { /* not yet */ }
      }
      await sleep(50);
    }
    throw new Error(`the daemon did not start: ${this.logTail()}`);
  }
  logTail() {
    try { return fs.readFileSync(path.join(this.dir, 'daemon.log'), 'utf8').slice(-2000); } catch (_) { return ''; }
  }
  async stop() {
    if (this.proc && !this.exited) {
      const done = new Promise((r) => this.proc.on('exit', r));
      this.proc.kill('SIGTERM');
      await Promise.race([done, sleep(20000)]);
      if (!this.exited) this.proc.kill('SIGKILL');
    }
    fs.rmSync(this.dir, {recursive: true, force: true});
  }
  // The API from node, with a key by name.
  async call(keyName, method, p, {json, body, headers = {}} = {}) {
    const h = {Authorization: `Bearer ${this.keys[keyName]}`, ...headers};
    if (json !== undefined) h['Content-Type'] = 'application/json';
    const res = await fetch(this.url + p, {method, headers: h, body: json !== undefined ? JSON.stringify(json) : body});
    const type = res.headers.get('content-type') || '';
    const data = type.startsWith('application/json') ? await res.json() : Buffer.from(await res.arrayBuffer());
    if (res.status >= 400) throw new Error(`${method} ${p}: ${res.status} ${JSON.stringify(data)}`);
    return data;
  }
  async enrol(keyName, file, meta = {}) {
    const q = new URLSearchParams({name: path.basename(file), ...meta});
    return this.call(keyName, 'POST', '/v1/skulls?' + q, {body: fs.readFileSync(file),
      headers: {'Content-Type': 'application/octet-stream'}});
  }
}

export async function launchBrowser() {
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'swkdd-chromium-'));
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: {width: 1440, height: 900},
    args: ['--headless=new', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
  context.profile = profile;
  return context;
}

export async function closeBrowser(context) {
  await context.close();
  fs.rmSync(context.profile, {recursive: true, force: true});
}

// ---- PNG (8-bit RGB / RGBA, not interlaced: what chromium writes) -------------------
export function decodePng(buf) {
  let off = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), type = buf.toString('ascii', off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('unsupported PNG');
      channels = {2: 3, 6: 4}[data[9]];
      if (!channels) throw new Error('unsupported PNG colour type ' + data[9]);
    } else if (type === 'IDAT') idat.push(data);
    off += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat)), stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? px[y * stride + x - channels] : 0, b = y ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y ? px[(y - 1) * stride + x - channels] : 0;
      let v = line[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = v & 255;
    }
  }
  return {width, height, channels, px};
}

// Pixels further than `tol` from colour rgb, and pixels that differ between two images.
export function countUnlike(img, rgb, tol = 24) {
  let n = 0;
  for (let i = 0; i < img.px.length; i += img.channels)
    if (Math.abs(img.px[i] - rgb[0]) + Math.abs(img.px[i + 1] - rgb[1]) + Math.abs(img.px[i + 2] - rgb[2]) > tol) n++;
  return n;
}
export function countChanged(a, b, tol = 24) {
  let n = 0;
  for (let i = 0; i < a.px.length; i += a.channels)
    if (Math.abs(a.px[i] - b.px[i]) + Math.abs(a.px[i + 1] - b.px[i + 1]) + Math.abs(a.px[i + 2] - b.px[i + 2]) > tol) n++;
  return n;
}

// ---- the runner -------------------------------------------------------------------
const tests = [];
// BROWSER_TESTS=regex runs only the tests whose name matches (while working on one).
export function test(name, fn) {
  if (!process.env.BROWSER_TESTS || new RegExp(process.env.BROWSER_TESTS).test(name)) tests.push({name, fn});
}
export function assert(cond, what) { if (!cond) throw new Error(what); }
export function near(a, b, tol, what) {
  if (!(Math.abs(a - b) <= tol)) throw new Error(`${what}: ${a} vs ${b} (tolerance ${tol})`);
}

export async function run(setup, teardown) {
  let passed = 0, failed = 0;
  let env;
  try {
    env = await setup();
  } catch (err) {
    console.log(`FAIL setup: ${err.stack || err}`);
    console.log(`0 passed, ${tests.length} failed`);
    process.exitCode = 1;
    if (teardown) await teardown(env).catch(() => {});
    return;
  }
  for (const t of tests) {
    const t0 = Date.now();
    try {
      await t.fn(env);
      passed++;
      console.log(`ok   ${t.name} (${Date.now() - t0} ms)`);
    } catch (err) {
      failed++;
      console.log(`FAIL ${t.name}: ${err.stack || err}`);
      if (env && env.onFailure) await env.onFailure(t.name).catch(() => {});
    }
  }
  if (teardown) await teardown(env).catch((err) => console.log(`teardown: ${err}`));
  console.log(`${passed} passed, ${failed} failed`);
  process.exitCode = failed ? 1 : 0;
}
