//! Textures: a decoded image with its mipmap chain, and trilinear sampling in linear light.
//!
//! A terminal pixel usually covers dozens of texels, so a texture is sampled from the
//! mipmap level that matches the pixel's footprint: point sampling of the full image
//! would pick one texel of those dozens, a different one each time the model turns.

use std::sync::Arc;

use glam::Vec2;

use crate::shade::{linear_to_srgb, srgb_to_linear};

/// How texture coordinates outside 0..1 are brought back into the image (glTF's
/// sampler `wrapS` / `wrapT`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Wrap {
    /// The image tiles: u and u + 1 are the same texel.
    #[default]
    Repeat,
    /// The image tiles, every other copy mirrored.
    MirroredRepeat,
    /// Coordinates are clamped to the edge texels.
    ClampToEdge,
}

/// Why a [`Texture`] could not be made.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum TextureError {
    /// The image has no pixels, or more than [`Texture::MAX_SIDE`] on a side.
    #[error("an image of {width}x{height} pixels: expected 1 to {max} on each side", max = Texture::MAX_SIDE)]
    Size {
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The file is not a PNG or JPEG image that can be decoded.
    #[error("{0}")]
    Decode(String),
    /// The pixel data is not width × height × channels bytes.
    #[error("{got} bytes of pixels: expected {expected}")]
    Length {
        /// What the size and channels call for.
        expected: usize,
        /// What was given.
        got: usize,
    },
}

/// One mipmap level: its size and where its texels start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Level {
    width: u32,
    height: u32,
    start: usize,
}

/// A decoded image (sRGB colour, alpha dropped) and its mipmap chain, built once.
///
/// Level 0 is the image; each next level halves each side (rounding down, at least 1),
/// every texel the average in linear light of the texels it covers. All the levels
/// together hold at most 4/3 of the image's texels, 3 bytes each. Shared by every
/// material that uses it through an `Arc`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Texture {
    texels: Vec<[u8; 3]>,
    levels: Vec<Level>,
}

impl Texture {
    /// The largest side an image may have, in pixels.
    pub const MAX_SIDE: u32 = 16384;

    /// A texture from `width` × `height` pixels of `channels` bytes each (1 grey, 2 grey +
    /// alpha, 3 RGB, 4 RGBA; sRGB), row by row from the top; alpha is dropped.
    pub fn from_pixels(
        width: u32,
        height: u32,
        channels: usize,
        pixels: &[u8],
    ) -> Result<Texture, TextureError> {
        if width == 0 || height == 0 || width > Self::MAX_SIDE || height > Self::MAX_SIDE {
            return Err(TextureError::Size { width, height });
        }
        let count = width as usize * height as usize;
        let channels = channels.clamp(1, 4);
        if pixels.len() != count * channels {
            return Err(TextureError::Length {
                expected: count * channels,
                got: pixels.len(),
            });
        }
        // Level sizes first, so the buffer is allocated once at its final size.
        let mut levels = vec![Level {
            width,
            height,
            start: 0,
        }];
        let mut total = count;
        while let Some(&last) = levels.last().filter(|l| l.width > 1 || l.height > 1) {
            let (w, h) = ((last.width / 2).max(1), (last.height / 2).max(1));
            levels.push(Level {
                width: w,
                height: h,
                start: total,
            });
            total += w as usize * h as usize;
        }
        let mut texels = Vec::with_capacity(total);
        texels.extend(pixels.chunks_exact(channels).map(|p| match channels {
            1 | 2 => [p[0]; 3],
            _ => [p[0], p[1], p[2]],
        }));
        for k in 1..levels.len() {
            downsample(&mut texels, levels[k - 1], levels[k]);
        }
        Ok(Texture { texels, levels })
    }

    /// A texture from a PNG or JPEG file held in memory (the formats models name), checked
    /// before decoding so that no image allocates more than its data could hold.
    pub fn decode(bytes: &[u8]) -> Result<Texture, TextureError> {
        crate::load::decode_image(bytes).map_err(TextureError::Decode)
    }

    /// The image's width in pixels.
    pub fn width(&self) -> u32 {
        self.levels[0].width
    }

    /// The image's height in pixels.
    pub fn height(&self) -> u32 {
        self.levels[0].height
    }

