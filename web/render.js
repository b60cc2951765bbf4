// WebGL2 drawing of a skinned figure, straight from the wasm module's planes.
//
// The six skinned planes (x, y, z of positions and of normals) are six float attributes
// of one buffer, each plane a range of it, refreshed every frame with one
// bufferSubData per plane from a view of wasm memory: no interleaving in JavaScript.
// The camera and the lights are the demo's picture (examples/demo/raster.rs): an
// orthographic three-quarter view from the front left, a warm key light, a cool fill,
// a sky ambient, a specular highlight and a rim; no shadows.

const VERTEX = `#version 300 es
in float px; in float py; in float pz;
in float nx; in float ny; in float nz;
in vec3 color;
uniform vec3 u_right, u_up, u_fwd;   // view basis
uniform vec3 u_center, u_scale;      // view space -> clip space
out vec3 v_normal;
out vec3 v_color;
void main() {
  vec3 p = vec3(px, py, pz);
  vec3 v = vec3(dot(p, u_right), dot(p, u_up), dot(p, u_fwd));
  gl_Position = vec4((v - u_center) * u_scale, 1.0);
  v_normal = vec3(nx, ny, nz);
  v_color = color;
}`;

const FRAGMENT = `#version 300 es
precision highp float;
in vec3 v_normal;
in vec3 v_color;
uniform vec3 u_key, u_fill, u_eye;
out vec4 out_color;
void main() {
  // Skinned normals are not renormalised by the kernel; the shader does it.
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  vec3 albedo = pow(v_color, vec3(2.2));
  float key = max(dot(n, u_key), 0.0);
  float fill = max(dot(n, u_fill), 0.0);
  vec3 ambient = mix(vec3(0.16, 0.14, 0.13), vec3(0.30, 0.34, 0.42), 0.5 + 0.5 * n.y);
  float spec = pow(max(dot(n, normalize(u_key + u_eye)), 0.0), 32.0) * 0.12;
  float rim = pow(1.0 - max(dot(n, u_eye), 0.0), 4.0) * 0.18;
  vec3 c = albedo * (vec3(1.0, 0.95, 0.88) * (1.9 * key) + vec3(0.55, 0.65, 0.85) * (0.35 * fill) + ambient)
         + vec3(spec + rim);
  out_color = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}`;

/** The page's background, sRGB 0..255 (the browser test looks for pixels that differ). */
export const BACKGROUND = [222, 226, 232];

const norm = (v) => { const l = Math.hypot(...v); return v.map((c) => c / l); };
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const add = (...vs) => vs.reduce((s, v) => s.map((c, i) => c + v[i]));
const scale = (v, k) => v.map((c) => c * k);

function compile(gl, type, source) {
  const shader = gl.createShader(type);
  gl.shaderSource(shader, source);
  gl.compileShader(shader);
  if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
  return shader;
}

export class Renderer {
  constructor(canvas) {
    // preserveDrawingBuffer: a paused frame stays on the canvas for screenshots.
    const gl = canvas.getContext('webgl2', { antialias: true, preserveDrawingBuffer: true });
    if (!gl) throw new Error('WebGL2 is not available in this browser');
    this.gl = gl;
    this.canvas = canvas;
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl, gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl, gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
    this.program = program;
    this.planes = gl.createBuffer();
    this.colors = gl.createBuffer();
    this.indices = gl.createBuffer();
    this.vao = gl.createVertexArray();
    this.count = 0;

    // The demo's camera: yaw 35°, pitch 12°, looking at the figure from its front left.
    const [yaw, pitch] = [35 * Math.PI / 180, 12 * Math.PI / 180];
    const eye = [Math.sin(yaw) * Math.cos(pitch), Math.sin(pitch), Math.cos(yaw) * Math.cos(pitch)];
    const fwd = scale(eye, -1);
    const right = norm(cross(fwd, [0, 1, 0]));
    this.basis = { right, up: cross(right, fwd), fwd };
    this.lights = {
      key: norm(add(scale(right, -0.55), [0, 1, 0], scale(eye, 0.65))),
      fill: norm(add(scale(right, 0.8), [0, 0.2, 0], scale(eye, 0.3))),
      eye,
    };
  }

