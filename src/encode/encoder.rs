//! Pixels → character cells, for a glyph set and a colour depth.
//!
//! A cell of at most two colours is shown exactly; with more, the pattern and the two
//! colours (each the mean of the pixels it stands for) with the least squared error win.
//! A `None` colour is the terminal's own background.

use super::cell::{Block, Cell};
use super::glyphs::GlyphSet;
use super::palette::{ColorDepth, Quantizer, dither};
use crate::framebuffer::{Framebuffer, Key, NONE_KEY, Rgb, key_of, unkey};

/// How cells are made from pixels: the glyph set, the colour depth, dithering.
#[derive(Clone, Debug)]
pub struct Encoding {
    glyphs: GlyphSet,
    dither: bool,
    quantizer: Quantizer,
}

impl Default for Encoding {
    /// Half blocks in truecolor: the one-frame contract.
    fn default() -> Self {
        Encoding::new(GlyphSet::Half, ColorDepth::TrueColor, false)
    }
}

impl Encoding {
    /// Cells of `glyphs` in `depth`, ordered-dithered when `dither` (256 and 16 colours
    /// only). `ColorDepth::None` always gives the ASCII ramp without colour.
    pub fn new(glyphs: GlyphSet, depth: ColorDepth, dither: bool) -> Self {
        let glyphs = if depth == ColorDepth::None {
            GlyphSet::Ascii
        } else {
            glyphs
        };
        Encoding {
            glyphs,
            dither,
            quantizer: Quantizer::new(depth),
        }
    }

    /// The glyph set cells are drawn with.
    pub fn glyphs(&self) -> GlyphSet {
        self.glyphs
    }

    /// The colour depth.
    pub fn depth(&self) -> ColorDepth {
        self.quantizer.depth()
    }

    pub(crate) fn quantizer(&mut self) -> &mut Quantizer {
        &mut self.quantizer
    }

    /// The framebuffer size for `cols × rows` cells.
    pub fn pixels_for(&self, cols: u32, rows: u32) -> (u32, u32) {
        let (w, h) = self.glyphs.cell_size();
        (cols * w, rows * h)
    }

    /// Whether colours must be mapped to a palette (256 or 16 colours).
    #[inline(always)]
    pub(crate) fn quantizes(&self) -> bool {
        matches!(
            self.quantizer.depth(),
            ColorDepth::Ansi256 | ColorDepth::Ansi16
        )
    }

    /// The key of the colour the terminal will show for pixel (x, y) of key `k`;
    /// `quantize` is [`Encoding::quantizes`], passed in so that loops can be specialised.
    #[inline(always)]
    fn shown(&mut self, quantize: bool, k: Key, x: u32, y: u32) -> Key {
        if !quantize {
            return k;
        }
        match unkey(k) {
            Some(c) if self.dither => {
                let depth = self.quantizer.depth();
                self.quantizer.nearest_key(dither(c, x, y, depth).key())
            }
            _ => self.quantizer.nearest_key(k),
        }
    }

    /// The cell for the cell-sized block of `fb` at cell (col, row).
    pub fn cell(&mut self, fb: &Framebuffer, col: u32, row: u32) -> Cell {
        let lines = self.lines(fb, row);
        self.cell_in(&lines, col, row)
    }

    /// Whether colours are ordered-dithered (so equal pixels may show differently).
    #[inline]
    pub(crate) fn dithers(&self) -> bool {
        self.dither
    }

