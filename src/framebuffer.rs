//! The colour and depth buffers that the rasterizer writes and the encoder reads.

use std::fmt;

use crate::memory::resize_filled_in;
use crate::shade::{linear_to_srgb, srgb_to_linear};

/// An sRGB colour, 8 bits a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Rgb {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Rgb {
    /// The colour (r, g, b).
    pub const fn new(r: u8, g: u8, b: u8) -> Self {
        Rgb { r, g, b }
    }

    /// The colour scaled by `k` (clamped to 0..=1), each channel rounded to nearest.
    pub fn scaled(self, k: f32) -> Rgb {
        let k = k.clamp(0.0, 1.0);
        // + ½ then truncate: round to nearest for these non-negative values, without libm.
        let s = |c: u8| (c as f32 * k + 0.5) as u8;
        Rgb::new(s(self.r), s(self.g), s(self.b))
    }

    /// Rec. 709 luma of the sRGB bytes, 0 (black) to 255 (white), computed in integers.
    pub fn luma(self) -> u8 {
        // 0.2126 R + 0.7152 G + 0.0722 B, weights scaled to sum to 10000.
        ((2126 * self.r as u32 + 7152 * self.g as u32 + 722 * self.b as u32 + 5000) / 10000) as u8
    }

    /// The colour packed as 0x00rrggbb: its [`Key`].
    #[inline]
    pub(crate) const fn key(self) -> Key {
        (self.r as u32) << 16 | (self.g as u32) << 8 | self.b as u32
    }
}

/// A pixel packed in one integer: 0x00rrggbb for a colour, [`NONE_KEY`] for the
/// terminal's background. Comparing and copying plain integers is what keeps the
/// per-pixel and per-cell loops fast; the order of colour keys breaks depth ties.
pub(crate) type Key = u32;

/// The depth test on one pixel: `colour` at `inv_depth` (1/s) replaces what is there when
/// nearer; equal depths are settled by the larger colour key, never by drawing order.
#[inline]
fn depth_test(key: &mut Key, depth: &mut f32, inv_depth: f32, colour: Rgb) {
    depth_test_key(key, depth, inv_depth, colour.key());
}

/// [`depth_test`] for a colour given by its key.
#[inline]
fn depth_test_key(key: &mut Key, depth: &mut f32, inv_depth: f32, colour: Key) {
    let old = *depth;
    let wins =
        inv_depth > old || (inv_depth == old && old > 0.0 && *key != NONE_KEY && colour > *key);
    if wins {
        *depth = inv_depth;
        *key = colour;
    }
}

/// The key of a background pixel (no colour fits in 24 bits this large).
pub(crate) const NONE_KEY: Key = u32::MAX;

/// The key of an optional colour.
#[inline]
pub(crate) const fn key_of(c: Option<Rgb>) -> Key {
    match c {
        Some(c) => c.key(),
        None => NONE_KEY,
    }
}

/// The optional colour of a key.
#[inline]
pub(crate) const fn unkey(k: Key) -> Option<Rgb> {
    if k == NONE_KEY {
        None
    } else {
        Some(Rgb::new((k >> 16) as u8, (k >> 8) as u8, k as u8))
    }
}

/// Whether two keys are the same, or two colours within `e` of each other in every channel.
#[inline]
pub(crate) fn keys_within(a: Key, b: Key, e: u8) -> bool {
    if a == b {
        return true;
    }
    if a == NONE_KEY || b == NONE_KEY {
        return false;
    }
    let e = e as u32;
    let d = |shift: u32| ((a >> shift) & 0xff).abs_diff((b >> shift) & 0xff) <= e;
    d(16) && d(8) && d(0)
}

impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.r, self.g, self.b)
    }
}

/// A `width × height` image of optional colours (`None` is the terminal's own background)
/// with a depth buffer beside it.
///
/// Depth is stored as 1/s, s = −z the distance along the view axis, so that it can be
/// interpolated linearly in screen space (perspective-correct) and so that 0 means
/// "nothing here yet": larger is nearer.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    width: u32,
    height: u32,
    /// Pixels as [`Key`]s.
    colour: Vec<Key>,
    depth: Vec<f32>,
}

impl Default for Framebuffer {
    /// An empty 0 × 0 buffer.
    fn default() -> Self {
        Framebuffer::new(0, 0)
    }
}

