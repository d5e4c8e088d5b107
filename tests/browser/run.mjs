// run.mjs — the intranet page in a real browser (Debian's chromium, headless, through
// playwright-core) against the real daemon on a loopback port with a real database.
// Every number the page shows is checked against the API's own answer for the same
// request, never against a number written here. Screenshots of the main screens go to
// build/screenshots/. Run by tests/browser.test.sh (and so by `make test`).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {execFileSync} from 'node:child_process';
import {BIN, DATA, Daemon, SHOTS, assert, closeBrowser, countChanged, countUnlike, decodePng,
  launchBrowser, near, run, sleep, test} from './harness.mjs';

const XSS = '<img src=x onerror=alert(1)>';
const PANE_BG = [0x20, 0x24, 0x2b];
const T = 60000; // generous: the sanitizer build computes descriptors several times slower

async function newPage(env) {
  const page = await env.browser.newPage();
  page.dialogs = [];
  page.cspErrors = [];
  page.on('dialog', (d) => { page.dialogs.push(d.message()); d.dismiss().catch(() => {}); });
  page.on('console', (m) => { if (/Content.Security.Policy/i.test(m.text())) page.cspErrors.push(m.text()); });
  page.on('pageerror', (e) => page.cspErrors.push('page error: ' + e.message));
  env.pages.push(page);
  return page;
}

async function signIn(env, page, keyName, daemon = env.d) {
  await page.goto(daemon.url + '/');
  await page.fill('#key', daemon.keys[keyName]);
  await page.click('#signin button[type=submit]');
  await page.waitForSelector('#who-name', {timeout: T});
}

// Polls fn() until it gives a truthy value (returned), or throws `what` at the deadline.
async function until(fn, what, ms = T) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() > end) throw new Error(`not within ${ms} ms: ${what}`);
    await sleep(50);
  }
}

// A canvas's screenshot once it shows something other than the pane's background.
async function drawnShot(locator, what) {
  return until(async () => {
    const img = decodePng(await locator.screenshot());
    return countUnlike(img, PANE_BG) > img.width * img.height * 0.03 ? img : null;
  }, what + ' draws a skull');
}

// A percentage as the page shows it: three significant digits, and below 0.001 % (an
// identical copy aligns to rounding error, e.g. 2e-14 %) "< 0.001 %".
const pct = (v) => (v === 0 ? '0 %' : v < 0.001 ? '< 0.001 %' : `${Number(v.toPrecision(3))} %`);

async function shot(page, name) {
  fs.mkdirSync(SHOTS, {recursive: true});
  await page.screenshot({path: path.join(SHOTS, name + '.png'), fullPage: true});
}

// Searches with the file through the page and waits for its answer. Returns {sawComputing}:
// whether the "computing descriptor" state was shown. A fast query shows it for less than
// a frame, so it is not waited for: a MutationObserver, set up before the upload, records
// every change of the phase line, and the state is read from that record.
async function searchWithFile(page, file, k) {
  await page.goto(page.url().split('#')[0] + '#/search');
  await page.waitForSelector('#mesh-file', {state: 'attached'});
  if (k) await page.fill('#opt-k', String(k));
  await page.evaluate(() => {
    window.sawComputing = false;
    new MutationObserver((records) => {
      for (const r of records) {
        const el = r.target.nodeType === 1 ? r.target : r.target.parentElement;
        if (el && el.id === 'search-phase' && el.classList.contains('busy') && /computing/.test(el.textContent))
          window.sawComputing = true;
      }
    }).observe(document.body, {subtree: true, childList: true, attributes: true, characterData: true});
  });
  await page.setInputFiles('#mesh-file', file);
  await page.waitForSelector('#results-table tbody tr, #search-status .error', {timeout: 3 * T});
  return {sawComputing: await page.evaluate(() => window.sawComputing)};
}

async function setup() {
  const d = new Daemon('main');
  d.key('lab-admin', 'admin');
  d.key('lab-reader', 'reader');
  d.key('lab-writer', 'writer');
  d.key('lab-temp', 'reader');
  await d.start();
  const ids = {};
  ids.full = (await d.enrol('lab-admin', path.join(DATA, 'odedstein_skull.obj'), {label: 'odedstein full', case_number: '2024-17', sex: 'female', age: '41', tags: 'museum,adult'})).id;
  for (const f of ['openforge_skull_b.stl', 'openforge_skull_c.stl', 'openforge_skull_d.stl', 'openforge_skull_g.stl'])
    ids[f] = (await d.enrol('lab-admin', path.join(DATA, f), {label: f.replace(/\.stl$/, ''), population: 'openforge'})).id;
  ids.xss = (await d.enrol('lab-admin', path.join(DATA, 'openforge_skull_e.stl'), {label: XSS, notes: XSS, tags: XSS})).id;
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'swkdd-browser-files-'));
  const browser = await launchBrowser();
  return {d, ids, tmp, browser, pages: [],
    async onFailure(name) {
      for (const p of this.pages) if (!p.isClosed()) await shot(p, 'failed-' + name.replace(/\W+/g, '_').slice(0, 40)).catch(() => {});
      for (const p of this.pages) if (p.cspErrors.length) console.log('page errors: ' + p.cspErrors.join(' | '));
      console.log('daemon log tail:\n' + d.logTail());
    }};
}

async function teardown(env) {
  if (!env) return;
  await closeBrowser(env.browser).catch(() => {});
  await env.d.stop();
  if (env.busy) await env.busy.stop();
  fs.rmSync(env.tmp, {recursive: true, force: true});
}

test('the page and its assets carry the security headers; the page breaks none of them', async (env) => {
  const res = await fetch(env.d.url + '/');
  const csp = res.headers.get('content-security-policy') || '';
  assert(res.status === 200 && (res.headers.get('content-type') || '').startsWith('text/html'), `GET / ${res.status} ${res.headers.get('content-type')}`);
  assert(csp.includes("default-src 'self'") && csp.includes("script-src 'self'") && csp.includes("frame-ancestors 'none'"), 'CSP: ' + csp);
  assert(!/unsafe-inline|unsafe-eval/.test(csp), 'CSP allows inline or eval: ' + csp);
  assert(res.headers.get('x-content-type-options') === 'nosniff', 'nosniff');
  assert(res.headers.get('x-frame-options') === 'DENY', 'frame denial');
  assert(res.headers.get('referrer-policy') === 'no-referrer', 'Referrer-Policy');
  const etag = res.headers.get('etag');
  assert(etag && res.headers.get('cache-control') === 'no-cache', 'ETag and revalidation');
  const again = await fetch(env.d.url + '/', {headers: {'If-None-Match': etag}});
  assert(again.status === 304, `If-None-Match gives ${again.status}`);
  const js = await fetch(env.d.url + '/web/vendor/three/three.module.js');
  assert(js.status === 200 && js.headers.get('content-type').startsWith('text/javascript'), 'three.js served as JavaScript');
  const api = await fetch(env.d.url + '/v1/whoami');
  assert(api.status === 401 && api.headers.get('content-security-policy') === csp, 'API answers carry the same headers');
  const page = await newPage(env);
  await page.goto(env.d.url + '/');
  await page.waitForSelector('#signin');
  await shot(page, 'signin');
  assert(page.cspErrors.length === 0, 'console: ' + page.cspErrors.join(' | '));
  await page.close();
});

