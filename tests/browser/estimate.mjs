// estimate.mjs — the sex estimate on the search screen and the model's own screen
// (#/models) in a real browser (Debian's chromium through playwright-core) against the
// real daemon with a real database. The labelled records are copies of one skull's
// descriptor (`swkdd describe --json`) whose spectrum is bent one way for "male" and the
// other for "female" plus seeded noise, enrolled as descriptors: a model is trained in
// the background (--estimate-min-per-class 10). Every number the page shows is checked
// against the API's answer to the same request. Run by tests/browser_estimate.test.sh.
import fs from 'node:fs';
import path from 'node:path';
import {execFileSync} from 'node:child_process';
import {BIN, DATA, Daemon, SHOTS, assert, closeBrowser, launchBrowser, run, sleep, test} from './harness.mjs';

const T = 60000;
const PER_CLASS = 12;

// A seeded generator (xorshift32): the same records every run.
function rng(seed) {
  let s = seed >>> 0 || 1;
  return () => { s ^= s << 13; s >>>= 0; s ^= s >>> 17; s ^= s << 5; s >>>= 0; return s / 4294967296; };
}

// The spectrum as the daemon checks it: z-scored and scaled by 20 (SWKDD_SPECTRUM_SCALE).
function zscale(v) {
  const m = v.reduce((a, b) => a + b, 0) / v.length;
  const sd = Math.sqrt(v.reduce((a, b) => a + (b - m) * (b - m), 0) / v.length) || 1;
  return v.map((x) => 20 * (x - m) / sd);
}

function labelledCopies(desc) {
  const next = rng(20251224), out = [];
  for (let i = 0; i < 2 * PER_CLASS; i++) {
    const male = i % 2 === 1, copy = JSON.parse(JSON.stringify(desc));
    copy.spectrum = zscale(desc.spectrum.map((x, j) =>
      x + (male ? 1 : -1) * 0.6 * Math.sin(j / 6) + 0.8 * (next() - 0.5)));
    // the duplicate check hashes swkdd, wkdd_cdf and wkdd_svd: each copy differs there too
    copy.swkdd = desc.swkdd.map((x, j) => x + 1e-9 * (i + 1) * (j % 2 ? 1 : -1));
    delete copy.file;
    copy.metadata = {sex: male ? 'male' : 'female', label: `${male ? 'M' : 'F'}${i}`};
    out.push(copy);
  }
  return out;
}

async function newPage(env) {
  const page = await env.browser.newPage();
  page.cspErrors = [];
  page.on('console', (m) => { if (/Content.Security.Policy/i.test(m.text())) page.cspErrors.push(m.text()); });
  page.on('pageerror', (e) => page.cspErrors.push('page error: ' + e.message));
  env.pages.push(page);
  return page;
}

async function signIn(env, page) {
  await page.goto(env.d.url + '/');
  await page.fill('#key', env.d.keys['lab-reader']);
  await page.click('#signin button[type=submit]');
  await page.waitForSelector('#who-name', {timeout: T});
}

async function shot(page, name) {
  fs.mkdirSync(SHOTS, {recursive: true});
  await page.screenshot({path: path.join(SHOTS, name + '.png'), fullPage: true});
}

async function setup() {
  const d = new Daemon('estimate', ['--estimate-min-per-class', '10']);
  d.key('lab-admin', 'admin');
  d.key('lab-reader', 'reader');
  await d.start();
  try {
    return await populate(d);
  } catch (err) {
    await d.stop();
    throw err;
  }
}

