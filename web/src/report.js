// SPDX-License-Identifier: MIT
// twincal's HTML run report: reads the JSON that `twincal report DIR --html` embeds in the
// page (<script id="twincal-data">, format in app/src/report_html.h) and draws
//   - the robot from its URDF (meshes embedded as base64) posed at each measurement's
//     commanded q by a slider, the ground plane and keep-out boxes, the measured tool
//     positions coloured by order and the hold-out test positions coloured by final error;
//   - the error-vs-measurements curve (a sweep: median and quartiles per strategy), the
//     error along the test line and the histogram of hold-out errors (plotly.js);
//   - the run's summary.
// Everything is in the robot base frame, metres and radians; the URDF is z-up, three.js
// y-up, so the whole scene hangs under one group rotated -90 degrees about x.
// For the browser test (tests/browser) the page publishes window.twincalReport:
//   {ready, error, links: [names], joints, measurementPoints, testPoints, plots,
//    measurementQ, toolAt(k) -> tool link position at measurement k}.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { STLLoader } from 'three/examples/jsm/loaders/STLLoader.js';
import { ColladaLoader } from 'three/examples/jsm/loaders/ColladaLoader.js';
import URDFLoader from 'urdf-loader';
import Plotly from 'plotly.js-basic-dist-min';

const state = { ready: false, error: null, links: [], joints: 0, measurementPoints: 0,
                testPoints: 0, plots: 0 };
window.twincalReport = state;

// ---------- small helpers ----------
const el = (tag, attrs = {}, text = '') => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text) e.textContent = text;
  return e;
};

function base64ToBytes(b64) {
  const bin = atob(b64);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) out[i] = bin.charCodeAt(i);
  return out;
}

// Length unit for a set of errors (m): um below 1 mm, else mm.
function lengthUnit(maxMetres) {
  return maxMetres < 1e-3 ? { name: 'µm', scale: 1e6 } : { name: 'mm', scale: 1e3 };
}

// Colour ramps, t in [0, 1], linear between control points: viridis-like for the order of
// the measurements, blue-white-red for the hold-out errors.
const ORDER_RAMP = [[0.267, 0.005, 0.329], [0.230, 0.322, 0.546], [0.128, 0.567, 0.551],
                    [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];
const ERROR_RAMP = [[0.230, 0.299, 0.754], [0.552, 0.690, 0.996], [0.865, 0.865, 0.865],
                    [0.958, 0.604, 0.482], [0.706, 0.016, 0.150]];
function ramp(t, stops = ORDER_RAMP) {
  const x = Math.min(1, Math.max(0, t)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x));
  const f = x - i;
  return stops[i].map((c, k) => c + f * (stops[i + 1][k] - c));
}
const rampCss = (t, stops) => `rgb(${ramp(t, stops).map((c) => Math.round(255 * c)).join(',')})`;
const gradientCss = (stops) =>
  `linear-gradient(to right, ${[0, 0.25, 0.5, 0.75, 1].map((t) => rampCss(t, stops)).join(',')})`;

function quantile(sorted, p) {
  if (sorted.length === 0) return NaN;
  const x = p * (sorted.length - 1);
  const i = Math.floor(x);
  const f = x - i;
  return i + 1 < sorted.length ? sorted[i] + f * (sorted[i + 1] - sorted[i]) : sorted[i];
}

// ---------- 3D view ----------
function loadMesh(meshes, path, manager, material, done) {
  const m = meshes[path];
  if (!m) {
    console.warn(`twincal report: mesh ${path} was not embedded; link drawn without it`);
    done(null);
    return;
  }
  const bytes = base64ToBytes(m.base64);
  if (m.format === 'stl') {
    const geometry = new STLLoader().parse(bytes.buffer);
    geometry.computeVertexNormals();
    done(new THREE.Mesh(geometry, material));
  } else if (m.format === 'dae') {
    const collada = new ColladaLoader(manager).parse(new TextDecoder().decode(bytes), '');
    done(collada.scene);
  } else {
    console.warn(`twincal report: mesh format ${m.format} of ${path} is not drawn`);
    done(null);
  }
}

