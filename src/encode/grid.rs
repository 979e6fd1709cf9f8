//! A grid of cells: a rendered frame plus whatever is drawn over it (a status line,
//! a help box).

use super::cell::Cell;
use super::encoder::Encoding;
use crate::framebuffer::Framebuffer;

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

    /// The cells of one row, left to right; empty outside the grid.
    pub(crate) fn row(&self, row: u16) -> &[Cell] {
        let w = self.cols as usize;
        let start = row as usize * w;
        self.cells.get(start..start + w).unwrap_or(&[])
    }

    /// Sets the cell at (col, row); ignored outside the grid.
    pub fn set(&mut self, col: u16, row: u16, cell: Cell) {
        if col < self.cols && row < self.rows {
            self.cells[row as usize * self.cols as usize + col as usize] = cell;
        }
    }

    /// Fills the rows from `first_row` down with the cells of `fb` as `encoding` makes
    /// them, clipped to the grid.
    pub fn put_frame(&mut self, fb: &Framebuffer, first_row: u16, encoding: &mut Encoding) {
        self.put_frame_at(fb, 0, first_row, encoding);
    }

    /// Fills the cells from (`col`, `row`) rightwards and down with the cells of `fb` as
    /// `encoding` makes them, clipped to the grid: a tile of a larger picture.
    pub fn put_frame_at(&mut self, fb: &Framebuffer, col: u16, row: u16, encoding: &mut Encoding) {
        let (w, h) = encoding.glyphs().cell_size();
        let rows = fb
            .height()
            .div_ceil(h)
            .min(self.rows.saturating_sub(row) as u32);
        let cols = fb
            .width()
            .div_ceil(w)
            .min(self.cols.saturating_sub(col) as u32);
        for r in 0..rows {
            let lines = encoding.lines(fb, r);
            for c in 0..cols {
                let cell = encoding.cell_in(&lines, c, r);
                self.set(col + c as u16, row + r as u16, cell);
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
            self.set(c as u16, row, Cell::text(ch));
        }
    }
}