async function populate(d) {
  const desc = JSON.parse(execFileSync(BIN, ['describe', path.join(DATA, 'odedstein_skull_low.obj'), '--json']).toString());
  const ids = [];
  for (const c of labelledCopies(desc))
    ids.push((await d.call('lab-admin', 'POST', '/v1/skulls', {json: c})).id);
  let model = null;
  for (let i = 0; i < 600 && !model; i++) { // the background training: poll, no fixed wait
    try { model = await d.call('lab-reader', 'GET', '/v1/models/sex'); } catch (_) { await sleep(200); }
  }
  if (!model) throw new Error('no model was trained: ' + d.logTail());
  const browser = await launchBrowser();
  return {d, ids, model, browser, pages: [],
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
}

test('the search screen shows the estimate of an enrolled record as the API gives it', async (env) => {
  const page = await newPage(env);
  await signIn(env, page);
  const id = env.ids[3];
  const api = await env.d.call('lab-reader', 'POST', '/v1/estimate', {json: {id}});
  await page.goto(env.d.url + `/#/search/${id}`);
  await page.waitForSelector('#estimate-class', {timeout: 3 * T});
  const cls = await page.textContent('#estimate-class');
  const prob = await page.textContent('#estimate-probability');
  const model = await page.textContent('#estimate-model');
  assert(cls === api.class, `class ${cls} vs the API's ${api.class}`);
  assert(prob.includes(api.probability.toFixed(2)), `probability "${prob}" vs ${api.probability}`);
  assert(model.includes(`model version ${api.model.version}`) && model.includes(api.model.auc.toFixed(3)) &&
    model.includes(api.model.auc_interval[0].toFixed(3)), `model line "${model}"`);
  assert(api.typicality.atypical === (await page.$('#estimate-atypical') !== null), 'atypical badge as the API says');
  assert(page.cspErrors.length === 0, 'CSP: ' + page.cspErrors.join(' | '));
  await shot(page, 'estimate-search');
  await page.close();
});

test('a skull unlike every labelled one is flagged atypical on the search screen', async (env) => {
  const page = await newPage(env);
  await signIn(env, page);
  const file = path.join(DATA, 'openforge_skull_b.stl');
  const api = await env.d.call('lab-reader', 'POST', '/v1/estimate?attribute=sex',
    {body: fs.readFileSync(file), headers: {'Content-Type': 'application/octet-stream'}});
  assert(api.typicality.atypical, 'the API calls it atypical: ' + JSON.stringify(api.typicality));
  await page.goto(env.d.url + '/#/search');
  await page.waitForSelector('#mesh-file', {state: 'attached'});
  await page.setInputFiles('#mesh-file', file);
  await page.waitForSelector('#estimate-atypical', {timeout: 3 * T});
  const msg = await page.textContent('#estimate-message');
  assert(msg === api.message, `message "${msg}" vs "${api.message}"`);
  assert(page.cspErrors.length === 0, 'CSP: ' + page.cspErrors.join(' | '));
  await page.close();
});

test('the model screen draws each reading\'s ROC and shows the counts and confusion matrix', async (env) => {
  const page = await newPage(env);
  await signIn(env, page);
  const m = await env.d.call('lab-reader', 'GET', '/v1/models/sex');
  await page.goto(env.d.url + '/#/models');
  await page.waitForSelector('#roc-svg polyline', {timeout: T});
  const curves = await page.$$eval('#roc-svg polyline', (els) => els.map((e) => [e.dataset.reading, e.getAttribute('points').split(' ').length]));
  assert(curves.length === m.evaluation.readings.length, `${curves.length} curves for ${m.evaluation.readings.length} readings`);
  m.evaluation.readings.forEach((r, i) => assert(curves[i][0] === r.reading && curves[i][1] === r.roc.length,
    `curve ${i}: ${curves[i]} vs ${r.reading} with ${r.roc.length} points`));
  const cells = await page.$$eval('#confusion td', (els) => els.map((e) => Number(e.textContent)));
  assert(JSON.stringify(cells) === JSON.stringify(m.evaluation.selected.confusion.flat()), `confusion ${cells}`);
  const summary = await page.textContent('#model-summary');
  assert(summary.includes(`Version ${m.version}`) && summary.includes(`${m.counts.female} female`) &&
    summary.includes(`${m.counts.male} male`) && summary.includes(m.auc.toFixed(3)), `summary "${summary}"`);
  const aucs = await page.$$eval('#roc-table tbody tr td:nth-child(3)', (els) => els.map((e) => e.textContent));
  assert(aucs[0] === m.evaluation.readings[0].auc.toFixed(3), `AUC cell ${aucs[0]}`);
  assert(page.cspErrors.length === 0, 'CSP: ' + page.cspErrors.join(' | '));
  await shot(page, 'estimate-model');
  await page.close();
});

run(setup, teardown);