test('a reader key: name and role in the header, no enrolment, editing or deleting offered', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  assert(await page.textContent('#who-name') === 'lab-reader', 'key name shown');
  assert(await page.textContent('#who-role') === 'reader', 'role shown');
  assert(await page.locator('nav a[href="#/enrol"]').count() === 0, 'Enrol is not offered to a reader');
  assert(await page.locator('nav a[href="#/jobs"]').count() === 0, 'bulk jobs are not offered to a reader');
  await page.goto(env.d.url + '/#/skull/' + env.ids.full);
  await page.waitForSelector('#record-title');
  assert(await page.locator('button.edit').count() === 0 && await page.locator('button.delete').count() === 0, 'no edit/delete for a reader');
  assert(await page.evaluate(() => document.cookie === '' && localStorage.length === 0), 'no cookie, nothing in localStorage');
  await page.click('text=Sign out');
  await page.waitForSelector('#signin');
  assert(await page.evaluate(() => sessionStorage.length === 0), 'signing out forgets the key');
  await page.close();
});

test('a writer key: enrolment and bulk jobs offered, deleting not', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-writer');
  assert(await page.textContent('#who-role') === 'writer', 'role shown');
  assert(await page.locator('nav a[href="#/enrol"]').count() === 1, 'Enrol offered');
  await page.click('nav a[href="#/enrol"]');
  await page.waitForSelector('#enrol-form');
  await page.goto(env.d.url + '/#/skull/' + env.ids.full);
  await page.waitForSelector('#record-title');
  assert(await page.locator('button.edit').count() === 1, 'edit offered to a writer');
  assert(await page.locator('button.delete').count() === 0, 'delete not offered to a writer');
  await page.close();
});

test('search by upload: the low-resolution odedstein skull finds the full one first, with the API\'s similarity', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  const file = path.join(DATA, 'odedstein_skull_low.obj');
  const {sawComputing} = await searchWithFile(page, file);
  const api = await env.d.call('lab-reader', 'POST', '/v1/search?name=odedstein_skull_low.obj', {body: fs.readFileSync(file), headers: {'Content-Type': 'application/octet-stream'}});
  const first = page.locator('#results-table tbody tr').first();
  assert(await first.getAttribute('data-id') === env.ids.full, 'first row is odedstein_skull.obj');
  assert(api.results[0].id === env.ids.full, 'and so is the API\'s');
  const shown = Number(await first.locator('.sim-value').textContent());
  near(shown, api.results[0].similarity, 0.0005, 'similarity shown vs the API');
  assert(await page.locator('#results-table tbody tr').count() === api.results.length, 'as many rows as the API gives');
  assert(await sawComputing, 'the "computing descriptor" state was shown');
  await page.waitForSelector('#results-table tbody tr .thumb img', {timeout: T});
  await shot(page, 'search');
  await page.close();
});

test('a coarse query (made with the simplifier) shows the coarse_mesh badge with its message', async (env) => {
  const ply = await env.d.call('lab-reader', 'POST', '/v1/preview?max_faces=1200', {body: fs.readFileSync(path.join(DATA, 'odedstein_skull_low.obj')), headers: {'Content-Type': 'application/octet-stream'}});
  const file = path.join(env.tmp, 'coarse_low.ply');
  fs.writeFileSync(file, ply);
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  await searchWithFile(page, file);
  const api = await env.d.call('lab-reader', 'POST', '/v1/search', {body: ply, headers: {'Content-Type': 'application/octet-stream'}});
  const w = api.query.warnings.find((x) => x.code === 'coarse_mesh');
  assert(w, 'the API calls the query coarse: ' + JSON.stringify(api.query.warnings));
  const badge = page.locator('#query-summary .warning');
  assert(await badge.locator('.badge').textContent() === 'coarse_mesh', 'badge shown');
  assert(await badge.locator('.warning-message').textContent() === w.message, 'with the API\'s message');
  await page.close();
});

test('3D view: both canvases draw a skull, rotating one turns the other; /v1/compare\'s variants shown', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  const file = path.join(DATA, 'odedstein_skull_low.obj');
  await searchWithFile(page, file);
  await page.locator('#results-table tbody tr').first().locator('button.view3d').click();
  const t0 = Date.now();
  await page.waitForSelector('.pane.drawn >> nth=1', {timeout: 2 * T});
  await page.waitForSelector('#compare-result', {timeout: 2 * T});
  if (process.env.BROWSER_TIMING) console.log(`3D view drawn in ${Date.now() - t0} ms`);
  const left = page.locator('#canvas-left'), right = page.locator('#canvas-right');
  const l0 = await drawnShot(left, 'the left canvas'), r0 = await drawnShot(right, 'the right canvas');
  const area = l0.width * l0.height;
  await shot(page, 'view3d');
  const box = await left.boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  for (let i = 1; i <= 3; i++) await page.mouse.move(box.x + box.width / 2 + 60 * i, box.y + box.height / 2 + 12 * i);
  await page.mouse.up();
  if (process.env.BROWSER_TIMING) console.log(`dragged at ${Date.now() - t0} ms`);
  await until(async () => countChanged(l0, decodePng(await left.screenshot())) > area * 0.01, 'the dragged view turned');
  await until(async () => countChanged(r0, decodePng(await right.screenshot())) > area * 0.01, 'the other view followed');
  const form = new FormData();
  form.append('a', new Blob([fs.readFileSync(file)]), 'odedstein_skull_low.obj');
  form.append('b', env.ids.full);
  const api = await env.d.call('lab-reader', 'POST', '/v1/compare', {body: form});
  for (const v of ['spectrum', 'swkdd', 'wkdd_cdf', 'wkdd_svd'])
    near(Number(await page.textContent(`#compare-result tr[data-variant=${v}] .cmp-sim`)), api.variants[v].similarity, 0.00005, v);
  await page.click('button.reset-view');
  await page.close();
});

