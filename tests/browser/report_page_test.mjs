// SPDX-License-Identifier: MIT
// Browser test of the HTML run report (ctest label `browser`): runs twincal, opens each
// report.html from file:// in headless Chromium (puppeteer-core from web/node_modules) and
// checks from the page that
//   - the page finished (window.twincalReport.ready) with no console error, no page error
//     and no request other than file: / data: / blob: (no network, no server);
//   - the robot urdf-loader built has exactly the links results.json lists (robot.links);
//   - posed at the first and the last measurement's q, the page's tool link is where
//     `twincal fk` puts the tool;
//   - the drawn measurement points are results.json's `measurements` and the drawn test
//     points are the rows of errors.csv;
//   - the three plots were drawn;
// and saves a screenshot next to each page (report.png).
// Cases: the main job (scenarios/planar2r.yaml, a DH arm, 30 measurements), a WAM sweep
// (scenarios/wam7.yaml, two strategies x two seeds, reduced budget) and the WAM from its
// URDF (STL meshes behind package://twincal/...).
// Usage: node report_page_test.mjs TWINCAL_EXE SOURCE_DIR WORK_DIR
// Exit 0 pass, 1 fail, 77 skipped (no Chromium or no web/node_modules).
import { execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import { existsSync, readFileSync, rmSync, mkdirSync, writeFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';

const SKIP = 77;
const [twincal, source, work] = process.argv.slice(2);
if (!work) {
  console.error('usage: node report_page_test.mjs TWINCAL_EXE SOURCE_DIR WORK_DIR');
  process.exit(2);
}
const chromium = [process.env.CHROMIUM, '/usr/bin/chromium', '/usr/bin/chromium-browser']
  .find((p) => p && existsSync(p));
if (!chromium) {
  console.log('SKIP: no Chromium (install Debian chromium or set CHROMIUM)');
  process.exit(SKIP);
}
let puppeteer;
try {
  puppeteer = createRequire(join(source, 'web/package.json'))('puppeteer-core');
} catch (e) {
  console.log(`SKIP: puppeteer-core not installed in web/node_modules (scripts/setup.sh): ${e}`);
  process.exit(SKIP);
}

const PAGE_TIMEOUT_MS = 90000;
// three.js composes the link transforms in doubles; rounding over 8 links stays < 1e-12 m.
const FK_TOLERANCE_M = 1e-9;
const failures = [];
const check = (ok, what) => {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
};

function tw(args) {
  console.log(`$ twincal ${args.join(' ')}`);
  execFileSync(twincal, args, { stdio: ['ignore', 'inherit', 'inherit'] });
}

async function checkPage(browser, dir, expect) {
  const page_file = join(dir, 'report.html');
  check(existsSync(page_file), `${page_file} written`);
  if (!existsSync(page_file)) return;
  const page = await browser.newPage();
  await page.setViewport({ width: 1280, height: 900 });
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
  page.on('request', (r) => {
    if (!/^(file|data|blob):/.test(r.url())) problems.push(`network request: ${r.url()}`);
  });
  await page.goto(pathToFileURL(page_file).href, { waitUntil: 'load' });
  await page.waitForFunction('window.twincalReport && (window.twincalReport.ready || ' +
                             'window.twincalReport.error)', { timeout: PAGE_TIMEOUT_MS });
  const st = await page.evaluate(() => window.twincalReport);
  check(!st.error, `${dir}: page loaded${st.error ? `: ${st.error}` : ''}`);
  const links = [...st.links].sort();
  const want = [...expect.links].sort();
  check(JSON.stringify(links) === JSON.stringify(want),
        `${dir}: robot links ${links.length} (${links.join(' ')}) = results.json ${want.length}`);
  check(st.joints === expect.joints, `${dir}: movable joints ${st.joints} = ${expect.joints}`);
  check(st.measurementPoints === expect.measurements,
        `${dir}: measurement points ${st.measurementPoints} = results.json ${expect.measurements}`);
  check(st.testPoints === expect.testPoints,
        `${dir}: test points ${st.testPoints} = errors.csv rows ${expect.testPoints}`);
  check(st.plots === expect.plots, `${dir}: plots drawn ${st.plots} = ${expect.plots}`);
  // The arm urdf-loader poses at a measurement's q puts the tool where twincal's FK does.
  const nq = st.measurementQ.length;
  for (const k of [0, nq - 1]) {
    const q = st.measurementQ[k];
    const fk = JSON.parse(execFileSync(twincal, ['fk', '--robot', expect.robot, '--q',
                                                 q.join(' ')]).toString());
    const page_p = await page.evaluate((i) => window.twincalReport.toolAt(i), k);
    const d = Math.hypot(...fk.position.map((v, i) => v - page_p[i]));
    check(d < FK_TOLERANCE_M, `${dir}: page tool at measurement ${k + 1} is ${d.toExponential(2)} m ` +
          `from twincal fk (< ${FK_TOLERANCE_M})`);
  }
  // The 3D view must not be blank: some pixels of the canvas differ from the background.
  const painted = await page.evaluate(() => {
    const c = document.querySelector('#view canvas');
    const g = document.createElement('canvas');
    g.width = 64; g.height = 48;
    const ctx = g.getContext('2d');
    ctx.drawImage(c, 0, 0, 64, 48);
    const d = ctx.getImageData(0, 0, 64, 48).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 244) + Math.abs(d[i + 2] - 247) > 40) ++n;
    return n;
  });
  check(painted > 20, `${dir}: 3D view painted (${painted} of 3072 sampled pixels not background)`);
  const shot = join(dir, 'report.png');
  await page.screenshot({ path: shot });
  console.log(`screenshot: ${shot} (${statSync(shot).size} bytes)`);
  for (const p of problems) check(false, `${dir}: ${p}`);
  await page.close();
}

