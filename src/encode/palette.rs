//! Colour depths: truecolor, the xterm 256-colour palette, the 16 standard colours, or
//! none; nearest colours by perceptual (Oklab) distance; ordered dithering.

use crate::fmath::root;
use crate::framebuffer::{Key, NONE_KEY, Rgb, unkey};
use crate::shade::SRGB_LINEAR;

/// How many colours the terminal shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ColorDepth {
    /// 24-bit colour: `ESC[38;2;r;g;bm`.
    #[default]
    TrueColor,
    /// The xterm 256-colour palette: `ESC[38;5;nm`.
    Ansi256,
    /// The 16 standard colours: SGR 30–37, 90–97 (foreground), 40–47, 100–107 (background).
    Ansi16,
    /// No colour and no escape sequence at all: a luminance ramp of ASCII characters.
    None,
}

impl ColorDepth {
    /// The depth `--color auto` picks, from the environment (`get` reads a variable) and
    /// whether stdout is a terminal:
    ///
    /// `NO_COLOR` set and non-empty → none. Stdout not a terminal → truecolor (a frame in a
    /// file is usually `cat`-ed back in a modern terminal). Else `COLORTERM` = `truecolor`
    /// or `24bit` → truecolor; `TERM_PROGRAM=Apple_Terminal` → 256; `TERM` starting with
    /// `screen` or containing `256color` → 256; `TERM=linux` → 16; `TERM=dumb` → none;
    /// anything else → 16.
    pub fn detect(get: impl Fn(&str) -> Option<String>, stdout_is_terminal: bool) -> ColorDepth {
        if get("NO_COLOR").is_some_and(|v| !v.is_empty()) {
            return ColorDepth::None;
        }
        if !stdout_is_terminal {
            return ColorDepth::TrueColor;
        }
        if get("COLORTERM").is_some_and(|v| v == "truecolor" || v == "24bit") {
            return ColorDepth::TrueColor;
        }
        if get("TERM_PROGRAM").is_some_and(|v| v == "Apple_Terminal") {
            return ColorDepth::Ansi256;
        }
        let term = get("TERM").unwrap_or_default();
        if term.starts_with("screen") || term.contains("256color") {
            ColorDepth::Ansi256
        } else if term == "dumb" {
            ColorDepth::None
        } else {
            // TERM=linux and everything unknown: the 16 colours every terminal has.
            ColorDepth::Ansi16
        }
    }
}

/// The six levels of each channel in the xterm 6×6×6 cube (not evenly spaced).
pub const CUBE_LEVELS: [u8; 6] = [0, 95, 135, 175, 215, 255];

/// The 16 standard colours as xterm shows them by default, in SGR order.
pub const ANSI16: [Rgb; 16] = [
    Rgb::new(0, 0, 0),
    Rgb::new(205, 0, 0),
    Rgb::new(0, 205, 0),
    Rgb::new(205, 205, 0),
    Rgb::new(0, 0, 238),
    Rgb::new(205, 0, 205),
    Rgb::new(0, 205, 205),
    Rgb::new(229, 229, 229),
    Rgb::new(127, 127, 127),
    Rgb::new(255, 0, 0),
    Rgb::new(0, 255, 0),
    Rgb::new(255, 255, 0),
    Rgb::new(92, 92, 255),
    Rgb::new(255, 0, 255),
    Rgb::new(0, 255, 255),
    Rgb::new(255, 255, 255),
];

impl Rgb {
    /// The colour of xterm palette entry `i` (16–255: the 6×6×6 cube and the grey ramp;
    /// 0–15: the 16 ANSI colours as xterm shows them), for reading indexed colours back.
    pub fn from_xterm256(i: u8) -> Rgb {
        xterm256(i)
    }
}

/// The colour of xterm palette entry `i` (16–255: cube and grey ramp; 0–15: [`ANSI16`]).
pub(crate) fn xterm256(i: u8) -> Rgb {
    match i {
        0..=15 => ANSI16[i as usize],
        16..=231 => {
            let k = i - 16;
            Rgb::new(
                CUBE_LEVELS[(k / 36) as usize],
                CUBE_LEVELS[(k / 6 % 6) as usize],
                CUBE_LEVELS[(k % 6) as usize],
            )
        }
        _ => {
            let v = 8 + 10 * (i - 232);
            Rgb::new(v, v, v)
        }
    }
}

/// A colour in Oklab (L, a, b): distances there follow how different colours look.
///
/// Computed with IEEE-754 arithmetic only (the roots are Newton iterations, not the
/// platform's `powf` and `cbrt`, whose last bits differ between libms), so that the
/// palette entry chosen for a colour is the same on every machine.
fn oklab(c: Rgb) -> [f32; 3] {
    // sRGB bytes → linear light, from the compile-time table.
    let lin = |v: u8| SRGB_LINEAR[v as usize];
    let (r, g, b) = (lin(c.r), lin(c.g), lin(c.b));
    // Björn Ottosson's matrices: linear sRGB → LMS, cube root, → Lab.
    let l = root(
        0.412_221_470_8 * r + 0.536_332_536_3 * g + 0.051_445_992_9 * b,
        3,
    );
    let m = root(
        0.211_903_498_2 * r + 0.680_699_545_1 * g + 0.107_396_956_6 * b,
        3,
    );
    let s = root(
        0.088_302_461_9 * r + 0.281_718_837_6 * g + 0.629_978_700_5 * b,
        3,
    );
    [
        (0.210_454_255_3 * l + 0.793_617_785_0 * m - 0.004_072_046_8 * s) as f32,
        (1.977_998_495_1 * l - 2.428_592_205_0 * m + 0.450_593_709_9 * s) as f32,
        (0.025_904_037_1 * l + 0.782_771_766_2 * m - 0.808_675_766_0 * s) as f32,
    ]
}

