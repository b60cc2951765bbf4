//! Files a person can look at: a Wavefront OBJ of one skinned frame and the rendered
//! picture (PNG; binary PPM on wasm32, where the `png` dev-dependency is not built).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use skinning::Vec3Planes;

use crate::raster::Image;

/// Writes positions, normals and faces (1-based `v//vn` indices) as OBJ.
pub fn write_obj(
    path: &Path,
    comment: &str,
    positions: Vec3Planes<'_>,
    normals: Vec3Planes<'_>,
    triangles: &[[u32; 3]],
) -> io::Result<()> {
    let mut out = BufWriter::new(File::create(path)?);
    writeln!(out, "# {comment}")?;
    writeln!(out, "# {} vertices, {} triangles", positions.len(), triangles.len())?;
    writeln!(out, "o skinned_character")?;
    let [x, y, z] = positions.planes();
    for i in 0..positions.len() {
        writeln!(out, "v {:.6} {:.6} {:.6}", x[i], y[i], z[i])?;
    }
    let [x, y, z] = normals.planes();
    for i in 0..normals.len() {
        writeln!(out, "vn {:.5} {:.5} {:.5}", x[i], y[i], z[i])?;
    }
    for t in triangles {
        let [a, b, c] = t.map(|i| u64::from(i) + 1);
        writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    out.flush()
}

/// Writes the image next to `stem` (adding the extension) and returns the path.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_image(stem: &Path, image: &Image) -> Result<PathBuf, Box<dyn std::error::Error>> {
    let path = stem.with_extension("png");
    let mut encoder = png::Encoder::new(
        BufWriter::new(File::create(&path)?),
        u32::try_from(image.width)?,
        u32::try_from(image.height)?,
    );
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(&image.rgb)?;
    writer.finish()?;
    Ok(path)
}

/// Writes the image next to `stem` (adding the extension) and returns the path.
#[cfg(target_arch = "wasm32")]
pub fn write_image(stem: &Path, image: &Image) -> Result<PathBuf, Box<dyn std::error::Error>> {
    let path = stem.with_extension("ppm");
    let mut out = BufWriter::new(File::create(&path)?);
    write!(out, "P6\n{} {}\n255\n", image.width, image.height)?;
    out.write_all(&image.rgb)?;
    out.flush()?;
    Ok(path)
}
