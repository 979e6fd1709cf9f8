//! The live-frame diff: applied to a real terminal parser holding frame A, the diff
//! A→B leaves exactly B on screen.

use proptest::prelude::*;
use tty3d::{Cell, CellGrid, GlyphSet, Quality, Rgb, Screen};

use crate::common::parsed_grid;

/// What the parser shows, read back as cells.
fn decode(parser: &vt100::Parser, cols: u16, rows: u16) -> CellGrid {
    parsed_grid(parser.screen(), cols, rows, GlyphSet::Half)
}

fn cell_strategy() -> impl Strategy<Value = Cell> {
    let palette = [
        Rgb::new(0, 0, 0),
        Rgb::new(250, 250, 250),
        Rgb::new(30, 160, 90),
        Rgb::new(30, 162, 91),
    ];
    let colour = prop::option::weighted(0.7, (0usize..4).prop_map(move |i| palette[i]));
    prop_oneof![
        8 => (colour.clone(), colour).prop_map(|(t, b)| Cell::pixels(t, b)),
        1 => prop::sample::select(vec!['a', 'Z', '?', '│', '─']).prop_map(Cell::text),
    ]
}

/// Cells of a smooth gradient, the case colour reuse is for: neighbouring colours a few
/// levels apart, some cells half background, some coloured text.
fn gradient_cell_strategy() -> impl Strategy<Value = Cell> {
    let colour = prop::option::weighted(
        0.8,
        (0u8..24).prop_map(|k| Rgb::new(100 + 3 * k, 50 + 2 * k, 200 - 3 * k)),
    );
    prop_oneof![
        8 => (colour.clone(), colour.clone()).prop_map(|(t, b)| Cell::pixels(t, b)),
        1 => (prop::sample::select(vec!['a', '?', '│']), colour).prop_map(|(ch, fg)| Cell::Char { ch, fg }),
    ]
}

fn grids(cols: u16, rows: u16, n: usize) -> impl Strategy<Value = Vec<CellGrid>> {
    prop::collection::vec(
        prop::collection::vec(cell_strategy(), (cols * rows) as usize),
        n,
    )
    .prop_map(move |frames| {
        frames
            .into_iter()
            .map(|cells| {
                let mut g = CellGrid::new(cols, rows);
                for (i, c) in cells.into_iter().enumerate() {
                    g.set(i as u16 % cols, i as u16 / cols, c);
                }
                g
            })
            .collect()
    })
}

/// Cells to change in one frame: (col, row, new cell).
type Edits = Vec<(u16, u16, Cell)>;

/// Random frames that change a few cells at a time, like a spinning model does.
fn edited(cols: u16, rows: u16) -> impl Strategy<Value = (CellGrid, Vec<Edits>)> {
    edited_with(cols, rows, cell_strategy)
}

/// [`edited`] with cells from `cells`.
fn edited_with<S: Strategy<Value = Cell> + 'static>(
    cols: u16,
    rows: u16,
    cells: fn() -> S,
) -> impl Strategy<Value = (CellGrid, Vec<Edits>)> {
    let edit = (0..cols, 0..rows, cells());
    (
        prop::collection::vec(cells(), (cols * rows) as usize).prop_map(move |cells| {
            let mut g = CellGrid::new(cols, rows);
            for (i, c) in cells.into_iter().enumerate() {
                g.set(i as u16 % cols, i as u16 / cols, c);
            }
            vec![g]
        }),
        prop::collection::vec(prop::collection::vec(edit, 0..12), 1..6),
    )
        .prop_map(|(mut first, edits)| (first.remove(0), edits))
}

