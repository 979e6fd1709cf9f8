//! The depth (1/s) of a face at each pixel: an affine function of the pixel position.

use glam::Vec3;

use crate::camera::Projection;

/// 1/s across a planar face as an affine function of the pixel position.
///
/// The face's plane is n·p = d in camera space. The eye ray through pixel (px, py) is
/// p = s·(X, Y, −1) with X = (px − W/2)/(f·a) and Y = −(py − H/2)/f (a the pixel aspect), so
/// n·p = s·(nx·X + ny·Y − nz) = d and 1/s = (nx·X + ny·Y − nz)/d: affine in px and py.
/// That is why depth interpolated in screen space is perspective-correct.
///
/// Inside a planar polygon 1/s lies between its vertices' values, so the result is kept
/// in that range: exact for planar faces, and sane for a face that is not flat (a folded
/// quad), whose plane can otherwise put parts of it behind the eye.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DepthPlane {
    a: f32,
    b: f32,
    c: f32,
    /// The smallest and largest 1/s of the face's vertices (as drawn, after clipping).
    min: f32,
    max: f32,
}

impl DepthPlane {
    /// The plane through `centroid` with normal `n` (camera space), for `proj`'s pixels,
    /// its 1/s kept within `min..max`.
    #[inline(always)]
    pub(crate) fn new(n: Vec3, centroid: Vec3, proj: &Projection, (min, max): (f32, f32)) -> Self {
        let d = n.dot(centroid);
        // A plane through the eye is seen edge-on: use the centroid's depth throughout.
        if d * d <= 1e-12 * n.length_squared() * centroid.length_squared() || d == 0.0 {
            let c = (1.0 / -centroid.z).clamp(min, max);
            return DepthPlane {
                a: 0.0,
                b: 0.0,
                c,
                min,
                max,
            };
        }
        let (fx, fy) = (proj.focal * proj.aspect, proj.focal);
        let (hw, hh) = (proj.width as f32 * 0.5, proj.height as f32 * 0.5);
        // X = (px − W/2)/fx and Y = −(py − H/2)/fy in the formula above.
        DepthPlane {
            a: n.x / (fx * d),
            b: -n.y / (fy * d),
            c: (-n.x * hw / fx + n.y * hh / fy - n.z) / d,
            min,
            max,
        }
    }

    /// How 1/s grows from one pixel row to the next (unclamped).
    #[inline]
    pub(crate) fn row_step(&self) -> f32 {
        self.b
    }

    /// The depth at the first pixel centre of the span `x0..x1` of row `y`, and its step
    /// per pixel, kept within the face's depth range.
    #[inline]
    pub(crate) fn span(&self, x0: u32, x1: u32, y: u32) -> (f32, f32) {
        let at = |x: u32| self.a * (x as f32 + 0.5) + self.b * (y as f32 + 0.5) + self.c;
        let (first, last) = (at(x0), at(x1 - 1));
        let inside = |v: f32| v >= self.min && v <= self.max;
        if inside(first) && inside(last) {
            (first, self.a)
        } else {
            // NaN (from a degenerate plane) takes the far end of the range.
            let clamp = |v: f32| {
                if v.is_nan() {
                    self.min
                } else {
                    v.clamp(self.min, self.max)
                }
            };
            let (first, last) = (clamp(first), clamp(last));
            let n = (x1 - x0 - 1).max(1) as f32;
            (first, (last - first) / n)
        }
    }
}