fn distance2(a: [f32; 3], b: [f32; 3]) -> f32 {
    let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
}

/// Nearest palette entries, with the palette in Oklab and a cache of recent answers
/// (a flat-shaded frame has few distinct colours, so most lookups are hits).
#[derive(Clone, Debug)]
pub struct Quantizer {
    depth: ColorDepth,
    /// (index, Oklab) of each candidate entry; empty for truecolor and none.
    entries: Vec<(u8, [f32; 3])>,
    /// Each palette index's colour as a key.
    palette: Vec<Key>,
    /// Recent answers by hash of the colour's key: (key, index); a slot whose key is
    /// [`NONE_KEY`] is empty. Allocated only when there is a palette.
    cache: Vec<(Key, u8)>,
    /// The last (colour, shown colour) of [`Quantizer::nearest_key`]: runs of one colour
    /// are the rule in a frame.
    last: (Key, Key),
}

/// 2¹⁶ slots (512 KiB, only with a palette): a dithered, smooth-shaded frame holds tens of
/// thousands of colours, and a search costs a few hundred nanoseconds. In the encode
/// benchmark's dithered sextant frame, 2¹² slots took 2.9 ms, 2¹⁶ take 1.0 ms.
const CACHE_BITS: u32 = 16;

impl Quantizer {
    /// A quantizer for `depth`; for truecolor and none it passes colours through.
    pub fn new(depth: ColorDepth) -> Self {
        let entries: Vec<(u8, [f32; 3])> = match depth {
            // 16–255 only: the first 16 differ from terminal to terminal.
            ColorDepth::Ansi256 => (16..=255u8).map(|i| (i, oklab(xterm256(i)))).collect(),
            ColorDepth::Ansi16 => (0..16u8).map(|i| (i, oklab(ANSI16[i as usize]))).collect(),
            _ => Vec::new(),
        };
        let (palette, cache) = if entries.is_empty() {
            (Vec::new(), Vec::new())
        } else {
            let palette = (0..=255u8).map(|i| xterm256(i).key()).collect();
            (palette, vec![(NONE_KEY, 0); 1 << CACHE_BITS])
        };
        Quantizer {
            depth,
            entries,
            palette,
            cache,
            last: (NONE_KEY, NONE_KEY),
        }
    }

    /// The depth quantized to.
    pub fn depth(&self) -> ColorDepth {
        self.depth
    }

    /// The palette index nearest to `c` (for truecolor and none: 0).
    #[inline]
    pub fn index(&mut self, c: Rgb) -> u8 {
        if self.entries.is_empty() {
            return 0;
        }
        let k = c.key();
        // Fibonacci hashing: the top bits of k·⌊2³²/φ⌋ spread nearby colours apart.
        let slot = (k.wrapping_mul(0x9E37_79B9) >> (32 - CACHE_BITS)) as usize;
        match self.cache.get(slot) {
            Some(&(key, i)) if key == k => i,
            _ => {
                let i = self.search(c);
                if let Some(e) = self.cache.get_mut(slot) {
                    *e = (k, i);
                }
                i
            }
        }
    }

