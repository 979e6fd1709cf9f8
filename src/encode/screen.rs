//! Frames for a live terminal: a grid of cells, and a screen model that writes only
//! the cells that changed since the last frame.
//!
//! Each frame is one burst of bytes wrapped in synchronized output (`ESC[?2026h` …
//! `ESC[?2026l`), so terminals that know it never show half a frame and others ignore it.
//! Inside, the cursor jumps over runs of unchanged cells (`ESC[nC`, `ESC[r;cH`), or
//! rewrites a short unchanged run when that costs fewer bytes, and colours change with
//! the same minimal SGR as the one-frame encoder. A frame that changes nothing is empty.

use super::ansi::Pen;
use super::cell::Cell;
use super::grid::CellGrid;
use super::palette::{ColorDepth, Quantizer};
use crate::framebuffer::Rgb;

/// How far the cells written to a live terminal may stray from the frame, in return
/// for fewer bytes: what the viewer gives up, step by step, on a slow link. The
/// default is exact.
///
/// Geometry is never given up: a glyph keeps its shape unless its colours are near
/// enough to be one colour, and a background pixel stays background.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Quality {
    /// A cell is left alone while what the screen shows is within this many levels per
    /// channel of it (`--tolerance`).
    pub tolerance: u8,
    /// A cell is left alone within this many levels too, and a changed one may be
    /// written in colours this near its own: the colours already set, when they are
    /// (a smooth gradient then costs one SGR a run of cells, not one a cell), or one
    /// colour for both halves.
    pub reuse: u8,
}

impl Quality {
    /// Every cell exactly as in the frame.
    pub const EXACT: Quality = Quality {
        tolerance: 0,
        reuse: 0,
    };

    /// Exact colours, but a cell within `tolerance` of what is shown is left alone.
    pub const fn within(tolerance: u8) -> Quality {
        Quality {
            tolerance,
            reuse: 0,
        }
    }

    /// The most a channel on screen can differ from the frame last drawn.
    pub fn max_error(self) -> u8 {
        self.tolerance.max(self.reuse)
    }
}

/// What the terminal shows, cell by cell, so that each frame writes only what changed.
#[derive(Clone, Debug)]
pub struct Screen {
    shown: CellGrid,
    /// False until the first frame, and after [`Screen::invalidate`]: repaint everything.
    known: bool,
    scratch: Vec<u8>,
    /// The other ordering of a frame, to keep the shorter.
    scratch_frame: Vec<u8>,
    /// This frame's changed cells: (colour group, row, column).
    changed: Vec<(u64, u16, u16)>,
    /// What the planned bytes leave in each cell they write: (row, column, cell).
    planned: Vec<(u16, u16, Cell)>,
    /// The same for the other ordering.
    planned_other: Vec<(u16, u16, Cell)>,
    /// The grid size a planned full repaint gives the screen.
    planned_size: Option<(u16, u16)>,
    /// Palette indices for the colour depth the cells are written in.
    quantizer: Quantizer,
    /// The terminal cell (column, row) where the grid's top-left cell is shown.
    origin: (u16, u16),
}

impl Default for Screen {
    fn default() -> Self {
        Self::new()
    }
}

/// At most this many unchanged cells are considered for rewriting instead of skipping.
const MAX_REWRITE: u16 = 8;

impl Screen {
    /// A truecolor screen whose contents are unknown: the first frame repaints it whole.
    pub fn new() -> Self {
        Self::with_depth(ColorDepth::TrueColor)
    }

    /// A screen written in `depth`'s colour codes.
    pub fn with_depth(depth: ColorDepth) -> Self {
        Screen {
            shown: CellGrid::new(0, 0),
            known: false,
            scratch: Vec::new(),
            scratch_frame: Vec::new(),
            changed: Vec::new(),
            planned: Vec::new(),
            planned_other: Vec::new(),
            planned_size: None,
            quantizer: Quantizer::new(depth),
            origin: (0, 0),
        }
    }

