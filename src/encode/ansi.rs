//! Half-block cells as truecolor SGR text, with the fewest colour changes.
//!
//! Character cell (c, r) shows pixel (c, 2r) in its top half and (c, 2r + 1) in its
//! bottom half. Background pixels (`None`) are the terminal's own background: nothing is
//! painted there, so a frame blends with any theme.
//!
//! | top    | bottom | glyph | foreground | background |
//! |--------|--------|-------|------------|------------|
//! | none   | none   | ` `   | (any)      | default    |
//! | A      | none   | `▀`   | A          | default    |
//! | none   | B      | `▄`   | B          | default    |
//! | A      | A      | ` `   | (any)      | A          |
//! | A      | B      | `▀`   | A          | B          |
//! | A      | B      | `▄`   | B          | A          |
//!
//! The last two rows show the same thing; the encoder picks whichever reuses the colours
//! already set (`▀` on a tie). Colours are emitted only when they change from the
//! previous cell, combined into one SGR sequence, and every line ends with `ESC[0m`.

use crate::framebuffer::{Framebuffer, Rgb};

/// The glyphs of the half-block set: (upper half, lower half).
pub const HALF_BLOCKS: (char, char) = ('▀', '▄');
const UPPER: &[u8] = "▀".as_bytes();
const LOWER: &[u8] = "▄".as_bytes();
const RESET: &[u8] = b"\x1b[0m";

/// The one-frame text of `fb`: ⌈H/2⌉ lines of W cells, each line ending in `ESC[0m\n`.
pub fn to_ansi(fb: &Framebuffer) -> String {
    let mut out = Vec::with_capacity(fb.width() as usize * fb.height() as usize * 8);
    write_ansi(fb, &mut out);
    // Only ASCII, whole UTF-8 glyphs and escape sequences are ever written.
    String::from_utf8(out).unwrap_or_default()
}

/// Appends the one-frame text of `fb` to `out` (see [`to_ansi`]); allocates only if `out` must grow.
pub fn write_ansi(fb: &Framebuffer, out: &mut Vec<u8>) {
    let (w, h) = (fb.width(), fb.height());
    for r in 0..h.div_ceil(2) {
        let top = fb.row(2 * r);
        let bottom = if 2 * r + 1 < h {
            Some(fb.row(2 * r + 1))
        } else {
            None
        };
        let mut pen = Pen::default();
        for c in 0..w as usize {
            pen.cell(out, top[c], bottom.and_then(|b| b[c]));
        }
        out.extend_from_slice(RESET);
        out.push(b'\n');
    }
}

/// The colours currently set on the terminal: `None` is the default colour.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Pen {
    fg: Option<Rgb>,
    bg: Option<Rgb>,
}

impl Pen {
    /// Writes a character of text in the terminal's default colours.
    pub(crate) fn text(&mut self, out: &mut Vec<u8>, ch: char) {
        self.reset(out);
        let mut buf = [0u8; 4];
        out.extend_from_slice(ch.encode_utf8(&mut buf).as_bytes());
    }

    /// Goes back to the default colours, writing `ESC[0m` only if any colour is set.
    pub(crate) fn reset(&mut self, out: &mut Vec<u8>) {
        if *self != Pen::default() {
            out.extend_from_slice(RESET);
            *self = Pen::default();
        }
    }

    /// Writes one cell showing `top` over `bottom`, with only the SGR changes it needs.
    #[inline(always)]
    pub(crate) fn cell(&mut self, out: &mut Vec<u8>, top: Option<Rgb>, bottom: Option<Rgb>) {
        match (top, bottom) {
            (None, None) => {
                if self.bg.is_some() {
                    out.extend_from_slice(RESET);
                    *self = Pen::default();
                }
                out.push(b' ');
            }
            (Some(c), None) => self.glyph(out, UPPER, Some(c), None),
            (None, Some(c)) => self.glyph(out, LOWER, Some(c), None),
            (Some(a), Some(b)) if a == b => self.glyph(out, b" ", None, Some(a)),
            (Some(a), Some(b)) => {
                // ▀ wants (fg a, bg b), ▄ wants (fg b, bg a): count the colours each must change.
                let changes =
                    |fg: Rgb, bg: Rgb| (self.fg != Some(fg)) as u8 + (self.bg != Some(bg)) as u8;
                if changes(b, a) < changes(a, b) {
                    self.glyph(out, LOWER, Some(b), Some(a));
                } else {
                    self.glyph(out, UPPER, Some(a), Some(b));
                }
            }
        }
    }

