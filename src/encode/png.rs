//! A frame as a PNG image (the `png` crate): each pixel a block of image pixels shaped as
//! the terminal shows it, the background transparent where nothing is drawn.

use std::io::Write;

use crate::framebuffer::Framebuffer;

/// The size of the block of image pixels that stands for one frame pixel whose height is
/// `pixel_aspect` times its width on screen: `width` image pixels wide and as tall as
/// that shape asks (at least 1).
pub fn png_block(width: u32, pixel_aspect: f32) -> (u32, u32) {
    let width = width.max(1);
    let h = (width as f32 * pixel_aspect + 0.5) as u32; // round half up; NaN gives 0
    (width, h.clamp(1, 64 * width))
}

/// Writes `fb` to `out` as an 8-bit RGBA PNG in which each pixel is a `block` (width,
/// height) of image pixels: drawn ones opaque, background ones transparent (paint a
/// background into the frame, as `RenderOptions::background` does, for none).
pub fn write_png(fb: &Framebuffer, block: (u32, u32), out: &mut dyn Write) -> std::io::Result<()> {
    let (bw, bh) = (block.0.max(1), block.1.max(1));
    let (w, h) = (fb.width() * bw, fb.height() * bh);
    let mut encoder = png::Encoder::new(out, w.max(1), h.max(1));
    encoder.set_color(png::ColorType::Rgba);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    let mut data = Vec::with_capacity(w.max(1) as usize * h.max(1) as usize * 4);
    let mut row = Vec::with_capacity(w as usize * 4);
    for y in 0..fb.height() {
        row.clear();
        for x in 0..fb.width() {
            let px = match fb.pixel(x, y) {
                Some(c) => [c.r, c.g, c.b, 255],
                None => [0, 0, 0, 0],
            };
            for _ in 0..bw {
                row.extend_from_slice(&px);
            }
        }
        for _ in 0..bh {
            data.extend_from_slice(&row);
        }
    }
    if data.is_empty() {
        data.resize(4, 0); // an empty frame: one transparent pixel
    }
    writer
        .write_image_data(&data)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}
