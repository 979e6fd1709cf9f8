//! Texture images: PNG (the `png` crate) and JPEG (`zune-jpeg`), decoded into a
//! [`Texture`] with its mipmaps. Nothing else is read.
//!
//! No image may make us allocate more than its file justifies: before decoding, the
//! size its header announces is checked against what its compressed data could hold.

use crate::texture::Texture;

/// The most decoded bytes a deflate stream can give per byte (its best case is 1032:1),
/// and then some: a PNG's pixel rows may not be larger than this times its `IDAT` bytes.
const PNG_EXPANSION: u64 = 1100;
/// JPEG's best case is a few bits an 8×8 block: the decoded RGB may not be larger than
/// this times the file.
const JPEG_EXPANSION: u64 = 2000;
/// Whatever the file, an image may decode to this many bytes at most (256 MiB).
const MAX_DECODED: u64 = 1 << 28;

/// Decodes a PNG or JPEG file held in memory into a texture; the message says what is
/// wrong (the caller names the file).
pub(crate) fn decode_image(bytes: &[u8]) -> Result<Texture, String> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        decode_png(bytes)
    } else if bytes.starts_with(&[0xff, 0xd8, 0xff]) {
        decode_jpeg(bytes)
    } else {
        let head: Vec<u8> = bytes.iter().take(8).copied().collect();
        Err(format!(
            "not a PNG or JPEG image (it starts with `{}`)",
            super::shown(&head)
        ))
    }
}

/// The bytes of pixel data a PNG's chunks hold (the sum of its `IDAT` lengths), read
/// from the chunk headers without decoding anything.
fn png_data_bytes(bytes: &[u8]) -> u64 {
    let mut at = 8usize;
    let mut total = 0u64;
    while let Some(head) = bytes.get(at..at + 8) {
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as u64;
        if &head[4..8] == b"IDAT" {
            total += len;
        }
        at = at.saturating_add(12).saturating_add(len as usize);
    }
    total
}

fn decode_png(bytes: &[u8]) -> Result<Texture, String> {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    // Palette and low bit depths to 8 bits, 16 bits to 8: every output is 8-bit.
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    decoder.set_limits(png::Limits {
        bytes: MAX_DECODED as usize,
    });
    let mut reader = decoder
        .read_info()
        .map_err(|e| format!("not a readable PNG: {}", one_line(&e.to_string())))?;
    let (width, height) = (reader.info().width, reader.info().height);
    check_side(width, height)?;
    // The filtered rows the deflate stream must hold: a byte per row plus the pixels.
    let bits = reader.info().bits_per_pixel() as u64;
    let raw = height as u64 * (1 + (width as u64 * bits).div_ceil(8));
    let data = png_data_bytes(bytes);
    if raw > data.saturating_mul(PNG_EXPANSION) + 1024 {
        return Err(format!(
            "a PNG of {width}x{height} pixels with only {data} bytes of image data: it is truncated or corrupt"
        ));
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| format!("a PNG of {width}x{height} pixels is too large"))?;
    if size as u64 > MAX_DECODED {
        return Err(format!("a PNG of {width}x{height} pixels is too large"));
    }
    let mut buf = vec![0; size];
    let info = reader
        .next_frame(&mut buf)
        .map_err(|e| format!("not a readable PNG: {}", one_line(&e.to_string())))?;
    buf.truncate(info.buffer_size());
    let channels = info.color_type.samples();
    Texture::from_pixels(info.width, info.height, channels, &buf).map_err(|e| e.to_string())
}

fn decode_jpeg(bytes: &[u8]) -> Result<Texture, String> {
    use zune_jpeg::zune_core::{
        bytestream::ZCursor, colorspace::ColorSpace, options::DecoderOptions,
    };
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::RGB)
        .set_max_width(Texture::MAX_SIDE as usize)
        .set_max_height(Texture::MAX_SIDE as usize);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    decoder
        .decode_headers()
        .map_err(|e| format!("not a readable JPEG: {}", one_line(&format!("{e:?}"))))?;
    let info = decoder
        .info()
        .ok_or_else(|| "not a readable JPEG: no frame header".to_string())?;
    let (width, height) = (info.width as u32, info.height as u32);
    check_side(width, height)?;
    let decoded = width as u64 * height as u64 * 3;
    if decoded > (bytes.len() as u64).saturating_mul(JPEG_EXPANSION) + 1024 || decoded > MAX_DECODED
    {
        return Err(format!(
            "a JPEG of {width}x{height} pixels in only {} bytes: it is truncated or corrupt",
            bytes.len()
        ));
    }
    let pixels = decoder
        .decode()
        .map_err(|e| format!("not a readable JPEG: {}", one_line(&format!("{e:?}"))))?;
    Texture::from_pixels(width, height, 3, &pixels).map_err(|e| e.to_string())
}