    /// Shows the grid with its top-left cell at terminal column `col`, row `row` (both
    /// from 0) instead of the terminal's corner, leaving the cells around it alone: a
    /// live picture under a header or beside a panel. A new origin repaints the grid.
    pub fn set_origin(&mut self, col: u16, row: u16) {
        if self.origin != (col, row) {
            self.origin = (col, row);
            self.known = false;
        }
    }

    /// The terminal cell where the grid's top-left cell is shown.
    pub fn origin(&self) -> (u16, u16) {
        self.origin
    }

    /// Moves the cursor from grid cell `from` (`None`: unknown) to grid cell (`row`,
    /// `col`), in terminal coordinates, so that a carriage return and an absolute move
    /// land where the grid is.
    fn move_to(&self, out: &mut Vec<u8>, from: Option<(u16, u16)>, row: u16, col: u16) {
        let (ox, oy) = self.origin;
        let at = |r: u16, c: u16| (r.saturating_add(oy), c.saturating_add(ox));
        let (r, c) = at(row, col);
        move_cursor(out, from.map(|(fr, fc)| at(fr, fc)), r, c);
    }

    /// Forgets what the terminal shows (after a resize, Ctrl-L, a suspend): the next frame repaints every cell.
    pub fn invalidate(&mut self) {
        self.known = false;
    }

    /// What the terminal is taken to show.
    pub fn shown(&self) -> &CellGrid {
        &self.shown
    }

    /// Appends to `out` the bytes that turn the terminal from what it shows into `next`
    /// (within `quality`), takes them as written, and returns how many were appended:
    /// none at all when nothing changed. [`Screen::plan`] and [`Screen::commit`] in one.
    pub fn draw(&mut self, next: &CellGrid, quality: Quality, out: &mut Vec<u8>) -> usize {
        let n = self.plan(next, quality, out);
        self.commit();
        n
    }

    /// Appends to `out` the bytes that turn the terminal from what it shows into `next`
    /// within `quality`, and returns how many were appended; the screen is unchanged
    /// until [`Screen::commit`], so a caller may plan the same frame at several
    /// qualities and write the one that fits.
    ///
    /// A cell is left alone while what is shown is within `quality.tolerance` per
    /// channel of it (it is always compared with what is on screen, so the error never
    /// grows past the tolerance) or `quality.reuse`, whichever is larger.
    /// A full repaint (first frame, new size, after [`Screen::invalidate`]) writes every
    /// cell and never clears the screen. Otherwise the changed cells are written in
    /// whichever order costs fewer bytes: row by row, or grouped by colours (each pair of
    /// colours set once, the cursor moved from cell to cell), which wins when a moving
    /// model repaints large faces whose colours change a little every frame.
    pub fn plan(&mut self, next: &CellGrid, quality: Quality, out: &mut Vec<u8>) -> usize {
        let start = out.len();
        let full =
            !self.known || self.shown.cols() != next.cols() || self.shown.rows() != next.rows();
        self.planned.clear();
        self.planned_size = full.then(|| (next.cols(), next.rows()));
        let alike = quality.max_error();
        self.changed.clear();
        for r in 0..next.rows() {
            let row = next.row(r);
            if full {
                // Every cell, in screen order: no colour groups needed.
                self.changed
                    .extend((0..row.len() as u16).map(|c| (0, r, c)));
                continue;
            }
            for (c, (cell, shown)) in row.iter().zip(self.shown.row(r)).enumerate() {
                if !cell.within(*shown, alike) {
                    self.changed.push((group_key(cell), r, c as u16));
                }
            }
        }
        if !self.changed.is_empty() {
            self.write(next, full, quality.reuse, out);
        }
        out.len() - start
    }

    /// Takes the bytes of the last [`Screen::plan`] as written: the screen now shows them.
    pub fn commit(&mut self) {
        if let Some((cols, rows)) = self.planned_size.take() {
            self.shown.resize(cols, rows);
        }
        for &(r, c, cell) in &self.planned {
            self.shown.set(c, r, cell);
        }
        self.planned.clear();
        self.known = true;
    }

