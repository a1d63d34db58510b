//! Writing camera images as PNG files for people to look at.

use std::io::BufWriter;
use std::path::Path;

use crate::home::HomePngError;

fn save(
    path: &Path,
    width: usize,
    height: usize,
    color: png::ColorType,
    data: &[u8],
) -> Result<(), HomePngError> {
    let io = |source| HomePngError::Io {
        path: path.display().to_string(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(color);
    encoder.set_depth(png::BitDepth::Eight);
    let enc = |e: png::EncodingError| HomePngError::Encode {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let mut writer = encoder.write_header().map_err(enc)?;
    writer.write_image_data(data).map_err(enc)?;
    writer.finish().map_err(enc)
}

/// An RGB image (`H × W × 3`).
pub fn write_rgb_png(
    path: &Path,
    width: usize,
    height: usize,
    rgb: &[u8],
) -> Result<(), HomePngError> {
    save(path, width, height, png::ColorType::Rgb, rgb)
}

/// A depth image as grey levels: near white, `max_depth` and beyond black, no hit black.
pub fn write_depth_png(
    path: &Path,
    width: usize,
    height: usize,
    depth: &[f32],
    max_depth: f32,
) -> Result<(), HomePngError> {
    let grey: Vec<u8> = depth
        .iter()
        .map(|&d| {
            if d > 0.0 {
                (255.0 * (1.0 - (d / max_depth).min(1.0))) as u8
            } else {
                0
            }
        })
        .collect();
    save(path, width, height, png::ColorType::Grayscale, &grey)
}

/// A goal mask: goal pixels white.
pub fn write_mask_png(
    path: &Path,
    width: usize,
    height: usize,
    mask: &[u8],
) -> Result<(), HomePngError> {
    let grey: Vec<u8> = mask.iter().map(|&m| if m != 0 { 255 } else { 0 }).collect();
    save(path, width, height, png::ColorType::Grayscale, &grey)
}
