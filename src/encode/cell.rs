//! One character cell: a glyph pattern with its two colours, in one canonical form for
//! each look, so that equal looks compare equal (a glyph and its inverse with swapped
//! colours, a full pattern and a plain background).

use super::glyphs::GlyphSet;
use crate::framebuffer::{Key, NONE_KEY, Rgb, key_of, keys_within, unkey};

/// One character cell of a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// A glyph of `set` whose `pattern` sub-cells show `fg` and the others `bg`; made by
    /// [`Cell::glyph`], which keeps one form for each look, so equal looks compare equal.
    Glyph {
        /// The glyph set.
        set: GlyphSet,
        /// The sub-cells in the foreground colour.
        pattern: u8,
        /// Foreground colour; `None` only when the pattern is empty.
        fg: Option<Rgb>,
        /// Background colour; `None` is the terminal's.
        bg: Option<Rgb>,
    },
    /// A character in `fg` (`None`: the default colour) on the terminal's background:
    /// ramp characters, and text such as a status line.
    Char {
        /// The character.
        ch: char,
        /// Its colour.
        fg: Option<Rgb>,
    },
}

impl Cell {
    /// A cell of terminal background: a space.
    pub const BLANK: Cell = Cell::Glyph {
        set: GlyphSet::Half,
        pattern: 0,
        fg: None,
        bg: None,
    };

    /// A half-block cell showing `top` over `bottom`.
    pub fn pixels(top: Option<Rgb>, bottom: Option<Rgb>) -> Cell {
        Block::half(key_of(top), key_of(bottom)).cell()
    }

    /// A character of text in the default colours.
    pub fn text(ch: char) -> Cell {
        Cell::Char { ch, fg: None }
    }

    /// The cell showing `fg` on the sub-cells of `pattern` and `bg` on the rest, in its
    /// one canonical form: an empty pattern has no foreground (and is a plain space in
    /// any set); a full one becomes an empty one on that background; the terminal's own
    /// background is always the background; and where glyphs have inverses, bit 0 is in
    /// the pattern.
    pub fn glyph(set: GlyphSet, pattern: u8, fg: Option<Rgb>, bg: Option<Rgb>) -> Cell {
        Block::new(set, pattern, key_of(fg), key_of(bg)).cell()
    }

    /// The colour this cell shows at sub-cell (dx, dy) (`None`: the terminal's
    /// background); a character cell shows no pixels.
    pub fn pixel(self, dx: u32, dy: u32) -> Option<Rgb> {
        match self {
            Cell::Glyph { pattern: 0, bg, .. } => bg,
            Cell::Glyph {
                set,
                pattern,
                fg,
                bg,
            } => {
                if pattern >> set.bit(dx, dy) & 1 == 1 {
                    fg
                } else {
                    bg
                }
            }
            Cell::Char { .. } => None,
        }
    }

    /// Whether `self` looks like `other` up to `tolerance` per colour channel: every
    /// sub-cell in both shows no colour, or colours that near.
    pub fn within(self, other: Cell, tolerance: u8) -> bool {
        let near = |a: Option<Rgb>, b: Option<Rgb>| keys_within(key_of(a), key_of(b), tolerance);
        match (self, other) {
            (
                Cell::Glyph {
                    set,
                    pattern,
                    fg,
                    bg,
                },
                Cell::Glyph {
                    set: set2,
                    pattern: p2,
                    fg: fg2,
                    bg: bg2,
                },
            ) if set == set2 && pattern == p2 => near(fg, fg2) && near(bg, bg2),
            // Another pattern can still look the same within the tolerance (a plain cell
            // written for two near colours): compare sub-cell by sub-cell, in the set of
            // whichever is not plain (a plain cell is the same in every set).
            (Cell::Glyph { set, pattern, .. }, Cell::Glyph { set: set2, .. })
                if pattern == 0 || set == set2 =>
            {
                let set = if pattern == 0 { set2 } else { set };
                let (w, h) = set.cell_size();
                (0..h).all(|dy| (0..w).all(|dx| near(self.pixel(dx, dy), other.pixel(dx, dy))))
            }
            (Cell::Char { ch, fg }, Cell::Char { ch: ch2, fg: fg2 }) => ch == ch2 && near(fg, fg2),
            _ => false,
        }
    }
}