    /// How many mipmap levels it holds, the image included.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// The sRGB colour of texel (x, y) of mipmap level `level` (0 is the image), if there is one.
    pub fn texel(&self, level: usize, x: u32, y: u32) -> Option<[u8; 3]> {
        let l = self.levels.get(level)?;
        (x < l.width && y < l.height)
            .then(|| self.texels[l.start + y as usize * l.width as usize + x as usize])
    }

    /// The mean colour of the whole image (its last mipmap level, one texel), sRGB.
    pub fn mean(&self) -> [u8; 3] {
        self.texels[self.texels.len() - 1]
    }

    /// The bytes its texels take, every level included.
    pub fn byte_size(&self) -> usize {
        self.texels.len() * 3
    }

    /// The colour at texture coordinates `uv` (u right, v down from the top-left corner,
    /// 1 the width or height) in linear light, for a pixel whose footprint spans `dx` and
    /// `dy` in texture coordinates along the screen's two axes.
    ///
    /// Trilinear: the footprint's longer side ρ in texels of the image picks the level
    /// λ = log₂ ρ, and the two levels around λ are each sampled bilinearly and mixed.
    pub(crate) fn sample(&self, uv: Vec2, dx: Vec2, dy: Vec2, wrap: [Wrap; 2]) -> [f32; 3] {
        let size = Vec2::new(self.width() as f32, self.height() as f32);
        let rho2 = (dx * size)
            .length_squared()
            .max((dy * size).length_squared());
        let top = (self.levels.len() - 1) as f32;
        // λ = log₂ ρ = ½·log₂ ρ²; below one texel a pixel takes level 0 (magnification).
        let lambda = if rho2 > 1.0 && rho2.is_finite() {
            (0.5 * log2_approx(rho2)).min(top)
        } else if rho2 > 1.0 {
            top
        } else {
            0.0
        };
        let base = lambda as usize; // λ ≥ 0: truncation is the floor
        let t = lambda - base as f32;
        let a = self.bilinear(base, uv, wrap);
        if t == 0.0 || base + 1 >= self.levels.len() {
            return a;
        }
        let b = self.bilinear(base + 1, uv, wrap);
        [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * t)
    }

    /// Level `level` at `uv`, mixed from the four texels around it, in linear light.
    fn bilinear(&self, level: usize, uv: Vec2, wrap: [Wrap; 2]) -> [f32; 3] {
        let l = self.levels[level];
        // Texel centres sit at (i + ½)/width.
        let x = uv.x * l.width as f32 - 0.5;
        let y = uv.y * l.height as f32 - 0.5;
        let (x0, y0) = (floor_i64(x), floor_i64(y));
        let (fx, fy) = (frac(x, x0), frac(y, y0));
        // The next texel saturates too: beyond i64 a float has no fraction left (fx = 0).
        let xs = [
            wrap_index(x0, l.width, wrap[0]),
            wrap_index(x0.saturating_add(1), l.width, wrap[0]),
        ];
        let ys = [
            wrap_index(y0, l.height, wrap[1]),
            wrap_index(y0.saturating_add(1), l.height, wrap[1]),
        ];
        let at = |x: usize, y: usize| self.texels[l.start + y * l.width as usize + x];
        let mut out = [0.0; 3];
        for (j, wy) in [(0, 1.0 - fy), (1, fy)] {
            for (i, wx) in [(0, 1.0 - fx), (1, fx)] {
                let w = wx * wy;
                let c = at(xs[i], ys[j]);
                for (o, &ch) in out.iter_mut().zip(&c) {
                    *o += srgb_to_linear(ch) * w;
                }
            }
        }
        out
    }
}

/// log₂ x for finite x ≥ 1, within 0.01: x = m·2ᵉ with m in [1, 2), and
/// log₂ m ≈ t·(1.3465 − 0.3465·t) with t = m − 1 (exact at m = 1 and 2). Enough to pick a
/// mipmap level, and a few operations on the float's bits, the same on every machine.
fn log2_approx(x: f32) -> f32 {
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    let t = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000) - 1.0;
    e as f32 + t * (1.3465 - 0.3465 * t)
}