    /// The bytes of the changed cells, in the shorter of the two orders, with what they
    /// leave on screen in `planned`.
    fn write(&mut self, target: &CellGrid, full: bool, reuse: u8, out: &mut Vec<u8>) {
        // Synchronized update, cursor hidden; colours from a known state.
        out.extend_from_slice(b"\x1b[?2026h\x1b[?25l");
        if full {
            out.extend_from_slice(b"\x1b[0m");
        }
        let body = out.len();
        self.write_rows(target, reuse, out);
        if !full {
            let rows_len = out.len() - body;
            self.scratch_frame.clear();
            let mut grouped = std::mem::take(&mut self.scratch_frame);
            self.write_grouped(target, reuse, &mut grouped);
            if grouped.len() < rows_len {
                out.truncate(body);
                out.extend_from_slice(&grouped);
                std::mem::swap(&mut self.planned, &mut self.planned_other);
            }
            self.scratch_frame = grouped;
        }
        out.extend_from_slice(b"\x1b[?2026l");
    }

    /// The changed cells row by row, into `planned`; short unchanged runs between them
    /// are rewritten when that is shorter than jumping over them.
    fn write_rows(&mut self, target: &CellGrid, reuse: u8, out: &mut Vec<u8>) {
        let mut pen = Pen::default();
        let mut cursor: Option<(u16, u16)> = None;
        let mut gap = [Cell::BLANK; MAX_REWRITE as usize];
        for i in 0..self.changed.len() {
            let (_, r, c) = self.changed[i];
            match cursor {
                Some((row, at)) if row == r && at == c => {}
                Some((row, at)) if row == r && at < c && c - at <= MAX_REWRITE => {
                    self.scratch.clear();
                    let mut trial = pen;
                    for (k, shown) in (at..c).zip(gap.iter_mut()) {
                        *shown = trial.cell_within(
                            &mut self.scratch,
                            target.get(k, r),
                            reuse,
                            &mut self.quantizer,
                        );
                    }
                    let jump = 3 + if c - at > 1 {
                        digits((c - at) as u32)
                    } else {
                        0
                    };
                    if self.scratch.len() < jump {
                        out.extend_from_slice(&self.scratch);
                        pen = trial;
                        self.planned
                            .extend((at..c).zip(gap).map(|(k, cell)| (r, k, cell)));
                    } else {
                        cursor_forward(out, c - at);
                    }
                }
                _ => self.move_to(out, cursor, r, c),
            }
            let shown = pen.cell_within(out, target.get(c, r), reuse, &mut self.quantizer);
            self.planned.push((r, c, shown));
            // After the last column the cursor waits to wrap: its position is not to be trusted.
            cursor = (c + 1 < target.cols()).then_some((r, c + 1));
        }
        pen.reset(out);
    }

    /// The changed cells grouped by the colours they need, each group row by row, into
    /// `planned_other`.
    fn write_grouped(&mut self, target: &CellGrid, reuse: u8, out: &mut Vec<u8>) {
        self.changed.sort_unstable();
        self.planned_other.clear();
        let mut pen = Pen::default();
        let mut cursor: Option<(u16, u16)> = None;
        for &(_, r, c) in &self.changed {
            if cursor != Some((r, c)) {
                self.move_to(out, cursor, r, c);
            }
            let shown = pen.cell_within(out, target.get(c, r), reuse, &mut self.quantizer);
            self.planned_other.push((r, c, shown));
            cursor = (c + 1 < target.cols()).then_some((r, c + 1));
        }
        pen.reset(out);
        // Back to screen order for the caller.
        self.changed.sort_unstable_by_key(|&(_, r, c)| (r, c));
    }
}

