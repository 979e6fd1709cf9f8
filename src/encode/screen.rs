//! Frames for a live terminal: a grid of cells, and a screen model that writes only
//! the cells that changed since the last frame.
//!
//! Each frame is one burst of bytes wrapped in synchronized output (`ESC[?2026h` …
//! `ESC[?2026l`), so terminals that know it never show half a frame and others ignore it.
//! Inside, the cursor jumps over runs of unchanged cells (`ESC[nC`, `ESC[r;cH`), or
//! rewrites a short unchanged run when that costs fewer bytes, and colours change with
//! the same minimal SGR as the one-frame encoder. A frame that changes nothing is empty.

use super::ansi::Pen;
use crate::framebuffer::{Framebuffer, Rgb};

/// One character cell of a live frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    /// Two pixels, top over bottom, shown as a half block; `None` is the terminal's background.
    Pixels(Option<Rgb>, Option<Rgb>),
    /// A character of text (a status line, a help box) in the terminal's default colours.
    Text(char),
}

impl Cell {
    /// A cell of terminal background.
    pub const BLANK: Cell = Cell::Pixels(None, None);

    /// Whether `self` shows the same as `other` up to `tolerance` per colour channel.
    pub fn within(self, other: Cell, tolerance: u8) -> bool {
        let near = |a: Option<Rgb>, b: Option<Rgb>| match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.r.abs_diff(b.r) <= tolerance
                    && a.g.abs_diff(b.g) <= tolerance
                    && a.b.abs_diff(b.b) <= tolerance
            }
            _ => false,
        };
        match (self, other) {
            (Cell::Pixels(t1, b1), Cell::Pixels(t2, b2)) => near(t1, t2) && near(b1, b2),
            (Cell::Text(a), Cell::Text(b)) => a == b,
            _ => false,
        }
    }

    fn write(self, pen: &mut Pen, out: &mut Vec<u8>) {
        match self {
            Cell::Pixels(top, bottom) => pen.cell(out, top, bottom),
            Cell::Text(ch) => pen.text(out, ch),
        }
    }
}

/// A `cols × rows` grid of cells: a rendered frame plus whatever is drawn over it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CellGrid {
    cols: u16,
    rows: u16,
    cells: Vec<Cell>,
}

impl CellGrid {
    /// A grid of blank cells.
    pub fn new(cols: u16, rows: u16) -> Self {
        CellGrid {
            cols,
            rows,
            cells: vec![Cell::BLANK; cols as usize * rows as usize],
        }
    }

    /// Changes the size (keeping the allocation where it can) and blanks every cell.
    pub fn resize(&mut self, cols: u16, rows: u16) {
        self.cols = cols;
        self.rows = rows;
        self.cells.clear();
        self.cells
            .resize(cols as usize * rows as usize, Cell::BLANK);
    }

    /// Columns.
    pub fn cols(&self) -> u16 {
        self.cols
    }

    /// Rows.
    pub fn rows(&self) -> u16 {
        self.rows
    }

    /// The cell at (col, row); blank outside the grid.
    pub fn get(&self, col: u16, row: u16) -> Cell {
        if col < self.cols && row < self.rows {
            self.cells[row as usize * self.cols as usize + col as usize]
        } else {
            Cell::BLANK
        }
    }

    /// Sets the cell at (col, row); ignored outside the grid.
    pub fn set(&mut self, col: u16, row: u16, cell: Cell) {
        if col < self.cols && row < self.rows {
            self.cells[row as usize * self.cols as usize + col as usize] = cell;
        }
    }

    /// Fills the rows from `first_row` down with the framebuffer's pixels, two pixel rows
    /// per cell row (cell (c, r) shows pixels (c, 2r) over (c, 2r + 1)), clipped to the grid.
    pub fn put_frame(&mut self, fb: &Framebuffer, first_row: u16) {
        let rows = (fb.height().div_ceil(2)).min(self.rows.saturating_sub(first_row) as u32);
        let cols = fb.width().min(self.cols as u32);
        for r in 0..rows {
            for c in 0..cols {
                let cell = Cell::Pixels(fb.pixel(c, 2 * r), fb.pixel(c, 2 * r + 1));
                self.set(c as u16, first_row + r as u16, cell);
            }
        }
    }

    /// Writes `text` from (col, row) rightwards, one character per cell, clipped to the grid.
    pub fn put_text(&mut self, col: u16, row: u16, text: &str) {
        for (k, ch) in text.chars().enumerate() {
            let c = col as usize + k;
            if c >= self.cols as usize {
                break;
            }
            self.set(c as u16, row, Cell::Text(ch));
        }
    }
}

/// What the terminal shows, cell by cell, so that each frame writes only what changed.
#[derive(Clone, Debug)]
pub struct Screen {
    shown: CellGrid,
    /// False until the first frame, and after [`Screen::invalidate`]: repaint everything.
    known: bool,
    scratch: Vec<u8>,
}

impl Default for Screen {
    fn default() -> Self {
        Self::new()
    }
}

/// At most this many unchanged cells are considered for rewriting instead of skipping.
const MAX_REWRITE: u16 = 8;

impl Screen {
    /// A screen whose contents are unknown: the first frame repaints it whole.
    pub fn new() -> Self {
        Screen {
            shown: CellGrid::new(0, 0),
            known: false,
            scratch: Vec::new(),
        }
    }

    /// Forgets what the terminal shows (after a resize, Ctrl-L, a suspend): the next frame repaints every cell.
    pub fn invalidate(&mut self) {
        self.known = false;
    }

    /// What the terminal is taken to show.
    pub fn shown(&self) -> &CellGrid {
        &self.shown
    }

