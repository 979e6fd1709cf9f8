//! The common case in cells: a model rendered at COLS × ROWS character cells, and the
//! forms a frame is read in (terminal text, a plain picture, escapes made visible,
//! each cell).
//!
//! ```
//! use tty3d::{Camera, Frame, Output, RenderOptions};
//!
//! let mesh = tty3d::builtin("cube").expect("a built-in");
//! let output = Output::default(); // half blocks, truecolor, cells twice as tall as wide
//! let camera = Camera::framing(&mesh, &output, 40, 12);
//! let frame = Frame::render(&mesh, &camera, &RenderOptions::default(), &output, 40, 12);
//! assert_eq!(frame.ansi().lines().count(), 12);
//! assert!(frame.escaped().contains("␛[38;2;"));
//! assert_eq!(frame.cells().count(), 40 * 12);
//! ```

use crate::camera::Camera;
use crate::encode::{Cell, CellGrid, ColorDepth, Encoding, GlyphSet, to_text};
use crate::framebuffer::{Framebuffer, Rgb};
use crate::mesh::Mesh;
use crate::render::{PixelAspect, RenderOptions, Renderer};

/// How a frame is written as text: the glyph set, the colour depth, the shape of a cell
/// and dithering. The pixel size and shape of a frame of cells follow from it.
///
/// It will grow, so it is built from [`Output::default`] and the `with_` methods, or
/// changed field by field.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Output {
    /// The characters that draw the pixels.
    pub glyphs: GlyphSet,
    /// How many colours the terminal shows.
    pub depth: ColorDepth,
    /// A cell's height over its width (2 for most fonts).
    pub cell_aspect: f32,
    /// Ordered dithering, for 256 and 16 colours.
    pub dither: bool,
}

impl Default for Output {
    /// Half blocks in truecolor on cells twice as tall as wide: the one-frame contract.
    fn default() -> Self {
        Output {
            glyphs: GlyphSet::Half,
            depth: ColorDepth::TrueColor,
            cell_aspect: 2.0,
            dither: false,
        }
    }
}

impl Output {
    /// This output drawn with `glyphs`.
    pub fn with_glyphs(mut self, glyphs: GlyphSet) -> Self {
        self.glyphs = glyphs;
        self
    }

    /// This output in colour depth `depth`.
    pub fn with_depth(mut self, depth: ColorDepth) -> Self {
        self.depth = depth;
        self
    }

    /// This output on cells `cell_aspect` times as tall as wide.
    pub fn with_cell_aspect(mut self, cell_aspect: f32) -> Self {
        self.cell_aspect = cell_aspect;
        self
    }

    /// This output with ordered dithering on or off.
    pub fn with_dither(mut self, dither: bool) -> Self {
        self.dither = dither;
        self
    }

    /// The pixels of a frame of `cols × rows` cells: (width, height).
    pub fn pixels(&self, cols: u32, rows: u32) -> (u32, u32) {
        let (w, h) = self.glyphs.cell_size();
        (cols * w, rows * h)
    }

    /// A pixel's height over its width on screen (see [`GlyphSet::pixel_aspect`]).
    pub fn pixel_aspect(&self) -> PixelAspect {
        PixelAspect(self.glyphs.pixel_aspect(self.cell_aspect))
    }

    /// The encoder that makes cells as this output does.
    pub fn encoding(&self) -> Encoding {
        Encoding::new(self.glyphs, self.depth, self.dither)
    }
}

impl Camera {
    /// The default view of `mesh` as it is (not moved or scaled): from the default yaw
    /// and pitch, the target and distance at which it fills a frame of `cols × rows`
    /// cells of `output` ([`Camera::filling`]: its projection centred, spanning
    /// [`Camera::FILL`] of the limiting dimension); for an empty mesh, or one that is a
    /// single point, its bounding sphere framed about its centre.
    pub fn framing(mesh: &Mesh, output: &Output, cols: u32, rows: u32) -> Camera {
        let pixels = output.pixels(cols, rows);
        let aspect = output.pixel_aspect().0;
        if let Some(camera) =
            Camera::default().filling(mesh.positions(), glam::Mat4::IDENTITY, pixels, aspect)
        {
            return camera;
        }
        let (lo, hi) = mesh.bounds().unwrap_or_default();
        let centre = (lo + hi) * 0.5;
        let radius = mesh.radius_about(centre);
        Camera {
            target: centre,
            distance: Camera::framing_distance_for_aspect(
                radius,
                Camera::DEFAULT_FOV,
                pixels.0,
                pixels.1,
                aspect,
            ),
            ..Camera::default()
        }
    }
}

