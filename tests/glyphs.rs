//! Every glyph set and colour depth: only that depth's SGR forms, the text contract, and
//! the emitted text decoded by a real terminal parser giving back the cells (and so the
//! pixels, wherever a cell holds at most two colours).

use insta::assert_snapshot;
use proptest::prelude::*;
use tty3d::{
    Camera, Cell, ColorDepth, Encoding, Framebuffer, GlyphSet, Mode, PixelAspect, RenderOptions,
    Renderer, Rgb,
};

use crate::common::parsed_grid;

const SETS: [GlyphSet; 5] = [
    GlyphSet::Half,
    GlyphSet::Quadrant,
    GlyphSet::Sextant,
    GlyphSet::Braille,
    GlyphSet::Ascii,
];
const DEPTHS: [ColorDepth; 4] = [
    ColorDepth::TrueColor,
    ColorDepth::Ansi256,
    ColorDepth::Ansi16,
    ColorDepth::None,
];

/// `name` at `cols × rows` cells in `set`, pixels kept square on a 1:2 font.
fn frame_in(name: &str, set: GlyphSet, cols: u32, rows: u32, mode: Mode) -> Framebuffer {
    let mut mesh = tty3d::builtin(name).unwrap();
    mesh.fit_to_unit_sphere();
    let (w, h) = set.cell_size();
    let aspect = set.pixel_aspect(2.0);
    let (pw, ph) = (cols * w, rows * h);
    let camera = Camera {
        distance: Camera::framing_distance_for_aspect(1.0, Camera::DEFAULT_FOV, pw, ph, aspect),
        ..Camera::default()
    };
    let mut fb = Framebuffer::new(pw, ph);
    let options = RenderOptions::default()
        .with_mode(mode)
        .with_pixel_aspect(PixelAspect(aspect));
    Renderer::new().render(&mesh, &camera, &options, &mut fb);
    fb
}

/// Every escape sequence's parameters, checking that each is an SGR.
fn sgr_params(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find('\x1b') {
        let seq = &rest[i + 1..];
        assert!(
            seq.starts_with('['),
            "only CSI sequences: {:?}",
            &seq[..seq.len().min(10)]
        );
        let end = seq.find('m').expect("an SGR ends in m");
        let params = &seq[1..end];
        assert!(
            params.chars().all(|c| c.is_ascii_digit() || c == ';'),
            "not an SGR: {params:?}"
        );
        out.push(params.to_string());
        rest = &seq[end + 1..];
    }
    out
}

/// Splits SGR parameters into the attributes they set.
fn attributes(params: &str) -> Vec<Vec<u32>> {
    let nums: Vec<u32> = params.split(';').map(|n| n.parse().unwrap()).collect();
    let mut attrs = Vec::new();
    let mut i = 0;
    while i < nums.len() {
        let take = match nums[i] {
            38 | 48 if nums.get(i + 1) == Some(&2) => 5,
            38 | 48 if nums.get(i + 1) == Some(&5) => 3,
            _ => 1,
        };
        attrs.push(nums[i..(i + take).min(nums.len())].to_vec());
        i += take;
    }
    attrs
}

#[test]
fn each_depth_emits_only_its_own_sgr_forms_and_keeps_the_text_contract() {
    for set in SETS {
        for depth in DEPTHS {
            let mut enc = Encoding::new(set, depth, true);
            let fb = frame_in("torus", enc.glyphs(), 30, 10, Mode::Solid);
            let text = enc.encode(&fb);
            let lines: Vec<&str> = text.split_terminator('\n').collect();
            assert_eq!(lines.len(), 10, "{set:?} {depth:?}");
            for params in sgr_params(&text) {
                for a in attributes(&params) {
                    let ok = match (depth, a.as_slice()) {
                        (_, [0]) | (_, [49]) => true,
                        (ColorDepth::TrueColor, [38 | 48, 2, r, g, b]) => {
                            *r < 256 && *g < 256 && *b < 256
                        }
                        (ColorDepth::Ansi256, [38 | 48, 5, n]) => *n < 256,
                        (ColorDepth::Ansi16, [n]) => {
                            matches!(n, 30..=37 | 90..=97 | 40..=47 | 100..=107)
                        }
                        _ => false,
                    };
                    assert!(ok, "{set:?} {depth:?}: attribute {a:?}");
                }
            }
            match depth {
                ColorDepth::None => {
                    assert!(!text.contains('\x1b'), "no escape at all without colour");
                    assert!(
                        text.chars()
                            .all(|c| c == '\n' || tty3d::GlyphSet::ASCII_RAMP.contains(&(c as u8)))
                    );
                }
                _ => {
                    assert!(text.contains("\x1b["), "{set:?} {depth:?} has colour");
                    assert!(
                        lines.iter().all(|l| l.ends_with("\x1b[0m")),
                        "{set:?} {depth:?}"
                    );
                }
            }
        }
    }
}

