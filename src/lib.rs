//! tty3d: a 3D renderer for the text terminal.
//!
//! A model goes through one pipeline, one module per stage, data flowing one way:
//!
//! ```text
//! load (OBJ, STL, PLY, glTF; PNG/JPEG textures) / shapes ─▶ Mesh ─▶ camera (view +
//!   projection) ─▶ clip (near plane, guard band) ─▶ raster (fixed-point polygons, lines,
//!   depth) ─▶ shade (headlight, Blinn–Phong, mipmapped textures) ─▶ Framebuffer
//!   ─▶ encode (half-block cells ─▶ truecolor SGR text, or a plain picture)
//! ```
//!
//! The camera contract (see [`Camera`]): right-handed world, +Y up; an orbit camera at
//! eye = T + d·(cos θ·sin ψ, sin θ, cos θ·cos ψ) looking at T; an image of W × H pixels
//! with focal length f = (H/2)/tan(fov/2); a camera-space point (x, y, z), z < 0, lands on
//! px = W/2 + f·x/(−z), py = H/2 − f·y/(−z). Pixel (i, j) is covered when its centre
//! (i+½, j+½) is inside a polygon, ties by the top-left rule. Character cell (c, r) shows
//! pixels (c, 2r) over (c, 2r+1).
//!
//! ```
//! use tty3d::{Camera, Framebuffer, RenderOptions, Renderer};
//!
//! let mesh = tty3d::builtin("cube").unwrap();
//! let (cols, rows) = (40, 12);
//! let camera = Camera {
//!     distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
//!     ..Camera::default()
//! };
//! let mut fb = Framebuffer::new(cols, 2 * rows);
//! Renderer::new().render(&mesh, &camera, &RenderOptions::default(), &mut fb);
//! let ansi = tty3d::to_ansi(&fb); // what a terminal shows
//! let picture = tty3d::to_text(&fb); // what a snapshot diff shows
//! assert_eq!(ansi.lines().count(), 12);
//! assert!(picture.chars().any(|c| c != ' ' && c != '\n'));
//! ```

#![warn(missing_docs)]

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct Readme;

/// The vector maths the API speaks (`Vec3`, `Mat4`): this crate's own glam, so that a
/// user on another glam version still passes the right types.
pub use glam;

mod camera;
mod clip;
mod encode;
mod fmath;
mod frame;
mod framebuffer;
mod load;
mod memory;
mod mesh;
mod pool;
mod present;
mod raster;
mod render;
mod shade;
mod shapes;
mod texture;

pub use camera::{Camera, Projection, UpAxis, View};
pub use encode::{
    Cell, CellGrid, ColorDepth, Encoding, GlyphSet, Quality, Quantizer, Screen, to_ansi, to_html,
    to_text, write_ansi,
};
#[cfg(feature = "images")]
pub use encode::{png_block, write_png};
pub use frame::{CellView, Frame, Output};
pub use framebuffer::{Framebuffer, Rgb};
pub use load::{
    LoadError, Loaded, SUPPORTED_FORMATS, load, open_model, open_model_with_progress, parse_model,
};
pub use mesh::{Material, Mesh, MeshError};
pub use present::Presenter;
pub use render::{
    Antialias, Culling, Mode, PARALLEL_FACES, PixelAspect, RenderOptions, Renderer, Textures,
    Threads, render,
};
pub use shade::{Light, Lighting, Shading};
pub use shapes::{BUILTIN_NAMES, builtin, to_obj, uv_sphere};
pub use texture::{Texture, TextureError, TextureMap, Wrap};
