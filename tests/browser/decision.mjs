// decision.mjs — the open-set decision on the search screen in a real browser (Debian's
// chromium through playwright-core) against the real daemon with a real database. One
// daemon reads a calibration table written here (`serve --open-set-calibration`), so the
// outcomes are real ones: openforge_skull_e, a second file of the enrolled skull c, is a
// match; the other skulls are no match. A second daemon runs on the table built in
// (header-only until the benchmark writes it, or the benchmark's): its badges must say
// what its API says, "no decision (uncalibrated)" when it holds no threshold. A search
// without verification shows the note that no decision was made. Every badge is checked
// against the API's answer to the same request. Run by tests/browser_decision.test.sh.
import fs from 'node:fs';
import path from 'node:path';
import {fileURLToPath} from 'node:url';
import {DATA, Daemon, SHOTS, assert, closeBrowser, launchBrowser, run, test} from './harness.mjs';

const T = 60000;
// T_match = 0.03 (FPIR 0.000977), T_possible = 0.06 (FPIR 0.009766); e onto c scores
// about 0.015, e onto d or f 0.075 and more (90th percentile of the distances / RMS radius).
// The score this build verifies with: the one the built-in table names (bench/open_set.tsv;
// the daemon refuses a table made for another score, so the two cannot differ).
const BUILT_IN = fs.readFileSync(path.join(path.dirname(fileURLToPath(import.meta.url)),
  '../../bench/open_set.tsv'), 'utf8');
