//! Cells as SGR text, with the fewest colour changes.
//!
//! With the default half blocks, character cell (c, r) shows pixel (c, 2r) in its top
//! half and (c, 2r + 1) in its bottom half. Background pixels (`None`) are the
//! terminal's own background: nothing is painted there, so a frame blends with any theme.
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
//! already set (`▀` on a tie); quadrants and sextants are inverted the same way. Colours
//! are emitted only when they change from the previous cell, combined into one SGR
//! sequence, in the form of the colour depth (`38;2;r;g;b`, `38;5;n`, or `30`–`37` /
//! `90`–`97`), and every line ends with `ESC[0m`; without colour there is no escape at all.

use super::cell::{Block, Cell};
use super::encoder::Encoding;
use super::glyphs::GlyphSet;
use super::palette::{ColorDepth, Quantizer};
use crate::framebuffer::{Framebuffer, Key, NONE_KEY, Rgb, key_of, keys_within, unkey};

const RESET: &[u8] = b"\x1b[0m";

/// The one-frame text of `fb` in half blocks and truecolor: ⌈H/2⌉ lines of W cells, each
/// line ending in `ESC[0m\n`.
pub fn to_ansi(fb: &Framebuffer) -> String {
    Encoding::default().encode(fb)
}

/// Appends the one-frame text of `fb` in half blocks and truecolor (see [`to_ansi`]);
/// allocates only if `out` must grow.
pub fn write_ansi(fb: &Framebuffer, out: &mut Vec<u8>) {
    Encoding::default().encode_into(fb, out);
}

impl Encoding {
    /// The one-frame text of `fb` as this encoding makes it (see [`Encoding::encode_into`]).
    pub fn encode(&mut self, fb: &Framebuffer) -> String {
        let mut out = Vec::with_capacity(fb.width() as usize * fb.height() as usize * 8);
        self.encode_into(fb, &mut out);
        // Only ASCII, whole UTF-8 glyphs and escape sequences are ever written.
        String::from_utf8(out).unwrap_or_default()
    }

    /// Appends the one-frame text of `fb` as this encoding makes it: one line per cell
    /// row, each of `W / cell width` cells, ending in `ESC[0m\n` (just `\n` without
    /// colour); allocates only if `out` must grow.
    pub fn encode_into(&mut self, fb: &Framebuffer, out: &mut Vec<u8>) {
        write_frame(fb, self, out);
    }
}

impl Encoding {
    /// Appends the one-frame text of the cells of `grid` (a picture composed of tiles and
    /// text), as [`Encoding::encode_into`] writes a frame: a line per row, ending in
    /// `ESC[0m\n` (just `\n` without colour).
    pub fn encode_grid_into(&mut self, grid: &crate::encode::CellGrid, out: &mut Vec<u8>) {
        let colour = self.depth() != ColorDepth::None;
        for r in 0..grid.rows() {
            let mut pen = Pen::default();
            for &cell in grid.row(r) {
                pen.cell(out, cell, self.quantizer());
            }
            if colour {
                out.extend_from_slice(RESET);
            }
            out.push(b'\n');
        }
    }
}

/// The body of [`Encoding::encode_into`].
fn write_frame(fb: &Framebuffer, encoding: &mut Encoding, out: &mut Vec<u8>) {
    let set = encoding.glyphs();
    let (w, h) = set.cell_size();
    let (cols, rows) = (fb.width().div_ceil(w), fb.height().div_ceil(h));
    let colour = encoding.depth() != ColorDepth::None;
    let quantize = encoding.quantizes();
    for r in 0..rows {
        let lines = encoding.lines(fb, r);
        // Glyph cells stay in packed form from pixels to bytes, in a loop made for
        // each set and depth (the arguments are constants where `block_row` is inlined).
        use GlyphSet::{Braille, Half, Quadrant, Sextant};
        match (set, quantize) {
            (Half, false) => block_row(Half, false, encoding, &lines, r, cols, out),
            (Half, true) => block_row(Half, true, encoding, &lines, r, cols, out),
            (Quadrant, false) => block_row(Quadrant, false, encoding, &lines, r, cols, out),
            (Quadrant, true) => block_row(Quadrant, true, encoding, &lines, r, cols, out),
            (Sextant, false) => block_row(Sextant, false, encoding, &lines, r, cols, out),
            (Sextant, true) => block_row(Sextant, true, encoding, &lines, r, cols, out),
            (Braille, false) => block_row(Braille, false, encoding, &lines, r, cols, out),
            (Braille, true) => block_row(Braille, true, encoding, &lines, r, cols, out),
            _ => {
                let mut pen = Pen::default();
                for c in 0..cols {
                    let cell = encoding.cell_in(&lines, c, r);
                    pen.cell(out, cell, encoding.quantizer());
                }
            }
        }
        if colour {
            out.extend_from_slice(RESET);
        }
        out.push(b'\n');
    }
}