/// ⌊v⌋ as an integer (saturating; NaN gives 0), with no libm call.
fn floor_i64(v: f32) -> i64 {
    let t = v as i64;
    if (t as f32) > v {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// v − ⌊v⌋, in 0..1 (0 where v is beyond what an integer holds).
fn frac(v: f32, floor: i64) -> f32 {
    let f = v - floor as f32;
    if (0.0..1.0).contains(&f) { f } else { 0.0 }
}

/// Texel index `i` of a row or column of `n`, brought into 0..n by `wrap`.
#[inline]
fn wrap_index(i: i64, n: u32, wrap: Wrap) -> usize {
    let n = n as i64;
    if (0..n).contains(&i) {
        return i as usize; // inside the image: every mode leaves it
    }
    (match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let k = i.rem_euclid(2 * n);
            if k < n { k } else { 2 * n - 1 - k }
        }
        Wrap::ClampToEdge => i.clamp(0, n - 1),
    }) as usize
}

/// Appends level `to` to `texels`, made from level `from` (already in it): each texel the
/// linear-light mean of the 2×2 texels under it, 3 wide or high at an odd side's last
/// one, so that every texel of `from` counts once.
fn downsample(texels: &mut Vec<[u8; 3]>, from: Level, to: Level) {
    if from.width == 2 * to.width && from.height == 2 * to.height {
        // The common case, every texel the mean of a 2×2 block: by rows, without the
        // general spans (the same result).
        let (w, tw) = (from.width as usize, to.width as usize);
        for y in 0..to.height as usize {
            let top = from.start + 2 * y * w;
            for x in 0..tw {
                let at = top + 2 * x;
                let q = [
                    texels[at],
                    texels[at + 1],
                    texels[at + w],
                    texels[at + w + 1],
                ];
                let mean = |c: usize| {
                    let sum = srgb_to_linear(q[0][c])
                        + srgb_to_linear(q[1][c])
                        + srgb_to_linear(q[2][c])
                        + srgb_to_linear(q[3][c]);
                    linear_to_srgb(sum / 4.0)
                };
                texels.push([mean(0), mean(1), mean(2)]);
            }
        }
        return;
    }
    let span = |i: u32, dst: u32, src: u32| -> (u32, u32) {
        if dst == src {
            return (i, i + 1); // a side of 1 stays 1
        }
        let lo = 2 * i;
        let hi = if i + 1 == dst { src } else { lo + 2 };
        (lo, hi)
    };
    for y in 0..to.height {
        let (y0, y1) = span(y, to.height, from.height);
        for x in 0..to.width {
            let (x0, x1) = span(x, to.width, from.width);
            let mut sum = [0.0f32; 3];
            for sy in y0..y1 {
                for sx in x0..x1 {
                    let c = texels[from.start + sy as usize * from.width as usize + sx as usize];
                    for (s, &ch) in sum.iter_mut().zip(&c) {
                        *s += srgb_to_linear(ch);
                    }
                }
            }
            let n = ((y1 - y0) * (x1 - x0)) as f32;
            texels.push(sum.map(|s| linear_to_srgb(s / n)));
        }
    }
}

/// A texture as a material uses it: the image and how its coordinates wrap.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureMap {
    /// The image, shared with every other material that uses it.
    pub texture: Arc<Texture>,
    /// How u and v outside 0..1 wrap.
    pub wrap: [Wrap; 2],
}

impl TextureMap {
    /// `texture`, repeating in both directions (OBJ's and glTF's default).
    pub fn new(texture: Arc<Texture>) -> Self {
        TextureMap {
            texture,
            wrap: [Wrap::Repeat; 2],
        }
    }