/// A rendered frame in character cells: what a terminal shows.
#[derive(Clone, Debug)]
pub struct Frame {
    fb: Framebuffer,
    grid: CellGrid,
    output: Output,
}

/// One cell of a [`Frame`], as a terminal draws it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellView {
    /// Column, from 0 at the left.
    pub col: u16,
    /// Row, from 0 at the top.
    pub row: u16,
    /// The character.
    pub ch: char,
    /// Its colour; `None` is the terminal's default.
    pub fg: Option<Rgb>,
    /// The colour behind it; `None` is the terminal's background.
    pub bg: Option<Rgb>,
}

impl Frame {
    /// Renders `mesh` as `camera` sees it into `cols × rows` cells of `output`; the pixel
    /// shape in `options` is the output's own.
    pub fn render(
        mesh: &Mesh,
        camera: &Camera,
        options: &RenderOptions,
        output: &Output,
        cols: u16,
        rows: u16,
    ) -> Frame {
        let (w, h) = output.pixels(cols as u32, rows as u32);
        let mut fb = Framebuffer::new(w, h);
        let options = RenderOptions {
            pixel_aspect: output.pixel_aspect(),
            ..*options
        };
        Renderer::new().render(mesh, camera, &options, &mut fb);
        let mut grid = CellGrid::new(cols, rows);
        grid.put_frame(&fb, 0, &mut output.encoding());
        Frame {
            fb,
            grid,
            output: *output,
        }
    }

    /// Columns.
    pub fn cols(&self) -> u16 {
        self.grid.cols()
    }

    /// Rows.
    pub fn rows(&self) -> u16 {
        self.grid.rows()
    }

    /// The pixels the cells were made from.
    pub fn framebuffer(&self) -> &Framebuffer {
        &self.fb
    }

    /// The cells.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// Every cell, row by row, left to right, as a terminal draws it.
    pub fn cells(&self) -> impl Iterator<Item = CellView> + '_ {
        let (cols, rows) = (self.cols(), self.rows());
        (0..rows).flat_map(move |row| {
            (0..cols).map(move |col| {
                let (ch, fg, bg) = match self.grid.get(col, row) {
                    Cell::Glyph {
                        set,
                        pattern,
                        fg,
                        bg,
                    } => (set.glyph(pattern), if pattern == 0 { None } else { fg }, bg),
                    Cell::Char { ch, fg } => (ch, fg, None),
                };
                CellView {
                    col,
                    row,
                    ch,
                    fg,
                    bg,
                }
            })
        })
    }

    /// The text a terminal shows: one line a row, each ending in `ESC[0m` (just a line
    /// feed without colour), exactly as `tty3d --frame` prints it.
    pub fn ansi(&self) -> String {
        self.output.encoding().encode(&self.fb)
    }

    /// [`Frame::ansi`] with every escape made visible (`ESC` as `␛`), for a snapshot file
    /// that a reviewer reads: `␛[38;2;120;180;240m▀`.
    pub fn escaped(&self) -> String {
        self.ansi().replace('\x1b', "␛")
    }

    /// The plain picture, one character a pixel (` .:-=+*#%@` by luma), inside a
    /// border: no tool can trim the spaces at the end of a row or the blank rows at
    /// the bottom, so a snapshot shows every pixel.
    pub fn picture(&self) -> String {
        let bar = format!("+{}+\n", "-".repeat(self.fb.width() as usize));
        let mut s = bar.clone();
        for line in to_text(&self.fb).lines() {
            s.push('|');
            s.push_str(line);
            s.push_str("|\n");
        }
        s + &bar
    }
}

