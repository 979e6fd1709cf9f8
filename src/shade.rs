//! Shading: the colour of a face from its material and its normal.

use glam::Vec3;

use crate::framebuffer::Rgb;

/// Ambient share of the brightness: a face seen edge-on keeps 30% of its colour.
pub const AMBIENT: f32 = 0.3;
/// Diffuse share of the brightness.
pub const DIFFUSE: f32 = 0.7;

/// The normal of a polygon by Newell's method: robust for concave and nearly collinear
/// n-gons, and the exact (area-weighted) normal of a planar one.
///
/// n = Σᵢ (pᵢ − pᵢ₊₁) × (pᵢ + pᵢ₊₁) / 2 summed over the edges, which expands to
/// nx = Σ (yᵢ − yᵢ₊₁)(zᵢ + zᵢ₊₁), and cyclically for y and z. Its length is twice the
/// polygon's area; it is not normalised. Zero for a degenerate polygon.
pub fn newell_normal(polygon: &[Vec3]) -> Vec3 {
    let Some(&last) = polygon.last() else {
        return Vec3::ZERO;
    };
    // Relative to the first vertex: the same sum, with far less cancellation far from the origin.
    let o = polygon[0];
    let mut prev = last - o;
    let mut n = Vec3::ZERO;
    for &p in polygon {
        let cur = p - o;
        n.x += (prev.y - cur.y) * (prev.z + cur.z);
        n.y += (prev.z - cur.z) * (prev.x + cur.x);
        n.z += (prev.x - cur.x) * (prev.y + cur.y);
        prev = cur;
    }
    n
}

/// The headlight brightness of a face: 0.3 + 0.7·|cos α|.
///
/// α is the angle between the face normal and the view axis (the camera looks along −Z,
/// the light shines from the eye the same way), so in camera space cos α = n̂·ẑ. The
/// absolute value lights both sides of an open surface alike. A degenerate normal counts
/// as edge-on.
pub fn headlight_brightness(normal_camera: Vec3) -> f32 {
    let len = normal_camera.length();
    let cos = if len > 0.0 && len.is_finite() {
        normal_camera.z / len
    } else {
        0.0
    };
    AMBIENT + DIFFUSE * cos.abs()
}

/// Flat shading: the material colour times the headlight brightness, rounded per channel.
pub fn flat_colour(material: Rgb, normal_camera: Vec3) -> Rgb {
    material.scaled(headlight_brightness(normal_camera))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newell_normal_of_a_unit_square_is_twice_its_area_along_z() {
        let sq = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        assert_eq!(newell_normal(&sq), Vec3::new(0.0, 0.0, 2.0));
        let rev: Vec<Vec3> = sq.iter().rev().copied().collect();
        assert_eq!(newell_normal(&rev), Vec3::new(0.0, 0.0, -2.0));
    }

    #[test]
    fn newell_normal_survives_concave_and_collinear_starts() {
        // An L shape whose first three vertices are collinear, and whose third vertex is reflex.
        let l = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(1.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        // area 3 → normal (0, 0, 6)
        assert_eq!(newell_normal(&l), Vec3::new(0.0, 0.0, 6.0));
        assert_eq!(
            newell_normal(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0]),
            Vec3::ZERO
        );
    }

    #[test]
    fn headlight_brightness_at_known_angles() {
        assert!((headlight_brightness(Vec3::Z) - 1.0).abs() < 1e-6); // facing the eye
        assert!((headlight_brightness(-Vec3::Z * 3.0) - 1.0).abs() < 1e-6); // the back side too
        let at_60 = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
        assert!((headlight_brightness(at_60) - 0.65).abs() < 1e-6); // 0.3 + 0.7·½
        assert!((headlight_brightness(Vec3::X) - 0.3).abs() < 1e-6); // edge-on
        assert!((headlight_brightness(Vec3::ZERO) - 0.3).abs() < 1e-6);
    }

    #[test]
    fn flat_colour_scales_the_material() {
        assert_eq!(
            flat_colour(Rgb::new(200, 100, 50), Vec3::Z),
            Rgb::new(200, 100, 50)
        );
        assert_eq!(
            flat_colour(Rgb::new(200, 100, 50), Vec3::X),
            Rgb::new(60, 30, 15)
        );
    }
}