    /// This map with wrap modes `wrap` for u and v.
    pub fn with_wrap(mut self, wrap: [Wrap; 2]) -> Self {
        self.wrap = wrap;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(n: u32) -> Texture {
        let mut px = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let v = if (x + y) % 2 == 0 { 255 } else { 0 };
                px.extend([v, v, v]);
            }
        }
        Texture::from_pixels(n, n, 3, &px).unwrap()
    }

    #[test]
    fn the_mip_chain_halves_to_one_texel_and_stays_within_four_thirds() {
        let t = Texture::from_pixels(211, 211, 4, &vec![7; 211 * 211 * 4]).unwrap();
        let sides: Vec<u32> = t.levels.iter().map(|l| l.width).collect();
        assert_eq!(sides, [211, 105, 52, 26, 13, 6, 3, 1]);
        assert!(t.byte_size() * 3 <= 211 * 211 * 3 * 4);
        // A uniform image stays uniform at every level.
        assert_eq!(t.texel(7, 0, 0), Some([7, 7, 7]));
        let wide = Texture::from_pixels(8, 1, 1, &[0; 8]).unwrap();
        assert_eq!(wide.level_count(), 4);
    }

    #[test]
    fn a_checkerboard_averages_to_mid_grey_in_linear_light() {
        let t = checker(4);
        // Half white, half black in light is sRGB 188, not 128.
        assert_eq!(t.texel(1, 0, 0), Some([188; 3]));
        assert_eq!(t.texel(2, 0, 0), Some([188; 3]));
    }

    #[test]
    fn magnified_texels_are_exact_at_their_centres_and_wrap() {
        let t = checker(4);
        let at =
            |u: f32, v: f32, wrap| t.sample(Vec2::new(u, v), Vec2::ZERO, Vec2::ZERO, [wrap; 2])[0];
        assert_eq!(at(0.125, 0.125, Wrap::Repeat), 1.0);
        assert_eq!(at(0.375, 0.125, Wrap::Repeat), 0.0);
        assert_eq!(at(1.125, -0.875, Wrap::Repeat), 1.0);
        // Mirrored: texel 4 is texel 3 again (black at row 0).
        assert_eq!(at(1.125, 0.125, Wrap::MirroredRepeat), 0.0);
        assert_eq!(at(9.0, 0.125, Wrap::ClampToEdge), 0.0);
        // Halfway between a white and a black texel: half the light.
        assert!((at(0.25, 0.125, Wrap::Repeat) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn a_wide_footprint_reads_a_coarser_level() {
        let t = checker(64);
        // At a texel's centre.
        let uv = Vec2::new(19.5 / 64.0, 38.5 / 64.0);
        let fine = t.sample(
            uv,
            Vec2::new(1.0 / 64.0, 0.0),
            Vec2::ZERO,
            [Wrap::Repeat; 2],
        );
        let coarse = t.sample(uv, Vec2::new(0.5, 0.0), Vec2::ZERO, [Wrap::Repeat; 2]);
        // One pixel over half the image sees the mean, not one square.
        assert!((coarse[0] - srgb_to_linear(188)).abs() < 0.02, "{coarse:?}");
        assert_eq!(fine[0], 0.0);
    }

    #[test]
    fn a_coordinate_beyond_what_an_integer_holds_samples_an_edge_texel() {
        // A mutated model's texture coordinate of 1e30 once overflowed the neighbour's index.
        let t = checker(4);
        for u in [1e30, -1e30, f32::MAX, f32::MIN, f32::INFINITY, f32::NAN] {
            for wrap in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
                let c = t.sample(Vec2::new(u, u), Vec2::ZERO, Vec2::ZERO, [wrap; 2]);
                assert!(
                    c.iter().all(|v| (0.0..=1.0).contains(v)),
                    "{u} {wrap:?}: {c:?}"
                );
            }
        }
    }

    #[test]
    fn the_level_logarithm_is_close_and_exact_at_powers_of_two() {
        for k in 0..30 {
            assert_eq!(log2_approx((1u32 << k) as f32), k as f32);
        }
        for i in 0..10_000 {
            let x = 1.0 + i as f32 * 0.37;
            assert!((log2_approx(x) - x.log2()).abs() < 0.01, "{x}");
        }
    }

    #[test]
    fn bad_sizes_are_refused() {
        assert!(matches!(
            Texture::from_pixels(0, 4, 3, &[]),
            Err(TextureError::Size { .. })
        ));
        assert!(matches!(
            Texture::from_pixels(2, 2, 3, &[0; 11]),
            Err(TextureError::Length {
                expected: 12,
                got: 11
            })
        ));
        for wrap in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
            assert!(wrap_index(i64::MIN, 5, wrap) < 5 && wrap_index(i64::MAX, 5, wrap) < 5);
        }
    }
}