test('aligned overlay: the moving preview painted on the fixed skull, figures as /v1/compare?align=true gives', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  const file = path.join(DATA, 'odedstein_skull_low.obj');
  await searchWithFile(page, file);
  await page.locator(`#results-table tbody tr[data-id="${env.ids.full}"] button.view3d`).click();
  await page.waitForSelector('.pane.drawn >> nth=1', {timeout: 2 * T});
  await page.click('button.align-view');
  await page.waitForSelector('#aligned-pane.drawn, #aligned-out .error', {timeout: 3 * T});
  assert(await page.locator('#aligned-out .error').count() === 0, 'aligned: ' + await page.textContent('#aligned-out'));
  assert((await page.textContent('#aligned-pane .pane-status')) === '', 'painted: ' + await page.textContent('#aligned-pane .pane-status'));
  await drawnShot(page.locator('#canvas-aligned'), 'the aligned canvas');
  // the same request from node: the query's preview (what the page draws) onto the record
  const preview = await env.d.call('lab-reader', 'POST', '/v1/preview?name=odedstein_skull_low.obj', {body: fs.readFileSync(file), headers: {'Content-Type': 'application/octet-stream'}});
  const form = new FormData();
  form.append('a', new Blob([preview]), 'moving-preview.ply');
  form.append('b', env.ids.full);
  const al = (await env.d.call('lab-reader', 'POST', '/v1/compare?align=true', {body: form})).alignment;
  assert(!al.error && al.deviations.count === al.vertices, 'the API aligned the preview: ' + JSON.stringify(al).slice(0, 200));
  const s3 = (v) => Number(v.toPrecision(3)).toString();
  for (const k of ['rms', 'rms_trimmed', 'median', 'p90']) {
    assert(await page.textContent(`#aligned-figures tr[data-figure=${k}] .fig-abs`) === s3(al.distances[k]), `${k} in units`);
    assert(await page.textContent(`#aligned-figures tr[data-figure=${k}] .fig-rel`) === s3(100 * al.relative[k]), `${k} in %`);
  }
  assert(await page.textContent('#fig-overlap') === `${s3(100 * al.overlap)} %`, 'overlap');
  assert(await page.textContent('#fig-scale') === s3(al.transform.scale), 'scale');
  assert(await page.textContent('#fig-vertices') === String(al.vertices), 'as many deviations as vertices drawn');
  assert((await page.textContent('#aligned-legend')).includes(`${s3(100 * al.colour_scale.max_relative)} %`), 'legend in %');
  await page.locator('#aligned-pane').scrollIntoViewIfNeeded();
  await shot(page, 'aligned');
  const download = page.waitForEvent('download', {timeout: 3 * T});
  await page.click('button.download-ply');
  const saved = await (await download).path();
  const head = fs.readFileSync(saved).subarray(0, 400).toString('latin1');
  assert(head.startsWith('ply') && /property uchar red/.test(head), 'a vertex-coloured PLY: ' + head.slice(0, 120));
  assert(page.cspErrors.length === 0, 'no CSP violation: ' + page.cspErrors.join(' | '));
  await page.close();
});

test('verify top 3 in the search form: the verification column and rank by verified as the API answers; no_mesh in its words', async (env) => {
  // a record enrolled from the query's own descriptor alone: ranked first, with no mesh
  const desc = JSON.parse(execFileSync(BIN, ['describe', path.join(DATA, 'odedstein_skull_low.obj'), '--json']).toString());
  const only = (await env.d.call('lab-admin', 'POST', '/v1/skulls', {json: {...desc, metadata: {label: 'descriptor only'}}})).id;
  try {
    const page = await newPage(env);
    await signIn(env, page, 'lab-reader');
    await page.goto(env.d.url + '/#/search');
    await page.waitForSelector('#opt-verify');
    assert(await page.isDisabled('#opt-rank_by'), 'rank by verified is not offered before N >= 1');
    await page.fill('#opt-verify', '3');
    assert(await page.isEnabled('#opt-rank_by'), 'and is with N = 3');
    const file = path.join(DATA, 'odedstein_skull_low.obj'), body = fs.readFileSync(file);
    const octet = {'Content-Type': 'application/octet-stream'};
    const check = async (res, what) => {
      const rows = await page.locator('#results-table tbody tr').evaluateAll((trs) => trs.map((tr) => ({
        id: tr.dataset.id, rank: tr.cells[0].textContent, cell: tr.querySelector('.verification-cell')?.textContent,
        score: tr.querySelector('.ver-score')?.textContent, median: tr.querySelector('.ver-median')?.textContent,
        overlap: tr.querySelector('.ver-overlap')?.textContent})));
      assert(JSON.stringify(rows.map((r) => r.id)) === JSON.stringify(res.results.map((r) => r.id)), `${what}: the API's order ${JSON.stringify(res.results.map((r) => [r.id, r.similarity]))}, the page's ${JSON.stringify(rows)}`);
      res.results.forEach((r, i) => {
        assert(rows[i].rank === String(r.rank), `${what}: rank of row ${i}`);
        const v = r.verification;
        if (!v) assert(rows[i].cell === 'not verified', `${what}: row ${i} unverified`);
        else if (v.error) assert(rows[i].cell === v.message, `${what}: row ${i} says ${rows[i].cell}, the API ${v.message}`);
        else {
          assert(rows[i].score === `p90 ${pct(100 * v.relative.p90)}`, `${what}: row ${i} score ${rows[i].score}`);
          assert(rows[i].median === `median ${pct(100 * v.relative.median)}`, `${what}: row ${i} median ${rows[i].median}`);
          assert(rows[i].overlap === `overlap ${pct(100 * v.overlap)}`, `${what}: row ${i} overlap ${rows[i].overlap}`);
        }
      });
    };
    await page.setInputFiles('#mesh-file', file);
    await page.waitForSelector('#results-table tbody tr', {timeout: 3 * T});
    // the same request from node, with the options the form sends (its variant, its k)
    const same = `variant=${await page.inputValue('#opt-variant')}&k=${await page.inputValue('#opt-k')}&name=odedstein_skull_low.obj`;
    const plain = await env.d.call('lab-reader', 'POST', '/v1/search?verify=3&' + same, {body, headers: octet});
    assert(plain.verified === 3 && plain.results.slice(0, 3).some((r) => r.id === only && r.verification.error === 'no_mesh'), 'the descriptor-only record is among the verified and has no mesh');
    await check(plain, 'verify=3');
    await page.check('#opt-rank_by');
    await page.click('text=Search again');
    await page.waitForFunction(() => /ranked by p90 distance/.test(document.querySelector('#query-summary')?.textContent || ''), null, {timeout: 3 * T});
    const ranked = await env.d.call('lab-reader', 'POST', '/v1/search?verify=3&rank_by=verified&' + same, {body, headers: octet});
    assert(JSON.stringify(ranked.results.map((r) => r.id)) !== JSON.stringify(plain.results.map((r) => r.id)), 'the API reorders (no_mesh goes after the verified)');
    await check(ranked, 'rank_by=verified');
    const scores = await page.locator('#results-table tbody tr .verification').evaluateAll((ss) => ss.map((x) => Number(x.dataset.p90)));
    assert(scores.length >= 2 && scores.every((x, i) => i === 0 || scores[i - 1] <= x), 'rank_by=verified: the verified rows in p90 order ' + JSON.stringify(scores));
    await shot(page, 'search-verified');
    // the aligned view of a record with no mesh (its row offers no 3D view; its address
    // still opens one) says so as the API does
    await page.evaluate((id) => { location.hash = '#/view/' + encodeURIComponent(id); }, only);
    await page.click('button.align-view');
    await page.waitForSelector('#aligned-out .error', {timeout: 3 * T});
    const form = new FormData();
    form.append('a', new Blob([body]), 'odedstein_skull_low.obj');
    form.append('b', only);
    const al = (await env.d.call('lab-reader', 'POST', '/v1/compare?align=true&deviations=none', {body: form})).alignment;
    assert(al.error === 'no_mesh', 'the API: no_mesh');
    assert((await page.textContent('#aligned-error strong')) === al.message, 'shown as the API words it: ' + await page.textContent('#aligned-out'));
    await page.close();
  } finally {
    await env.d.call('lab-admin', 'DELETE', `/v1/skulls/${only}`);
  }
});

