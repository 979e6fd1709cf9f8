//! Rasterization: which pixels a polygon or a line covers. Knows nothing of colour.
//!
//! Polygons are filled from fixed-point vertices with exact integer arithmetic, so the
//! result is watertight and the same on every machine; lines are integer Bresenham.

mod line;
mod polygon;

pub use line::line_pixels;
pub use polygon::{Fixed, PolygonFiller, SUBPIXEL, SUBPIXEL_BITS};