  /** A new mesh: `figure` is sk_figure_info's JSON, `skinner` the module holding it. */
  setFigure(skinner, figure, colors) {
    const gl = this.gl;
    const n = figure.vertices;
    gl.bindVertexArray(this.vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.planes);
    gl.bufferData(gl.ARRAY_BUFFER, 6 * 4 * n, gl.DYNAMIC_DRAW);
    ['px', 'py', 'pz', 'nx', 'ny', 'nz'].forEach((name, k) => {
      const at = gl.getAttribLocation(this.program, name);
      gl.enableVertexAttribArray(at);
      gl.vertexAttribPointer(at, 1, gl.FLOAT, false, 0, 4 * k * n);
    });
    gl.bindBuffer(gl.ARRAY_BUFFER, this.colors);
    const at = gl.getAttribLocation(this.program, 'color');
    gl.enableVertexAttribArray(at);
    gl.vertexAttribPointer(at, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.indices);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, skinner.u32(figure.indices, figure.index_count), gl.STATIC_DRAW);
    gl.bindVertexArray(null);
    this.n = n;
    this.count = figure.index_count;
    this.setColors(skinner, figure, colors);
    this.frame(figure.bounds);
  }

  /** Per-vertex colours: `weights` (the demo's weight colouring) or `albedo`. */
  setColors(skinner, figure, which) {
    const gl = this.gl;
    const ptr = which === 'albedo' && figure.albedo !== null ? figure.albedo : figure.colors;
    gl.bindBuffer(gl.ARRAY_BUFFER, this.colors);
    gl.bufferData(gl.ARRAY_BUFFER, skinner.f32(ptr, 3 * figure.vertices), gl.STATIC_DRAW);
  }

  /** Fits the camera to a box (the first frame's, from the skinning call). */
  frame(bounds) {
    const { min, max } = bounds ?? { min: [-1, -1, -1], max: [1, 1, 1] };
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let corner = 0; corner < 8; corner++) {
      const p = [0, 1, 2].map((i) => ((corner >> i) & 1 ? max[i] : min[i]));
      const v = [dot(p, this.basis.right), dot(p, this.basis.up), dot(p, this.basis.fwd)];
      v.forEach((c, i) => { lo[i] = Math.min(lo[i], c); hi[i] = Math.max(hi[i], c); });
    }
    this.center = [0, 1, 2].map((i) => 0.5 * (lo[i] + hi[i]));
    this.half = [0, 1, 2].map((i) => Math.max(0.5 * (hi[i] - lo[i]), 1e-6));
  }

  /** Uploads the current skinned planes of `figure` from `skinner`'s memory and draws. */
  draw(skinner, figure) {
    const gl = this.gl, canvas = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const [w, h] = [Math.round(canvas.clientWidth * dpr), Math.round(canvas.clientHeight * dpr)];
    if (canvas.width !== w || canvas.height !== h) [canvas.width, canvas.height] = [w, h];
    gl.viewport(0, 0, w, h);
    gl.clearColor(...BACKGROUND.map((c) => c / 255), 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    if (!this.count) return;

    gl.bindBuffer(gl.ARRAY_BUFFER, this.planes);
    [...figure.positions, ...figure.normals].forEach((ptr, k) => {
      gl.bufferSubData(gl.ARRAY_BUFFER, 4 * k * this.n, skinner.f32(ptr, this.n));
    });

    // Pixels per unit: the box fills 85 % of the smaller side; depth keeps 50 % slack
    // for poses that leave the first frame's box.
    const ppu = 0.85 * Math.min(w / (2 * this.half[0]), h / (2 * this.half[1]));
    gl.useProgram(this.program);
    const u = (name) => gl.getUniformLocation(this.program, name);
    gl.uniform3fv(u('u_right'), this.basis.right);
    gl.uniform3fv(u('u_up'), this.basis.up);
    gl.uniform3fv(u('u_fwd'), this.basis.fwd);
    gl.uniform3fv(u('u_center'), this.center);
    gl.uniform3fv(u('u_scale'), [2 * ppu / w, 2 * ppu / h, 1 / (1.5 * this.half[2])]);
    gl.uniform3fv(u('u_key'), this.lights.key);
    gl.uniform3fv(u('u_fill'), this.lights.fill);
    gl.uniform3fv(u('u_eye'), this.lights.eye);
    gl.enable(gl.DEPTH_TEST);
    gl.bindVertexArray(this.vao);
    gl.drawElements(gl.TRIANGLES, this.count, gl.UNSIGNED_INT, 0);
    gl.bindVertexArray(null);
  }
}
