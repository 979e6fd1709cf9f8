//! Encoding: pixels → character cells → bytes. Knows nothing of 3D.
//!
//! Three forms: the exact ANSI text that a terminal shows ([`write_ansi`]),
//! a plain picture for reading in a diff ([`to_text`]), and for a live terminal the
//! changes from one frame to the next ([`Screen`]).

mod ansi;
mod cells;
mod palette;
mod screen;
mod text;

pub use ansi::{encode_frame, to_ansi, write_ansi, write_frame};
pub use cells::{ASCII_RAMP, Cell, CellGrid, Encoding, GlyphSet};
pub use palette::{ANSI16, CUBE_LEVELS, ColorDepth, Quantizer, dither, xterm256};
pub use screen::{Quality, Screen};
pub use text::{LUMA_RAMP, to_text};
