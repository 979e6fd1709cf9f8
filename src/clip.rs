//! Clipping: against the near plane in camera space, and against a guard band in screen space.
//!
//! Both are Sutherland–Hodgman: walk the polygon's edges, keep the vertices inside,
//! and add the crossing point of every edge that leaves or enters. The crossing point is
//! always computed from the inside end towards the outside end, so two polygons sharing
//! an edge get bit-identical new vertices and stay watertight after clipping.

use glam::{Vec2, Vec3};

use crate::camera::Projection;

/// Clips a camera-space polygon to the half-space in front of the near plane (z ≤ −near).
///
/// `out` is cleared and receives the clipped polygon (possibly empty). No output vertex
/// has z > −near, so the projection never divides by a z near zero.
pub fn clip_polygon_near(polygon: &[Vec3], near: f32, out: &mut Vec<Vec3>) {
    out.clear();
    let inside = |p: Vec3| p.z <= -near;
    let Some(&last) = polygon.last() else {
        return;
    };
    let mut prev = last;
    for &cur in polygon {
        match (inside(prev), inside(cur)) {
            (true, true) => out.push(cur),
            (true, false) => out.push(near_crossing(prev, cur, near)),
            (false, true) => {
                out.push(near_crossing(cur, prev, near));
                out.push(cur);
            }
            (false, false) => {}
        }
        prev = cur;
    }
}

/// Clips a camera-space segment to the near plane; `None` when it lies wholly behind it.
pub fn clip_segment_near(a: Vec3, b: Vec3, near: f32) -> Option<(Vec3, Vec3)> {
    match (a.z <= -near, b.z <= -near) {
        (true, true) => Some((a, b)),
        (true, false) => Some((a, near_crossing(a, b, near))),
        (false, true) => Some((near_crossing(b, a, near), b)),
        (false, false) => None,
    }
}

/// The point where the segment from `inside` to `outside` crosses z = −near.
#[inline]
fn near_crossing(inside: Vec3, outside: Vec3, near: f32) -> Vec3 {
    // inside.z ≤ −near < outside.z, so the denominator is positive and t ∈ [0, 1).
    let t = (-near - inside.z) / (outside.z - inside.z);
    let mut p = inside + (outside - inside) * t;
    p.z = -near; // exactly on the plane, whatever the rounding of the line above
    p
}

/// An axis-aligned rectangle in pixel coordinates, used as a guard band.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Smallest corner.
    pub min: Vec2,
    /// Largest corner.
    pub max: Vec2,
}

impl Rect {
    /// Whether `p` lies in the closed rectangle.
    #[inline]
    pub fn contains(&self, p: Vec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }
}

/// Clips a screen-space polygon to `rect`; `scratch` is working space, `out` the result.
///
/// Used only for polygons that reach far outside the image (a guard band many times the
/// image's size), to keep fixed-point coordinates small; inside the image nothing changes.
pub fn clip_polygon_rect(
    polygon: &[Vec2],
    rect: Rect,
    scratch: &mut Vec<Vec2>,
    out: &mut Vec<Vec2>,
) {
    out.clear();
    out.extend_from_slice(polygon);
    // One pass per side: (axis, bound, keep-if-less-or-equal).
    let sides = [
        (0, rect.min.x, false),
        (0, rect.max.x, true),
        (1, rect.min.y, false),
        (1, rect.max.y, true),
    ];
    for (axis, bound, keep_below) in sides {
        std::mem::swap(scratch, out);
        out.clear();
        let inside = |p: Vec2| {
            if keep_below {
                p[axis] <= bound
            } else {
                p[axis] >= bound
            }
        };
        let Some(&last) = scratch.last() else {
            return;
        };
        let mut prev = last;
        for &cur in scratch.iter() {
            match (inside(prev), inside(cur)) {
                (true, true) => out.push(cur),
                (true, false) => out.push(axis_crossing(prev, cur, axis, bound)),
                (false, true) => {
                    out.push(axis_crossing(cur, prev, axis, bound));
                    out.push(cur);
                }
                (false, false) => {}
            }
            prev = cur;
        }
    }
}

/// The point where the segment from `inside` to `outside` crosses the line `p[axis] = bound`.
#[inline]
fn axis_crossing(inside: Vec2, outside: Vec2, axis: usize, bound: f32) -> Vec2 {
    let t = (bound - inside[axis]) / (outside[axis] - inside[axis]);
    let mut p = inside + (outside - inside) * t;
    p[axis] = bound;
    p
}

