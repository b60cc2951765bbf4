// The page: both wasm builds loaded side by side, holding the same figure; the chosen
// one skins every frame, the other skins the same frame twice a second so the page can
// show that both give the same checksum.
//
// URL parameters (all optional):
//   test=1       fixed frame, no animation; results as JSON in <pre id=results>
//   bench=1      run the benchmark after loading (results in the same place)
//   frame=F      frame F (F/60 s) instead of the animation clock (test: default 30)
//   seed=S       benchmark scene seed, decimal or 0x-hex (default: the benches' own)
//   vertices=N   benchmark scene size (default 10000); rounds=R (default 31)
//   show=1       show the results JSON on the page

import { loadBuilds } from './loader.js';
import { Renderer } from './render.js';

const FPS = 60;
const params = new URLSearchParams(location.search);
const TEST = params.has('test');
const BENCH = params.has('bench');
const SEED = BigInt(params.get('seed') ?? '0x9e3779b97f4a7c15');
const VERTICES = Number(params.get('vertices') ?? 10000);
const ROUNDS = Number(params.get('rounds') ?? 31);
const FIXED = params.has('frame') ? Number(params.get('frame')) : TEST ? 30 : null;

const $ = (id) => document.getElementById(id);
const fmt = (n, d = 1) => n.toLocaleString('en-US', { minimumFractionDigits: d, maximumFractionDigits: d });
const nextFrame = () => new Promise((r) => requestAnimationFrame(() => r()));
const pause = () => new Promise((r) => setTimeout(r, 0));

const results = { state: 'loading', frame: FIXED, seed: '0x' + BigInt.asUintN(64, SEED).toString(16) };
function publish(extra = {}) {
  Object.assign(results, extra);
  const pre = $('results');
  pre.textContent = JSON.stringify(results, null, 1);
  pre.dataset.state = results.state;
}
function fail(e) {
  console.error(e);
  $('status').textContent = String(e?.message ?? e);
  $('status').className = 'error';
  publish({ state: 'error', error: String(e?.stack ?? e) });
}
window.addEventListener('error', (e) => fail(e.error ?? e.message));
window.addEventListener('unhandledrejection', (e) => fail(e.reason));

const app = {
  builds: {}, // build name -> Skinner
  figures: {}, // build name -> sk_figure_info JSON
  active: 'scalar',
  source: '',
  colors: 'weights',
  frame: FIXED ?? 0,
  playing: FIXED === null,
  clock: { t0: 0, frame0: 0 },
  skinTimes: [],
  paletteReps: 16,
  busy: false,
  renderer: null,
};

const skinner = () => app.builds[app.active];
const figure = () => app.figures[app.active];

/** Loads a figure into every build (`load(skinner)` returns its sk_figure_info). */
function loadFigure(source, load) {
  for (const [build, s] of Object.entries(app.builds)) app.figures[build] = load(s);
  app.source = source;
  app.skinTimes = [];
  const f = figure();
  $('colors').querySelector('[value=albedo]').disabled = f.albedo === null;
  if (f.albedo === null) app.colors = $('colors').value = 'weights';
  app.renderer.setFigure(skinner(), f, app.colors);
  const counts = f.histogram.map((c) => c.toLocaleString('en-US')).join(' / ');
  $('s-mesh').textContent = `${source}: ${f.vertices.toLocaleString('en-US')} vertices, ` +
    `${f.triangles.toLocaleString('en-US')} triangles, ${f.joints} joints, K = ${f.slots} ` +
    `(vertices with 1…${f.slots} weights: ${counts})` +
    (f.skipped ? `; ${f.skipped} non-triangle primitives left out` : '');
  step();
}

/** Poses the active build at the current frame, skins (timed) and draws. */
function step() {
  const s = skinner();
  s.pose(app.frame);
  const t0 = performance.now();
  s.skin();
  app.skinTimes.push(performance.now() - t0);
  if (app.skinTimes.length > 90) app.skinTimes.shift();
  app.renderer.draw(s, figure());
}

// Paused, nothing is redrawn: whatever changes the picture (a load, the backend, the
// colours, a frame step) calls step() itself.
function tick(now) {
  if (!app.busy && app.playing) {
    app.frame = app.clock.frame0 + ((now - app.clock.t0) / 1000) * FPS;
    step();
  }
  requestAnimationFrame(tick);
}

/** Every build's checksum of one frame. */
function checksums(frame, kind = 'figure') {
  const out = {};
  for (const [build, s] of Object.entries(app.builds)) {
    if (kind === 'figure') {
      s.pose(frame);
      s.skin();
      out[build] = s.checksum();
    } else out[build] = s.sceneChecksum();
  }
  return out;
}

/** Milliseconds one call of `run` takes. */
function time(run) {
  const t0 = performance.now();
  run();
  return performance.now() - t0;
}

