//! The live-frame diff: applied to a real terminal parser holding frame A, the diff
//! A→B leaves exactly B on screen.

use proptest::prelude::*;
use tty3d::{Cell, CellGrid, GlyphSet, Rgb, Screen};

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
    let edit = (0..cols, 0..rows, cell_strategy());
    (
        grids(cols, rows, 1),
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
            screen.draw(f, 0, &mut out);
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
        screen.draw(&first, 0, &mut out);
        parser.process(&out);
        let mut frame = first;
        for step in edits {
            for (c, r, cell) in step {
                frame.set(c, r, cell);
            }
            let mut out = Vec::new();
            screen.draw(&frame, 0, &mut out);
            parser.process(&out);
            prop_assert_eq!(&decode(&parser, cols, rows), &frame);
            let mut again = Vec::new();
            prop_assert_eq!(screen.draw(&frame, 0, &mut again), 0);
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
            screen.draw(&g, n, &mut out);
            parser.process(&out);
            let shown = decode(&parser, 1, 1).get(0, 0);
            prop_assert!(shown.within(g.get(0, 0), n), "{:?} vs {:?}", shown, g.get(0, 0));
        }
    }
}