/// Clips a screen-space segment from `a` to `b` to `rect` (Liang–Barsky).
///
/// Returns the parameters (t0, t1), 0 ≤ t0 ≤ t1 ≤ 1, of the part inside: the points
/// a + (b − a)·t for t in [t0, t1]; `None` when the segment misses the rectangle.
pub fn clip_segment_rect(a: Vec2, b: Vec2, rect: Rect) -> Option<(f32, f32)> {
    let d = b - a;
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    // Each side: p·t ≤ q keeps the point inside.
    for (p, q) in [
        (-d.x, a.x - rect.min.x),
        (d.x, rect.max.x - a.x),
        (-d.y, a.y - rect.min.y),
        (d.y, rect.max.y - a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// How far outside the image, in pixels, a projected vertex may lie before its polygon
/// is clipped in screen space. Keeps fixed-point coordinates far below overflow.
const GUARD: f32 = 16384.0;

/// The rectangle outside which a polygon is clipped in screen space.
pub(crate) fn guard_band(proj: &Projection) -> Rect {
    Rect {
        min: Vec2::splat(-GUARD),
        max: Vec2::new(proj.width as f32 + GUARD, proj.height as f32 + GUARD),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_polygon_in_front_is_kept_whole() {
        let tri = [
            Vec3::new(0.0, 0.0, -2.0),
            Vec3::new(1.0, 0.0, -2.0),
            Vec3::new(0.0, 1.0, -3.0),
        ];
        let mut out = Vec::new();
        clip_polygon_near(&tri, 0.1, &mut out);
        assert_eq!(out, tri);
    }

    #[test]
    fn a_polygon_behind_is_removed() {
        let tri = [
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, -0.05),
        ];
        let mut out = vec![Vec3::ZERO];
        clip_polygon_near(&tri, 0.1, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn a_polygon_crossing_the_near_plane_is_cut_on_it() {
        // A square from z = −1 to z = +1: the part behind the camera goes, the cut lies on z = −0.5.
        let quad = [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(-1.0, 0.0, 1.0),
        ];
        let mut out = Vec::new();
        clip_polygon_near(&quad, 0.5, &mut out);
        assert_eq!(
            out,
            [
                Vec3::new(-1.0, 0.0, -0.5),
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, -0.5),
            ]
        );
        assert!(out.iter().all(|p| p.z <= -0.5));
    }

    #[test]
    fn a_shared_edge_is_cut_at_the_same_point_from_both_sides() {
        let (a, b) = (Vec3::new(0.3, 0.7, -3.0), Vec3::new(-0.9, 0.1, 2.0));
        let mut one = Vec::new();
        let mut two = Vec::new();
        clip_polygon_near(&[a, b, Vec3::new(1.0, 1.0, -2.0)], 0.1, &mut one);
        clip_polygon_near(&[b, a, Vec3::new(-1.0, -1.0, -2.0)], 0.1, &mut two);
        // The edge a–b is cut at one point, whichever way round it is walked...
        let cut = clip_segment_near(a, b, 0.1).unwrap().1;
        assert_eq!(clip_segment_near(b, a, 0.1).unwrap().0, cut);
        // ...and both polygons hold exactly that point.
        assert!(
            one.contains(&cut) && two.contains(&cut),
            "{one:?} {two:?} {cut:?}"
        );
    }

    #[test]
    fn segments_are_cut_at_the_near_plane() {
        let (a, b) = (Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.0, 2.0, 1.0));
        assert_eq!(
            clip_segment_near(a, b, 0.5),
            Some((a, Vec3::new(0.0, 0.5, -0.5)))
        );
        assert_eq!(clip_segment_near(-a, b, 0.5), None);
    }

    #[test]
    fn rect_clipping_keeps_the_inside() {
        let rect = Rect {
            min: Vec2::new(0.0, 0.0),
            max: Vec2::new(10.0, 10.0),
        };
        let tri = [
            Vec2::new(-10.0, 5.0),
            Vec2::new(20.0, 5.0),
            Vec2::new(5.0, 8.0),
        ];
        let (mut s, mut out) = (Vec::new(), Vec::new());
        clip_polygon_rect(&tri, rect, &mut s, &mut out);
        assert!(out.iter().all(|&p| rect.contains(p)));
        assert!(out.contains(&Vec2::new(5.0, 8.0)));
        assert_eq!(
            clip_segment_rect(Vec2::new(-5.0, 5.0), Vec2::new(15.0, 5.0), rect),
            Some((0.25, 0.75))
        );
        assert_eq!(
            clip_segment_rect(Vec2::new(-5.0, -1.0), Vec2::new(15.0, -1.0), rect),
            None
        );
    }
}
