//! Encoding: pixels → character cells → bytes. Knows nothing of 3D.
//!
//! Two forms of one frame: the exact ANSI text that a terminal shows ([`write_ansi`]),
//! and a plain picture for reading in a diff ([`to_text`]).

mod ansi;
mod text;

pub use ansi::{HALF_BLOCKS, to_ansi, write_ansi};
pub use text::{LUMA_RAMP, to_text};