test('similarity matrix: (k+1)² cells, each /v1/compare\'s value', async (env) => {
  const k = 3;
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  const file = path.join(DATA, 'odedstein_skull_low.obj');
  await searchWithFile(page, file, k);
  const variant = await page.inputValue('#opt-variant');
  const ids = await page.locator('#results-table tbody tr').evaluateAll((rows) => rows.map((r) => r.dataset.id));
  assert(ids.length === k, `k = ${k} rows`);
  await page.click('button.matrix-button');
  await page.waitForSelector('#heatmap', {timeout: 3 * T});
  const cells = await page.locator('#heatmap td.cell').evaluateAll((c) => c.map((x) => ({i: +x.dataset.i, j: +x.dataset.j, v: x.dataset.value, text: x.textContent})));
  assert(cells.length === (k + 1) ** 2, `${cells.length} cells`);
  const mesh = fs.readFileSync(file);
  const expect = async (i, j) => {
    if (i === j) return 1;
    if (i === 0 || j === 0) {
      const form = new FormData();
      form.append('a', new Blob([mesh]), 'odedstein_skull_low.obj');
      form.append('b', ids[Math.max(i, j) - 1]);
      return (await env.d.call('lab-reader', 'POST', '/v1/compare', {body: form})).variants[variant].similarity;
    }
    return (await env.d.call('lab-reader', 'POST', '/v1/compare', {json: {a: ids[i - 1], b: ids[j - 1]}})).variants[variant].similarity;
  };
  for (const c of cells) {
    const want = await expect(c.i, c.j);
    near(Number(c.v), want, 1e-9, `cell ${c.i},${c.j}`);
    assert(c.text === want.toFixed(2), `cell ${c.i},${c.j} reads ${c.text}`);
  }
  const self = (await env.d.call('lab-reader', 'POST', '/v1/compare', {json: {a: ids[0], b: ids[0]}})).variants[variant].similarity;
  near(self, 1, 1e-12, 'the API agrees that the diagonal is 1');
  await page.hover('#heatmap td.cell[data-i="0"][data-j="1"]');
  assert((await page.textContent('#matrix-readout')).includes(Number(cells.find((c) => c.i === 0 && c.j === 1).v).toFixed(4)), 'value on hover');
  await shot(page, 'matrix');
  await page.close();
});

test('a bulk archive through the page reaches done, with the right counts and the broken file\'s error', async (env) => {
  const dir = path.join(env.tmp, 'bulk');
  fs.mkdirSync(path.join(dir, 'skulls'), {recursive: true});
  fs.copyFileSync(path.join(DATA, 'myohub_skull.stl'), path.join(dir, 'skulls/myohub.stl'));
  fs.copyFileSync(path.join(DATA, 'clayscan_skull.obj'), path.join(dir, 'skulls/clayscan.obj'));
  fs.writeFileSync(path.join(dir, 'skulls/broken.obj'), 'v 0 0 0\nv 1 0 0\nf 1 2 7\nthis is not obj\n');
  fs.copyFileSync(path.join(DATA, 'openforge_skull_b.stl'), path.join(dir, 'skulls/again.stl')); // enrolled already
  fs.writeFileSync(path.join(dir, 'manifest.csv'), 'file,label,sex\nskulls/myohub.stl,Myohub bulk,male\nskulls/clayscan.obj,Clayscan bulk,female\n');
  const archive = path.join(env.tmp, 'batch.tar.gz');
  execFileSync('tar', ['-czf', archive, '-C', dir, 'manifest.csv', 'skulls']);
  const page = await newPage(env);
  await signIn(env, page, 'lab-writer');
  await page.goto(env.d.url + '/#/enrol');
  await page.setInputFiles('#bulk-file', archive);
  await page.click('#bulk-form button[type=submit]');
  await page.waitForSelector('#job-status', {timeout: T});
  const jobId = decodeURIComponent(page.url().split('#/jobs/')[1]);
  await page.waitForFunction(() => ['done', 'failed', 'cancelled'].includes(document.querySelector('#job-status')?.textContent), null, {timeout: 5 * T});
  const job = await env.d.call('lab-writer', 'GET', `/v1/jobs/${jobId}`);
  assert(await page.textContent('#job-status') === 'done' && job.status === 'done', `status ${job.status}`);
  assert(job.total === 4 && job.done === 2 && job.failed === 1 && job.duplicates === 1, 'the API counts 2 done, 1 failed, 1 duplicate: ' + JSON.stringify(job));
  for (const k of ['total', 'done', 'failed', 'duplicates', 'pending'])
    assert(await page.textContent('#job-' + k) === String(job[k]), `${k} shown as the API gives it`);
  const row = page.locator('#job-errors tbody tr');
  assert(await row.count() === 1, 'one failed entry listed');
  assert((await row.locator('td').nth(1).textContent()) === 'skulls/broken.obj', 'the broken file named');
  assert((await row.locator('td').nth(3).textContent()) === job.errors[0].error.message, 'with the API\'s error message');
  // the duplicate named, with the record it duplicates, as ?entries=all gives them
  const dup = (await env.d.call('lab-writer', 'GET', `/v1/jobs/${jobId}?entries=all`)).entries.find((e) => e.status === 'duplicate');
  assert(dup && dup.file === 'skulls/again.stl' && dup.id === env.ids['openforge_skull_b.stl'], 'the API: ' + JSON.stringify(dup));
  const dupRow = page.locator('#job-duplicates tbody tr');
  await dupRow.first().waitFor({timeout: T});
  assert(await dupRow.count() === 1, 'one duplicate listed');
  assert((await dupRow.locator('td').nth(1).textContent()) === dup.file, 'the duplicate file named');
  assert((await dupRow.locator('a').getAttribute('href')) === `#/skull/${encodeURIComponent(dup.id)}`, 'with a link to the record it duplicates');
  await shot(page, 'bulk-job');
  await page.close();
});

