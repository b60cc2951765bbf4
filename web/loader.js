// The two wasm builds of skinning-web and a thin wrapper over their exports
// (web/src/exports.rs): status codes become exceptions, text comes out of wasm memory.

export const BUILDS = {
  simd128: 'pkg/skinning_web_simd128.wasm', // -C target-feature=+simd128: the Simd128 backend
  scalar: 'pkg/skinning_web_scalar.wasm', // without it: the Scalar backend
};

const utf8 = new TextDecoder();

/** One instance of one build. Every instance has its own memory and its own state. */
export class Skinner {
  constructor(build, exports) {
    this.build = build;
    this.x = exports;
    this.module = this.json('sk_module'); // {backend, lanes, compiled}
  }

  // A fresh view each time: growing wasm memory detaches the old ArrayBuffer.
  get memory() { return this.x.memory.buffer; }
  f32(ptr, n) { return new Float32Array(this.memory, ptr, n); }
  u32(ptr, n) { return new Uint32Array(this.memory, ptr, n); }

  text() {
    const ptr = this.x.sk_text_ptr() >>> 0, len = this.x.sk_text_len() >>> 0;
    return utf8.decode(new Uint8Array(this.memory, ptr, len));
  }
  call(name, ...args) {
    if (this.x[name](...args) !== 0) throw new Error(`${this.build}: ${name}: ${this.text()}`);
  }
  json(name, ...args) { this.call(name, ...args); return JSON.parse(this.text()); }

  loadCharacter() { this.call('sk_load_character'); return this.figure(); }
  loadGltf(bytes) {
    const ptr = this.x.sk_staging(bytes.length) >>> 0;
    new Uint8Array(this.memory, ptr, bytes.length).set(bytes);
    this.call('sk_load_gltf');
    return this.figure();
  }
  figure() { return this.json('sk_figure_info'); }
  pose(frame) { this.call('sk_pose', frame); }
  palette(reps) { this.call('sk_palette', reps); }
  skin() { this.call('sk_skin'); }
  checksum() { this.call('sk_checksum'); return this.text(); }
  scene(vertices, seed) { this.call('sk_scene', vertices, BigInt.asUintN(64, seed)); }
  sceneSkin(reps) { this.call('sk_scene_skin', reps); }
  sceneChecksum() { this.call('sk_scene_checksum'); return this.text(); }
}

/**
 * Fetches both builds and instantiates every one this browser can run. `simd128` is
 * whether the browser validates the simd128 build (it is left out if not).
 */
export async function loadBuilds(base = '') {
  const bytes = {};
  for (const [build, path] of Object.entries(BUILDS)) {
    const response = await fetch(base + path);
    if (!response.ok) throw new Error(`${path}: HTTP ${response.status} (run web/build.sh first)`);
    bytes[build] = new Uint8Array(await response.arrayBuffer());
  }
  const simd128 = WebAssembly.validate(bytes.simd128);
  const skinners = {};
  for (const build of Object.keys(BUILDS)) {
    if (build === 'simd128' && !simd128) continue;
    const { instance } = await WebAssembly.instantiate(bytes[build], {});
    skinners[build] = new Skinner(build, instance.exports);
  }
  return { simd128, skinners, sizes: Object.fromEntries(Object.entries(bytes).map(([k, v]) => [k, v.length])) };
}