/// The cells of one row of a glyph set (not ASCII), from a default pen, without the
/// line's end.
#[inline(always)]
fn block_row(
    set: GlyphSet,
    quantize: bool,
    encoding: &mut Encoding,
    lines: &[&[Key]; 4],
    row: u32,
    cols: u32,
    out: &mut Vec<u8>,
) {
    let mut pen = Pen::default();
    if set == GlyphSet::Half && !(quantize && encoding.dithers()) {
        return half_row(&mut pen, quantize, encoding, lines, row, cols, out);
    }
    for c in 0..cols {
        let block = encoding.block_in(set, quantize, lines, c, row);
        pen.block(out, block, encoding.quantizer());
    }
}

/// A row of half blocks, undithered (the default): each run of cells with the same two
/// pixels is written once and then repeated as its glyph alone, since the pen already
/// holds the run's colours (and the same orientation wins again: it needs no change).
#[inline(always)]
fn half_row(
    pen: &mut Pen,
    quantize: bool,
    encoding: &mut Encoding,
    lines: &[&[Key]; 4],
    row: u32,
    cols: u32,
    out: &mut Vec<u8>,
) {
    // The last cell row of an odd-height image has no bottom pixels: the terminal's.
    let (top, bottom) = (lines[0], lines[1]);
    let at = |line: &[Key], c: usize| line.get(c).copied().unwrap_or(NONE_KEY);
    let cols = cols as usize;
    let mut c = 0;
    while c < cols {
        let (t, b) = (at(top, c), at(bottom, c));
        let block = encoding.block_in(GlyphSet::Half, quantize, lines, c as u32, row);
        let glyph = pen.block(out, block, encoding.quantizer());
        c += 1;
        let run = if top.len() >= cols && bottom.len() >= cols {
            top[c..cols]
                .iter()
                .zip(&bottom[c..cols])
                .take_while(|&(&x, &y)| x == t && y == b)
                .count()
        } else {
            (c..cols)
                .take_while(|&k| at(top, k) == t && at(bottom, k) == b)
                .count()
        };
        c += run;
        if glyph.is_ascii() {
            out.resize(out.len() + run, glyph as u8);
        } else {
            let mut buf = [0u8; 4];
            let bytes = glyph.encode_utf8(&mut buf).as_bytes();
            for _ in 0..run {
                out.extend_from_slice(bytes);
            }
        }
    }
}

/// "Any colour will do" for [`Pen::set`]: leave that layer as it is.
const ANY: Key = NONE_KEY - 1;

/// The colours currently set on the terminal as [`Key`]s: [`NONE_KEY`] is the default colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Pen {
    fg: Key,
    bg: Key,
}

impl Default for Pen {
    /// The terminal's default colours, as after `ESC[0m`.
    fn default() -> Self {
        Pen {
            fg: NONE_KEY,
            bg: NONE_KEY,
        }
    }
}

impl Pen {
    /// Goes back to the default colours, writing `ESC[0m` only if any colour is set.
    pub(crate) fn reset(&mut self, out: &mut Vec<u8>) {
        if *self != Pen::default() {
            out.extend_from_slice(RESET);
            *self = Pen::default();
        }
    }

    /// Writes one cell with only the SGR changes it needs; `q` gives palette indices.
    #[inline(always)]
    pub(crate) fn cell(&mut self, out: &mut Vec<u8>, cell: Cell, q: &mut Quantizer) {
        match cell {
            Cell::Char { ch, fg } => {
                let fg = key_of(fg);
                if self.bg != NONE_KEY || (fg == NONE_KEY && self.fg != NONE_KEY) {
                    out.extend_from_slice(RESET);
                    *self = Pen::default();
                }
                if fg != NONE_KEY {
                    self.set(out, fg, ANY, q);
                }
                push_char(out, ch);
            }
            Cell::Glyph {
                set,
                pattern,
                fg,
                bg,
            } => {
                let block = Block {
                    set,
                    pattern,
                    fg: key_of(fg),
                    bg: key_of(bg),
                };
                self.block(out, block, q);
            }
        }
    }

