//! Rasterization: which pixels a polygon or a line covers, and at what depth. Knows
//! nothing of colour.
//!
//! Polygons are filled from fixed-point vertices with exact integer arithmetic, so the
//! result is watertight and the same on every machine; lines are integer Bresenham.

mod depth;
mod line;
mod polygon;

pub(crate) use depth::DepthPlane;

pub(crate) use line::line_pixels;
pub(crate) use polygon::{Fixed, PolygonFiller, SMALL_TRIANGLE, SmallCover};