/// Cells that need the same colours set share a key: a pair of colours (in either
/// order, since a glyph and its inverse trade them), or one colour as foreground or as
/// background, or none.
fn group_key(cell: &Cell) -> u64 {
    const NONE: u64 = 1 << 24;
    let k = |c: Option<Rgb>| {
        c.map_or(NONE, |c| {
            (c.r as u64) << 16 | (c.g as u64) << 8 | c.b as u64
        })
    };
    let (a, b) = match *cell {
        Cell::Glyph {
            fg: Some(f),
            bg: Some(b),
            ..
        } => {
            let (f, b) = (k(Some(f)), k(Some(b)));
            (f.min(b), f.max(b))
        }
        Cell::Glyph { fg, bg, .. } => (k(fg), k(bg)),
        Cell::Char { fg, .. } => (k(fg), NONE),
    };
    a << 25 | b
}

/// Moves the cursor from `from` (`None`: unknown) to (`row`, `col`) in the fewest bytes:
/// an absolute `ESC[r;cH`, or relative steps: line feeds (`\n`, which in raw mode keeps
/// the column, and never scrolls here since the target row is on screen) or `ESC[nB`
/// down, `ESC[nA` up, then `ESC[nC` right, backspaces or `ESC[nD` left, or a carriage
/// return and `ESC[nC`.
fn move_cursor(out: &mut Vec<u8>, from: Option<(u16, u16)>, row: u16, col: u16) {
    let param = |n: u16| if n > 1 { digits(n as u32) } else { 0 };
    let absolute = 3
        + digits(row as u32 + 1)
        + if col > 0 {
            1 + digits(col as u32 + 1)
        } else {
            0
        };
    let Some((r0, c0)) = from else {
        return cursor_to(out, col, row);
    };
    let vertical = match row.cmp(&r0) {
        std::cmp::Ordering::Equal => 0,
        std::cmp::Ordering::Greater => ((row - r0) as usize).min(3 + param(row - r0)),
        std::cmp::Ordering::Less => 3 + param(r0 - row),
    };
    let right = |from: u16| if col > from { 3 + param(col - from) } else { 0 };
    let horizontal_keep = if col >= c0 {
        right(c0)
    } else {
        ((c0 - col) as usize).min(3 + param(c0 - col))
    };
    let horizontal_cr = 1 + right(0);
    if vertical + horizontal_keep.min(horizontal_cr) >= absolute {
        return cursor_to(out, col, row);
    }
    match row.cmp(&r0) {
        std::cmp::Ordering::Equal => {}
        std::cmp::Ordering::Greater => steps_or_csi(out, row - r0, b'\n', b'B'),
        std::cmp::Ordering::Less => csi(out, r0 - row, b'A'),
    }
    if horizontal_cr < horizontal_keep {
        out.push(b'\r');
        if col > 0 {
            csi(out, col, b'C');
        }
    } else if col > c0 {
        csi(out, col - c0, b'C');
    } else if col < c0 {
        steps_or_csi(out, c0 - col, 0x08, b'D');
    }
}

/// n single-byte steps (line feeds, backspaces), or `ESC[n<op>` when that is shorter.
fn steps_or_csi(out: &mut Vec<u8>, n: u16, step: u8, op: u8) {
    let csi_len = 3 + if n > 1 { digits(n as u32) } else { 0 };
    if n as usize <= csi_len {
        out.extend(std::iter::repeat_n(step, n as usize));
    } else {
        csi(out, n, op);
    }
}

/// `ESC[nX` with the count left out when it is one.
fn csi(out: &mut Vec<u8>, n: u16, op: u8) {
    out.extend_from_slice(b"\x1b[");
    if n > 1 {
        push_num(out, n as u32);
    }
    out.push(op);
}

/// `ESC[nC`: n columns right (`ESC[C` for one).
fn cursor_forward(out: &mut Vec<u8>, n: u16) {
    out.extend_from_slice(b"\x1b[");
    if n > 1 {
        push_num(out, n as u32);
    }
    out.push(b'C');
}

/// `ESC[row;colH` (1-based), `ESC[rowH` for the first column.
fn cursor_to(out: &mut Vec<u8>, col: u16, row: u16) {
    out.extend_from_slice(b"\x1b[");
    push_num(out, row as u32 + 1);
    if col > 0 {
        out.push(b';');
        push_num(out, col as u32 + 1);
    }
    out.push(b'H');
}