const SCORE = (BUILT_IN.match(/^# score\t(\S+)$/m) || [])[1];
if (!SCORE) throw new Error('bench/open_set.tsv names no score');
const TABLE = ['# written by tests/browser/decision.mjs', `# score\t${SCORE}`, '# verify\t3',
  '# searches\tmated\t64\tnonmated\t1024', '# threshold\tfpir\tfnir',
  '0.010000\t0.000000\t0.300000', '0.030000\t0.000977\t0.050000', '0.045000\t0.003906\t0.020000',
  '0.060000\t0.009766\t0.015625', '0.200000\t0.200000\t0.000000', ''].join('\n');
const LABELS = {match: 'match', possible: 'possible', no_match: 'no match'};
const octet = {'Content-Type': 'application/octet-stream'};
const skull = (x) => path.join(DATA, `openforge_skull_${x}.stl`);

async function newPage(env) {
  const page = await env.browser.newPage();
  page.cspErrors = [];
  page.on('console', (m) => { if (/Content.Security.Policy/i.test(m.text())) page.cspErrors.push(m.text()); });
  page.on('pageerror', (e) => page.cspErrors.push('page error: ' + e.message));
  env.pages.push(page);
  return page;
}

async function signIn(page, d) {
  await page.goto(d.url + '/');
  await page.fill('#key', d.keys['lab-reader']);
  await page.click('#signin button[type=submit]');
  await page.waitForSelector('#who-name', {timeout: T});
}

async function shot(page, name) {
  fs.mkdirSync(SHOTS, {recursive: true});
  await page.screenshot({path: path.join(SHOTS, name + '.png'), fullPage: true});
}

async function startDaemon(name, extra, files) {
  const d = new Daemon(name, extra);
  d.key('lab-admin', 'admin');
  d.key('lab-reader', 'reader');
  await d.start();
  d.ids = {};
  for (const x of files) d.ids[x] = (await d.enrol('lab-admin', skull(x), {label: x})).id;
  return d;
}

async function setup() {
  const env = {pages: [], daemons: []};
  try {
    const dir = fs.mkdtempSync(path.join(fs.realpathSync('/tmp'), 'swkdd-open-set-'));
    env.tableDir = dir;
    fs.writeFileSync(path.join(dir, 'open_set.tsv'), TABLE);
    env.d = await startDaemon('decision', ['--open-set-calibration', path.join(dir, 'open_set.tsv')], ['c', 'd', 'f']);
    env.daemons.push(env.d);
    env.builtIn = await startDaemon('decision-builtin', [], ['c', 'd']);
    env.daemons.push(env.builtIn);
    env.browser = await launchBrowser();
  } catch (err) {
    await teardown(env);
    throw err;
  }
  env.onFailure = async (name) => {
    for (const p of env.pages) if (!p.isClosed()) await shot(p, 'failed-' + name.replace(/\W+/g, '_').slice(0, 40)).catch(() => {});
    for (const p of env.pages) if (p.cspErrors.length) console.log('page errors: ' + p.cspErrors.join(' | '));
    for (const d of env.daemons) console.log('daemon log tail:\n' + d.logTail());
  };
  return env;
}

async function teardown(env) {
  if (!env) return;
  if (env.browser) await closeBrowser(env.browser).catch(() => {});
  for (const d of env.daemons) await d.stop();
  if (env.tableDir) fs.rmSync(env.tableDir, {recursive: true, force: true});
}

// Searches with file e through the page with verify=n (none when n is 0); returns the
// rows' badges and the note, and the API's answer to the same request.
async function searchE(env, d, n) {
  const page = await newPage(env);
  await signIn(page, d);
  await page.goto(d.url + '/#/search');
  await page.waitForSelector('#mesh-file', {state: 'attached'});
  if (n) await page.fill('#opt-verify', String(n));
  await page.setInputFiles('#mesh-file', skull('e'));
  await page.waitForSelector('#results-table tbody tr', {timeout: 3 * T});
  const rows = await page.locator('#results-table tbody tr').evaluateAll((trs) => trs.map((tr) => {
    const b = tr.querySelector('.decision');
    return {id: tr.dataset.id, badge: b && {text: b.textContent, title: b.title, label: b.getAttribute('aria-label'),
      decision: b.dataset.decision, colour: getComputedStyle(b).backgroundColor}};
  }));
  const note = await page.$eval('#decision-note', (el) => ({text: el.textContent, kind: el.dataset.kind})).catch(() => null);
  const q = `variant=${await page.inputValue('#opt-variant')}&k=${await page.inputValue('#opt-k')}` +
    (n ? `&verify=${n}` : '') + '&name=openforge_skull_e.stl';
  const api = await d.call('lab-reader', 'POST', '/v1/search?' + q, {body: fs.readFileSync(skull('e')), headers: octet});
  assert(page.cspErrors.length === 0, 'CSP: ' + page.cspErrors.join(' | '));
  return {page, rows, note, api};
}

// Every verified row's badge says what the API decided; its meaning is in words.
function checkBadges(rows, api, what) {
  for (const r of api.results) {
    const row = rows.find((x) => x.id === r.id), v = r.verification;
    assert(row, `${what}: the page shows ${r.id}`);
    if (!v || v.error) { assert(!row.badge, `${what}: no badge on a row without a decision to show (${r.id})`); continue; }
    const b = row.badge;
    assert(b, `${what}: a verified row has a decision badge (${r.id})`);
    assert(b.decision === (v.decision || 'none'), `${what}: badge ${b.decision}, the API ${v.decision}`);
    const want = v.decision ? LABELS[v.decision]
      : /calibration/.test(v.decision_reason) ? 'no decision (uncalibrated)' : 'no decision';
    assert(b.text === want, `${what}: the badge reads "${b.text}", want "${want}"`);
    assert(b.title.length > 40 && b.label.startsWith(want + '. ') && b.label.includes(b.title),
      `${what}: the badge's meaning is its tooltip and accessible name: ${b.title}`);
    if (v.decision) assert(b.title.includes(`FPIR ${pct(100 * v.decision_fpir)}`), `${what}: the tooltip quotes FPIR: ${b.title}`);
    else assert(b.title.includes(v.decision_reason), `${what}: the tooltip says why: ${b.title}`);
  }
}

// At 1280 px the table still fits its box and no verification cell is cut (the badge wraps).
async function checkFits(page, what) {
  await page.setViewportSize({width: 1280, height: 800});
  const m = await page.evaluate(() => {
    const wrap = document.querySelector('#results-table').closest('.table-wrap');
    const cut = [...document.querySelectorAll('#results-table .verification-cell, #results-table .decision')]
      .filter((el) => el.scrollWidth > el.clientWidth + 1 || el.getBoundingClientRect().right > wrap.getBoundingClientRect().right + 0.5)
      .map((el) => el.textContent);
    return {scroll: wrap.scrollWidth, client: wrap.clientWidth, cut};
  });
  assert(m.scroll <= m.client && m.cut.length === 0, `${what}: at 1280 px ${JSON.stringify(m)}`);
  await page.setViewportSize({width: 1440, height: 900});
}

const pct = (v) => (v === 0 ? '0 %' : v < 0.001 ? '< 0.001 %' : `${Number(v.toPrecision(3))} %`);

test('a verified search shows match for a second file of an enrolled skull and no match for the others', async (env) => {
  const {page, rows, note, api} = await searchE(env, env.d, 3);
  const byId = Object.fromEntries(api.results.map((r) => [r.id, r]));
  assert(byId[env.d.ids.c].verification.decision === 'match', 'the API: e onto c is a match: ' + JSON.stringify(byId[env.d.ids.c].verification.score));
  assert(byId[env.d.ids.d].verification.decision === 'no_match' && byId[env.d.ids.f].verification.decision === 'no_match',
    'the API: e onto d and f are no match');
  checkBadges(rows, api, 'calibrated');
  const badge = (x) => rows.find((r) => r.id === env.d.ids[x]).badge;
  assert(badge('c').text === 'match' && badge('d').text === 'no match' && badge('f').text === 'no match', 'match, no match, no match');
  assert(badge('c').colour !== badge('d').colour, 'match and no match look different (besides their words)');
  assert(note === null, 'no note when the search verified as many as the calibration: ' + JSON.stringify(note));
  await checkFits(page, 'calibrated');
  await shot(page, 'search-decision');
  await page.close();
});

test('fewer verified than the calibration measured: the note says the rates hold approximately', async (env) => {
  const {page, note, api} = await searchE(env, env.d, 2);
  assert(api.open_set.note && /approximately/.test(api.open_set.note), 'the API notes it: ' + api.open_set.note);
  assert(note && note.kind === 'open-set' && note.text.includes(api.open_set.note), 'the page shows the API\'s note: ' + JSON.stringify(note));
  await page.close();
});

test('a search without verification shows that no decision was made, and no badge', async (env) => {
  const {page, rows, note, api} = await searchE(env, env.d, 0);
  assert(api.decision === null && /no verification requested/.test(api.decision_reason), 'the API makes no decision');
  assert(note && note.kind === 'unverified' && /No open-set decision was made/.test(note.text), 'the note: ' + JSON.stringify(note));
  assert(rows.every((r) => !r.badge), 'no decision badge on an unverified answer');
  await page.close();
});

test('the built-in calibration: each badge says what the API says ("no decision (uncalibrated)" without thresholds)', async (env) => {
  const {page, rows, note, api} = await searchE(env, env.builtIn, 2);
  checkBadges(rows, api, 'built in');
  const empty = api.open_set.match === null && api.open_set.possible === null;
  if (empty) {
    assert(rows.filter((r) => r.badge).every((r) => r.badge.text === 'no decision (uncalibrated)'), 'uncalibrated badges');
    assert(note && note.text.includes(api.open_set.note), 'the note says why nothing is decided: ' + JSON.stringify(note));
  }
  await checkFits(page, 'built in');
  await shot(page, 'search-decision-builtin');
  await page.close();
});

run(setup, teardown);
