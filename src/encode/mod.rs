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
mod palette;
mod screen;
mod text;

pub use ansi::{encode_frame, to_ansi, write_ansi, write_frame};
pub use cell::Cell;
pub use encoder::Encoding;
pub use glyphs::{ASCII_RAMP, GlyphSet};
pub use grid::CellGrid;
pub use palette::{ANSI16, CUBE_LEVELS, ColorDepth, Quantizer, dither, xterm256};
pub use screen::{Quality, Screen};
pub use text::{LUMA_RAMP, to_text};