fn digits(mut n: u32) -> usize {
    let mut d = 1;
    while n >= 10 {
        n /= 10;
        d += 1;
    }
    d
}

fn push_num(out: &mut Vec<u8>, n: u32) {
    let mut buf = [0u8; 10];
    let mut i = buf.len();
    let mut n = n;
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[i..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Rgb = Rgb::new(200, 10, 10);
    const B: Rgb = Rgb::new(10, 200, 10);

    fn grid(cells: &[Cell], cols: u16) -> CellGrid {
        let mut g = CellGrid::new(cols, (cells.len() / cols as usize) as u16);
        for (i, &c) in cells.iter().enumerate() {
            g.set(i as u16 % cols, i as u16 / cols, c);
        }
        g
    }

    #[test]
    fn the_first_frame_paints_every_cell_then_an_unchanged_frame_is_empty() {
        let g = grid(
            &[
                Cell::pixels(Some(A), None),
                Cell::BLANK,
                Cell::text('x'),
                Cell::pixels(Some(B), Some(B)),
            ],
            2,
        );
        let mut s = Screen::new();
        let mut out = Vec::new();
        s.draw(&g, Quality::EXACT, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[0m\x1b[1H\x1b[38;2;200;10;10m▀ \x1b[2H\x1b[0mx\x1b[48;2;10;200;10m \x1b[0m\x1b[?2026l"
        );
        let mut again = Vec::new();
        assert_eq!(s.draw(&g, Quality::EXACT, &mut again), 0);
        assert!(again.is_empty());
    }

    /// Regression: the screen took its grid for the whole terminal, so a live picture
    /// could not sit under a header. At an origin, every move lands inside the grid: an
    /// absolute one offset, a carriage return followed by the origin's columns.
    #[test]
    fn a_grid_at_an_origin_is_drawn_there() {
        let g = grid(
            &[
                Cell::pixels(Some(A), None),
                Cell::BLANK,
                Cell::text('x'),
                Cell::pixels(Some(B), Some(B)),
            ],
            2,
        );
        let mut s = Screen::new();
        s.set_origin(4, 2);
        let mut out = Vec::new();
        s.draw(&g, Quality::EXACT, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[0m\x1b[3;5H\x1b[38;2;200;10;10m▀ \x1b[4;5H\x1b[0mx\x1b[48;2;10;200;10m \x1b[0m\x1b[?2026l"
        );
        // The same origin again changes nothing; a new one repaints.
        s.set_origin(4, 2);
        assert_eq!(s.draw(&g, Quality::EXACT, &mut Vec::new()), 0);
        s.set_origin(0, 0);
        assert!(s.draw(&g, Quality::EXACT, &mut Vec::new()) > 0);
    }

    #[test]
    fn only_changed_cells_are_written_with_the_cursor_moved_to_them() {
        let blank = CellGrid::new(40, 3);
        let mut s = Screen::new();
        s.draw(&blank, Quality::EXACT, &mut Vec::new());
        let mut g = blank.clone();
        g.set(30, 1, Cell::pixels(Some(A), None));
        let mut out = Vec::new();
        s.draw(&g, Quality::EXACT, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[2;31H\x1b[38;2;200;10;10m▀\x1b[0m\x1b[?2026l"
        );
    }

    #[test]
    fn a_short_unchanged_gap_is_rewritten_when_cheaper_than_a_jump() {
        let mut s = Screen::new();
        s.draw(&CellGrid::new(10, 1), Quality::EXACT, &mut Vec::new());
        let mut g = CellGrid::new(10, 1);
        g.set(0, 0, Cell::text('a'));
        g.set(2, 0, Cell::text('b'));
        let mut out = Vec::new();
        s.draw(&g, Quality::EXACT, &mut out);
        // The blank between them costs one byte; a jump (ESC[C) costs three.
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[1Ha b\x1b[?2026l"
        );
    }

    #[test]
    fn tolerance_leaves_near_colours_alone_and_compares_with_what_is_shown() {
        let mut s = Screen::new();
        let at = |v: u8| grid(&[Cell::pixels(Some(Rgb::new(v, v, v)), None)], 1);
        s.draw(&at(100), Quality::EXACT, &mut Vec::new());
        assert_eq!(s.draw(&at(103), Quality::within(3), &mut Vec::new()), 0);
        assert_eq!(s.shown().get(0, 0), at(100).get(0, 0));
        // 106 is 6 away from the 100 on screen: redrawn.
        assert_ne!(s.draw(&at(106), Quality::within(3), &mut Vec::new()), 0);
        assert_eq!(s.shown().get(0, 0), at(106).get(0, 0));
    }

    #[test]
    fn a_new_size_or_invalidate_repaints_everything() {
        let mut s = Screen::new();
        s.draw(&CellGrid::new(4, 2), Quality::EXACT, &mut Vec::new());
        assert!(s.draw(&CellGrid::new(5, 2), Quality::EXACT, &mut Vec::new()) > 0);
        s.invalidate();
        let mut out = Vec::new();
        s.draw(&CellGrid::new(5, 2), Quality::EXACT, &mut out);
        assert_eq!(String::from_utf8(out).unwrap().matches(' ').count(), 10);
    }

    /// A row of a smooth gradient, one level a cell: exact, every cell sets its colour;
    /// with colours reused within 4, one SGR serves a run of cells.
    #[test]
    fn a_gradient_costs_one_colour_a_run_when_colours_are_reused() {
        let mut g = CellGrid::new(40, 1);
        for c in 0..40u16 {
            let v = 100 + c as u8;
            g.set(
                c,
                0,
                Cell::pixels(Some(Rgb::new(v, v, 50)), Some(Rgb::new(v, v, 52))),
            );
        }
        let sgrs = |quality| {
            let mut out = Vec::new();
            Screen::new().draw(&g, quality, &mut out);
            String::from_utf8(out).unwrap().matches("\x1b[4").count()
        };
        assert_eq!(sgrs(Quality::EXACT), 40);
        let reused = Quality {
            tolerance: 0,
            reuse: 4,
        };
        // Each colour serves the cells up to 4 levels on: five of them a run.
        assert_eq!(sgrs(reused), 8);
    }

    /// Planning leaves the screen as it was until the plan is committed, so a frame can
    /// be tried at several qualities; the last plan is the one taken.
    #[test]
    fn a_plan_changes_nothing_until_it_is_committed() {
        let mut s = Screen::new();
        let blank = CellGrid::new(3, 1);
        s.draw(&blank, Quality::EXACT, &mut Vec::new());
        let mut g = blank.clone();
        g.set(1, 0, Cell::pixels(Some(A), Some(Rgb::new(201, 10, 10))));
        let mut out = Vec::new();
        let exact = s.plan(&g, Quality::EXACT, &mut out);
        assert_eq!(s.shown(), &blank);
        out.clear();
        let near = s.plan(
            &g,
            Quality {
                tolerance: 0,
                reuse: 2,
            },
            &mut out,
        );
        assert!(near < exact, "{near} {exact}");
        s.commit();
        // One colour for both halves: a space on the mean of the two.
        assert_eq!(
            s.shown().get(1, 0),
            Cell::pixels(Some(Rgb::new(201, 10, 10)), Some(Rgb::new(201, 10, 10)))
        );
        assert_eq!(s.draw(&g, Quality::within(1), &mut Vec::new()), 0);
    }

    #[test]
    fn numbers_and_moves() {
        let mut v = Vec::new();
        push_num(&mut v, 0);
        push_num(&mut v, 4096);
        assert_eq!(v, b"04096");
        assert_eq!((digits(9), digits(10), digits(4096)), (1, 2, 4));
        let mut v = Vec::new();
        cursor_forward(&mut v, 1);
        cursor_forward(&mut v, 12);
        cursor_to(&mut v, 0, 0);
        cursor_to(&mut v, 4, 9);
        assert_eq!(v, b"\x1b[C\x1b[12C\x1b[1H\x1b[10;5H");
    }
}