impl Framebuffer {
    /// A cleared buffer of `width × height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        // Both buffers are written whole at once: their pages filled in by one call each
        // rather than by a fault a page (a one-frame run's buffers are new).
        let (mut colour, mut depth) = (Vec::new(), Vec::new());
        resize_filled_in(&mut colour, n, NONE_KEY);
        resize_filled_in(&mut depth, n, 0.0);
        Framebuffer {
            width,
            height,
            colour,
            depth,
        }
    }

    /// Changes the size, keeping the allocations when they are large enough; the contents are cleared.
    pub fn resize(&mut self, width: u32, height: u32) {
        self.width = width;
        self.height = height;
        let n = width as usize * height as usize;
        self.colour.resize(n, NONE_KEY);
        self.depth.resize(n, 0.0);
        self.clear();
    }

    /// Sets every pixel to background and every depth to "infinitely far".
    pub fn clear(&mut self) {
        self.colour.fill(NONE_KEY);
        self.depth.fill(0.0);
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour of pixel (x, y), `None` for background or outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        if x < self.width && y < self.height {
            unkey(self.colour[(y * self.width + x) as usize])
        } else {
            None
        }
    }

    /// The stored depth (1/s) of pixel (x, y); 0 for background or outside the image.
    pub fn depth(&self, x: u32, y: u32) -> f32 {
        if x < self.width && y < self.height {
            self.depth[(y * self.width + x) as usize]
        } else {
            0.0
        }
    }

    /// One row of pixels as keys.
    #[inline]
    pub(crate) fn row(&self, y: u32) -> &[Key] {
        let w = self.width as usize;
        &self.colour[y as usize * w..(y as usize + 1) * w]
    }

    /// Paints every background pixel `colour` (their depth stays "infinitely far").
    pub fn fill_background(&mut self, colour: Rgb) {
        for c in &mut self.colour {
            if *c == NONE_KEY {
                *c = colour.key();
            }
        }
    }

    /// Sets pixel (x, y) to `colour` regardless of depth (for drawing overlays and tests).
    pub fn set_pixel(&mut self, x: u32, y: u32, colour: Option<Rgb>) {
        if x < self.width && y < self.height {
            self.colour[(y * self.width + x) as usize] = key_of(colour);
        }
    }

    /// The depth test: writes `colour` at (x, y) when `inv_depth` (1/s) is nearer than what is there.
    ///
    /// Equal depths are broken by the colour value, never by drawing order, so the image
    /// does not depend on the order of the faces. Out-of-range coordinates are ignored.
    #[inline]
    pub fn plot(&mut self, x: u32, y: u32, inv_depth: f32, colour: Rgb) {
        if x < self.width && y < self.height {
            let i = (y * self.width + x) as usize;
            self.plot_index(i, inv_depth, colour);
        }
    }

    /// Clears this framebuffer and fills it from `hi`, its supersampled version at `k` × the
    /// size: each pixel the mean of its k × k samples in linear light. With a
    /// `background`, every pixel is that mean, the background's samples included, so edges
    /// blend into it; without one (the terminal's background cannot be blended with) a
    /// pixel is drawn when at least `need` of its samples are, in the mean of those.
    pub(crate) fn resolve(&mut self, hi: &Framebuffer, k: u32, need: u32, background: Option<Rgb>) {
        self.clear();
        let n = k * k;
        let bg = background.map(|c| [c.r, c.g, c.b].map(srgb_to_linear));
        for y in 0..self.height() {
            for x in 0..self.width() {
                let (mut drawn, mut sum, mut depth) = (0u32, [0.0f32; 3], 0.0f32);
                for sy in 0..k {
                    for sx in 0..k {
                        let (px, py) = (x * k + sx, y * k + sy);
                        if let Some(c) = hi.pixel(px, py) {
                            drawn += 1;
                            for (s, v) in sum.iter_mut().zip([c.r, c.g, c.b]) {
                                *s += srgb_to_linear(v);
                            }
                            depth = depth.max(hi.depth(px, py));
                        }
                    }
                }
                let colour = match bg {
                    Some(bg) => {
                        let mix = |i: usize| (sum[i] + (n - drawn) as f32 * bg[i]) / n as f32;
                        Some([mix(0), mix(1), mix(2)])
                    }
                    None if drawn >= need => Some(sum.map(|s| s / drawn as f32)),
                    None => None,
                };
                if let Some(c) = colour {
                    let rgb = Rgb::new(
                        linear_to_srgb(c[0]),
                        linear_to_srgb(c[1]),
                        linear_to_srgb(c[2]),
                    );
                    self.plot(x, y, depth.max(f32::MIN_POSITIVE), rgb);
                }
            }
        }
    }

    #[inline]
    fn plot_index(&mut self, i: usize, inv_depth: f32, colour: Rgb) {
        depth_test(&mut self.colour[i], &mut self.depth[i], inv_depth, colour);
    }

    /// [`Framebuffer::plot`] for a run of pixels `x0..x1` of row `y` whose depth starts at
    /// `inv_depth` (at the first pixel's centre) and grows by `step` per pixel.
    #[inline]
    pub(crate) fn plot_span(
        &mut self,
        y: u32,
        x0: u32,
        x1: u32,
        mut inv_depth: f32,
        step: f32,
        colour: Rgb,
    ) {
        let row = (y * self.width) as usize;
        let range = row + x0 as usize..row + x1 as usize;
        for (key, depth) in self.colour[range.clone()]
            .iter_mut()
            .zip(&mut self.depth[range])
        {
            depth_test(key, depth, inv_depth, colour);
            inv_depth += step;
        }
    }

    /// Whether a sample at inverse depth `inv_depth` could be drawn at (x, y) (it is not
    /// behind what is there; a tie is settled by colour), so a shader can skip the
    /// colours of hidden pixels.
    #[inline]
    pub(crate) fn may_win(&self, x: u32, y: u32, inv_depth: f32) -> bool {
        x < self.width && y < self.height && inv_depth >= self.depth[(y * self.width + x) as usize]
    }

    /// Merges `other` (of the same size) into this frame: each of its drawn pixels goes
    /// through the depth test here, as if it had been drawn here. The test is a maximum
    /// (nearest first, then the larger colour), so merging frames drawn from parts of a
    /// scene gives the frame of the whole scene, in any order.
    pub(crate) fn merge(&mut self, other: &Framebuffer) {
        debug_assert_eq!((self.width, self.height), (other.width, other.height));
        let theirs = other.colour.iter().zip(&other.depth);
        for ((key, depth), (&k, &d)) in self.colour.iter_mut().zip(&mut self.depth).zip(theirs) {
            if k != NONE_KEY {
                depth_test_key(key, depth, d, k);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_wins_and_ties_do_not_depend_on_order() {
        let (a, b) = (Rgb::new(10, 0, 0), Rgb::new(0, 10, 0));
        let mut fb = Framebuffer::new(2, 1);
        fb.plot(0, 0, 0.5, a);
        fb.plot(0, 0, 0.25, b);
        assert_eq!(fb.pixel(0, 0), Some(a));
        fb.plot(0, 0, 0.75, b);
        assert_eq!(fb.pixel(0, 0), Some(b));

        let mut one = Framebuffer::new(1, 1);
        one.plot(0, 0, 0.5, a);
        one.plot(0, 0, 0.5, b);
        let mut two = Framebuffer::new(1, 1);
        two.plot(0, 0, 0.5, b);
        two.plot(0, 0, 0.5, a);
        assert_eq!(one, two);
    }

    #[test]
    fn out_of_range_is_ignored() {
        let mut fb = Framebuffer::new(2, 2);
        fb.plot(2, 0, 1.0, Rgb::new(1, 2, 3));
        fb.plot(0, 2, 1.0, Rgb::new(1, 2, 3));
        assert_eq!(fb.pixel(5, 5), None);
        assert!(fb.colour.iter().all(|&k| k == NONE_KEY));
    }

    #[test]
    fn scaling_and_luma_round_to_nearest() {
        assert_eq!(Rgb::new(200, 100, 1).scaled(0.5), Rgb::new(100, 50, 1));
        assert_eq!(Rgb::new(255, 255, 255).luma(), 255);
        assert_eq!(Rgb::new(0, 0, 0).luma(), 0);
        assert_eq!(Rgb::new(0, 255, 0).luma(), 182);
    }
}
