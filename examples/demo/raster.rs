//! A tiny software rasterizer: orthographic three-quarter view, z-buffer, per-pixel
//! lighting from interpolated (skinned) normals, a shadow map for the key light, a
//! floor, and 2×2 supersampling.
//!
//! Each mesh gets its own panel of the image; all panels share the camera and the
//! scale, so the rest pose and the posed frame can be compared directly.

use glam::Vec3;
use skinning::Vec3Planes;

/// Supersampling factor per axis.
const SS: usize = 2;
/// Shadow map resolution.
const SHADOW_RES: usize = 1024;

/// One mesh to draw.
pub struct Mesh<'a> {
    /// Vertex positions.
    pub positions: Vec3Planes<'a>,
    /// Vertex normals (need not be unit length).
    pub normals: Vec3Planes<'a>,
    /// Per-vertex albedo, sRGB.
    pub albedo: &'a [Vec3],
    /// Triangles.
    pub triangles: &'a [[u32; 3]],
}

/// An 8-bit RGB image, rows top to bottom.
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width × height × 3` bytes.
    pub rgb: Vec<u8>,
}

/// An orthonormal view basis looking along `fwd`.
#[derive(Clone, Copy)]
struct Basis {
    right: Vec3,
    up: Vec3,
    fwd: Vec3,
}

impl Basis {
    fn looking(fwd: Vec3) -> Self {
        let fwd = fwd.normalize();
        let right = fwd.cross(Vec3::Y).normalize();
        Self { right, up: right.cross(fwd), fwd }
    }

    /// View-space coordinates: (right, up, depth along the view direction).
    fn view(&self, p: Vec3) -> Vec3 {
        Vec3::new(p.dot(self.right), p.dot(self.up), p.dot(self.fwd))
    }
}

fn srgb_to_linear(c: Vec3) -> Vec3 {
    c.powf(2.2)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Calls `f(x, y, barycentrics)` for every pixel centre of `clip = [x0, y0, x1, y1)`
/// covered by the screen-space triangle `v` (either winding).
fn raster(v: [Vec3; 3], clip: [usize; 4], mut f: impl FnMut(usize, usize, Vec3)) {
    let edge =
        |a: Vec3, b: Vec3, px: f32, py: f32| (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
    let area = edge(v[0], v[1], v[2].x, v[2].y);
    if area.abs() < 1e-12 || !area.is_finite() {
        return;
    }
    let min = v[0].min(v[1]).min(v[2]);
    let max = v[0].max(v[1]).max(v[2]);
    let lo = |m: f32, c: usize| (m - 0.5).ceil().max(c as f32) as usize;
    let hi = |m: f32, c: usize| ((m - 0.5).floor() + 1.0).clamp(0.0, c as f32) as usize;
    let (x0, x1) = (lo(min.x, clip[0]), hi(max.x, clip[2]));
    let (y0, y1) = (lo(min.y, clip[1]), hi(max.y, clip[3]));
    let inv = 1.0 / area;
    for y in y0..y1 {
        let py = y as f32 + 0.5;
        for x in x0..x1 {
            let px = x as f32 + 0.5;
            let b = Vec3::new(
                edge(v[1], v[2], px, py),
                edge(v[2], v[0], px, py),
                edge(v[0], v[1], px, py),
            ) * inv;
            if b.min_element() >= 0.0 {
                f(x, y, b);
            }
        }
    }
}

/// A depth map seen from the key light (orthographic).
struct ShadowMap {
    basis: Basis,
    min: Vec3,
    scale: f32,
    depth: Vec<f32>,
}

impl ShadowMap {
    fn new(mesh: &Mesh<'_>, light: Vec3) -> Self {
        let basis = Basis::looking(-light);
        let n = mesh.positions.len();
        let view: Vec<Vec3> =
            (0..n).filter_map(|i| mesh.positions.get(i)).map(|p| basis.view(p)).collect();
        let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for &v in &view {
            min = min.min(v);
            max = max.max(v);
        }
        let extent = (max - min).max_element().max(1e-6);
        let scale = (SHADOW_RES - 2) as f32 / extent;
        min -= Vec3::splat(1.0 / scale);
        let mut depth = vec![f32::INFINITY; SHADOW_RES * SHADOW_RES];
        let to_map = |v: Vec3| Vec3::new((v.x - min.x) * scale, (v.y - min.y) * scale, v.z);
        for t in mesh.triangles {
            let tri = t.map(|i| to_map(view[i as usize]));
            raster(tri, [0, 0, SHADOW_RES, SHADOW_RES], |x, y, b| {
                let z = b.dot(Vec3::new(tri[0].z, tri[1].z, tri[2].z));
                let d = &mut depth[y * SHADOW_RES + x];
                if z < *d {
                    *d = z;
                }
            });
        }
        Self { basis, min, scale, depth }
    }

    /// Fraction of the key light reaching `p` (5×5 percentage-closer filtering over
    /// every other texel, for soft edges).
    fn light(&self, p: Vec3, bias: f32) -> f32 {
        let v = self.basis.view(p);
        let (mx, my) = ((v.x - self.min.x) * self.scale, (v.y - self.min.y) * self.scale);
        let mut lit = 0.0;
        for dy in -2..=2 {
            for dx in -2..=2 {
                let (x, y) = (mx as isize + 2 * dx, my as isize + 2 * dy);
                let inside =
                    (0..SHADOW_RES as isize).contains(&x) && (0..SHADOW_RES as isize).contains(&y);
                if !inside || v.z - bias <= self.depth[y as usize * SHADOW_RES + x as usize] {
                    lit += 1.0;
                }
            }
        }
        lit / 25.0
    }
}

/// The light rig, in world space.
struct Lights {
    key: Vec3,
    fill: Vec3,
    to_eye: Vec3,
}

impl Lights {
    /// Linear colour of a surface point.
    fn shade(&self, albedo: Vec3, n: Vec3, shadow: f32) -> Vec3 {
        let key = n.dot(self.key).max(0.0) * shadow;
        let fill = n.dot(self.fill).max(0.0);
        let sky = 0.5 + 0.5 * n.y;
        let ambient = Vec3::new(0.16, 0.14, 0.13).lerp(Vec3::new(0.30, 0.34, 0.42), sky);
        let half = (self.key + self.to_eye).normalize();
        let spec = n.dot(half).max(0.0).powi(32) * 0.12 * shadow;
        let rim = (1.0 - n.dot(self.to_eye).max(0.0)).powi(4) * 0.18;
        albedo
            * (Vec3::new(1.0, 0.95, 0.88) * (1.9 * key)
                + Vec3::new(0.55, 0.65, 0.85) * (0.35 * fill)
                + ambient)
            + Vec3::splat(spec + rim)
    }
}

/// Renders each mesh into its own panel, side by side, `width × height` pixels in all.
pub fn render(width: usize, height: usize, meshes: &[Mesh<'_>]) -> Image {
    let (w, h) = (width * SS, height * SS);
    let panels = meshes.len().max(1);
    let pw = w / panels;

    // Camera: three-quarter view from the character's front left, slightly above.
    let (yaw, pitch) = (35f32.to_radians(), 12f32.to_radians());
    let eye_dir = Vec3::new(yaw.sin() * pitch.cos(), pitch.sin(), yaw.cos() * pitch.cos());
    let cam = Basis::looking(-eye_dir);
    let lights = Lights {
        key: (-0.55 * cam.right + Vec3::Y + 0.65 * eye_dir).normalize(),
        fill: (0.8 * cam.right + 0.2 * Vec3::Y + 0.3 * eye_dir).normalize(),
        to_eye: eye_dir,
    };

    // One scale for all panels; each panel centred horizontally on its mesh.
    let mut x_range = Vec::with_capacity(meshes.len());
    let (mut y_min, mut y_max) = (0.0f32, f32::NEG_INFINITY);
    let mut scale = f32::INFINITY;
    for m in meshes {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for i in 0..m.positions.len() {
            let v = m.positions.get(i).map_or(Vec3::ZERO, |p| cam.view(p));
            lo = lo.min(v.x);
            hi = hi.max(v.x);
            y_min = y_min.min(v.y);
            y_max = y_max.max(v.y);
        }
        scale = scale.min(pw as f32 * 0.86 / (hi - lo).max(1e-6));
        x_range.push(0.5 * (lo + hi));
    }
    scale = scale.min(h as f32 * 0.84 / (y_max - y_min).max(1e-6));
    let y_mid = 0.5 * (y_min + y_max);
    let py0 = h as f32 * 0.47;

    let mut color = vec![Vec3::ZERO; w * h];
    let mut depth = vec![f32::INFINITY; w * h];
    let top = srgb_to_linear(Vec3::new(0.74, 0.80, 0.88));
    let bottom = srgb_to_linear(Vec3::new(0.93, 0.92, 0.89));
    for (i, m) in meshes.iter().enumerate() {
        let (cx, px0) = (x_range[i], (i as f32 + 0.5) * pw as f32);
        let clip = [i * pw, 0, (i + 1) * pw, h];
        let shadow = ShadowMap::new(m, lights.key);

        // Background and floor (y = 0), ray-cast per pixel.
        for y in 0..h {
            for x in clip[0]..clip[2] {
                let vx = (x as f32 + 0.5 - px0) / scale + cx;
                let vy = (py0 - (y as f32 + 0.5)) / scale + y_mid;
                let bg = top.lerp(bottom, y as f32 / h as f32);
                let d = -(cam.up.y * vy) / cam.fwd.y;
                let p = cam.right * vx + cam.up * vy + cam.fwd * d;
                let r = Vec3::new(p.x, 0.0, p.z).length();
                let edge = (x - clip[0]).min(clip[2] - 1 - x) as f32 / pw as f32;
                let fade = (1.0 - smoothstep(0.7, 1.3, r)) * smoothstep(0.0, 0.12, edge);
                let mut c = bg;
                if fade > 0.0 {
                    let tile = ((p.x / 0.25).floor() + (p.z / 0.25).floor()).rem_euclid(2.0);
                    let floor = srgb_to_linear(
                        Vec3::splat(0.80 + 0.05 * tile) * Vec3::new(1.0, 0.98, 0.95),
                    );
                    let lit = 0.45 + 0.55 * shadow.light(p, 0.02);
                    c = bg.lerp(floor * lit, fade);
                    depth[y * w + x] = d;
                }
                color[y * w + x] = c;
            }
        }

        // The mesh.
        let n = m.positions.len();
        let screen: Vec<Vec3> = (0..n)
            .map(|i| {
                let v = cam.view(m.positions.get(i).unwrap_or(Vec3::ZERO));
                Vec3::new(px0 + (v.x - cx) * scale, py0 - (v.y - y_mid) * scale, v.z)
            })
            .collect();
        let albedo: Vec<Vec3> = m.albedo.iter().map(|&c| srgb_to_linear(c)).collect();
        for t in m.triangles {
            let [a, b, c] = t.map(|i| i as usize);
            let tri = [screen[a], screen[b], screen[c]];
            let zs = Vec3::new(tri[0].z, tri[1].z, tri[2].z);
            raster(tri, clip, |x, y, bc| {
                let z = bc.dot(zs);
                let k = y * w + x;
                if z >= depth[k] {
                    return;
                }
                depth[k] = z;
                let lerp3 = |s: Vec3Planes<'_>| {
                    let g = |i: usize| s.get(i).unwrap_or(Vec3::ZERO);
                    g(a) * bc.x + g(b) * bc.y + g(c) * bc.z
                };
                let normal = lerp3(m.normals).normalize_or(Vec3::Y);
                let pos = lerp3(m.positions);
                let alb = albedo[a] * bc.x + albedo[b] * bc.y + albedo[c] * bc.z;
                let lit = shadow.light(pos + normal * 0.01, 0.015);
                color[k] = lights.shade(alb, normal, 0.25 + 0.75 * lit);
            });
        }
    }

    // Downsample, tone map (clamp) and encode as sRGB.
    let mut rgb = Vec::with_capacity(width * height * 3);
    for y in 0..height {
        for x in 0..width {
            let mut sum = Vec3::ZERO;
            for sy in 0..SS {
                for sx in 0..SS {
                    sum += color[(y * SS + sy) * w + x * SS + sx];
                }
            }
            let c = (sum / (SS * SS) as f32).clamp(Vec3::ZERO, Vec3::ONE).powf(1.0 / 2.2);
            rgb.extend(c.to_array().map(|v| (v * 255.0 + 0.5) as u8));
        }
    }
    Image { width, height, rgb }
}