// A white disc with a dark rim, tinted per point by the vertex colours.
let discTexture = null;
function disc() {
  if (discTexture) return discTexture;
  const c = document.createElement('canvas');
  c.width = c.height = 64;
  const ctx = c.getContext('2d');
  ctx.beginPath();
  ctx.arc(32, 32, 28, 0, 2 * Math.PI);
  ctx.fillStyle = '#fff';
  ctx.fill();
  ctx.lineWidth = 5;
  ctx.strokeStyle = '#333';
  ctx.stroke();
  discTexture = new THREE.CanvasTexture(c);
  return discTexture;
}

function pointsObject(positions, colors, sizePx) {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(positions.flat(), 3));
  g.setAttribute('color', new THREE.Float32BufferAttribute(colors.flat(), 3));
  const mat = new THREE.PointsMaterial({ size: sizePx, sizeAttenuation: false,
                                         vertexColors: true, map: disc(), alphaTest: 0.5 });
  return new THREE.Points(g, mat);
}

function buildScene(run, container, slider, sliderLabel, colorbar) {
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xf4f5f7);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.0));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(3, 5, 4);
  scene.add(sun);
  const world = new THREE.Group();  // robot base frame, z up
  world.rotation.x = -Math.PI / 2;
  scene.add(world);

  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  const controls = new OrbitControls(camera, renderer.domElement);
  const render = () => renderer.render(scene, camera);
  controls.addEventListener('change', render);
  const resize = () => {
    const w = container.clientWidth, h = container.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    render();
  };
  window.addEventListener('resize', resize);

  // Reach: the farthest drawn point, for the size of the ground and the camera distance.
  const all = run.measurements.p_base.concat(run.test.p_base);
  let reach = 0.2;
  for (const p of all) reach = Math.max(reach, Math.hypot(p[0], p[1], p[2]));

  // Ground plane (or a reference grid at z = 0) and keep-out boxes.
  const env = run.environment;
  const gz = env.ground_height ?? 0;
  const grid = new THREE.GridHelper(2.5 * reach, 10, 0x9099a8, 0xc8ccd4);
  grid.rotation.x = Math.PI / 2;
  grid.position.z = gz;
  world.add(grid);
  if (env.ground_height !== null && env.ground_height !== undefined) {
    const plane = new THREE.Mesh(new THREE.PlaneGeometry(2.5 * reach, 2.5 * reach),
                                 new THREE.MeshLambertMaterial({ color: 0xb9a27c,
                                   transparent: true, opacity: 0.45, side: THREE.DoubleSide }));
    plane.position.z = gz - 1e-4;
    world.add(plane);
  }
  for (const b of env.keep_out) {
    const size = [0, 1, 2].map((k) => b.max[k] - b.min[k]);
    const geo = new THREE.BoxGeometry(...size);
    const box = new THREE.Mesh(geo, new THREE.MeshLambertMaterial({ color: 0xd9534f,
      transparent: true, opacity: 0.25, depthWrite: false }));
    const edges = new THREE.LineSegments(new THREE.EdgesGeometry(geo),
                                         new THREE.LineBasicMaterial({ color: 0xb02a25 }));
    for (const o of [box, edges]) {
      o.position.set(...[0, 1, 2].map((k) => 0.5 * (b.max[k] + b.min[k])));
      world.add(o);
    }
  }

  // Measured tool positions coloured by order; hold-out positions coloured by final error.
  const nMeas = run.measurements.p_base.length;
  const measColors = run.measurements.p_base.map((_, i) => ramp(nMeas > 1 ? i / (nMeas - 1) : 0));
  const measPoints = pointsObject(run.measurements.p_base, measColors, 12);
  world.add(measPoints);
  state.measurementPoints = measPoints.geometry.getAttribute('position').count;

  const err = run.test.position_error;
  const emax = Math.max(...err, 1e-12);
  const emin = Math.min(...err, emax);
  const unit = lengthUnit(emax);
  const testColors = err.map((e) => ramp((e - emin) / Math.max(emax - emin, 1e-15), ERROR_RAMP));
  const testPoints = pointsObject(run.test.p_base, testColors, 6);
  world.add(testPoints);
  state.testPoints = testPoints.geometry.getAttribute('position').count;
  const [orderBar, errorBar] = colorbar.querySelectorAll('.scale');
  orderBar.querySelector('.bar').style.background = gradientCss(ORDER_RAMP);
  orderBar.querySelector('.lo').textContent = 'measurement 1';
  orderBar.querySelector('.hi').textContent = String(nMeas);
  errorBar.querySelector('.bar').style.background = gradientCss(ERROR_RAMP);
  errorBar.querySelector('.lo').textContent = (emin * unit.scale).toPrecision(3);
  errorBar.querySelector('.hi').textContent = `${(emax * unit.scale).toPrecision(3)} ${unit.name}`;

  const marker = new THREE.Mesh(new THREE.SphereGeometry(0.012 * reach, 16, 12),
                                new THREE.MeshBasicMaterial({ color: 0xe8590c }));
  world.add(marker);

  // Looking from the front right and above at the middle of everything drawn.
  const box = new THREE.Box3();
  for (const p of all) box.expandByPoint(new THREE.Vector3(p[0], p[2], -p[1]));
  box.expandByPoint(new THREE.Vector3(0, 0, 0));
  const centre = box.getCenter(new THREE.Vector3());
  const size = box.getSize(new THREE.Vector3()).length();
  controls.target.copy(centre);
  camera.position.copy(centre).add(new THREE.Vector3(0.35, 0.75, 0.55).multiplyScalar(size));
  controls.update();

  // The robot: URDF text with mesh file names rewritten to keys of run.robot.meshes.
  const loader = new URDFLoader();
  loader.parseCollision = false;
  let pending = 0;
  const whenMeshesLoaded = [];
  loader.loadMeshCb = (path, manager, material, done) => {
    ++pending;
    loadMesh(run.robot.meshes, path, manager, material, (obj) => {
      done(obj);
      if (--pending === 0) whenMeshesLoaded.splice(0).forEach((f) => f());
    });
  };
  const robot = loader.parse(run.robot.urdf);
  world.add(robot);

  // Two alternating link colours, and a skeleton through the link frames (visible also for
  // a robot without shapes).
  const linkMaterials = [0x5b7fa6, 0xc9ced6].map((color) =>
    new THREE.MeshStandardMaterial({ color, metalness: 0.2, roughness: 0.6 }));
  const colorLinks = () => Object.values(robot.links).forEach((link, i) => {
    link.children.filter((c) => c.isURDFVisual).forEach((v) => v.traverse((o) => {
      if (o.isMesh) o.material = linkMaterials[i % 2];
    }));
  });
  const skeleton = new THREE.Line(new THREE.BufferGeometry(),
                                  new THREE.LineBasicMaterial({ color: 0x1b2a3a }));
  world.add(skeleton);
  const updateSkeleton = () => {
    robot.updateMatrixWorld(true);
    const pts = Object.values(robot.links).map((l) => world.worldToLocal(l.getWorldPosition(
      new THREE.Vector3())));
    skeleton.geometry.setFromPoints(pts);
  };

  const jointNames = run.robot.joints;
  const pose = (k) => {
    const q = run.measurements.q[k];
    if (q) jointNames.forEach((name, i) => robot.setJointValue(name, q[i]));
    updateSkeleton();
    const p = run.measurements.p_base[k];
    marker.visible = !!p;
    if (p) marker.position.set(...p);
    sliderLabel.textContent = q
      ? `measurement ${k + 1} of ${nMeas}: q = [${q.map((v) => v.toFixed(3)).join(', ')}]`
      : 'no measurements';
    render();
  };
  slider.max = String(Math.max(0, nMeas - 1));
  slider.addEventListener('input', () => pose(Number(slider.value)));

  // For the browser test: the commanded q of each measurement and the tool link's
  // position (base frame, m) at measurement k.
  state.measurementQ = run.measurements.q;
  state.toolAt = (k) => {
    pose(k);
    robot.updateMatrixWorld(true);
    const p = world.worldToLocal(robot.links[run.robot.links[run.robot.links.length - 1]]
      .getWorldPosition(new THREE.Vector3()));
    return [p.x, p.y, p.z];
  };

  return new Promise((resolve) => {
    const finish = () => {
      state.links = Object.keys(robot.links);
      state.joints = Object.values(robot.joints).filter((j) => j.jointType !== 'fixed').length;
      colorLinks();
      resize();
      pose(nMeas > 0 ? nMeas - 1 : 0);
      slider.value = String(Math.max(0, nMeas - 1));
      resolve();
    };
    // Meshes decode synchronously; the callbacks may already have run.
    if (pending === 0) finish(); else whenMeshesLoaded.push(finish);
  });
}