/// A decoder's message on one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn check_side(width: u32, height: u32) -> Result<(), String> {
    if width == 0 || height == 0 || width > Texture::MAX_SIDE || height > Texture::MAX_SIDE {
        return Err(format!(
            "an image of {width}x{height} pixels: expected 1 to {} on each side",
            Texture::MAX_SIDE
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG written by the `png` crate's encoder.
    pub(crate) fn png_of(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().unwrap();
        w.write_image_data(rgb).unwrap();
        w.finish().unwrap();
        out
    }

    #[test]
    fn a_png_decodes_to_its_pixels() {
        let px = [255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30];
        let t = decode_image(&png_of(2, 2, &px)).unwrap();
        assert_eq!((t.width(), t.height()), (2, 2));
        assert_eq!(t.texel(0, 1, 0), Some([0, 255, 0]));
        assert_eq!(t.texel(0, 1, 1), Some([10, 20, 30]));
    }

    #[test]
    fn a_jpeg_decodes_to_about_its_pixels() {
        let mut rgb = Vec::new();
        for y in 0..16 {
            for x in 0..16 {
                rgb.extend(if x < 8 && y < 8 {
                    [20, 40, 220]
                } else {
                    [250, 160, 30]
                });
            }
        }
        let mut jpeg = Vec::new();
        jpeg_encoder::Encoder::new(&mut jpeg, 95)
            .encode(&rgb, 16, 16, jpeg_encoder::ColorType::Rgb)
            .unwrap();
        let t = decode_image(&jpeg).unwrap();
        assert_eq!((t.width(), t.height()), (16, 16));
        let close = |a: [u8; 3], b: [u8; 3]| a.iter().zip(b).all(|(x, y)| x.abs_diff(y) <= 12);
        assert!(
            close(t.texel(0, 2, 2).unwrap(), [20, 40, 220]),
            "{:?}",
            t.texel(0, 2, 2)
        );
        assert!(
            close(t.texel(0, 13, 12).unwrap(), [250, 160, 30]),
            "{:?}",
            t.texel(0, 13, 12)
        );
        // Cut short, it is an error, not a panic.
        for n in [3, 20, jpeg.len() / 2] {
            let _ = decode_image(&jpeg[..n]);
        }
    }

    #[test]
    fn bad_images_are_one_line_each() {
        let good = png_of(2, 2, &[9; 12]);
        for (bytes, expected) in [
            (b"GIF89a...".to_vec(), "not a PNG or JPEG image"),
            (good[..good.len() - 20].to_vec(), "PNG"),
            (good[..20].to_vec(), "not a readable PNG"),
            (vec![0xff, 0xd8, 0xff, 0xe0, 0, 16], "not a readable JPEG"),
        ] {
            let e = decode_image(&bytes).unwrap_err();
            assert!(e.contains(expected) && !e.contains("\n"), "{e:?}");
        }
    }

    /// A 60-byte PNG that claims 16384 × 16384 pixels must be refused before the
    /// gigabyte it would take is allocated.
    #[test]
    fn a_huge_claim_in_a_tiny_png_is_refused_before_allocating() {
        let mut png = png_of(1, 1, &[1, 2, 3]);
        // IHDR's width and height are bytes 16..24; its CRC (29..33) must be redone.
        png[16..20].copy_from_slice(&16384u32.to_be_bytes());
        png[20..24].copy_from_slice(&16384u32.to_be_bytes());
        let crc = crc32(&png[12..29]);
        png[29..33].copy_from_slice(&crc.to_be_bytes());
        let e = decode_image(&png).unwrap_err();
        assert!(e.contains("16384x16384") && e.contains("truncated"), "{e}");
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
}
