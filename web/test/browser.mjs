// The page in a real browser: headless Chromium opens web/index.html with a fixed frame
// and seed, and this script checks what it reports against the native build.
//
//   node web/test/browser.mjs --native PATH [--models DIR] [--out DIR] [--frame F]
//                             [--seed S] [--chromium PATH] [--docs PNG] [--origin URL]
//                             [--model FILE]   (a model in --models; default CesiumMan.glb)
//   node web/test/browser.mjs --bench [--rounds R] [--out DIR]      (figures, no checks)
//   BROWSER_FLAGS='...' adds Chromium flags (experiments: '--js-flags=--no-liftoff')
//
// Test mode checks that
//   1. the browser validates the simd128 build and its module reports backend simd128,
//      the other build backend scalar;
//   2. the demo character's frame and the seeded benchmark scene have one checksum in
//      both wasm modules and in every backend of the native example (`--native`, the
//      same crate built for the host), and with --models (or SKINNING_MODELS) so does
//      CesiumMan.glb, loaded through the page's file input;
//   3. the canvas is not blank: in the screenshot, pixels other than the background
//      cover 1-80 % of it, with hundreds of colours, a range of brightness (shading)
//      and several hues (the weight colouring), and the character is at the centre.
// It writes results.json, native.json and web.png (the screenshot; web-gltf.png for
// the model) to --out (default target/web) and copies web.png to --docs if given.
//
// Nothing but Node's standard library: Chromium is driven over the DevTools protocol on
// a pipe (--remote-debugging-pipe: JSON messages ending in NUL on fds 3 and 4), the page
// is served by node:http, and the PNG is decoded with node:zlib.

import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync, writeFileSync, copyFileSync, rmSync, existsSync } from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';

const WEB = path.dirname(path.dirname(fileURLToPath(import.meta.url)));
const BACKGROUND = [222, 226, 232]; // render.js
const TIMEOUT_MS = 120_000;

// ---------------------------------------------------------------- arguments
const argv = process.argv.slice(2);
const opt = (name, fallback) => {
  const i = argv.indexOf(name);
  return i >= 0 ? argv[i + 1] : fallback;
};
const BENCH = argv.includes('--bench');
const OUT = path.resolve(opt('--out', path.join(WEB, '..', 'target', 'web')));
const FRAME = Number(opt('--frame', '30'));
const SEED = opt('--seed', '1');
const ROUNDS = opt('--rounds', '31');
const NATIVE = opt('--native');
const MODELS = opt('--models', process.env.SKINNING_MODELS);
const CHROMIUM = opt('--chromium', '/usr/bin/chromium');
const DOCS = opt('--docs');
const MODEL = opt('--model', 'CesiumMan.glb'); // a file in --models
// Extra Chromium flags for experiments, e.g. BROWSER_FLAGS='--js-flags=--no-liftoff'.
const EXTRA_FLAGS = (process.env.BROWSER_FLAGS ?? '').split(' ').filter(Boolean);
if (!BENCH && !NATIVE) {
  console.error('usage: browser.mjs --native PATH [--models DIR] [--out DIR] | --bench');
  process.exit(2);
}
mkdirSync(OUT, { recursive: true });

// ---------------------------------------------------------------- static server
const TYPES = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.css': 'text/css' };
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://localhost');
  const file = path.join(WEB, path.normalize(decodeURIComponent(url.pathname)).replace(/^(\.\.[/\\])+/, ''));
  const target = url.pathname.endsWith('/') ? path.join(file, 'index.html') : file;
  if (!target.startsWith(WEB) || !existsSync(target)) {
    res.writeHead(404).end('not found');
    return;
  }
  res.writeHead(200, { 'content-type': TYPES[path.extname(target)] ?? 'application/octet-stream' });
  res.end(readFileSync(target));
});
// --origin URL: test a page someone else serves (python3 -m http.server -d web 8000).
const ORIGIN = opt('--origin') ?? await new Promise((r) => {
  server.listen(0, '127.0.0.1', () => r(`http://127.0.0.1:${server.address().port}/`));
});