// ---------- plots ----------
const plotLayout = (title, xTitle, yTitle, logY) => ({
  title: { text: title, font: { size: 14 }, x: 0.02, xanchor: 'left' },
  margin: { l: 60, r: 12, t: 36, b: 44 },
  xaxis: { title: { text: xTitle } },
  yaxis: { title: { text: yTitle }, type: logY ? 'log' : 'linear', ...(logY ? { dtick: 1 } : {}) },
  legend: { x: 1, xanchor: 'right', y: 1, bgcolor: 'rgba(255,255,255,0.7)', font: { size: 11 } },
  paper_bgcolor: 'rgba(0,0,0,0)',
});
const PALETTE = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#17becf'];

async function plot(div, traces, layout) {
  await Plotly.newPlot(div, traces, layout, { displaylogo: false, responsive: true });
  state.plots += 1;
}

function runCurveTraces(results, unit) {
  const rows = [results.initial, ...results.curve];
  const x = rows.map((m) => m.num_measurements);
  return [
    { x, y: rows.map((m) => m.position_rms * unit.scale), name: 'position RMS', mode: 'lines+markers' },
    { x, y: rows.map((m) => m.position_median * unit.scale), name: 'median', mode: 'lines' },
    { x, y: rows.map((m) => m.position_max * unit.scale), name: 'max', mode: 'lines',
      line: { dash: 'dot' } },
  ];
}