    /// The pixel rows of cell row `row` (empty past the bottom of the image).
    #[inline]
    pub(crate) fn lines<'f>(&self, fb: &'f Framebuffer, row: u32) -> [&'f [Key]; 4] {
        let h = self.glyphs.cell_size().1;
        std::array::from_fn(|dy| {
            let y = row * h + dy as u32;
            if (dy as u32) < h && y < fb.height() {
                fb.row(y)
            } else {
                &[]
            }
        })
    }

    /// The cell at column `col` of cell row `row`, whose pixel rows are `lines`.
    #[inline(always)]
    pub(crate) fn cell_in(&mut self, lines: &[&[Key]; 4], col: u32, row: u32) -> Cell {
        match self.glyphs {
            GlyphSet::Ascii => self.ascii_in(lines, col, row),
            set => {
                let quantize = self.quantizes();
                self.block_in(set, quantize, lines, col, row).cell()
            }
        }
    }

    /// The sub-pixels of a cell of `set` as shown, row by row (sub-cell k = dy·w + dx);
    /// the terminal's background past the image's edges.
    #[inline(always)]
    fn gather(
        &mut self,
        set: GlyphSet,
        quantize: bool,
        lines: &[&[Key]; 4],
        col: u32,
        row: u32,
    ) -> [Key; 8] {
        let mut px = gather_raw(set, lines, col);
        if quantize {
            self.quantize_cell(set, &mut px, col, row);
        }
        px
    }

    /// The pixels of a cell as the palette shows them.
    #[inline(always)]
    fn quantize_cell(&mut self, set: GlyphSet, px: &mut [Key; 8], col: u32, row: u32) {
        let (w, h) = set.cell_size();
        let n = (w * h) as usize;
        if !self.dither && px[1..n].iter().all(|&p| p == px[0]) {
            // One colour (most cells): one lookup.
            let shown = self.quantizer.nearest_key(px[0]);
            px[..n].fill(shown);
            return;
        }
        for (k, p) in px[..n].iter_mut().enumerate() {
            let (dx, dy) = (k as u32 % w, k as u32 / w);
            *p = self.shown(true, *p, col * w + dx, row * h + dy);
        }
    }

    /// A cell of [`GlyphSet::Ascii`]: the ramp character of its pixels' mean luma.
    fn ascii_in(&mut self, lines: &[&[Key]; 4], col: u32, row: u32) -> Cell {
        let quantize = self.quantizes();
        let px = self.gather(GlyphSet::Ascii, quantize, lines, col, row);
        let Some(mean) = mean(px[..2].iter().filter_map(|&k| unkey(k))) else {
            return Cell::BLANK;
        };
        // Luma 0..=255 → ramp index 1..=9: a drawn cell is never a space.
        let ch = GlyphSet::ASCII_RAMP[1 + mean.luma() as usize * 9 / 256] as char;
        let fg = (self.depth() != ColorDepth::None).then(|| self.quantizer.nearest(mean));
        Cell::Char { ch, fg }
    }

    /// A cell of [`GlyphSet::Braille`]: a dot for each drawn pixel, in their mean colour.
    #[inline(always)]
    fn braille_in(&mut self, quantize: bool, lines: &[&[Key]; 4], col: u32, row: u32) -> Block {
        let px = self.gather(GlyphSet::Braille, quantize, lines, col, row);
        let mut pattern = 0u8;
        for dy in 0..4 {
            for dx in 0..2 {
                if px[(dy * 2 + dx) as usize] != NONE_KEY {
                    pattern |= 1 << GlyphSet::Braille.bit(dx, dy);
                }
            }
        }
        let fg = mean(px.iter().filter_map(|&k| unkey(k))).map(|m| self.quantizer.nearest(m));
        Block::new(GlyphSet::Braille, pattern, key_of(fg), NONE_KEY)
    }

    /// A cell of any set but ASCII (`set`, which is this encoding's, and `quantize`, its
    /// [`Encoding::quantizes`], are passed in so that callers can specialise their loops).
    /// Half blocks, quadrants and sextants are exact for up to two colours and take the
    /// least squared error beyond.
    #[inline(always)]
    pub(crate) fn block_in(
        &mut self,
        set: GlyphSet,
        quantize: bool,
        lines: &[&[Key]; 4],
        col: u32,
        row: u32,
    ) -> Block {
        debug_assert!(set == self.glyphs && quantize == self.quantizes());
        if set == GlyphSet::Half {
            // The common case, without the general block's array.
            let at = |dy: usize| lines[dy].get(col as usize).copied().unwrap_or(NONE_KEY);
            let top = self.shown(quantize, at(0), col, 2 * row);
            let bottom = self.shown(quantize, at(1), col, 2 * row + 1);
            return Block::half(top, bottom);
        }
        if set == GlyphSet::Braille {
            return self.braille_in(quantize, lines, col, row);
        }
        // One colour (most cells), straight from the rows; undithered, all its pixels show
        // the same palette colour.
        if !(quantize && self.dither)
            && let Some(k) = uniform(set, lines, col)
        {
            return Block::plain(self.shown(quantize, k, 0, 0));
        }
        let (w, h) = set.cell_size();
        let px = self.gather(set, quantize, lines, col, row);
        let px = &px[..(w * h) as usize];
        // One colour and two (most of the rest) are exact.
        let first = px[0];
        let Some(&second) = px.iter().find(|&&p| p != first) else {
            return Block::plain(first);
        };
        let mut pattern = 0u8;
        let mut two = true;
        for (k, &p) in px.iter().enumerate() {
            pattern |= ((p == first) as u8) << k;
            two &= p == first || p == second;
        }
        if two {
            return Block::new(set, pattern, first, second);
        }
        self.least_error(px)
    }

    /// The cell of three or more colours: the split of the sub-cells into two sides, each
    /// shown in its mean colour, with the least squared error (the terminal's background
    /// counts as black). In these sets sub-cell k is pattern bit k.
    #[inline(never)]
    fn least_error(&mut self, px: &[Key]) -> Block {
        // For a side of n pixels summing to S, its error is Σ|p|² − |S|²/n, so the best
        // split is the one with the largest |S₁|²/n₁ + |S₀|²/n₀. Equal pixels belong on one
        // side (the best split is cut by a plane), so only the splits of the distinct
        // values are tried, in Gray code order: one value moves a step.
        let n = px.len();
        let rgb = |p: Key| -> [i64; 3] {
            if p == NONE_KEY {
                [0; 3]
            } else {
                [
                    (p >> 16 & 0xff) as i64,
                    (p >> 8 & 0xff) as i64,
                    (p & 0xff) as i64,
                ]
            }
        };
        // The distinct values: key, count and sum of each; and which one each sub-cell is.
        let (mut keys, mut counts, mut sums) = ([0 as Key; 8], [0i64; 8], [[0i64; 3]; 8]);
        let mut which = [0u8; 8];
        let mut d = 0;
        let mut background = 0u32; // bit k: sub-cell k is the terminal's background
        let mut total = [0i64; 3];
        for (k, &p) in px.iter().enumerate() {
            let i = keys[..d].iter().position(|&e| e == p).unwrap_or_else(|| {
                keys[d] = p;
                d += 1;
                d - 1
            });
            which[k] = i as u8;
            counts[i] += 1;
            let v = rgb(p);
            for c in 0..3 {
                sums[i][c] += v[c];
                total[c] += v[c];
            }
            background |= ((p == NONE_KEY) as u32) << k;
        }
        // |S₁|²/n₁ + |S₀|²/n₀ as the exact fraction (|S₁|²·n₀ + |S₀|²·n₁) / (n₁·n₀), compared
        // by cross-multiplying: integers only, so ties break the same way everywhere. The
        // split with every value on one side scores 0/0, which is never better: some
        // proper split is always at least as good.
        let sq = |s: [i64; 3]| s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
        let rest = |s: [i64; 3]| [total[0] - s[0], total[1] - s[1], total[2] - s[2]];
        let score = |s1: [i64; 3], k1: i64| -> (i64, i64) {
            let k0 = n as i64 - k1;
            (sq(s1) * k0 + sq(rest(s1)) * k1, k1 * k0)
        };
        let better = |a: (i64, i64), b: (i64, i64)| a.0 * b.1 > b.0 * a.1;
        // Value 0 stays on side 1; Gray codes over the other d − 1 values.
        let mut side1 = sums[0];
        let mut count1 = counts[0];
        let mut chosen = 1u32; // bit i: distinct value i is on side 1
        let mut best = (score(side1, count1), chosen, side1, count1);
        for step in 1..(1u32 << (d - 1)) {
            let i = step.trailing_zeros() as usize + 1;
            let sign = if chosen >> i & 1 == 1 { -1 } else { 1 };
            chosen ^= 1 << i;
            count1 += sign * counts[i];
            for (sum, x) in side1.iter_mut().zip(sums[i]) {
                *sum += sign * x;
            }
            let s = score(side1, count1);
            if better(s, best.0) {
                best = (s, chosen, side1, count1);
            }
        }
        let (_, chosen, sum1, count1) = best;
        let members = (0..n).fold(0u32, |m, k| m | (chosen >> which[k] & 1) << k);
        let all = (1u32 << n) - 1;
        let sum0 = rest(sum1);
        // A side made only of the terminal's background stays the terminal's background.
        let mean_of = |sum: [i64; 3], count: i64, side: u32| -> Key {
            if count == 0 || side & !background == 0 {
                return NONE_KEY;
            }
            let avg = |s: i64| ((s + count / 2) / count) as u8;
            Rgb::new(avg(sum[0]), avg(sum[1]), avg(sum[2])).key()
        };
        let fg = mean_of(sum1, count1, members);
        let bg = mean_of(sum0, n as i64 - count1, all & !members);
        // The means of palette colours are not palette colours: quantize them again.
        let (fg, bg) = (
            self.quantizer.nearest_key(fg),
            self.quantizer.nearest_key(bg),
        );
        Block::new(self.glyphs, members as u8, fg, bg)
    }
}