/// Decoding the text of `fb` gives the very cells the encoder chose, and a cell of at
/// most two colours (one for braille) gives back its pixels exactly.
fn assert_decodes(fb: &Framebuffer, set: GlyphSet, depth: ColorDepth) {
    let mut enc = Encoding::new(set, depth, false);
    let set = enc.glyphs();
    let (w, h) = set.cell_size();
    let (cols, rows) = (
        fb.width().div_ceil(w) as u16,
        fb.height().div_ceil(h) as u16,
    );
    let mut grid = tty3d::CellGrid::new(cols, rows);
    grid.put_frame(fb, 0, &mut enc);
    let text = enc.encode(fb);
    let nz = |n: u16| std::num::NonZeroU16::new(n).unwrap();
    let mut parser = vt100::Parser::new(nz(rows + 1), nz(cols), 0);
    parser.process(text.replace('\n', "\r\n").as_bytes());
    let decoded = parsed_grid(parser.screen(), cols, rows, set);
    assert_eq!(decoded, grid, "{set:?} {depth:?}");
    if depth != ColorDepth::TrueColor || set == GlyphSet::Ascii {
        return; // palette colours are not the pixels' own; ASCII shows no pixels
    }
    for r in 0..rows as u32 {
        for c in 0..cols as u32 {
            let block: Vec<Option<Rgb>> = (0..h)
                .flat_map(|dy| (0..w).map(move |dx| (dx, dy)))
                .map(|(dx, dy)| fb.pixel(c * w + dx, r * h + dy))
                .collect();
            let mut distinct = block.clone();
            distinct.sort();
            distinct.dedup();
            let limit = if set == GlyphSet::Braille {
                distinct.contains(&None) as usize + 1
            } else {
                2
            };
            if distinct.len() > limit {
                continue;
            }
            let cell = decoded.get(c as u16, r as u16);
            for dy in 0..h {
                for dx in 0..w {
                    assert_eq!(
                        cell.pixel(dx, dy),
                        fb.pixel(c * w + dx, r * h + dy),
                        "{set:?} cell ({c}, {r}) sub ({dx}, {dy}): {cell:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn every_set_and_depth_decodes_to_its_cells() {
    for set in SETS {
        for depth in DEPTHS {
            let shown = Encoding::new(set, depth, false).glyphs();
            for (name, mode) in [
                ("sphere", Mode::Solid),
                ("torus", Mode::Wireframe),
                ("cube", Mode::Solid),
            ] {
                assert_decodes(&frame_in(name, shown, 40, 12, mode), set, depth);
            }
        }
    }
}

proptest! {
    #[test]
    fn random_two_and_three_colour_frames_decode(
        set in prop::sample::select(SETS.to_vec()),
        pixels in prop::collection::vec(prop::option::of(0usize..3), 12 * 12),
    ) {
        let palette = [Rgb::new(250, 250, 250), Rgb::new(200, 30, 40), Rgb::new(10, 60, 200)];
        let mut fb = Framebuffer::new(12, 12);
        for (i, p) in pixels.iter().enumerate() {
            fb.set_pixel(i as u32 % 12, i as u32 / 12, p.map(|k| palette[k]));
        }
        assert_decodes(&fb, set, ColorDepth::TrueColor);
    }
}

/// The finer sets keep a sphere round: as wide as tall on screen, where a cell is 1:2.
#[test]
fn a_sphere_stays_round_in_every_set() {
    for set in SETS {
        let fb = frame_in("sphere", set, 60, 20, Mode::Solid);
        let (w, h) = set.cell_size();
        let drawn_cols = (0..fb.width())
            .filter(|&x| (0..fb.height()).any(|y| fb.pixel(x, y).is_some()))
            .count() as f32;
        let drawn_rows = (0..fb.height())
            .filter(|&y| (0..fb.width()).any(|x| fb.pixel(x, y).is_some()))
            .count() as f32;
        // In cell widths: a column of pixels is 1/w wide, a row is 2/h tall.
        let (width, height) = (drawn_cols / w as f32, drawn_rows * 2.0 / h as f32);
        assert!(
            (width / height - 1.0).abs() < 0.08,
            "{set:?}: {width} wide, {height} tall"
        );
    }
}

/// The cube and the sphere in every glyph set and colour depth, escapes shown as `\x1b`.
#[test]
fn snapshots_of_every_set_and_depth() {
    for name in ["cube", "sphere"] {
        let mut all = String::new();
        for set in SETS {
            for depth in DEPTHS {
                let mut enc = Encoding::new(set, depth, false);
                let fb = frame_in(name, enc.glyphs(), 24, 7, Mode::Solid);
                let text = enc.encode(&fb);
                all += &format!("--- {set:?} {depth:?}\n{}", text.replace('\x1b', "\\x1b"));
            }
        }
        assert_snapshot!(format!("{name}_every_set_and_depth"), all);
    }
}

/// Dithering turns the sphere's smooth shading into a pattern instead of bands, the same
/// on every run.
#[test]
fn dithering_is_deterministic_and_uses_more_palette_entries() {
    let fb = frame_in("sphere", GlyphSet::Half, 40, 12, Mode::Solid);
    let count = |dither: bool| {
        let text = Encoding::new(GlyphSet::Half, ColorDepth::Ansi16, dither).encode(&fb);
        let mut codes: Vec<String> = sgr_params(&text)
            .iter()
            .flat_map(|p| attributes(p))
            .map(|a| format!("{a:?}"))
            .collect();
        codes.sort();
        codes.dedup();
        (codes.len(), text)
    };
    let (plain, _) = count(false);
    let (dithered, a) = count(true);
    let (_, b) = count(true);
    assert_eq!(a, b);
    assert!(dithered > plain, "{dithered} vs {plain}");
    let _ = Cell::BLANK;
}