test('keyboard only: sign in with Enter, then Tab reaches the search file input, with a visible focus', async (env) => {
  const page = await newPage(env);
  await page.goto(env.d.url + '/');
  await page.waitForSelector('#key:focus');
  await page.keyboard.type(env.d.keys['lab-reader']);
  await page.keyboard.press('Enter');
  await page.waitForSelector('#who-name', {timeout: T});
  let reached = false;
  for (let i = 0; i < 12 && !reached; i++) {
    await page.keyboard.press('Tab');
    reached = await page.evaluate(() => document.activeElement && document.activeElement.id === 'mesh-file');
  }
  assert(reached, 'Tab reaches the file input');
  assert(await page.evaluate(() => getComputedStyle(document.querySelector('#drop')).outlineStyle !== 'none'), 'the drop zone shows focus');
  await page.close();
});

test('enrol one mesh with its metadata, edit it as a writer, delete it as an admin after the named confirmation', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-writer');
  await page.goto(env.d.url + '/#/enrol');
  await page.setInputFiles('#enrol-file', path.join(DATA, 'openforge_skull_f.stl'));
  await page.fill('#enrol-label', 'Skull F (page)');
  await page.fill('#enrol-case_number', '2025-3');
  await page.selectOption('#enrol-sex', 'male');
  await page.fill('#enrol-tags', 'page, test');
  await page.click('#enrol-form button[type=submit]');
  await page.waitForSelector('#enrol-out .ok a', {timeout: T});
  const id = decodeURIComponent((await page.getAttribute('#enrol-out .ok a', 'href')).split('#/skull/')[1]);
  const rec = await env.d.call('lab-reader', 'GET', `/v1/skulls/${id}`);
  assert(rec.label === 'Skull F (page)' && rec.case_number === '2025-3' && rec.sex === 'male' &&
    JSON.stringify(rec.tags) === '["page","test"]', 'stored as typed: ' + JSON.stringify(rec));
  await page.click('#enrol-out .ok a');
  await page.waitForSelector('button.edit');
  await page.click('button.edit');
  await page.fill('#edit-form input[name=label]', 'Skull F (edited)');
  await page.click('#edit-form button[type=submit]');
  await page.waitForFunction(() => document.querySelector('#record-title')?.textContent === 'Skull F (edited)', null, {timeout: T});
  assert((await env.d.call('lab-reader', 'GET', `/v1/skulls/${id}`)).label === 'Skull F (edited)', 'PATCHed');
  await page.close();
  const admin = await newPage(env);
  await signIn(env, admin, 'lab-admin');
  await admin.goto(env.d.url + '/#/skull/' + id);
  await admin.click('button.delete');
  assert((await admin.textContent('#delete-name')) === `Skull F (edited) (${id})`, 'the confirmation names the record');
  await admin.click('#delete-dialog button.confirm-delete');
  await admin.waitForSelector('#browse-table', {timeout: T});
  const gone = await fetch(`${env.d.url}/v1/skulls/${id}`, {headers: {Authorization: `Bearer ${env.d.keys['lab-admin']}`}});
  assert(gone.status === 404, 'deleted: ' + gone.status);
  for (const [w, h] of [[1280, 800], [1920, 1080]]) {
    await admin.setViewportSize({width: w, height: h});
    await admin.goto(env.d.url + '/#/browse');
    await admin.waitForSelector('#browse-table tbody tr');
    await admin.waitForFunction(() => !document.querySelector('.thumb-wait'), null, {timeout: 3 * T});
    const overflow = await admin.evaluate(() => document.documentElement.scrollWidth - document.documentElement.clientWidth);
    assert(overflow <= 0, `no sideways scrolling at ${w} px: ${overflow}`);
    await shot(admin, `browse-${w}`);
  }
  await admin.close();
});

test('the XSS label renders as text everywhere and no dialog opens', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-admin');
  await page.goto(env.d.url + '/#/browse');
  await page.waitForSelector(`#browse-table tr[data-id="${env.ids.xss}"]`);
  assert(await page.textContent(`#browse-table tr[data-id="${env.ids.xss}"] a.label`) === XSS, 'label shown literally in the list');
  assert(await page.textContent(`#browse-table tr[data-id="${env.ids.xss}"] .tag`) === XSS, 'tag shown literally');
  await page.goto(env.d.url + '/#/skull/' + env.ids.xss);
  await page.waitForSelector('#record-title');
  assert(await page.textContent('#record-title') === XSS, 'record title literal');
  assert(await page.textContent('.notes') === XSS, 'notes literal');
  const terms = await page.locator('dt').allTextContents();
  assert(terms.filter((t) => /version/i.test(t)).join() === 'Format version', 'the format version is listed once: ' + terms.join(', '));
  await page.click('button.delete');
  assert((await page.textContent('#delete-name')).includes(XSS), 'the delete confirmation names the record, literally');
  await page.click('#delete-dialog button.secondary');
  await page.waitForSelector('#audit-table', {timeout: T});
  await page.waitForFunction(() => !document.querySelector('.thumb-wait'), null, {timeout: T});
  assert(await page.locator('img[src="x"]').count() === 0, 'no <img src=x> was made');
  assert(page.dialogs.length === 0, 'no dialog opened: ' + page.dialogs.join(', '));
  assert(page.cspErrors.length === 0, 'no CSP violation: ' + page.cspErrors.join(' | '));
  await shot(page, 'record');
  await page.close();
});

test('a 401 in the middle of a session returns to sign-in', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-temp');
  await page.goto(env.d.url + '/#/browse');
  await page.waitForSelector('#browse-table');
  env.d.revoke('lab-temp');
  await page.click('#browse-filters button[type=submit]');
  await page.waitForSelector('#signin', {timeout: T});
  const note = await page.textContent('#signin-note');
  assert(/Signed out: .+/.test(note), 'the reason is shown: ' + note);
  assert(await page.evaluate(() => sessionStorage.length === 0), 'the key is forgotten');
  await page.close();
});