/// The pixels of the cell of `set` at column `col`, whose pixel rows are `lines`, row by
/// row (sub-cell k = dy·w + dx); the terminal's background past the image's edges.
#[inline(always)]
fn gather_raw(set: GlyphSet, lines: &[&[Key]; 4], col: u32) -> [Key; 8] {
    let (w, h) = set.cell_size();
    let mut px = [NONE_KEY; 8];
    let x = (col * w) as usize;
    for dy in 0..h as usize {
        let line = lines[dy];
        let row = &mut px[dy * w as usize..(dy + 1) * w as usize];
        match line.get(x..x + w as usize) {
            // The whole cell is inside the image (all but a ragged edge): one copy.
            Some(keys) => row.copy_from_slice(keys),
            None => {
                for (dx, p) in row.iter_mut().enumerate() {
                    *p = line.get(x + dx).copied().unwrap_or(NONE_KEY);
                }
            }
        }
    }
    px
}

/// The one colour of every pixel of the cell of `set` at column `col`, if they have one
/// and the cell is inside the image.
#[inline(always)]
fn uniform(set: GlyphSet, lines: &[&[Key]; 4], col: u32) -> Option<Key> {
    let (w, h) = set.cell_size();
    let x = (col * w) as usize;
    let first = *lines[0].get(x)?;
    for line in &lines[..h as usize] {
        if line.get(x..x + w as usize)?.iter().any(|&p| p != first) {
            return None;
        }
    }
    Some(first)
}