// Sweep: rows {strategy, seed, n, position_rms}; per strategy the median and the quartile
// band over seeds at each number of measurements.
function sweepCurveTraces(rows, unit) {
  const by = new Map();
  for (const r of rows) {
    if (!by.has(r.strategy)) by.set(r.strategy, new Map());
    const m = by.get(r.strategy);
    if (!m.has(r.n)) m.set(r.n, []);
    m.get(r.n).push(r.position_rms * unit.scale);
  }
  const traces = [];
  [...by.entries()].forEach(([strategy, m], i) => {
    const color = PALETTE[i % PALETTE.length];
    const ns = [...m.keys()].sort((a, b) => a - b);
    const stats = ns.map((n) => m.get(n).sort((a, b) => a - b));
    const q = (p) => stats.map((s) => quantile(s, p));
    traces.push({ x: ns, y: q(0.25), mode: 'lines', line: { width: 0, color },
                  showlegend: false, hoverinfo: 'skip', legendgroup: strategy });
    traces.push({ x: ns, y: q(0.75), mode: 'lines', line: { width: 0, color }, fill: 'tonexty',
                  fillcolor: color + '33', name: `${strategy} quartiles`, showlegend: false,
                  legendgroup: strategy });
    traces.push({ x: ns, y: q(0.5), mode: 'lines', line: { color, width: 2 },
                  name: `${strategy} (median of ${Math.max(...stats.map((s) => s.length))} seeds)`,
                  legendgroup: strategy });
  });
  return traces;
}

function histogramTrace(values, bins) {
  const lo = Math.min(...values), hi = Math.max(...values);
  const w = (hi - lo) / bins || 1;
  const counts = new Array(bins).fill(0);
  for (const v of values) counts[Math.min(bins - 1, Math.floor((v - lo) / w))] += 1;
  return { x: counts.map((_, i) => lo + (i + 0.5) * w), y: counts, type: 'bar',
           width: w * 0.95, marker: { color: '#4c72b0' }, name: 'test poses' };
}

async function drawPlots(data, run) {
  const errors = [...run.test.position_error, ...(run.line.position_error || [])];
  const curveMax = data.sweep
    ? Math.max(...data.sweep.curve.map((r) => r.position_rms))
    : Math.max(run.results.initial.position_rms, ...run.results.curve.map((m) => m.position_max));
  const cu = lengthUnit(curveMax);
  const eu = lengthUnit(Math.max(...errors, 1e-12));
  const curveTraces = data.sweep ? sweepCurveTraces(data.sweep.curve, cu)
                                 : runCurveTraces(run.results, cu);
  await plot('plot-curve', curveTraces,
             plotLayout('hold-out position error vs measurements', 'measurements',
                        `position error (${cu.name})`, true));
  if (run.line.s.length > 0) {
    await plot('plot-line',
               [{ x: run.line.s, y: run.line.position_error.map((e) => e * eu.scale),
                  mode: 'lines+markers', name: 'final' }],
               plotLayout('final error along the test line', 'distance from the centre (m)',
                          `position error (${eu.name})`, false));
  } else {
    document.getElementById('plot-line').textContent = 'no test line in this run';
  }
  await plot('plot-hist', [histogramTrace(run.test.position_error.map((e) => e * eu.scale), 20)],
             plotLayout('final hold-out position errors', `position error (${eu.name})`,
                        'test poses', false));
}