    /// The nearest entry by Oklab distance, searching every one.
    #[cold]
    fn search(&self, c: Rgb) -> u8 {
        let lab = oklab(c);
        let mut best = (f32::INFINITY, 0u8);
        for &(i, e) in &self.entries {
            let d = distance2(lab, e);
            // Strictly less: ties go to the lower index, the same on every run.
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    /// The colour the terminal shows for `c`: the nearest palette entry's, or `c` itself.
    pub fn nearest(&mut self, c: Rgb) -> Rgb {
        unkey(self.nearest_key(c.key())).unwrap_or(c)
    }

    /// [`Quantizer::nearest`] on keys; the background key passes through.
    #[inline]
    pub(crate) fn nearest_key(&mut self, k: Key) -> Key {
        if self.entries.is_empty() || k == NONE_KEY {
            return k;
        }
        if self.last.0 == k {
            return self.last.1;
        }
        let Some(c) = unkey(k) else { return k };
        let i = self.index(c);
        let shown = self.palette.get(i as usize).copied().unwrap_or(k);
        self.last = (k, shown);
        shown
    }
}

/// The 4×4 Bayer matrix, thresholds 0..16 in the order that spreads them evenly.
const BAYER4: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];

/// Ordered dithering: `c` pushed by the Bayer threshold of pixel (x, y), by up to about
/// half the spacing of the palette's levels, so that a smooth gradient becomes a fine
/// pattern of the two nearest entries instead of bands. The same every run.
pub fn dither(c: Rgb, x: u32, y: u32, depth: ColorDepth) -> Rgb {
    let spread = match depth {
        ColorDepth::Ansi256 => 40.0,
        ColorDepth::Ansi16 => 110.0,
        _ => return c,
    };
    let t = (BAYER4[(y % 4) as usize][(x % 4) as usize] as f32 + 0.5) / 16.0 - 0.5; // −½..½
    let push = |v: u8| (v as f32 + t * spread).round().clamp(0.0, 255.0) as u8;
    Rgb::new(push(c.r), push(c.g), push(c.b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |k| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn oklab_of_white_and_black() {
        let w = oklab(Rgb::new(255, 255, 255));
        assert!(
            (w[0] - 1.0).abs() < 1e-4 && w[1].abs() < 1e-4 && w[2].abs() < 1e-4,
            "{w:?}"
        );
        assert_eq!(oklab(Rgb::new(0, 0, 0)), [0.0; 3]);
    }

    #[test]
    fn detection_follows_the_documented_order() {
        use ColorDepth::*;
        type Vars<'a> = &'a [(&'a str, &'a str)];
        let cases: &[(Vars, bool, ColorDepth)] = &[
            (&[("NO_COLOR", "1"), ("COLORTERM", "truecolor")], true, None),
            (&[("NO_COLOR", "")], true, Ansi16),
            (&[("NO_COLOR", "1")], false, None),
            (&[("TERM", "dumb")], false, TrueColor),
            (
                &[("COLORTERM", "truecolor"), ("TERM", "xterm")],
                true,
                TrueColor,
            ),
            (&[("COLORTERM", "24bit")], true, TrueColor),
            (
                &[
                    ("TERM_PROGRAM", "Apple_Terminal"),
                    ("TERM", "xterm-256color"),
                ],
                true,
                Ansi256,
            ),
            (&[("TERM", "screen")], true, Ansi256),
            (&[("TERM", "screen.xterm-new")], true, Ansi256),
            (&[("TERM", "xterm-256color")], true, Ansi256),
            (&[("TERM", "linux")], true, Ansi16),
            (&[("TERM", "dumb")], true, None),
            (&[("TERM", "vt100")], true, Ansi16),
            (&[], true, Ansi16),
        ];
        for (vars, tty, want) in cases {
            assert_eq!(
                ColorDepth::detect(env(vars), *tty),
                *want,
                "{vars:?} tty {tty}"
            );
        }
    }

    #[test]
    fn the_xterm_palette() {
        assert_eq!(xterm256(16), Rgb::new(0, 0, 0));
        assert_eq!(xterm256(21), Rgb::new(0, 0, 255));
        assert_eq!(xterm256(196), Rgb::new(255, 0, 0));
        assert_eq!(xterm256(231), Rgb::new(255, 255, 255));
        assert_eq!(xterm256(232), Rgb::new(8, 8, 8));
        assert_eq!(xterm256(255), Rgb::new(238, 238, 238));
    }

    #[test]
    fn known_colours_map_to_known_entries() {
        let mut q = Quantizer::new(ColorDepth::Ansi256);
        assert_eq!(q.index(Rgb::new(255, 0, 0)), 196);
        assert_eq!(q.index(Rgb::new(0, 0, 0)), 16);
        assert_eq!(q.index(Rgb::new(95, 135, 175)), 16 + 36 + 2 * 6 + 3);
        // Levels are not evenly spaced: 100 is nearest 95 (cube level 1), not 102 = 2·51.
        assert_eq!(q.nearest(Rgb::new(100, 100, 100)), Rgb::new(98, 98, 98));
        // Greys go to the grey ramp.
        assert_eq!(q.index(Rgb::new(128, 128, 128)), 244);
        assert_eq!(q.index(Rgb::new(20, 20, 20)), 233);
        let mut q = Quantizer::new(ColorDepth::Ansi16);
        assert_eq!(q.index(Rgb::new(250, 10, 10)), 9);
        assert_eq!(q.index(Rgb::new(10, 10, 10)), 0);
        assert_eq!(q.index(Rgb::new(250, 250, 250)), 15);
        assert_eq!(q.index(Rgb::new(0, 0, 200)), 4);
        // The cache gives the same answers.
        assert_eq!(q.index(Rgb::new(250, 10, 10)), 9);
    }

    #[test]
    fn dithering_is_deterministic_and_averages_out() {
        let c = Rgb::new(120, 120, 120);
        let mut sum = 0u32;
        for y in 0..4 {
            for x in 0..4 {
                assert_eq!(
                    dither(c, x, y, ColorDepth::Ansi256),
                    dither(c, x + 4, y + 8, ColorDepth::Ansi256)
                );
                sum += dither(c, x, y, ColorDepth::Ansi256).r as u32;
            }
        }
        assert!((sum as i32 - 120 * 16).abs() <= 16, "{sum}");
        assert_eq!(dither(c, 1, 2, ColorDepth::TrueColor), c);
    }
}