proptest! {
    #[test]
    fn applying_the_diff_of_a_to_b_on_a_gives_b(frames in grids(13, 5, 3)) {
        let (cols, rows) = (13, 5);
        let mut parser = vt100::Parser::new(std::num::NonZeroU16::new(rows).unwrap(), std::num::NonZeroU16::new(cols).unwrap(), 0);
        let mut screen = Screen::new();
        for f in &frames {
            let mut out = Vec::new();
            screen.draw(f, Quality::EXACT, &mut out);
            parser.process(&out);
            prop_assert_eq!(&decode(&parser, cols, rows), f);
            prop_assert_eq!(screen.shown(), f);
        }
    }

    #[test]
    fn sparse_changes_give_the_new_frame_and_a_repeat_is_empty((first, edits) in edited(17, 4)) {
        let (cols, rows) = (17, 4);
        let mut parser = vt100::Parser::new(std::num::NonZeroU16::new(rows).unwrap(), std::num::NonZeroU16::new(cols).unwrap(), 0);
        let mut screen = Screen::new();
        let mut out = Vec::new();
        screen.draw(&first, Quality::EXACT, &mut out);
        parser.process(&out);
        let mut frame = first;
        for step in edits {
            for (c, r, cell) in step {
                frame.set(c, r, cell);
            }
            let mut out = Vec::new();
            screen.draw(&frame, Quality::EXACT, &mut out);
            parser.process(&out);
            prop_assert_eq!(&decode(&parser, cols, rows), &frame);
            let mut again = Vec::new();
            prop_assert_eq!(screen.draw(&frame, Quality::EXACT, &mut again), 0);
        }
    }

    /// A grid shown at an origin inside a larger terminal: each diff leaves the grid's
    /// cells at the offset and every cell around it as it was.
    #[test]
    fn a_grid_at_an_origin_leaves_the_rest_of_the_terminal_alone(
        (first, edits) in edited(9, 3),
        (ox, oy) in (0u16..6, 0u16..4),
    ) {
        let (cols, rows, tcols, trows) = (9u16, 3u16, 16u16, 8u16);
        let nonzero = |n: u16| std::num::NonZeroU16::new(n).unwrap();
        let mut parser = vt100::Parser::new(nonzero(trows), nonzero(tcols), 0);
        // The terminal is full of text that is not the grid's.
        let filler: Vec<String> = (0..trows).map(|r| ((b'a' + r as u8) as char).to_string().repeat(tcols as usize)).collect();
        parser.process(filler.join("\r\n").as_bytes());
        let mut screen = Screen::new();
        screen.set_origin(ox, oy);
        let mut frame = first;
        for step in std::iter::once(Vec::new()).chain(edits) {
            for (c, r, cell) in step {
                frame.set(c, r, cell);
            }
            let mut out = Vec::new();
            screen.draw(&frame, Quality::EXACT, &mut out);
            parser.process(&out);
            for r in 0..trows {
                for c in 0..tcols {
                    let cell = parser.screen().cell(r, c).unwrap();
                    let inside = (ox..ox + cols).contains(&c) && (oy..oy + rows).contains(&r);
                    if inside {
                        prop_assert_eq!(
                            crate::common::parsed_cell(cell, GlyphSet::Half),
                            frame.get(c - ox, r - oy),
                            "grid cell ({}, {})", c - ox, r - oy
                        );
                    } else {
                        prop_assert_eq!(cell.contents(), &filler[r as usize][..1], "terminal cell ({}, {})", c, r);
                    }
                }
            }
        }
    }

    /// With a tolerance, what is on screen never strays more than N per channel from the
    /// latest frame, however many frames drift by a little each.
    #[test]
    fn tolerance_bounds_the_error_on_screen(start in 0u8..=255, drift in prop::collection::vec(-3i16..=3, 1..40), n in 0u8..6) {
        let mut parser = vt100::Parser::new(std::num::NonZeroU16::new(1).unwrap(), std::num::NonZeroU16::new(1).unwrap(), 0);
        let mut screen = Screen::new();
        let mut v = start as i16;
        for d in drift {
            v = (v + d).clamp(0, 255);
            let c = Rgb::new(v as u8, 255 - v as u8, 7);
            let mut g = CellGrid::new(1, 1);
            g.set(0, 0, Cell::pixels(Some(c), Some(c)));
            let mut out = Vec::new();
            screen.draw(&g, Quality::within(n), &mut out);
            parser.process(&out);
            let shown = decode(&parser, 1, 1).get(0, 0);
            prop_assert!(shown.within(g.get(0, 0), n), "{:?} vs {:?}", shown, g.get(0, 0));
        }
    }

    /// With colours reused within N, the screen model is what the terminal shows, and
    /// that is within N of the frame in every channel, frame after frame.
    #[test]
    fn reused_colours_are_what_the_terminal_shows_and_stay_within_n(
        (first, edits) in edited_with(17, 4, gradient_cell_strategy),
        n in 1u8..40,
    ) {
        let (cols, rows) = (17, 4);
        let mut parser = vt100::Parser::new(std::num::NonZeroU16::new(rows).unwrap(), std::num::NonZeroU16::new(cols).unwrap(), 0);
        let mut screen = Screen::new();
        let quality = Quality { tolerance: 0, reuse: n };
        let mut frame = first;
        for step in std::iter::once(Vec::new()).chain(edits) {
            for (c, r, cell) in step {
                frame.set(c, r, cell);
            }
            let mut out = Vec::new();
            screen.draw(&frame, quality, &mut out);
            parser.process(&out);
            let shown = decode(&parser, cols, rows);
            prop_assert_eq!(&shown, screen.shown());
            for r in 0..rows {
                for c in 0..cols {
                    prop_assert!(shown.get(c, r).within(frame.get(c, r), n), "({}, {}): {:?} for {:?}", c, r, shown.get(c, r), frame.get(c, r));
                }
            }
            // Back to exact: only the cells that differ are sent, and then it is the frame.
            let mut exact = Vec::new();
            let mut probe = screen.clone();
            probe.draw(&frame, Quality::EXACT, &mut exact);
            let mut check = vt100::Parser::new(std::num::NonZeroU16::new(rows).unwrap(), std::num::NonZeroU16::new(cols).unwrap(), 0);
            let mut repaint = Vec::new();
            let mut fresh = Screen::new();
            fresh.draw(&shown, Quality::EXACT, &mut repaint);
            check.process(&repaint);
            check.process(&exact);
            prop_assert_eq!(&decode(&check, cols, rows), &frame);
        }
    }
}