    /// Writes `cell` in colours within `reuse` per channel of its own, in the look that
    /// needs the fewest colour changes from the colours set now, and returns the cell
    /// the terminal then shows. With `reuse` 0 that is `cell` itself.
    ///
    /// The looks tried: the cell as it is, each layer taking the colour already set when
    /// that is near enough (so a smooth gradient is one SGR per run of cells, not one per
    /// cell); its inverse glyph, which trades the layers; and one colour for the whole
    /// cell, the background set now or the mean of its two, where both are near it (a
    /// plain space, one byte instead of a three-byte glyph). Ties go to the plain cell,
    /// then to the cell's own orientation.
    #[inline(always)]
    pub(crate) fn cell_within(
        &mut self,
        out: &mut Vec<u8>,
        cell: Cell,
        reuse: u8,
        q: &mut Quantizer,
    ) -> Cell {
        let shown = if reuse == 0 {
            cell
        } else {
            self.look_within(cell, reuse)
        };
        self.cell(out, shown, q);
        shown
    }

    /// The look of `cell` that [`Pen::cell_within`] writes.
    #[inline(never)]
    fn look_within(&self, cell: Cell, e: u8) -> Cell {
        let near = |a: Key, b: Key| keys_within(a, b, e);
        match cell {
            Cell::Char { ch, fg: Some(f) } if self.bg == NONE_KEY && near(self.fg, f.key()) => {
                Cell::Char {
                    ch,
                    fg: unkey(self.fg),
                }
            }
            Cell::Char { .. } => cell,
            Cell::Glyph {
                set,
                pattern,
                fg,
                bg,
            } => {
                let (f, b) = (key_of(fg), key_of(bg));
                let plain = |k: Key| Block::new(set, 0, NONE_KEY, k).cell();
                if pattern == 0 {
                    return if b != NONE_KEY && near(self.bg, b) {
                        plain(self.bg)
                    } else {
                        cell
                    };
                }
                if b != NONE_KEY && near(self.bg, f) && near(self.bg, b) {
                    return plain(self.bg);
                }
                let changes = |nf: Key, nb: Key| (nf != self.fg) as u8 + (nb != self.bg) as u8;
                let pick = |own: Key, set_now: Key| if near(set_now, own) { set_now } else { own };
                // The cell's own orientation, and its inverse where the set has one.
                let (nf, nb) = (pick(f, self.fg), pick(b, self.bg));
                let mut best = (changes(nf, nb), pattern, nf, nb);
                if b != NONE_KEY && set != GlyphSet::Braille {
                    let (inf, inb) = (pick(b, self.fg), pick(f, self.bg));
                    if changes(inf, inb) < best.0 {
                        best = (changes(inf, inb), !pattern & set.full(), inf, inb);
                    }
                }
                // One colour for both: a background change and a one-byte space.
                if best.0 >= 1 && b != NONE_KEY && keys_within(f, b, e.saturating_mul(2)) {
                    return plain(mean_key(f, b));
                }
                Block::new(set, best.1, best.2, best.3).cell()
            }
        }
    }

    /// Writes one glyph cell: the glyph or its inverse with the colours swapped, whichever
    /// needs fewer colour changes (the glyph itself on a tie); returns the character written.
    #[inline(always)]
    pub(crate) fn block(&mut self, out: &mut Vec<u8>, block: Block, q: &mut Quantizer) -> char {
        let Block {
            set,
            mut pattern,
            mut fg,
            mut bg,
        } = block;
        if pattern == 0 && bg == NONE_KEY {
            if self.bg != NONE_KEY {
                out.extend_from_slice(RESET);
                *self = Pen::default();
            }
            out.push(b' ');
            return ' ';
        }
        if pattern != 0 && fg != NONE_KEY && bg != NONE_KEY && set != GlyphSet::Braille {
            let changes = |f: Key, b: Key| (self.fg != f) as u8 + (self.bg != b) as u8;
            if changes(bg, fg) < changes(fg, bg) {
                pattern = !pattern & set.full();
                std::mem::swap(&mut fg, &mut bg);
            }
        }
        // A space does not care about the foreground.
        let fg = if pattern == 0 || fg == NONE_KEY {
            ANY
        } else {
            fg
        };
        self.set(out, fg, bg, q);
        let glyph = set.glyph(pattern);
        push_char(out, glyph);
        glyph
    }

