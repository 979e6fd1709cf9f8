//! Encoding: pixels → character cells → bytes. Knows nothing of 3D.
//!
//! Three forms: the exact ANSI text that a terminal shows ([`write_ansi`]),
//! a plain picture for reading in a diff ([`to_text`]), and for a live terminal the
//! changes from one frame to the next ([`Screen`]).

mod ansi;
mod cell;
mod encoder;
mod glyphs;
mod grid;
mod html;
mod palette;
#[cfg(feature = "images")]
mod png;
mod screen;
mod text;

pub use ansi::{to_ansi, write_ansi};
pub use cell::Cell;
pub use encoder::Encoding;
pub use glyphs::GlyphSet;
pub use grid::CellGrid;
pub use html::to_html;
pub use palette::{ColorDepth, Quantizer};
#[cfg(feature = "images")]
pub use png::{png_block, write_png};
pub use screen::{Quality, Screen};
pub use text::to_text;