test('a 503 busy is shown, then the request is retried and answered', async (env) => {
  const b = env.busy = new Daemon('busy', ['--workers', '1', '--queue', '1']);
  b.key('lab-admin', 'admin');
  await b.start();
  await b.enrol('lab-admin', path.join(DATA, 'openforge_skull_c.stl'), {label: 'c'});
  const page = await newPage(env);
  await signIn(env, page, 'lab-admin', b);
  await page.goto(b.url + '/#/search');
  await page.waitForSelector('#mesh-file', {state: 'attached'});
  // fill the worker and its one queue place with two slow computations
  const big = fs.readFileSync(path.join(DATA, 'rat_skull.ply'));
  // one at a time: the second sent while the first still waits in the queue would be a 503
  const blockers = [];
  const waitFor = (res) => until(async () => {
    const m = (await b.call('lab-admin', 'GET', '/metrics')).toString();
    return res.every((r) => r.test(m));
  }, 'the daemon reports ' + res.join(' and '));
  blockers.push(b.call('lab-admin', 'POST', '/v1/search', {body: big, headers: {'Content-Type': 'application/octet-stream'}}));
  await waitFor([/swkdd_compute_running 1\b/]);
  blockers.push(b.call('lab-admin', 'POST', '/v1/search', {body: big, headers: {'Content-Type': 'application/octet-stream'}}));
  await waitFor([/swkdd_compute_queue_depth 1\b/, /swkdd_compute_running 1\b/]);
  const sawBusy = page.waitForSelector('#banner .busy', {timeout: T}).then(() => true, () => false);
  await page.setInputFiles('#mesh-file', path.join(DATA, 'openforge_skull_c.stl'));
  assert(await sawBusy, 'the busy state was shown');
  assert(/busy/i.test(await page.textContent('#banner')), 'with the daemon\'s words');
  await page.waitForSelector('#results-table tbody tr', {timeout: 3 * T});
  assert(await page.isHidden('#banner'), 'the banner goes once answered');
  await Promise.all(blockers);
  await page.close();
});

// ---- the page as a lab user meets it --------------------------------------------------

test('first load: the sign-in and search pages come gzip-compressed and without three.js, which loads with the first 3D view', async (env) => {
  const page = await newPage(env);
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Network.enable');
  await cdp.send('Network.setCacheDisabled', {cacheDisabled: true});
  const urls = new Map(), seen = [];
  cdp.on('Network.responseReceived', (ev) => urls.set(ev.requestId, {url: ev.response.url,
    encoding: (ev.response.headers['content-encoding'] || ev.response.headers['Content-Encoding'] || '')}));
  cdp.on('Network.loadingFinished', (ev) => { if (urls.has(ev.requestId)) seen.push({...urls.get(ev.requestId), bytes: ev.encodedDataLength}); });
  const total = () => seen.reduce((n, r) => n + r.bytes, 0);
  const three = () => seen.filter((r) => /three\.module\.js$/.test(r.url));
  await page.goto(env.d.url + '/');
  await page.waitForSelector('#signin');
  await page.waitForLoadState('networkidle');
  const atSignIn = total();
  await page.fill('#key', env.d.keys['lab-reader']);
  await page.click('#signin button[type=submit]');
  await page.waitForSelector('#who-name', {timeout: T});
  await page.waitForSelector('#mesh-file', {state: 'attached'});
  await page.waitForLoadState('networkidle');
  const atSearch = total();
  console.log(`     first load: ${atSignIn} bytes transferred for the sign-in page, ${atSearch} with the search page`);
  const assets = seen.filter((r) => /\/(web\/.*|)$/.test(new URL(r.url).pathname) && !/LICENSE$/.test(r.url));
  assert(assets.length >= 3 && assets.every((r) => r.encoding === 'gzip'), 'every asset sent gzip: ' + JSON.stringify(assets.map((r) => [r.url, r.encoding])));
  assert(three().length === 0, 'three.js is not loaded for the sign-in or the search page');
  assert(atSearch < 150000, `the page until the search form is under 150 KB: ${atSearch} bytes`);
  await page.goto(env.d.url + '/#/skull/' + env.ids.full);
  await page.click('text=3D view');
  await page.waitForSelector('.pane.drawn', {timeout: 2 * T});
  assert(three().length === 1 && three()[0].encoding === 'gzip', 'three.js loads, gzip, with the 3D view: ' + JSON.stringify(three()));
  assert(!/move together/.test(await page.textContent('.view-head')), 'one view alone is not said to move with another');
  await page.close();
});

test('Enter in a search option searches; the button reads "Search" until a search was made', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  await page.goto(env.d.url + '/#/search');
  await page.waitForSelector('#search-options');
  assert(await page.locator('button:has-text("Search again")').count() === 0, '"Search again" before any search');
  await page.setInputFiles('#mesh-file', path.join(DATA, 'openforge_skull_c.stl'));
  await page.waitForSelector('#results-table tbody tr', {timeout: 3 * T});
  assert(await page.locator('#results-table tbody tr').count() > 2, 'more than two rows at the default k');
  assert(await page.locator('button:has-text("Search again")').count() === 1, '"Search again" once searched');
  await page.fill('#opt-k', '2');
  await page.focus('#opt-k');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => document.querySelectorAll('#results-table tbody tr').length === 2, null, {timeout: 3 * T});
  await page.fill('#opt-tag', 'museum'); // only the full odedstein skull carries it
  await page.focus('#opt-tag');
  await page.keyboard.press('Enter');
  await page.waitForFunction((id) => {
    const rows = document.querySelectorAll('#results-table tbody tr');
    return rows.length === 1 && rows[0].dataset.id === id;
  }, env.ids.full, {timeout: 3 * T});
  await page.close();
});