function expectFromRun(runDir) {
  const r = JSON.parse(readFileSync(join(runDir, 'results.json'), 'utf8'));
  const rows = readFileSync(join(runDir, 'errors.csv'), 'utf8').trim().split('\n').length - 1;
  return { links: r.robot.links, joints: r.robot.joints.length, measurements: r.measurements,
           testPoints: rows, plots: r.test_set.line_points > 0 ? 3 : 2,
           robot: r.scenario.robot };
}

rmSync(work, { recursive: true, force: true });
mkdirSync(work, { recursive: true });
const scen = (name) => join(source, 'scenarios', name);

// 1. The main job: the 2R arm (DH robot, geometry from urdf/planar2r.urdf), 30 measurements.
const main = join(work, 'planar2r');
tw(['run', scen('planar2r.yaml'), '--out', main, '--quiet']);
// 2. A WAM sweep, small: the page shows the quartile curves and the first run in 3D.
const sweep = join(work, 'wam7-sweep');
tw(['sweep', scen('wam7.yaml'), '--strategies', 'gp-ucb,random', '--seeds', '2', '--budget', '8',
    '--out', sweep, '--jobs', '2', '--quiet']);
// 3. The WAM from its URDF: STL meshes behind package://twincal/meshes/wam7/.
const urdfScenario = join(work, 'wam7_urdf.yaml');
writeFileSync(urdfScenario, [
  'name: wam7_urdf',
  `robot: {file: ${join(source, 'urdf/wam7.urdf')}}`,
  'simulator: kinematic',
  'distortions: {encoder_offsets: [0.002, -0.001, 0.0015, 0.001, -0.002, 0.001, 0.0005]}',
  'sensor: {type: position, position_noise: 1.0e-5}',
  'calibrator: {model: nonparametric, outputs: position, pool: {size: 300}}',
  'strategy: {name: gp-ucb}',
  'budget: 8',
  'test_set: {size: 40, line: false}',
  'seed: 3', ''].join('\n'));
const urdfRun = join(work, 'wam7-urdf');
tw(['run', urdfScenario, '--out', urdfRun, '--quiet']);

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-gpu-sandbox'],
});
try {
  await checkPage(browser, main, expectFromRun(main));
  check(expectFromRun(main).measurements === 30, 'main job: 30 measurements');
  await checkPage(browser, sweep, expectFromRun(join(sweep, 'gp-ucb', 'seed-1')));
  await checkPage(browser, urdfRun, expectFromRun(urdfRun));
  const urdf = JSON.parse(readFileSync(join(urdfRun, 'results.json'), 'utf8'));
  check(urdf.scenario.robot.endsWith('wam7.urdf'), 'third case is a URDF robot');
} finally {
  await browser.close();
}
if (failures.length) {
  console.error(`${failures.length} check(s) failed`);
  process.exit(1);
}
console.log('all checks passed');
