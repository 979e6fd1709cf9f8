//! A contact sheet: several models in one frame, a grid of tiles at a common view, each
//! with its file name beneath it. A model that cannot be read shows its error in its
//! tile, and the others still render.

use tty3d::{CellGrid, Encoding, Framebuffer, Renderer};

use crate::cli::{Motion, Settings};

/// Where the tiles go: `per_row` tiles across, each `cols × rows` cells (its picture
/// `cols − 1` wide, a column's gap to its right, and `rows − 1` tall over its name).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Tiles in a row.
    pub per_row: u32,
    /// Cells across a tile, its gap included.
    pub cols: u32,
    /// Rows of a tile, its name's row included.
    pub rows: u32,
}

impl Layout {
    /// The grid for `n` tiles on `cols × rows` cells whose pictures are the largest
    /// squares (in pixels of `cell_aspect`-tall cells) it allows; `None` when they do not
    /// fit at 4 × 2 cells each.
    pub fn new(n: u32, cols: u32, rows: u32, cell_aspect: f32) -> Option<Layout> {
        let mut best: Option<(f32, Layout)> = None;
        for per_row in 1..=n.max(1) {
            let tile_rows = n.div_ceil(per_row);
            let (w, h) = (cols / per_row, rows / tile_rows);
            if w < 4 || h < 2 {
                continue;
            }
            // The side of the largest square picture, in cell widths.
            let side = ((w - 1) as f32).min((h - 1) as f32 * cell_aspect);
            if best.is_none_or(|(s, _)| side > s) {
                best = Some((
                    side,
                    Layout {
                        per_row,
                        cols: w,
                        rows: h,
                    },
                ));
            }
        }
        best.map(|(_, l)| l)
    }

    /// The top-left cell of tile `k`.
    pub fn origin(&self, k: u32) -> (u32, u32) {
        (
            (k % self.per_row) * self.cols,
            (k / self.per_row) * self.rows,
        )
    }
}

/// The name shown under a tile: the file's name (or the built-in's), cut to `width`
/// characters with `…`, centred in them.
pub fn tile_name(spec: &std::ffi::OsStr, width: usize) -> String {
    let path = std::path::Path::new(spec);
    let name = path
        .file_name()
        .map_or_else(|| spec.to_string_lossy(), |n| n.to_string_lossy())
        .into_owned();
    let chars: Vec<char> = name.chars().collect();
    let shown: String = if chars.len() > width {
        chars[..width.saturating_sub(1)].iter().collect::<String>() + "…"
    } else {
        name
    };
    let pad = width.saturating_sub(shown.chars().count()) / 2;
    format!("{}{shown}", " ".repeat(pad))
}

/// Draws every model of `specs`, as `load` reads and prepares it, into its tile of
/// `grid`; returns the errors of those that could not be read (each also shown in its
/// tile).
pub fn draw(
    specs: &[&std::ffi::OsStr],
    settings: &Settings,
    layout: Layout,
    grid: &mut CellGrid,
    encoding: &mut Encoding,
    load: &mut dyn FnMut(&std::ffi::OsStr) -> Result<tty3d::Mesh, tty3d::LoadError>,
) -> Vec<String> {
    let mut errors = Vec::new();
    let mut renderer = Renderer::new();
    let (pic_cols, pic_rows) = (layout.cols - 1, layout.rows - 1);
    let pixels = encoding.pixels_for(pic_cols, pic_rows);
    let mut fb = Framebuffer::new(pixels.0, pixels.1);
    let up = tty3d::UpAxis::from(settings.args.up).to_world();
    for (k, &spec) in specs.iter().enumerate() {
        let (c0, r0) = layout.origin(k as u32);
        match load(spec) {
            Ok(mesh) => {
                let camera = settings.camera(&mesh, pixels, Motion::Still);
                // One frame per model: culling would not pay for finding the closed parts.
                let options = settings
                    .one_frame_options()
                    .with_culling(tty3d::Culling::Off);
                renderer.render_scene(&[(&mesh, up)], &camera, &options, &mut fb);
                grid.put_frame_at(&fb, c0 as u16, r0 as u16, encoding);
            }
            Err(e) => {
                // With its cause: "cannot read the file: No such file or directory".
                let message = format!("{:#}", anyhow::Error::new(e));
                put_wrapped(grid, c0, r0, pic_cols, pic_rows, &message);
                errors.push(message);
            }
        }
        grid.put_text(
            c0 as u16,
            (r0 + pic_rows) as u16,
            &tile_name(spec, pic_cols as usize),
        );
    }
    errors
}

/// `text` in the `cols × rows` cells from (col, row), broken at spaces (or anywhere, for
/// a word longer than a line), cut off at the last row.
fn put_wrapped(grid: &mut CellGrid, col: u32, row: u32, cols: u32, rows: u32, text: &str) {
    let width = cols.max(1) as usize;
    // The lines before the one being filled, and that one.
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let mut word: Vec<char> = word.chars().collect();
        loop {
            let used = line.chars().count();
            let room = width.saturating_sub(used + usize::from(used > 0));
            if word.len() <= room {
                if used > 0 {
                    line.push(' ');
                }
                line.extend(word.iter());
                break;
            }
            if used == 0 {
                // Longer than a whole line: cut it.
                line.extend(word[..width].iter());
                word.drain(..width);
            }
            lines.push(std::mem::take(&mut line));
        }
    }
    lines.push(line);
    for (k, line) in lines.iter().take(rows as usize).enumerate() {
        grid.put_text(col as u16, (row + k as u32) as u16, line);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_are_as_large_and_square_as_the_sheet_allows() {
        // Three models on 120x30 half-block cells: three across, each 40 × 30.
        assert_eq!(
            Layout::new(3, 120, 30, 2.0),
            Some(Layout {
                per_row: 3,
                cols: 40,
                rows: 30
            })
        );
        // Six on 80x40: three across, two down (26 × 20 each).
        assert_eq!(
            Layout::new(6, 80, 40, 2.0),
            Some(Layout {
                per_row: 3,
                cols: 26,
                rows: 20
            })
        );
        assert_eq!(Layout::new(50, 20, 5, 2.0), None);
        let l = Layout::new(6, 80, 40, 2.0).unwrap();
        assert_eq!(l.origin(4), (26, 20));
    }

    /// A word that ends a line exactly left no room (and the count went below zero).
    #[test]
    fn errors_wrap_into_their_tile() {
        let mut grid = CellGrid::new(10, 4);
        put_wrapped(
            &mut grid,
            0,
            0,
            10,
            3,
            "0123456789 abc averyveryverylongword end",
        );
        let row = |r: u16| (0..10).map(|c| grid.get(c, r)).collect::<Vec<_>>();
        assert_eq!(
            row(0),
            (0..10)
                .map(|k| tty3d::Cell::text(char::from(b'0' + k)))
                .collect::<Vec<_>>()
        );
        assert_eq!(grid.get(0, 1), tty3d::Cell::text('a'));
        assert_eq!(grid.get(0, 2), tty3d::Cell::text('a'));
        assert_eq!(grid.get(0, 3), tty3d::Cell::BLANK, "cut at the last row");
    }

    #[test]
    fn names_are_cut_and_centred() {
        assert_eq!(tile_name("dir/cube.obj".as_ref(), 12), "  cube.obj");
        assert_eq!(tile_name("a-very-long-name.stl".as_ref(), 8), "a-very-…");
    }
}