test('verify=5, rank by verified: the table fits at 1280 and 1400 px; tiny medians readable; a descriptor-only row asks for no picture or 3D view', async (env) => {
  const low = path.join(DATA, 'odedstein_skull_low.obj');
  const desc = JSON.parse(execFileSync(BIN, ['describe', low, '--json']).toString());
  const only = (await env.d.call('lab-admin', 'POST', '/v1/skulls', {json: {...desc, metadata: {label: 'descriptor only, from the query'}}})).id;
  const twin = (await env.d.enrol('lab-admin', low, {label: 'odedstein low, the query itself'})).id;
  try {
    const page = await newPage(env);
    const asked = [];
    page.on('request', (r) => asked.push(r.url()));
    await signIn(env, page, 'lab-reader');
    await page.goto(env.d.url + '/#/search');
    await page.fill('#opt-verify', '5');
    await page.check('#opt-rank_by');
    await page.setInputFiles('#mesh-file', low);
    await page.waitForFunction(() => /ranked by p90 distance/.test(document.querySelector('#query-summary')?.textContent || ''), null, {timeout: 3 * T});
    await page.waitForFunction(() => !document.querySelector('.thumb-wait'), null, {timeout: 3 * T});
    const same = `verify=5&rank_by=verified&variant=${await page.inputValue('#opt-variant')}&k=${await page.inputValue('#opt-k')}&name=odedstein_skull_low.obj`;
    const res = await env.d.call('lab-reader', 'POST', '/v1/search?' + same, {body: fs.readFileSync(low), headers: {'Content-Type': 'application/octet-stream'}});
    const t = res.results.find((r) => r.id === twin), o = res.results.find((r) => r.id === only);
    assert(t && t.verification && 100 * t.verification.relative.median < 0.001, 'the API: the identical copy aligns to rounding error: ' + JSON.stringify(t && t.verification));
    assert(o && o.verification && o.verification.error === 'no_mesh', 'the API: the descriptor-only record is verified as no_mesh');
    const twinMedian = await page.textContent(`#results-table tr[data-id="${twin}"] .ver-median`);
    assert(twinMedian === `median ${pct(100 * t.verification.relative.median)}` && twinMedian === 'median < 0.001 %', 'the identical copy reads ' + twinMedian);
    // the descriptor-only row: no 3D view, no thumbnail asked for
    assert(await page.locator(`#results-table tr[data-id="${only}"] button.view3d`).count() === 0, 'no 3D button for a record without a mesh');
    assert(await page.locator('#results-table tbody tr button.view3d').count() === res.results.length - 1, 'a 3D button for every other row');
    assert(await page.textContent(`#results-table tr[data-id="${only}"] .thumb`) === 'no mesh', 'its picture cell says why there is none');
    for (const [w, h] of [[1280, 800], [1400, 900]]) {
      await page.setViewportSize({width: w, height: h});
      const m = await page.evaluate(() => {
        const wrap = document.querySelector('#results-table').closest('.table-wrap');
        const cut = [...document.querySelectorAll('#results-table .verification-cell, #results-table .ver-rank')]
          .filter((el) => el.scrollWidth > el.clientWidth + 1 || el.getBoundingClientRect().right > wrap.getBoundingClientRect().right + 0.5)
          .map((el) => el.textContent);
        const buttons = [...document.querySelectorAll('#results-table button.view3d')].map((b) => b.getBoundingClientRect());
        return {scroll: wrap.scrollWidth, client: wrap.clientWidth, cut, vw: document.documentElement.clientWidth,
          outside: buttons.filter((r) => r.left < 0 || r.right > document.documentElement.clientWidth).length};
      });
      await shot(page, `search-verified-${w}`);
      assert(m.scroll <= m.client, `at ${w} px the table is ${m.scroll} px wide in a ${m.client} px box`);
      assert(m.outside === 0, `at ${w} px ${m.outside} 3D buttons lie outside the ${m.vw} px viewport`);
      assert(m.cut.length === 0, `at ${w} px cut off: ${JSON.stringify(m.cut)}`);
    }
    await page.setViewportSize({width: 1440, height: 900});
    // nor on its record page, nor in the list
    await page.goto(env.d.url + '/#/skull/' + only);
    await page.waitForSelector('#record-title');
    assert(await page.locator('text=3D view').count() === 0, 'no 3D view on its page');
    await page.goto(env.d.url + '/#/browse');
    await page.waitForSelector(`#browse-table tr[data-id="${only}"]`);
    await page.waitForFunction(() => !document.querySelector('.thumb-wait'), null, {timeout: 3 * T});
    const wrong = asked.filter((u) => u.includes(`/v1/skulls/${only}/`));
    assert(wrong.length === 0, 'nothing asked of a record that has no mesh: ' + wrong.join(', '));
    assert(asked.some((u) => u.includes(`/v1/skulls/${twin}/thumbnail`)), 'the thumbnail of a record with a mesh is asked for');
    await page.close();
  } finally {
    await env.d.call('lab-admin', 'DELETE', `/v1/skulls/${only}`);
    await env.d.call('lab-admin', 'DELETE', `/v1/skulls/${twin}`);
  }
});

test('Esc closes the delete dialog and removes it: opening it again makes one dialog', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-admin');
  await page.goto(env.d.url + '/#/skull/' + env.ids.full);
  await page.click('button.delete');
  await page.waitForSelector('#delete-dialog[open]');
  await page.keyboard.press('Escape');
  await page.waitForFunction(() => document.querySelectorAll('dialog#delete-dialog').length === 0, null, {timeout: T});
  await page.click('button.delete');
  await page.waitForSelector('#delete-dialog[open]');
  assert(await page.locator('dialog#delete-dialog').count() === 1, 'one dialog after opening it again');
  await page.click('#delete-dialog button.secondary');
  await page.waitForFunction(() => document.querySelectorAll('dialog#delete-dialog').length === 0, null, {timeout: T});
  assert((await env.d.call('lab-reader', 'GET', `/v1/skulls/${env.ids.full}`)).id === env.ids.full, 'nothing was deleted');
  await page.close();
});

test('a text file sent as a bulk archive gets one message, the API\'s, and no advice about meshes', async (env) => {
  const file = path.join(env.tmp, 'notes.txt');
  fs.writeFileSync(file, 'these are my notes, not an archive\n');
  const page = await newPage(env);
  await signIn(env, page, 'lab-writer');
  await page.goto(env.d.url + '/#/enrol');
  await page.setInputFiles('#bulk-file', file);
  await page.click('#bulk-form button[type=submit]');
  await page.waitForSelector('#bulk-out .error', {timeout: T});
  const form = new FormData();
  form.append('archive', new Blob([fs.readFileSync(file)]), 'notes.txt');
  const res = await fetch(env.d.url + '/v1/jobs', {method: 'POST', body: form, headers: {Authorization: `Bearer ${env.d.keys['lab-writer']}`}});
  const err = (await res.json()).error;
  assert(/not a tar, tar.gz or zip archive/.test(err.message), 'the API: ' + err.message);
  assert(await page.textContent('#bulk-out .error strong') === err.message, 'the API\'s message shown');
  const all = await page.textContent('#bulk-out .error');
  assert(!/OBJ|PLY|STL/.test(all), 'no advice that contradicts it: ' + all);
  await page.close();
});

