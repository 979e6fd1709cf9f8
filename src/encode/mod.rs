//! Encoding: pixels → character cells → bytes. Knows nothing of 3D.
//!
//! Three forms: the exact ANSI text that a terminal shows ([`write_ansi`]),
//! a plain picture for reading in a diff ([`to_text`]), and for a live terminal the
//! changes from one frame to the next ([`Screen`]).

mod ansi;
mod screen;
mod text;

pub use ansi::{HALF_BLOCKS, to_ansi, write_ansi};
pub use screen::{Cell, CellGrid, Screen};
pub use text::{LUMA_RAMP, to_text};