// ---------------------------------------------------------------- DevTools protocol
class Browser {
  constructor() {
    this.profile = mkdtempSync(path.join(os.tmpdir(), 'skinning-web-chromium-'));
    this.proc = spawn(CHROMIUM, [
      '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--mute-audio', '--hide-scrollbars', `--user-data-dir=${this.profile}`,
      // WebGL without a GPU: SwiftShader, which Chromium only uses when told to.
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--remote-debugging-pipe', ...EXTRA_FLAGS, 'about:blank',
    ], { stdio: ['ignore', 'ignore', 'pipe', 'pipe', 'pipe'] });
    this.stderr = '';
    this.proc.stderr.on('data', (d) => { this.stderr += d; });
    this.exited = new Promise((r) => this.proc.on('exit', r));
    this.next = 0;
    this.pending = new Map();
    this.listeners = [];
    let buf = Buffer.alloc(0);
    this.proc.stdio[4].on('data', (chunk) => {
      buf = Buffer.concat([buf, chunk]);
      for (let end; (end = buf.indexOf(0)) >= 0; buf = buf.subarray(end + 1)) {
        this.dispatch(JSON.parse(buf.subarray(0, end).toString('utf8')));
      }
    });
  }
  dispatch(msg) {
    if (msg.id === undefined) return this.listeners.forEach((l) => l(msg));
    const p = this.pending.get(msg.id);
    this.pending.delete(msg.id);
    if (msg.error) p.reject(new Error(`${p.method}: ${msg.error.message}`));
    else p.resolve(msg.result);
  }
  send(method, params = {}, sessionId = undefined) {
    const id = ++this.next;
    this.proc.stdio[3].write(JSON.stringify({ id, method, params, sessionId }) + '\0');
    return new Promise((resolve, reject) => this.pending.set(id, { resolve, reject, method }));
  }
  async page(width, height) {
    const { targetId } = await this.send('Target.createTarget', { url: 'about:blank' });
    const { sessionId } = await this.send('Target.attachToTarget', { targetId, flatten: true });
    const page = (method, params) => this.send(method, params, sessionId);
    this.listeners.push((m) => {
      if (m.sessionId !== sessionId) return;
      if (m.method === 'Runtime.consoleAPICalled') {
        console.log(`  [page ${m.params.type}]`, m.params.args.map((a) => a.value ?? a.description).join(' '));
      } else if (m.method === 'Runtime.exceptionThrown') {
        console.log('  [page exception]', m.params.exceptionDetails.exception?.description ?? m.params.exceptionDetails.text);
      }
    });
    await page('Runtime.enable');
    await page('Page.enable');
    await page('Emulation.setDeviceMetricsOverride', { width, height, deviceScaleFactor: 1, mobile: false });
    return page;
  }
  async close() {
    await Promise.race([this.send('Browser.close').catch(() => {}), new Promise((r) => setTimeout(r, 3000))]);
    const timer = setTimeout(() => this.proc.kill('SIGKILL'), 5000);
    await this.exited;
    clearTimeout(timer);
    rmSync(this.profile, { recursive: true, force: true });
  }
}

/** The page's results JSON once `ready(results)` holds (an error state fails at once). */
async function results(page, ready, what) {
  const deadline = Date.now() + TIMEOUT_MS;
  for (;;) {
    const { result } = await page('Runtime.evaluate', {
      expression: 'document.getElementById("results")?.textContent ?? ""', returnByValue: true,
    });
    const r = result.value ? JSON.parse(result.value) : {};
    if (r.state === 'error') throw new Error(`the page failed: ${r.error}`);
    if (ready(r)) return r;
    if (Date.now() > deadline) throw new Error(`timed out waiting for ${what}; last results: ${result.value}`);
    await new Promise((res) => setTimeout(res, 100));
  }
}

async function screenshot(page, file) {
  const { data } = await page('Page.captureScreenshot', { format: 'png' });
  const png = Buffer.from(data, 'base64');
  writeFileSync(file, png);
  return decodePng(png);
}

// ---------------------------------------------------------------- PNG
/** 8-bit RGB or RGBA, non-interlaced (what Chromium writes): {width, height, channels, data}. */
function decodePng(buf) {
  let pos = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString('latin1', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      [width, height] = [data.readUInt32BE(0), data.readUInt32BE(4)];
      if (data[8] !== 8 || (data[9] !== 2 && data[9] !== 6) || data[12] !== 0) {
        throw new Error(`PNG: depth ${data[8]}, colour type ${data[9]}, interlace ${data[12]} not supported`);
      }
      channels = data[9] === 6 ? 4 : 3;
    } else if (type === 'IDAT') idat.push(data);
    else if (type === 'IEND') break;
    pos += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels, out = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)], line = y * (stride + 1) + 1, row = y * stride;
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? out[row + x - channels] : 0;
      const b = y > 0 ? out[row - stride + x] : 0;
      const c = x >= channels && y > 0 ? out[row - stride + x - channels] : 0;
      let v = raw[line + x];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[row + x] = v & 255;
    }
  }
  return { width, height, channels, data: out };
}