/// The mean of some colours, rounded; `None` for none. Allocates nothing.
fn mean(colours: impl Iterator<Item = Rgb>) -> Option<Rgb> {
    let (n, sum) = colours.fold((0u32, [0u32; 3]), |(n, [r, g, b]), c| {
        (n + 1, [r + c.r as u32, g + c.g as u32, b + c.b as u32])
    });
    if n == 0 {
        return None;
    }
    let avg = |s: u32| ((s + n / 2) / n) as u8;
    Some(Rgb::new(avg(sum[0]), avg(sum[1]), avg(sum[2])))
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Rgb = Rgb::new(200, 30, 30);
    const B: Rgb = Rgb::new(20, 40, 220);
    const C: Rgb = Rgb::new(30, 210, 40);

    fn fb_of(w: u32, h: u32, px: &[Option<Rgb>]) -> Framebuffer {
        let mut fb = Framebuffer::new(w, h);
        for (i, &p) in px.iter().enumerate() {
            fb.set_pixel(i as u32 % w, i as u32 / w, p);
        }
        fb
    }

    #[test]
    fn two_colours_are_exact_and_more_take_the_least_error() {
        let mut e = Encoding::new(GlyphSet::Quadrant, ColorDepth::TrueColor, false);
        let fb = fb_of(2, 2, &[Some(A), Some(B), None, Some(A)]);
        // Three values (A, B, background): the split {A, A} against {B, background}…
        let cell = e.cell(&fb, 0, 0);
        match cell {
            Cell::Glyph {
                set,
                pattern,
                fg,
                bg,
            } => {
                assert_eq!(set, GlyphSet::Quadrant);
                assert_eq!((pattern, fg), (0b1001, Some(A)));
                assert_eq!(bg, Some(Rgb::new(10, 20, 110)), "mean of B and black");
            }
            other => panic!("{other:?}"),
        }
        let fb = fb_of(2, 2, &[Some(A), Some(C), Some(C), Some(A)]);
        assert_eq!(
            e.cell(&fb, 0, 0),
            Cell::glyph(GlyphSet::Quadrant, 0b1001, Some(A), Some(C))
        );
    }

    /// The split the encoder picks has the least squared error of all splits, with each
    /// side in its exact mean colour (background as black).
    #[test]
    fn the_split_search_finds_the_least_error() {
        use proptest::prelude::*;
        let sse = |px: &[Option<Rgb>], members: u32| -> f64 {
            let v = |p: Option<Rgb>| p.map_or([0.0; 3], |c| [c.r as f64, c.g as f64, c.b as f64]);
            let mut err = 0.0;
            for inside in [true, false] {
                let group: Vec<[f64; 3]> = px
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| (members >> k & 1 == 1) == inside)
                    .map(|(_, &p)| v(p))
                    .collect();
                if group.is_empty() {
                    continue;
                }
                let m: Vec<f64> = (0..3)
                    .map(|c| group.iter().map(|g| g[c]).sum::<f64>() / group.len() as f64)
                    .collect();
                err += group
                    .iter()
                    .map(|g| (0..3).map(|c| (g[c] - m[c]).powi(2)).sum::<f64>())
                    .sum::<f64>();
            }
            err
        };
        let colour = prop::option::of(
            (0u8..=255, 0u8..=255, 0u8..=255).prop_map(|(r, g, b)| Rgb::new(r, g, b)),
        );
        proptest!(|(px in prop::collection::vec(colour, 6))| {
            let mut fb = Framebuffer::new(2, 3);
            for (k, &p) in px.iter().enumerate() {
                fb.set_pixel(k as u32 % 2, k as u32 / 2, p);
            }
            let cell = Encoding::new(GlyphSet::Sextant, ColorDepth::TrueColor, false).cell(&fb, 0, 0);
            let best = (0..64u32).map(|m| sse(&px, m)).fold(f64::INFINITY, f64::min);
            // The chosen cell's split: the sub-cells it shows in its foreground.
            let members = match cell {
                Cell::Glyph { pattern, .. } => pattern as u32,
                Cell::Char { .. } => unreachable!(),
            };
            let chosen = sse(&px, members).min(sse(&px, !members & 63));
            prop_assert!(chosen <= best + 1e-6, "chose {} with error {}, best is {}", members, chosen, best);
        });
    }

    #[test]
    fn ascii_and_braille_cells() {
        let mut e = Encoding::new(GlyphSet::Half, ColorDepth::None, false);
        assert_eq!(e.glyphs(), GlyphSet::Ascii);
        let fb = fb_of(1, 2, &[Some(Rgb::new(255, 255, 255)), None]);
        assert_eq!(e.cell(&fb, 0, 0), Cell::Char { ch: '@', fg: None });
        assert_eq!(e.cell(&Framebuffer::new(1, 2), 0, 0), Cell::BLANK);
        let mut e = Encoding::new(GlyphSet::Braille, ColorDepth::TrueColor, false);
        let fb = fb_of(
            2,
            4,
            &[Some(A), None, None, None, None, None, Some(A), Some(B)],
        );
        assert_eq!(
            e.cell(&fb, 0, 0),
            Cell::Glyph {
                set: GlyphSet::Braille,
                pattern: 0b1100_0001,
                fg: Some(Rgb::new(140, 33, 93)),
                bg: None
            }
        );
    }
}