    /// Appends to `out` the bytes that turn the terminal from what it shows into `next`,
    /// and returns how many were appended: none at all when nothing changed.
    ///
    /// A cell within `tolerance` per channel of what is on screen is left alone; it is
    /// always compared with what is on screen, so the error never grows past `tolerance`.
    /// A full repaint (first frame, new size, after [`Screen::invalidate`]) writes every
    /// cell and never clears the screen.
    pub fn draw(&mut self, next: &CellGrid, tolerance: u8, out: &mut Vec<u8>) -> usize {
        let start = out.len();
        let full = !self.known || self.shown.cols != next.cols || self.shown.rows != next.rows;
        if full {
            self.shown.resize(next.cols, next.rows);
        }
        let mut pen = Pen::default();
        let mut began = false;
        for r in 0..next.rows {
            // Where the cursor is on this row, if known: just after the last cell written.
            let mut cursor: Option<u16> = None;
            for c in 0..next.cols {
                let cell = next.get(c, r);
                if !full && cell.within(self.shown.get(c, r), tolerance) {
                    continue;
                }
                if !began {
                    began = true;
                    // Synchronized update, cursor hidden; colours from a known state.
                    out.extend_from_slice(b"\x1b[?2026h\x1b[?25l");
                    if full {
                        out.extend_from_slice(b"\x1b[0m");
                    }
                }
                match cursor {
                    Some(at) if at == c => {}
                    Some(at) if at < c && c - at <= MAX_REWRITE => {
                        // Rewrite the unchanged run if that is shorter than jumping over it.
                        self.scratch.clear();
                        let mut trial = pen;
                        for k in at..c {
                            next.get(k, r).write(&mut trial, &mut self.scratch);
                        }
                        let jump = 3 + if c - at > 1 {
                            digits((c - at) as u32)
                        } else {
                            0
                        };
                        if self.scratch.len() < jump {
                            out.extend_from_slice(&self.scratch);
                            pen = trial;
                            for k in at..c {
                                self.shown.set(k, r, next.get(k, r));
                            }
                        } else {
                            cursor_forward(out, c - at);
                        }
                    }
                    Some(at) if at < c => cursor_forward(out, c - at),
                    _ => cursor_to(out, c, r),
                }
                cell.write(&mut pen, out);
                self.shown.set(c, r, cell);
                // After the last column the cursor waits to wrap: its position is not to be trusted.
                cursor = if c + 1 < next.cols { Some(c + 1) } else { None };
            }
        }
        if began {
            pen.reset(out);
            out.extend_from_slice(b"\x1b[?2026l");
        }
        self.known = true;
        out.len() - start
    }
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
                Cell::Pixels(Some(A), None),
                Cell::BLANK,
                Cell::Text('x'),
                Cell::Pixels(Some(B), Some(B)),
            ],
            2,
        );
        let mut s = Screen::new();
        let mut out = Vec::new();
        s.draw(&g, 0, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[0m\x1b[1H\x1b[38;2;200;10;10m▀ \x1b[2H\x1b[0mx\x1b[48;2;10;200;10m \x1b[0m\x1b[?2026l"
        );
        let mut again = Vec::new();
        assert_eq!(s.draw(&g, 0, &mut again), 0);
        assert!(again.is_empty());
    }

    #[test]
    fn only_changed_cells_are_written_with_the_cursor_moved_to_them() {
        let blank = CellGrid::new(40, 3);
        let mut s = Screen::new();
        s.draw(&blank, 0, &mut Vec::new());
        let mut g = blank.clone();
        g.set(30, 1, Cell::Pixels(Some(A), None));
        let mut out = Vec::new();
        s.draw(&g, 0, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[2;31H\x1b[38;2;200;10;10m▀\x1b[0m\x1b[?2026l"
        );
    }

    #[test]
    fn a_short_unchanged_gap_is_rewritten_when_cheaper_than_a_jump() {
        let mut s = Screen::new();
        s.draw(&CellGrid::new(10, 1), 0, &mut Vec::new());
        let mut g = CellGrid::new(10, 1);
        g.set(0, 0, Cell::Text('a'));
        g.set(2, 0, Cell::Text('b'));
        let mut out = Vec::new();
        s.draw(&g, 0, &mut out);
        // The blank between them costs one byte; a jump (ESC[C) costs three.
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\x1b[?2026h\x1b[?25l\x1b[1Ha b\x1b[?2026l"
        );
    }

    #[test]
    fn tolerance_leaves_near_colours_alone_and_compares_with_what_is_shown() {
        let mut s = Screen::new();
        let at = |v: u8| grid(&[Cell::Pixels(Some(Rgb::new(v, v, v)), None)], 1);
        s.draw(&at(100), 0, &mut Vec::new());
        assert_eq!(s.draw(&at(103), 3, &mut Vec::new()), 0);
        assert_eq!(s.shown().get(0, 0), at(100).get(0, 0));
        // 106 is 6 away from the 100 on screen: redrawn.
        assert_ne!(s.draw(&at(106), 3, &mut Vec::new()), 0);
        assert_eq!(s.shown().get(0, 0), at(106).get(0, 0));
    }

    #[test]
    fn a_new_size_or_invalidate_repaints_everything() {
        let mut s = Screen::new();
        s.draw(&CellGrid::new(4, 2), 0, &mut Vec::new());
        assert!(s.draw(&CellGrid::new(5, 2), 0, &mut Vec::new()) > 0);
        s.invalidate();
        let mut out = Vec::new();
        s.draw(&CellGrid::new(5, 2), 0, &mut out);
        assert_eq!(String::from_utf8(out).unwrap().matches(' ').count(), 10);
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