// ---------- summary ----------
function fmtLength(m) {
  const u = lengthUnit(Math.abs(m));
  return `${(m * u.scale).toPrecision(4)} ${u.name}`;
}

// Estimated physical terms, tracker frame and marker if results.json carries them: the
// parametric step's "parametric.terms", an array of {name, value, stddev}.
function physicalTerms(results) {
  const raw = results.parametric?.terms;
  if (!Array.isArray(raw)) return [];
  return raw.filter((t) => typeof t.value === 'number')
    .map((t) => ({ name: t.name, value: t.value, std: t.stddev }));
}

function summaryTable(data, run) {
  const r = run.results;
  const s = r.scenario;
  const rows = [];
  if (data.sweep) {
    rows.push(['sweep', `${data.sweep.strategies.length} strategies × ${data.sweep.seeds} seeds; ` +
               `3D view and lower plots: ${run.label}`]);
    for (const st of data.sweep.strategies) {
      rows.push([`${st.name}`, `final position RMS median ${fmtLength(st.median)}, mean ` +
                 `${fmtLength(st.mean)} (${st.runs_ok} runs ok)`]);
    }
  }
  rows.push(['scenario', `${s.name} (hash ${s.hash})`]);
  rows.push(['robot', `${run.robot.name}: ${run.robot.joints.length} joints, ${s.robot}`]);
  rows.push(['model / outputs', `${s.model} / ${s.outputs}`]);
  rows.push(['strategy / budget', `${s.strategy} / ${s.budget} measurements (seed ${r.seeds.seed})`]);
  rows.push(['measurements', `${r.measurements} (${r.journal.replayed} replayed from the journal)`]);
  rows.push(['position RMS', `${fmtLength(r.initial.position_rms)} → ${fmtLength(r.final.position_rms)}` +
             ` (max ${fmtLength(r.final.position_max)})`]);
  rows.push(['rotation RMS', `${(r.initial.rotation_rms * 1e3).toPrecision(4)} mrad → ` +
             `${(r.final.rotation_rms * 1e3).toPrecision(4)} mrad`]);
  rows.push(['stop reason', r.stop_reason]);
  rows.push(['timings', `setup ${r.timings.setup_seconds.toFixed(2)} s, run ` +
             `${r.timings.run_seconds.toFixed(2)} s, total ${r.timings.total_seconds.toFixed(2)} s`]);
  rows.push(['test set', `${r.test_set.random} random + ${r.test_set.line_points} on the line`]);
  for (const t of physicalTerms(r)) {
    const sd = typeof t.std === 'number' ? ` ± ${t.std.toPrecision(3)}` : '';
    rows.push([`estimate: ${t.name}`, `${t.value.toPrecision(5)}${sd} ${t.unit ?? ''}`]);
  }
  const table = el('table');
  for (const [k, v] of rows) {
    const tr = el('tr');
    tr.appendChild(el('th', {}, k));
    tr.appendChild(el('td', {}, String(v)));
    table.appendChild(tr);
  }
  return table;
}

// ---------- main ----------
async function main() {
  const data = JSON.parse(document.getElementById('twincal-data').textContent);
  const run = data.run;
  document.title = `twincal report: ${data.title}`;
  document.getElementById('title').textContent = data.title;
  document.getElementById('summary').appendChild(summaryTable(data, run));
  await buildScene(run, document.getElementById('view'), document.getElementById('slider'),
                   document.getElementById('slider-label'), document.getElementById('colorbar'));
  await drawPlots(data, run);
  state.ready = true;
  document.body.dataset.ready = 'true';
}

main().catch((e) => {
  state.error = String(e && e.stack ? e.stack : e);
  console.error('twincal report failed:', e);
});