test('the heat map colours a similarity the same in every matrix, on the fixed 0–1 scale of its legend', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  await page.goto(env.d.url + '/#/browse');
  const matrix = async (names) => {
    await page.click('nav a[href="#/browse"]'); // from the matrix too, back to the list
    await page.waitForSelector('#browse-table tbody tr');
    if (await page.textContent('#selected-count') !== '0 selected') await page.click('text=Clear selection');
    for (const n of names) await page.check(`#browse-table tr[data-id="${env.ids[n]}"] input[type=checkbox]`);
    await page.click('button.matrix-selection');
    await page.waitForSelector('#heatmap', {timeout: 3 * T});
    return page.locator('#heatmap td.cell').evaluateAll((c) => c.map((x) => ({i: +x.dataset.i, j: +x.dataset.j,
      v: Number(x.dataset.value), bg: getComputedStyle(x).backgroundColor})));
  };
  const a = await matrix(['openforge_skull_b.stl', 'openforge_skull_c.stl', 'openforge_skull_d.stl']);
  const diag = a.find((c) => c.i === 0 && c.j === 0).bg;
  const off = a.filter((c) => c.i !== c.j).sort((x, y) => y.v - x.v);
  assert(off[0].v < 0.95, 'the records are not near-identical: ' + off[0].v);
  assert(off[0].bg !== diag, `the largest off-diagonal similarity ${off[0].v.toFixed(3)} is not painted as 1.00 (${off[0].bg})`);
  assert(await page.textContent('#heatmap-legend .legend-min') === '0' && await page.textContent('#heatmap-legend .legend-max') === '1',
    'the legend spans 0 to 1: ' + await page.textContent('#heatmap-legend'));
  await shot(page, 'matrix-fixed-scale');
  const b = await matrix(['openforge_skull_b.stl', 'openforge_skull_c.stl', 'full']);
  const bc = (m) => m.find((c) => c.i === 0 && c.j === 1);
  near(bc(a).v, bc(b).v, 1e-12, 'the same pair in both');
  assert(bc(a).bg === bc(b).bg, `the same similarity, the same colour in both matrices: ${bc(a).bg} vs ${bc(b).bg}`);
  await page.close();
});

test('a wrong key at sign-in is "not accepted", not "signed out"', async (env) => {
  const page = await newPage(env);
  await page.goto(env.d.url + '/');
  await page.fill('#key', 'swk_this_is_not_a_key_of_this_daemon');
  await page.click('#signin button[type=submit]');
  await page.waitForSelector('#signin-error .error', {timeout: T});
  const text = await page.textContent('#signin');
  assert(/not accepted/.test(await page.textContent('#signin-error')), 'says the key was not accepted: ' + text);
  assert(!/Signed out/.test(text), 'does not say signed out: ' + text);
  assert(await page.evaluate(() => sessionStorage.length === 0), 'the wrong key is not kept');
  await page.close();
});

test('the 3D panes move by keyboard (arrows turn, + and - zoom, 0 resets) and show their focus ring whole', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-reader');
  await searchWithFile(page, path.join(DATA, 'odedstein_skull_low.obj'));
  await page.locator(`#results-table tbody tr[data-id="${env.ids.full}"] button.view3d`).click();
  await page.waitForSelector('.pane.drawn >> nth=1', {timeout: 2 * T});
  const left = page.locator('#canvas-left'), right = page.locator('#canvas-right');
  const start = await drawnShot(left, 'the left canvas'), rstart = await drawnShot(right, 'the right canvas');
  const area = start.width * start.height;
  let reached = false;
  for (let i = 0; i < 15 && !reached; i++) {
    await page.keyboard.press('Tab');
    reached = await page.evaluate(() => document.activeElement && document.activeElement.id === 'canvas-left');
  }
  assert(reached, 'Tab reaches the left pane');
  // the focus ring: the outline colour along the pane's left and bottom edges, inside the pane
  const ring = await until(async () => {
    const img = decodePng(await page.locator('#canvas-left').locator('xpath=..').screenshot());
    let leftEdge = 0, bottomEdge = 0;
    for (let y = 0; y < img.height; y++) for (let x = 0; x < 6; x++) {
      const k = (y * img.width + x) * img.channels;
      if (Math.abs(img.px[k] - 0xf0) + Math.abs(img.px[k + 1] - 0xa5) + Math.abs(img.px[k + 2]) < 60) leftEdge++;
    }
    for (let y = img.height - 6; y < img.height; y++) for (let x = 0; x < img.width; x++) {
      const k = (y * img.width + x) * img.channels;
      if (Math.abs(img.px[k] - 0xf0) + Math.abs(img.px[k + 1] - 0xa5) + Math.abs(img.px[k + 2]) < 60) bottomEdge++;
    }
    return leftEdge > img.height && bottomEdge > img.width ? {leftEdge, bottomEdge} : null;
  }, 'the focus ring shows along the pane\'s left and bottom edges', 10000);
  assert(ring, 'focus ring');
  // the left pane now shows its ring: compare it with itself so ringed; the right has none
  const unringed = async (loc) => decodePng(await loc.screenshot());
  const ringed = await unringed(left);
  const scrolled = await page.evaluate(() => window.scrollY);
  await page.keyboard.press('ArrowLeft');
  await until(async () => countChanged(ringed, await unringed(left)) > area * 0.01, 'ArrowLeft turns the focused view');
  await until(async () => countChanged(rstart, await unringed(right)) > area * 0.01, 'and the other follows');
  assert(await page.evaluate(() => window.scrollY) === scrolled, 'the arrow key does not scroll the page');
  await page.keyboard.press('0');
  const back = await until(async () => { const img = await unringed(right); return countChanged(rstart, img) < area * 0.002 ? img : null; }, '0 resets the views');
  assert(back, 'reset');
  const before = await unringed(right);
  await page.keyboard.press('+');
  await until(async () => countChanged(before, await unringed(right)) > area * 0.01, '+ zooms in');
  const zoomed = await unringed(right);
  await page.keyboard.press('-');
  await page.keyboard.press('-');
  await until(async () => countChanged(zoomed, await unringed(right)) > area * 0.01, '- zooms out');
  await page.keyboard.press('Home');
  await until(async () => countChanged(rstart, await unringed(right)) < area * 0.002, 'Home resets the views too');
  await page.close();
});

test('a message stays only until the next submit: a 409, then a submit the browser blocks, clears it', async (env) => {
  const page = await newPage(env);
  await signIn(env, page, 'lab-writer');
  await page.goto(env.d.url + '/#/enrol');
  await page.setInputFiles('#enrol-file', path.join(DATA, 'openforge_skull_b.stl'));
  await page.click('#enrol-form button[type=submit]');
  await page.waitForSelector('#enrol-out .error', {timeout: T});
  assert(/duplicate/.test(await page.textContent('#enrol-out .error-meta')), '409 duplicate shown: ' + await page.textContent('#enrol-out'));
  await page.setInputFiles('#enrol-file', []);
  await page.click('#enrol-form button[type=submit]');
  assert(await page.evaluate(() => !document.querySelector('#enrol-file').checkValidity()), 'the browser blocks the submit (no file)');
  await until(async () => (await page.locator('#enrol-out .error').count()) === 0, 'the old 409 goes when the blocked submit is tried', 10000);
  await page.close();
});

run(setup, teardown);