function stats() {
  if (app.busy) return;
  const s = skinner(), f = figure();
  $('s-backend').textContent = `${s.module.backend} (${s.module.lanes} lane${s.module.lanes > 1 ? 's' : ''}; ` +
    `module ${s.build}, compiled in: ${s.module.compiled.join(', ')})`;
  const ms = app.skinTimes.reduce((a, b) => a + b, 0) / Math.max(app.skinTimes.length, 1);
  // performance.now() is coarse (0.1 ms outside cross-origin isolation): a mean over
  // recent frames, and nothing for meshes that skin faster than a tick.
  $('s-skin').textContent = ms > 0
    ? `${fmt(f.vertices / ms / 1000)} M vertices/s (${fmt(ms, 3)} ms a frame, positions + normals, skin_compact)`
    : 'below the timer\'s resolution (try the benchmark)';
  // The palette alone is microseconds: time enough repetitions for 2 ms.
  let dt = time(() => s.palette(app.paletteReps));
  while (dt < 2 && app.paletteReps < 1 << 20) {
    app.paletteReps *= 2;
    dt = time(() => s.palette(app.paletteReps));
  }
  $('s-palette').textContent = `${fmt((dt * 1000) / app.paletteReps, 2)} µs (${f.joints} joints, ` +
    `${app.source === 'demo character' ? 'ArticulatedBody' : 'GltfSkeleton'}::compute_palette)`;
  const frame = app.frame;
  $('s-frame').textContent = `${Number.isInteger(frame) ? frame : fmt(frame, 2)} (${fmt(frame / FPS, 3)} s)` +
    (app.playing ? '' : ', paused');
  const sums = checksums(frame);
  const same = new Set(Object.values(sums)).size === 1;
  $('s-sums').innerHTML = Object.entries(sums).map(([b, h]) => `${b} <code>${h}</code>`).join('<br>') +
    `<br><span class="${same ? 'ok' : 'bad'}">${same ? 'identical' : 'DIFFERENT'}</span>` +
    (Object.keys(sums).length > 1 ? ' (fnv1a over the frame\'s positions and normals)' : '');
}

/** Median M vertices/s (or µs a call) of each build, rounds alternating between builds. */
async function measure(label, perCall, run) {
  const builds = Object.keys(app.builds);
  const reps = {};
  for (const b of builds) {
    // Warm-up: V8 runs wasm in its baseline compiler first and tiers hot functions up
    // to its optimising one between calls; 300 ms of calls gets there.
    $('status').textContent = `benchmark: ${label}, warming up ${b}`;
    for (const t0 = performance.now(); performance.now() - t0 < 300;) {
      run(app.builds[b], 1);
      await pause();
    }
    reps[b] = 1;
    while (time(() => run(app.builds[b], reps[b])) < 20 && reps[b] < 1 << 20) reps[b] *= 2;
  }
  const samples = Object.fromEntries(builds.map((b) => [b, []]));
  for (let r = 0; r < ROUNDS; r++) {
    $('status').textContent = `benchmark: ${label}, round ${r + 1} of ${ROUNDS}`;
    for (const b of r % 2 ? [...builds].reverse() : builds) {
      samples[b].push(perCall(time(() => run(app.builds[b], reps[b])) / reps[b]));
      await pause();
    }
  }
  const median = (v) => [...v].sort((a, b) => a - b)[v.length >> 1];
  const out = Object.fromEntries(builds.map((b) => [b, +median(samples[b]).toFixed(2)]));
  // The ratio as the median of per-round ratios: each round times both builds back to
  // back, so load that drifts between rounds (a shared machine) cancels out.
  if (samples.simd128 && samples.scalar) {
    out.ratio = +median(samples.simd128.map((v, r) => v / samples.scalar[r])).toFixed(2);
  }
  return out;
}

async function bench() {
  app.busy = true;
  $('bench').disabled = true;
  try {
    for (const s of Object.values(app.builds)) s.scene(VERTICES, SEED);
    const f = figure();
    for (const s of Object.values(app.builds)) s.pose(app.frame);
    const out = { rounds: ROUNDS, userAgent: navigator.userAgent };
    out.scene = { vertices: VERTICES, joints: 64, slots: 4, streams: 'positions+normals', call: 'skin' };
    out.scene.mvps = await measure('scene', (ms) => VERTICES / ms / 1000, (s, n) => s.sceneSkin(n));
    out.figure = { source: app.source, vertices: f.vertices, slots: f.slots, call: 'skin_compact' };
    out.figure.mvps = await measure(app.source, (ms) => f.vertices / ms / 1000, (s, n) => {
      for (let i = 0; i < n; i++) s.skin();
    });
    out.palette_us = await measure('palette', (ms) => ms * 1000, (s, n) => s.palette(n));
    for (const o of [out.scene, out.figure]) {
      if (o.mvps.ratio) o.ratio = o.mvps.ratio;
      delete o.mvps.ratio;
    }
    delete out.palette_us.ratio;
    const row = (name, v, unit) => `<tr><th>${name}</th>` +
      Object.keys(app.builds).map((b) => `<td>${fmt(v[b])} ${unit}</td>`).join('') + '</tr>';
    $('bench-out').innerHTML = `<table><tr><th></th>${Object.keys(app.builds).map((b) => `<th>${b}</th>`).join('')}</tr>` +
      row(`${VERTICES.toLocaleString('en-US')} random vertices, K=4, P+N (skin)`, out.scene.mvps, 'Mv/s') +
      row(`${app.source} (skin_compact)`, out.figure.mvps, 'Mv/s') +
      row('palette', out.palette_us, 'µs') + '</table>' +
      (out.scene.ratio ? `<p>simd128 ÷ scalar: <b>${fmt(out.scene.ratio, 2)}×</b> (scene), ` +
        `${fmt(out.figure.ratio, 2)}× (${app.source}); medians of ${ROUNDS} alternating rounds ` +
        '(the ratios: of the per-round ratios)</p>' : '');
    $('status').textContent = '';
    publish({ bench: out });
    return out;
  } finally {
    app.busy = false;
    $('bench').disabled = false;
  }
}