    /// Sets the foreground to `fg` and the background to `bg` ([`ANY`]: leave it;
    /// [`NONE_KEY`]: the default), in one SGR sequence, when they differ from the pen's.
    #[inline(always)]
    fn set(&mut self, out: &mut Vec<u8>, fg: Key, bg: Key, q: &mut Quantizer) {
        let set_bg = bg != ANY && self.bg != bg;
        let set_fg = fg != ANY && self.fg != fg;
        if !(set_bg || set_fg) {
            return;
        }
        out.extend_from_slice(b"\x1b[");
        if set_bg {
            match unkey(bg) {
                Some(c) => push_colour(out, Layer::Background, c, q),
                None => out.extend_from_slice(b"49"),
            }
            if set_fg {
                out.push(b';');
            }
            self.bg = bg;
        }
        if set_fg {
            match unkey(fg) {
                Some(c) => push_colour(out, Layer::Foreground, c, q),
                None => out.extend_from_slice(b"39"),
            }
            self.fg = fg;
        }
        out.push(b'm');
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Layer {
    Foreground,
    Background,
}

/// Appends the SGR parameters of colour `c` on `layer`, in the quantizer's depth.
#[inline(always)]
fn push_colour(out: &mut Vec<u8>, layer: Layer, c: Rgb, q: &mut Quantizer) {
    let fg = layer == Layer::Foreground;
    match q.depth() {
        ColorDepth::Ansi256 => {
            out.extend_from_slice(if fg { b"38;5;" } else { b"48;5;" });
            push_u8(out, q.index(c));
        }
        ColorDepth::Ansi16 => {
            // 30–37 / 90–97 for the foreground, 40–47 / 100–107 for the background.
            let i = q.index(c);
            let base = match (fg, i < 8) {
                (true, true) => 30,
                (true, false) => 90 - 8,
                (false, true) => 40,
                (false, false) => 100 - 8,
            };
            push_u8(out, base + i);
        }
        _ => {
            // The whole `38;2;r;g;b` made on the stack from the digits table, and
            // appended at once: one capacity check, not nine.
            let mut buf = [0u8; 20];
            buf[..5].copy_from_slice(if fg { b"38;2;" } else { b"48;2;" });
            let mut n = 5;
            for (k, v) in [c.r, c.g, c.b].into_iter().enumerate() {
                if k > 0 {
                    buf[n] = b';';
                    n += 1;
                }
                let d = &DECIMAL[v as usize];
                buf[n..n + 3].copy_from_slice(&d[..3]);
                n += d[3] as usize;
            }
            out.extend_from_slice(&buf[..n]);
        }
    }
}

/// The decimal digits of each byte value, then how many there are.
const DECIMAL: [[u8; 4]; 256] = {
    let mut t = [[0u8; 4]; 256];
    let mut v = 0;
    while v < 256 {
        let d = [(v / 100) as u8, (v / 10 % 10) as u8, (v % 10) as u8];
        t[v] = if v >= 100 {
            [b'0' + d[0], b'0' + d[1], b'0' + d[2], 3]
        } else if v >= 10 {
            [b'0' + d[1], b'0' + d[2], 0, 2]
        } else {
            [b'0' + d[2], 0, 0, 1]
        };
        v += 1;
    }
    t
};

/// Appends `ch` in UTF-8; each length is a copy of known size (no call to `memcpy`).
#[inline(always)]
fn push_char(out: &mut Vec<u8>, ch: char) {
    let mut buf = [0u8; 4];
    match ch.encode_utf8(&mut buf).len() {
        1 => out.push(buf[0]),
        2 => out.extend_from_slice(&buf[..2]),
        3 => out.extend_from_slice(&buf[..3]),
        _ => out.extend_from_slice(&buf),
    }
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

/// The colour halfway between two colour keys, channel by channel (rounded up).
#[inline]
fn mean_key(a: Key, b: Key) -> Key {
    let m = |shift: u32| (((a >> shift) & 0xff) + ((b >> shift) & 0xff)).div_ceil(2) << shift;
    m(16) | m(8) | m(0)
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
    fn palette_forms() {
        let mut fb = Framebuffer::new(2, 2);
        fb.set_pixel(0, 0, Some(Rgb::new(255, 0, 0)));
        fb.set_pixel(0, 1, Some(Rgb::new(0, 0, 255)));
        fb.set_pixel(1, 0, Some(Rgb::new(250, 250, 250)));
        let e256 =
            Encoding::new(super::super::GlyphSet::Half, ColorDepth::Ansi256, false).encode(&fb);
        assert_eq!(e256, "\x1b[48;5;21;38;5;196m▀\x1b[49;38;5;231m▀\x1b[0m\n");
        let e16 =
            Encoding::new(super::super::GlyphSet::Half, ColorDepth::Ansi16, false).encode(&fb);
        assert_eq!(e16, "\x1b[44;91m▀\x1b[49;97m▀\x1b[0m\n");
        let none = Encoding::new(super::super::GlyphSet::Half, ColorDepth::None, false).encode(&fb);
        assert_eq!(none, ":@\n");
    }

    /// Cells made one at a time and written by `Pen::cell` (as the viewer's screen does)
    /// give the same bytes as the frame encoder's packed loop.
    #[test]
    fn cell_by_cell_gives_the_contract_bytes_for_half_blocks() {
        let mut mesh = crate::shapes::builtin("torus").unwrap();
        mesh.fit_to_unit_sphere();
        let fb = crate::render::render(
            &mesh,
            &crate::camera::Camera::default(),
            &Default::default(),
            60,
            30,
        );
        let mut general = Vec::new();
        let mut enc = Encoding::default();
        let (w, h) = enc.glyphs().cell_size();
        for r in 0..fb.height().div_ceil(h) {
            let mut pen = Pen::default();
            let lines = enc.lines(&fb, r);
            for c in 0..fb.width().div_ceil(w) {
                let cell = enc.cell_in(&lines, c, r);
                pen.cell(&mut general, cell, enc.quantizer());
            }
            general.extend_from_slice(RESET);
            general.push(b'\n');
        }
        assert_eq!(String::from_utf8(general).unwrap(), to_ansi(&fb));
    }

    /// The encoder's bytes for `fb`, made cell by cell by `Pen::cell` (no runs).
    fn cell_by_cell(fb: &Framebuffer, enc: &mut Encoding) -> Vec<u8> {
        let mut out = Vec::new();
        let colour = enc.depth() != ColorDepth::None;
        let (w, h) = enc.glyphs().cell_size();
        for r in 0..fb.height().div_ceil(h) {
            let mut pen = Pen::default();
            let lines = enc.lines(fb, r);
            for c in 0..fb.width().div_ceil(w) {
                let cell = enc.cell_in(&lines, c, r);
                pen.cell(&mut out, cell, enc.quantizer());
            }
            if colour {
                out.extend_from_slice(RESET);
            }
            out.push(b'\n');
        }
        out
    }

    proptest::proptest! {
        /// Runs of equal cells written as repeated glyphs give the bytes that writing
        /// each cell gives: frames of few colours (long runs, runs of spaces, runs that
        /// swap the glyph), sizes that cut cells, every glyph set and depth, dithered or
        /// not (only half blocks have runs; the other sets are held to the same bytes).
        #[test]
        fn runs_of_equal_cells_give_the_bytes_of_cell_by_cell(
            w in 1u32..40,
            h in 1u32..9,
            pixels in proptest::collection::vec(0usize..4, 40 * 9),
            run in 1usize..12,
            depth in 0usize..4,
            dither: bool,
            set in proptest::sample::select(vec![
                super::super::GlyphSet::Half,
                super::super::GlyphSet::Quadrant,
                super::super::GlyphSet::Sextant,
                super::super::GlyphSet::Braille,
            ]),
        ) {
            let colours = [None, Some(A), Some(B), Some(Rgb::new(10, 20, 31))];
            let mut fb = Framebuffer::new(w, h);
            for y in 0..h {
                for x in 0..w {
                    // Each pixel repeats its left neighbour's colour in runs of `run`.
                    let k = (y * w + x / run as u32 * run as u32) as usize;
                    fb.set_pixel(x, y, colours[pixels[k % pixels.len()]]);
                }
            }
            let depth = [
                ColorDepth::TrueColor,
                ColorDepth::Ansi256,
                ColorDepth::Ansi16,
                ColorDepth::None,
            ][depth];
            let mut enc = Encoding::new(set, depth, dither);
            let expected = cell_by_cell(&fb, &mut enc);
            let mut runs = Vec::new();
            enc.encode_into(&fb, &mut runs);
            proptest::prop_assert_eq!(String::from_utf8(runs).unwrap(), String::from_utf8(expected).unwrap());
        }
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
