//! A plain picture of a frame for snapshot diffs: one character per pixel.

use std::fmt;

use crate::framebuffer::{Framebuffer, unkey};

/// Characters from dark to bright; a background pixel is a space, a drawn one never is.
pub const LUMA_RAMP: &[u8; 10] = b" .:-=+*#%@";

/// One line per pixel row, one character per pixel: a space for background, else the
/// character of the ramp ` .:-=+*#%@` for the pixel's luma (`.` darkest to `@` brightest).
///
/// A row of pixels reads as a row of text, so the picture looks twice as tall as the
/// terminal shows it; every pixel is visible in a diff.
pub fn to_text(fb: &Framebuffer) -> String {
    let mut s = String::with_capacity((fb.width() as usize + 1) * fb.height() as usize);
    for y in 0..fb.height() {
        s.extend(fb.row(y).iter().map(|&k| match unkey(k) {
            None => ' ',
            // luma 0..=255 → ramp index 1..=9
            Some(c) => LUMA_RAMP[1 + c.luma() as usize * 9 / 256] as char,
        }));
        s.push('\n');
    }
    s
}

impl fmt::Display for Framebuffer {
    /// The plain picture of [`to_text`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&to_text(self))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framebuffer::Rgb;

    #[test]
    fn background_is_space_and_luma_picks_the_ramp() {
        let mut fb = Framebuffer::new(4, 2);
        fb.set_pixel(0, 0, Some(Rgb::new(0, 0, 0)));
        fb.set_pixel(1, 0, Some(Rgb::new(255, 255, 255)));
        fb.set_pixel(2, 1, Some(Rgb::new(128, 128, 128)));
        assert_eq!(to_text(&fb), ".@  \n  + \n");
        assert_eq!(fb.to_string(), to_text(&fb));
    }
}