function setPlaying(playing) {
  app.playing = playing;
  if (playing) app.clock = { t0: performance.now(), frame0: app.frame };
  else app.frame = Math.round(app.frame); // a whole frame: `native --frame F` can reproduce it
  $('play').textContent = playing ? 'pause' : 'play';
  stats();
}

async function onFile(file) {
  const bytes = new Uint8Array(await file.arrayBuffer());
  $('status').textContent = `loading ${file.name}…`;
  $('status').className = '';
  try {
    loadFigure(file.name, (s) => s.loadGltf(bytes));
    $('status').textContent = '';
  } catch (e) {
    $('status').textContent = String(e.message ?? e);
    $('status').className = 'error';
    if (TEST) publish({ gltf: { file: file.name, error: String(e.message ?? e) }, loads: (results.loads ?? 0) + 1 });
    return;
  }
  if (TEST) {
    const f = figure();
    const sums = checksums(app.frame);
    step();
    await nextFrame();
    await nextFrame();
    stats();
    publish({ gltf: { file: file.name, vertices: f.vertices, checksums: sums }, loads: (results.loads ?? 0) + 1 });
  }
}

async function main() {
  if (location.protocol === 'file:') {
    throw new Error('wasm needs http: run web/build.sh, then python3 -m http.server -d web 8000 ' +
      'and open http://localhost:8000/');
  }
  const { simd128, skinners, sizes } = await loadBuilds();
  app.builds = skinners;
  app.active = simd128 ? 'simd128' : 'scalar';
  document.querySelector(`input[name=backend][value=${app.active}]`).checked = true;
  if (!simd128) {
    document.querySelector('input[name=backend][value=simd128]').disabled = true;
    $('status').textContent = 'This browser does not validate the simd128 module: scalar only.';
  }
  app.renderer = new Renderer($('canvas'));
  loadFigure('demo character', (s) => s.loadCharacter());

  $('character').onclick = () => loadFigure('demo character', (s) => s.loadCharacter());
  $('file').onchange = (e) => e.target.files[0] && onFile(e.target.files[0]);
  for (const radio of document.querySelectorAll('input[name=backend]')) {
    radio.onchange = () => {
      app.active = radio.value;
      app.skinTimes = [];
      step();
      stats();
    };
  }
  $('colors').onchange = () => {
    app.colors = $('colors').value;
    app.renderer.setColors(skinner(), figure(), app.colors);
    step();
  };
  $('play').onclick = () => setPlaying(!app.playing);
  for (const [id, d] of [['prev', -1], ['next', 1]]) {
    $(id).onclick = () => {
      if (app.playing) setPlaying(false);
      app.frame = Math.round(app.frame) + d;
      step();
      stats();
    };
  }
  $('bench').onclick = () => bench().catch(fail);
  $('play').textContent = app.playing ? 'pause' : 'play';
  if (params.has('show')) $('results').hidden = false;
  app.clock = { t0: performance.now(), frame0: app.frame };

  publish({
    simd128_validates: simd128,
    wasm_bytes: sizes,
    modules: Object.fromEntries(Object.entries(app.builds).map(([b, s]) => [b, s.module])),
  });
  if (TEST) {
    const character = { vertices: figure().vertices, checksums: checksums(app.frame) };
    for (const s of Object.values(app.builds)) s.scene(VERTICES, SEED);
    const scene = { vertices: VERTICES, checksums: checksums(app.frame, 'scene') };
    // The screenshot's skinning figure: skin calls alone (software WebGL, drawing on the
    // same cores, would slow them), after V8 has tiered the code up.
    const s = skinner();
    for (let t0 = performance.now(), i = 0; performance.now() - t0 < 400; i++) {
      s.skin();
      if (i % 8 === 0) await pause();
    }
    app.skinTimes = [];
    for (let i = 0; i < 40; i++) app.skinTimes.push(time(() => s.skin()));
    app.renderer.draw(s, figure());
    await nextFrame();
    await nextFrame();
    stats();
    const r = $('canvas').getBoundingClientRect();
    const canvas = { x: r.x, y: r.y, width: r.width, height: r.height, dpr: window.devicePixelRatio };
    publish({ state: 'done', character, scene, canvas });
  }
  if (BENCH) {
    await bench();
    if (!TEST) publish({ state: 'done' });
  }
  stats();
  setInterval(stats, 500);
  requestAnimationFrame(tick);
}

main().catch(fail);
