//! The glyph sets: how many pixels a cell covers, and the character of each pattern.
//!
//! A glyph is a pattern of sub-cells: the pattern's bits show the foreground colour, the
//! others the background.
//!
//! | set | pixels per cell | glyphs |
//! |---|---|---|
//! | `half` | 1 × 2 | ` ▀▄` |
//! | `quadrant` | 2 × 2 | ` ▘▝▀▖▌▞▛▗▚▐▜▄▙▟` |
//! | `sextant` | 2 × 3 | U+1FB00–U+1FB3B, plus ` ▌▐` |
//! | `braille` | 2 × 4 | U+2800–U+28FF, one colour per cell |
//! | `ascii` | 1 × 2 | ` .:-=+*#%@` by the luma of the drawn pixels |

/// Which characters draw the pixels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GlyphSet {
    /// Upper and lower half blocks: two pixels per cell.
    #[default]
    Half,
    /// Quadrant blocks: 2 × 2 pixels per cell.
    Quadrant,
    /// Sextants (Unicode 13, Symbols for Legacy Computing): 2 × 3 pixels per cell.
    Sextant,
    /// Braille dots: 2 × 4 pixels per cell, one colour each; for thin wireframe lines.
    Braille,
    /// An ASCII luminance ramp: one character per cell of 1 × 2 pixels.
    Ascii,
}

/// Quadrant glyphs by pattern: bit 0 top left, 1 top right, 2 bottom left, 3 bottom right.
const QUADRANTS: [char; 16] = [
    ' ', '▘', '▝', '▀', '▖', '▌', '▞', '▛', '▗', '▚', '▐', '▜', '▄', '▙', '▟', '█',
];

impl GlyphSet {
    /// The ramp of [`GlyphSet::Ascii`], dark to bright.
    pub const ASCII_RAMP: &[u8; 10] = b" .:-=+*#%@";

    /// Pixels per cell: (columns, rows).
    pub fn cell_size(self) -> (u32, u32) {
        match self {
            GlyphSet::Half | GlyphSet::Ascii => (1, 2),
            GlyphSet::Quadrant => (2, 2),
            GlyphSet::Sextant => (2, 3),
            GlyphSet::Braille => (2, 4),
        }
    }

    /// A pixel's height over its width when a cell is `cell_aspect` times as tall as it
    /// is wide: cell_aspect · columns / rows (1 for half blocks on a 1:2 font).
    pub fn pixel_aspect(self, cell_aspect: f32) -> f32 {
        let (w, h) = self.cell_size();
        cell_aspect * w as f32 / h as f32
    }

    /// The pattern with every sub-cell set.
    pub(crate) fn full(self) -> u8 {
        let (w, h) = self.cell_size();
        ((1u16 << (w * h)) - 1) as u8
    }

    /// Whether the inverse of every pattern is a glyph too, so that foreground and
    /// background may trade places.
    pub(crate) fn has_inverse(self) -> bool {
        matches!(
            self,
            GlyphSet::Half | GlyphSet::Quadrant | GlyphSet::Sextant
        )
    }

    /// The bit of sub-cell (dx, dy) in a pattern.
    pub(crate) fn bit(self, dx: u32, dy: u32) -> u8 {
        match self {
            // Braille numbers its dots down the left column, then the right, then the bottom row.
            GlyphSet::Braille => match (dx, dy) {
                (0, 3) => 6,
                (1, 3) => 7,
                (x, y) => (x * 3 + y) as u8,
            },
            _ => (dy * self.cell_size().0 + dx) as u8,
        }
    }

    /// The character of `pattern`.
    pub fn glyph(self, pattern: u8) -> char {
        let pattern = pattern & self.full();
        match self {
            GlyphSet::Half => [' ', '▀', '▄', '█'][pattern as usize],
            GlyphSet::Quadrant => QUADRANTS[pattern as usize],
            GlyphSet::Sextant => match pattern {
                0 => ' ',
                21 => '▌',
                42 => '▐',
                63 => '█',
                // U+1FB00 is pattern 1; the two half blocks are left out of the run.
                m => char::from_u32(0x1FB00 + m as u32 - 1 - (m > 21) as u32 - (m > 42) as u32)
                    .unwrap_or('?'),
            },
            GlyphSet::Braille => char::from_u32(0x2800 + pattern as u32).unwrap_or('?'),
            GlyphSet::Ascii => ' ',
        }
    }

    /// The pattern a character of this set shows, the inverse of [`GlyphSet::glyph`].
    pub fn pattern_of(self, ch: char) -> Option<u8> {
        (0..=self.full()).find(|&m| self.glyph(m) == ch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glyph_tables() {
        assert_eq!(GlyphSet::Quadrant.glyph(0b0110), '▞');
        assert_eq!(GlyphSet::Sextant.glyph(1), '\u{1FB00}');
        assert_eq!(GlyphSet::Sextant.glyph(20), '\u{1FB13}');
        assert_eq!(GlyphSet::Sextant.glyph(22), '\u{1FB14}');
        assert_eq!(GlyphSet::Sextant.glyph(62), '\u{1FB3B}');
        assert_eq!(GlyphSet::Sextant.glyph(21), '▌');
        assert_eq!(GlyphSet::Braille.glyph(0xff), '\u{28FF}');
        // Every pattern has its own character, and reading it back gives the pattern.
        for set in [
            GlyphSet::Half,
            GlyphSet::Quadrant,
            GlyphSet::Sextant,
            GlyphSet::Braille,
        ] {
            for m in 0..=set.full() {
                assert_eq!(set.pattern_of(set.glyph(m)), Some(m), "{set:?} {m}");
            }
        }
        assert_eq!(GlyphSet::Braille.bit(0, 3), 6);
        assert_eq!(GlyphSet::Braille.bit(1, 2), 5);
    }

    #[test]
    fn pixel_aspect_keeps_pixels_square_on_a_1_to_2_font() {
        assert_eq!(GlyphSet::Half.pixel_aspect(2.0), 1.0);
        assert_eq!(GlyphSet::Quadrant.pixel_aspect(2.0), 2.0);
        assert_eq!(GlyphSet::Braille.pixel_aspect(2.0), 1.0);
        assert!((GlyphSet::Sextant.pixel_aspect(2.0) - 4.0 / 3.0).abs() < 1e-6);
    }
}