/** What the canvas region of a screenshot shows, and the checks of item 3. */
function inspect(img, rect) {
  const [x0, y0] = [Math.round(rect.x), Math.round(rect.y)];
  const [w, h] = [Math.round(rect.width), Math.round(rect.height)];
  const px = (x, y) => {
    const i = ((y0 + y) * img.width + x0 + x) * img.channels;
    return [img.data[i], img.data[i + 1], img.data[i + 2]];
  };
  const isBackground = (p) => Math.max(...p.map((c, i) => Math.abs(c - BACKGROUND[i]))) <= 12;
  let figure = 0, lo = 255, hi = 0, centre = 0;
  const colours = new Set(), hues = new Array(6).fill(0);
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const p = px(x, y);
      if (isBackground(p)) continue;
      figure++;
      colours.add((p[0] << 16) | (p[1] << 8) | p[2]);
      const luma = 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      [lo, hi] = [Math.min(lo, luma), Math.max(hi, luma)];
      const [max, min] = [Math.max(...p), Math.min(...p)];
      if (max - min > 30) {
        const [r, g, b] = p, d = max - min;
        const hue = max === r ? ((g - b) / d + 6) % 6 : max === g ? (b - r) / d + 2 : (r - g) / d + 4;
        hues[Math.floor(hue) % 6]++;
      }
      if (Math.abs(x - w / 2) <= 4 && Math.abs(y - h / 2) <= 4) centre++;
    }
  }
  const corners = [px(2, 2), px(w - 3, 2), px(2, h - 3), px(w - 3, h - 3)];
  const m = {
    size: [w, h], figure_fraction: +(figure / (w * h)).toFixed(4), colours: colours.size,
    luma_range: Math.round(hi - lo), hue_bins: hues.filter((n) => n > 0.005 * figure).length,
    centre_pixels: centre, corners_background: corners.every(isBackground),
  };
  const checks = {
    'corners are the background colour': m.corners_background,
    'the figure covers 1-80 % of the canvas': m.figure_fraction >= 0.01 && m.figure_fraction <= 0.8,
    'hundreds of colours (shaded, not flat)': m.colours >= 500,
    'brightness varies by 60+ levels (lighting)': m.luma_range >= 60,
    'three or more hues (the weight colouring)': m.hue_bins >= 3,
    'the figure is at the centre': m.centre_pixels >= 40,
  };
  return { measured: m, checks };
}

