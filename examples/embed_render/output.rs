//! PNG frames and an animated PNG (APNG) of several, with the `png` crate.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::render::picture::Picture;

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn encoder(path: &Path, width: u32, height: u32) -> Result<png::Encoder<'static, BufWriter<File>>> {
    let file = File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    Ok(encoder)
}

/// Writes one picture as a PNG.
pub fn write_png(path: &Path, picture: &Picture) -> Result<()> {
    let mut writer = encoder(path, picture.width, picture.height)?.write_header()?;
    writer.write_image_data(&picture.rgba)?;
    writer.finish()?;
    Ok(())
}

/// Writes `pictures` (same size, at least one) as an animated PNG that loops forever,
/// `delay_ms` per frame.
pub fn write_apng(path: &Path, pictures: &[Picture], delay_ms: u16) -> Result<()> {
    let first = pictures.first().ok_or("no frames for the animation")?;
    let mut encoder = encoder(path, first.width, first.height)?;
    encoder.set_animated(pictures.len() as u32, 0)?;
    encoder.set_frame_delay(delay_ms, 1000)?;
    let mut writer = encoder.write_header()?;
    for picture in pictures {
        writer.write_image_data(&picture.rgba)?;
    }
    writer.finish()?;
    Ok(())
}

/// `frame.png` -> `frame_007.png` (frame 7 of several).
pub fn numbered(out: &Path, index: usize) -> PathBuf {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("frame");
    out.with_file_name(format!("{stem}_{index:03}.png"))
}