/// A [`Frame`] as a ratatui widget: its cells drawn into the buffer from the area's top
/// left corner, clipped to the area (and to the buffer).
#[cfg(feature = "ratatui")]
impl ratatui_core::widgets::Widget for &Frame {
    fn render(self, area: ratatui_core::layout::Rect, buf: &mut ratatui_core::buffer::Buffer) {
        use ratatui_core::style::Color;
        let mut palette = crate::encode::Quantizer::new(self.output.depth);
        let mut colour = |c: Option<Rgb>| match (c, self.output.depth) {
            (None, _) => Color::Reset,
            (Some(c), ColorDepth::TrueColor | ColorDepth::None) => Color::Rgb(c.r, c.g, c.b),
            (Some(c), ColorDepth::Ansi256 | ColorDepth::Ansi16) => Color::Indexed(palette.index(c)),
        };
        for cell in self.cells() {
            if cell.col >= area.width || cell.row >= area.height {
                continue;
            }
            let at = (area.x + cell.col, area.y + cell.row);
            if let Some(target) = buf.cell_mut(at) {
                target.set_char(cell.ch);
                target.set_fg(colour(cell.fg));
                target.set_bg(colour(cell.bg));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::encode::to_ansi;

    #[test]
    fn a_frame_in_cells_is_what_the_binary_prints_and_reads_back_cell_by_cell() {
        let mut mesh = crate::shapes::cube();
        mesh.fit_to_unit_sphere();
        let output = Output::default();
        let camera = Camera {
            distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, 30, 20),
            ..Camera::default()
        };
        let frame = Frame::render(&mesh, &camera, &RenderOptions::default(), &output, 30, 10);
        // The same text as the one-frame encoder of the same pixels.
        assert_eq!(frame.ansi(), to_ansi(frame.framebuffer()));
        assert_eq!(
            frame.escaped().matches('␛').count(),
            frame.ansi().matches('\x1b').count()
        );
        assert!(!frame.escaped().contains('\x1b'));
        // Cells: 30 × 10, each half block's colours those of its two pixels.
        let cells: Vec<CellView> = frame.cells().collect();
        assert_eq!(cells.len(), 300);
        for c in &cells {
            let (top, bottom) = (
                frame.framebuffer().pixel(c.col as u32, 2 * c.row as u32),
                frame
                    .framebuffer()
                    .pixel(c.col as u32, 2 * c.row as u32 + 1),
            );
            let shown = match c.ch {
                '▀' => (c.fg, c.bg),
                '▄' => (c.bg, c.fg),
                ' ' => (c.bg, c.bg),
                other => panic!("{other:?}"),
            };
            assert_eq!(shown, (top, bottom), "{c:?}");
        }
        // The picture keeps every row, blank ones too.
        let picture = frame.picture();
        assert_eq!(picture.lines().count(), 20 + 2);
        assert!(picture.lines().all(|l| l.chars().count() == 32));
    }

    #[test]
    fn framing_fits_a_mesh_as_it_is_in_every_glyph_set() {
        // A cube far from the origin and large: framed without moving it.
        let mut mesh = crate::shapes::cube();
        let far = mesh
            .positions()
            .iter()
            .map(|&p| p * 50.0 + glam::Vec3::new(1000.0, -200.0, 30.0))
            .collect::<Vec<_>>();
        mesh =
            Mesh::from_faces(far, mesh.faces().map(<[u32]>::to_vec).collect::<Vec<_>>()).unwrap();
        for glyphs in [GlyphSet::Half, GlyphSet::Sextant, GlyphSet::Braille] {
            let output = Output {
                glyphs,
                ..Output::default()
            };
            let camera = Camera::framing(&mesh, &output, 40, 12);
            let frame = Frame::render(&mesh, &camera, &RenderOptions::default(), &output, 40, 12);
            let fb = frame.framebuffer();
            let drawn = (0..fb.height())
                .flat_map(|y| (0..fb.width()).map(move |x| (x, y)))
                .filter(|&(x, y)| fb.pixel(x, y).is_some())
                .count();
            // In the picture, and not touching its edges.
            assert!(drawn > 50, "{glyphs:?}: {drawn} pixels");
            for y in 0..fb.height() {
                assert!(fb.pixel(0, y).is_none() && fb.pixel(fb.width() - 1, y).is_none());
            }
            assert_eq!(frame.rows(), 12);
        }
    }
}