// ---------------------------------------------------------------- the run
const failures = [];
const check = (ok, what) => {
  console.log(`  ${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
};
const same = (label, sums) => {
  const values = Object.values(sums);
  const ok = values.length >= 3 && new Set(values).size === 1;
  check(ok, `${label}: one checksum in ${Object.keys(sums).join(', ')} (${[...new Set(values)].join(' vs ')})`);
};

const browser = new Browser();
let exitCode = 0;
try {
  const version = await browser.send('Browser.getVersion');
  console.log(`browser: ${version.product} (${CHROMIUM}), page served at ${ORIGIN}`);
  const page = await browser.page(1280, 720);

  if (BENCH) {
    await page('Page.navigate', { url: `${ORIGIN}?bench=1&frame=30&rounds=${ROUNDS}` });
    const r = await results(page, (x) => x.bench, 'the benchmark');
    writeFileSync(path.join(OUT, 'bench.json'), JSON.stringify(r, null, 1));
    await screenshot(page, path.join(OUT, 'bench.png'));
    const b = r.bench;
    console.log(`wasm in ${version.product}, medians of ${b.rounds} alternating rounds (M vertices/s):`);
    console.log(`  ${b.scene.vertices} random vertices, K=4, P+N: simd128 ${b.scene.mvps.simd128}, scalar ${b.scene.mvps.scalar}, ratio ${b.scene.ratio}`);
    console.log(`  ${b.figure.source} (${b.figure.vertices} vertices, skin_compact): simd128 ${b.figure.mvps.simd128}, scalar ${b.figure.mvps.scalar}, ratio ${b.figure.ratio}`);
    console.log(`  palette (µs): simd128 ${b.palette_us.simd128}, scalar ${b.palette_us.scalar}`);
    console.log(`written: ${path.join(OUT, 'bench.json')}`);
  } else {
    const model = MODELS && path.join(MODELS, MODEL);
    const withModel = model && existsSync(model);
    const nativeArgs = ['--frame', String(FRAME), '--seed', SEED, ...(withModel ? ['--gltf', model] : [])];
    const native = JSON.parse(execFileSync(NATIVE, nativeArgs, { encoding: 'utf8' }));
    writeFileSync(path.join(OUT, 'native.json'), JSON.stringify(native, null, 1));
    console.log(`native: ${NATIVE} ${nativeArgs.join(' ')} (${native.cpu}; backends ${native.backends.join(', ')})`);

    await page('Page.navigate', { url: `${ORIGIN}?test=1&frame=${FRAME}&seed=${SEED}` });
    const r = await results(page, (x) => x.state === 'done', 'the test results');
    const img = await screenshot(page, path.join(OUT, 'web.png'));
    console.log(`page: frame ${r.frame}, seed ${r.seed}, wasm ${JSON.stringify(r.wasm_bytes)}`);
    check(r.simd128_validates === true, 'WebAssembly.validate accepts the simd128 build');
    check(r.modules?.simd128?.backend === 'simd128', `the simd128 build runs backend ${r.modules?.simd128?.backend}`);
    check(r.modules?.scalar?.backend === 'scalar', `the scalar build runs backend ${r.modules?.scalar?.backend}`);
    const prefix = (sums) => Object.fromEntries(Object.entries(sums).map(([k, v]) => [`native ${k}`, v]));
    same(`character frame ${FRAME} (${r.character.vertices} vertices)`,
      { ...r.character.checksums, ...prefix(native.character.checksums) });
    same(`scene seed ${SEED} (${r.scene.vertices} vertices)`, { ...r.scene.checksums, ...prefix(native.scene.checksums) });
    const canvas = inspect(img, r.canvas);
    console.log(`  canvas ${JSON.stringify(canvas.measured)}`);
    for (const [what, ok] of Object.entries(canvas.checks)) check(ok, `canvas: ${what}`);
    r.pixels = canvas;
    if (DOCS) copyFileSync(path.join(OUT, 'web.png'), DOCS);

    if (withModel) {
      const { root } = await page('DOM.getDocument', {});
      const { nodeId } = await page('DOM.querySelector', { nodeId: root.nodeId, selector: '#file' });
      await page('DOM.setFileInputFiles', { nodeId, files: [path.resolve(model)] });
      const g = await results(page, (x) => x.loads >= 1, 'the glTF file');
      await screenshot(page, path.join(OUT, 'web-gltf.png'));
      if (g.gltf.error) check(false, `${MODEL} loads: ${g.gltf.error}`);
      else same(`${MODEL} frame ${FRAME} (${g.gltf.vertices} vertices)`,
        { ...g.gltf.checksums, ...prefix(native.gltf.checksums) });
      r.gltf = g.gltf;
    } else {
      console.log(`  skipped: ${MODEL} (not in ${MODELS ?? '$SKINNING_MODELS (unset)'}; third-party data, never committed)`);
    }
    writeFileSync(path.join(OUT, 'results.json'), JSON.stringify(r, null, 1));
    console.log(`written: ${['results.json', 'native.json', 'web.png', withModel ? 'web-gltf.png' : null].filter(Boolean).map((f) => path.join(OUT, f)).join(', ')}`);
    if (failures.length) throw new Error(`${failures.length} check(s) failed`);
    console.log('browser test: all checks passed');
  }
} catch (e) {
  console.error(`error: ${e.message}`);
  // Chromium's stderr without its complaints about the D-Bus a container does not have.
  const log = browser.stderr.split('\n').filter((l) => l.trim() && !/dbus|D-Bus/.test(l));
  if (log.length) console.error(`chromium stderr (last lines):\n${log.slice(-15).join('\n')}`);
  exitCode = 1;
} finally {
  await browser.close();
  if (server.listening) server.close();
}
process.exit(exitCode);