    /// Writes `glyph` after setting the background to `bg` (`None`: default) and, when
    /// `fg` is `Some`, the foreground to it; a space does not care about the foreground.
    #[inline(always)]
    fn glyph(&mut self, out: &mut Vec<u8>, glyph: &[u8], fg: Option<Rgb>, bg: Option<Rgb>) {
        let set_bg = self.bg != bg;
        let set_fg = fg.is_some() && self.fg != fg;
        if set_bg || set_fg {
            out.extend_from_slice(b"\x1b[");
            if set_bg {
                match bg {
                    Some(c) => push_colour(out, b"48;2;", c),
                    None => out.extend_from_slice(b"49"),
                }
                if set_fg {
                    out.push(b';');
                }
            }
            if let (true, Some(c)) = (set_fg, fg) {
                push_colour(out, b"38;2;", c);
            }
            out.push(b'm');
            self.bg = bg;
            if set_fg {
                self.fg = fg;
            }
        }
        out.extend_from_slice(glyph);
    }
}

/// Appends `prefix` then `r;g;b` in decimal.
#[inline(always)]
fn push_colour(out: &mut Vec<u8>, prefix: &[u8], c: Rgb) {
    out.extend_from_slice(prefix);
    push_u8(out, c.r);
    out.push(b';');
    push_u8(out, c.g);
    out.push(b';');
    push_u8(out, c.b);
}

/// Appends `v` in decimal without allocating.
#[inline]
pub(crate) fn push_u8(out: &mut Vec<u8>, v: u8) {
    if v >= 100 {
        out.push(b'0' + v / 100);
    }
    if v >= 10 {
        out.push(b'0' + (v / 10) % 10);
    }
    out.push(b'0' + v % 10);
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Rgb = Rgb::new(255, 0, 7);
    const B: Rgb = Rgb::new(10, 20, 30);

    fn one_row(pixels: &[(Option<Rgb>, Option<Rgb>)]) -> String {
        let mut fb = Framebuffer::new(pixels.len() as u32, 2);
        for (x, &(t, b)) in pixels.iter().enumerate() {
            fb.set_pixel(x as u32, 0, t);
            fb.set_pixel(x as u32, 1, b);
        }
        to_ansi(&fb)
    }

    #[test]
    fn an_empty_frame_is_spaces_and_resets() {
        assert_eq!(to_ansi(&Framebuffer::new(3, 4)), "   \x1b[0m\n   \x1b[0m\n");
    }

    #[test]
    fn one_drawn_half_uses_a_half_block_with_a_foreground_only() {
        assert_eq!(one_row(&[(Some(A), None)]), "\x1b[38;2;255;0;7m▀\x1b[0m\n");
        assert_eq!(one_row(&[(None, Some(A))]), "\x1b[38;2;255;0;7m▄\x1b[0m\n");
    }

    #[test]
    fn equal_halves_are_a_space_on_a_background() {
        assert_eq!(
            one_row(&[(Some(B), Some(B))]),
            "\x1b[48;2;10;20;30m \x1b[0m\n"
        );
    }

    #[test]
    fn two_colours_set_both_in_one_sequence() {
        assert_eq!(
            one_row(&[(Some(A), Some(B))]),
            "\x1b[48;2;10;20;30;38;2;255;0;7m▀\x1b[0m\n"
        );
    }

    #[test]
    fn colours_are_emitted_only_when_they_change() {
        assert_eq!(
            one_row(&[(Some(A), None), (Some(A), None), (None, Some(A))]),
            "\x1b[38;2;255;0;7m▀▀▄\x1b[0m\n"
        );
    }

    #[test]
    fn the_glyph_that_reuses_the_colours_set_is_chosen() {
        // After ▀ with fg A, a cell with B over A reuses fg A as ▄ (fg A bottom, bg B top).
        assert_eq!(
            one_row(&[(Some(A), None), (Some(B), Some(A))]),
            "\x1b[38;2;255;0;7m▀\x1b[48;2;10;20;30m▄\x1b[0m\n"
        );
    }

    #[test]
    fn a_background_cell_after_a_coloured_background_resets() {
        assert_eq!(
            one_row(&[(Some(B), Some(B)), (None, None), (Some(A), None)]),
            "\x1b[48;2;10;20;30m \x1b[0m \x1b[38;2;255;0;7m▀\x1b[0m\n"
        );
        // A half block after a background colour goes back to the default background.
        assert_eq!(
            one_row(&[(Some(B), Some(B)), (Some(B), None)]),
            "\x1b[48;2;10;20;30m \x1b[49;38;2;10;20;30m▀\x1b[0m\n"
        );
    }

    #[test]
    fn an_odd_height_leaves_the_last_bottom_half_empty() {
        let mut fb = Framebuffer::new(1, 3);
        fb.set_pixel(0, 2, Some(A));
        assert_eq!(to_ansi(&fb), " \x1b[0m\n\x1b[38;2;255;0;7m▀\x1b[0m\n");
    }

    #[test]
    fn decimal_digits() {
        let mut v = Vec::new();
        for n in [0, 7, 10, 99, 100, 255] {
            push_u8(&mut v, n);
            v.push(b' ');
        }
        assert_eq!(v, b"0 7 10 99 100 255 ");
    }
}
