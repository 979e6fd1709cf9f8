//! A live picture: a mesh rendered into cells and drawn on a terminal as the changes
//! from the frame before, with every buffer kept from frame to frame.
//!
//! The viewer draws through it, and so do the benchmarks that measure the viewer's
//! frames, so that what they time is what the viewer does.

use glam::Mat4;

use crate::camera::Camera;
use crate::encode::{CellGrid, Encoding, Quality, Screen};
use crate::framebuffer::Framebuffer;
use crate::mesh::Mesh;
use crate::render::{RenderOptions, Renderer};

/// Renderer, framebuffer, cell grid, screen and encoding for one live picture.
#[derive(Debug)]
pub struct Presenter {
    renderer: Renderer,
    fb: Framebuffer,
    grid: CellGrid,
    screen: Screen,
    encoding: Encoding,
}

impl Presenter {
    /// A presenter that makes cells as `encoding` does; the first frame repaints every cell.
    pub fn new(encoding: Encoding) -> Self {
        Presenter {
            renderer: Renderer::new(),
            fb: Framebuffer::new(0, 0),
            grid: CellGrid::new(0, 0),
            screen: Screen::with_depth(encoding.depth()),
            encoding,
        }
    }

    /// Renders `mesh` into the top `picture_rows` rows of a `cols × rows` grid (the rest
    /// blank, for a status line) and returns the grid, for drawing over it.
    pub fn render(
        &mut self,
        mesh: &Mesh,
        camera: &Camera,
        options: &RenderOptions,
        size: (u16, u16),
        picture_rows: u16,
    ) -> &mut CellGrid {
        self.render_scene(
            &[(mesh, Mat4::IDENTITY)],
            camera,
            options,
            size,
            picture_rows,
        )
    }

    /// [`Presenter::render`] for a scene: each mesh placed by its transform, as
    /// [`Renderer::render_scene`] draws them.
    pub fn render_scene(
        &mut self,
        scene: &[(&Mesh, Mat4)],
        camera: &Camera,
        options: &RenderOptions,
        (cols, rows): (u16, u16),
        picture_rows: u16,
    ) -> &mut CellGrid {
        let (w, h) = self.encoding.pixels_for(cols as u32, picture_rows as u32);
        if self.fb.width() != w || self.fb.height() != h {
            self.fb.resize(w, h);
        }
        self.renderer
            .render_scene(scene, camera, options, &mut self.fb);
        // A new size blanks the grid; the same size keeps the rows below the picture,
        // which the caller draws anew.
        if self.grid.cols() != cols || self.grid.rows() != rows {
            self.grid.resize(cols, rows);
        }
        self.grid.put_frame(&self.fb, 0, &mut self.encoding);
        &mut self.grid
    }

    /// Appends the bytes that bring the terminal to the grid within `quality` and returns
    /// how many ([`Screen::plan`]); nothing is taken as shown until [`Presenter::commit`].
    pub fn plan(&mut self, quality: Quality, out: &mut Vec<u8>) -> usize {
        self.screen.plan(&self.grid, quality, out)
    }

    /// Takes the last plan as written ([`Screen::commit`]).
    pub fn commit(&mut self) {
        self.screen.commit();
    }

    /// Forgets what the terminal shows: the next frame repaints every cell.
    pub fn invalidate(&mut self) {
        self.screen.invalidate();
    }

    /// Shows the picture with its top-left cell at terminal column `col`, row `row`
    /// ([`Screen::set_origin`]).
    pub fn set_origin(&mut self, col: u16, row: u16) {
        self.screen.set_origin(col, row);
    }

    /// The grid as last rendered and drawn over.
    pub fn grid(&self) -> &CellGrid {
        &self.grid
    }

    /// What the terminal is taken to show.
    pub fn shown(&self) -> &CellGrid {
        self.screen.shown()
    }

    /// How cells are made.
    pub fn encoding(&self) -> &Encoding {
        &self.encoding
    }
}
