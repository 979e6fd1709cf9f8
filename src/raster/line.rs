//! Lines: integer Bresenham between the pixels that hold the two endpoints.

/// Calls `plot(x, y, t)` for each pixel of the line from pixel `a` to pixel `b`, both ends
/// included, with t ∈ [0, 1] the fraction of the way along (0 at `a`, 1 at `b`).
///
/// The endpoints are exact: the first pixel is `a` and the last is `b`. Each step moves
/// one pixel along the major axis, so the line is 8-connected and has no gaps. The
/// caller interpolates whatever it needs (1/z for depth) linearly in `t`.
pub fn line_pixels(a: (i32, i32), b: (i32, i32), mut plot: impl FnMut(i32, i32, f32)) {
    let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
    let (sx, sy) = ((b.0 - a.0).signum(), (b.1 - a.1).signum());
    let steps = dx.max(-dy);
    if steps == 0 {
        plot(a.0, a.1, 0.0);
        return;
    }
    let (mut x, mut y) = a;
    // err = dx + dy tracks (distance to the ideal line) × 2 without division.
    let mut err = dx + dy;
    for k in 0..=steps {
        plot(x, y, k as f32 / steps as f32);
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixels(a: (i32, i32), b: (i32, i32)) -> Vec<(i32, i32, f32)> {
        let mut v = Vec::new();
        line_pixels(a, b, |x, y, t| v.push((x, y, t)));
        v
    }

    #[test]
    fn endpoints_are_exact_in_every_octant() {
        for b in [
            (7, 2),
            (2, 7),
            (-7, 2),
            (-2, 7),
            (7, -2),
            (2, -7),
            (-7, -2),
            (-2, -7),
            (5, 0),
            (0, -5),
        ] {
            let v = pixels((0, 0), b);
            assert_eq!((v[0].0, v[0].1), (0, 0));
            let last = v[v.len() - 1];
            assert_eq!((last.0, last.1), b, "line to {b:?}");
            assert_eq!(v.len() as i32, b.0.abs().max(b.1.abs()) + 1);
            assert_eq!(last.2, 1.0);
            // 8-connected: each step moves at most one pixel in each axis.
            assert!(
                v.windows(2)
                    .all(|w| (w[0].0 - w[1].0).abs() <= 1 && (w[0].1 - w[1].1).abs() <= 1)
            );
        }
    }

    #[test]
    fn a_shallow_line_steps_as_bresenham_does() {
        let xy: Vec<(i32, i32)> = pixels((0, 0), (4, 2)).iter().map(|p| (p.0, p.1)).collect();
        assert_eq!(xy, [(0, 0), (1, 1), (2, 1), (3, 2), (4, 2)]);
    }

    #[test]
    fn a_point_is_one_pixel() {
        assert_eq!(pixels((3, 4), (3, 4)), [(3, 4, 0.0)]);
    }
}