/// A glyph cell with its colours as [`Key`]s: the form of [`Cell::Glyph`] that the
/// encoder's loops work in (plain integers compare and copy in one instruction).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Block {
    pub(crate) set: GlyphSet,
    pub(crate) pattern: u8,
    /// [`NONE_KEY`] only when the pattern is empty.
    pub(crate) fg: Key,
    pub(crate) bg: Key,
}

impl Block {
    /// A plain cell of colour `bg`: a space.
    #[inline]
    pub(crate) const fn plain(bg: Key) -> Block {
        Block {
            set: GlyphSet::Half,
            pattern: 0,
            fg: NONE_KEY,
            bg,
        }
    }

    /// The canonical form described at [`Cell::glyph`].
    #[inline]
    pub(crate) fn new(set: GlyphSet, pattern: u8, fg: Key, bg: Key) -> Block {
        let full = set.full();
        let (mut pattern, mut fg, mut bg) = (pattern & full, fg, bg);
        if fg == bg {
            pattern = 0;
        }
        if pattern == full && set != GlyphSet::Braille {
            pattern = 0;
            bg = fg;
        }
        if pattern != 0 && fg == NONE_KEY {
            // The pattern shows the terminal's background: draw the other sub-cells instead.
            pattern = !pattern & full;
            fg = bg;
            bg = NONE_KEY;
        }
        if pattern != 0 && bg != NONE_KEY && set.has_inverse() && pattern & 1 == 0 {
            pattern = !pattern & full;
            std::mem::swap(&mut fg, &mut bg);
        }
        if pattern == 0 {
            return Block::plain(bg);
        }
        Block {
            set,
            pattern,
            fg,
            bg,
        }
    }

    /// The half-block cell of `top` over `bottom`, canonical ([`Block::new`] in three cases).
    #[inline(always)]
    pub(crate) fn half(top: Key, bottom: Key) -> Block {
        let (pattern, fg, bg) = if top == bottom {
            (0, NONE_KEY, top)
        } else if top != NONE_KEY {
            (1, top, bottom) // ▀: bit 0 set, the bottom (maybe the terminal's) behind
        } else {
            (2, bottom, NONE_KEY) // ▄ on the terminal's background
        };
        Block {
            set: GlyphSet::Half,
            pattern,
            fg,
            bg,
        }
    }

    /// The public form.
    #[inline]
    pub(crate) fn cell(self) -> Cell {
        Cell::Glyph {
            set: self.set,
            pattern: self.pattern,
            fg: unkey(self.fg),
            bg: unkey(self.bg),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Rgb = Rgb::new(200, 30, 30);
    const B: Rgb = Rgb::new(20, 40, 220);

    #[test]
    fn canonical_forms_compare_equal() {
        let q = GlyphSet::Quadrant;
        assert_eq!(
            Cell::glyph(q, 0b0011, Some(A), Some(B)),
            Cell::glyph(q, 0b1100, Some(B), Some(A))
        );
        assert_eq!(
            Cell::glyph(q, 0b1111, Some(A), None),
            Cell::glyph(GlyphSet::Half, 0, None, Some(A))
        );
        assert_eq!(
            Cell::glyph(q, 0b0001, None, Some(A)),
            Cell::glyph(q, 0b1110, Some(A), None)
        );
        assert_eq!(Cell::glyph(q, 0, Some(A), None), Cell::BLANK);
        assert_eq!(
            Cell::pixels(Some(A), Some(A)),
            Cell::glyph(GlyphSet::Half, 0, None, Some(A))
        );
        assert_eq!(
            Cell::pixels(None, Some(A)),
            Cell::glyph(GlyphSet::Half, 2, Some(A), None)
        );
    }
}
