//! Shading: the colour of a face from its material and its normal.

use glam::{Vec2, Vec3};

use crate::camera::{Projection, View};
use crate::fmath::{pow01, root};
use crate::framebuffer::{Framebuffer, Rgb};
use crate::mesh::Mesh;
use crate::texture::TextureMap;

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
pub fn flat_color(material: Rgb, normal_camera: Vec3) -> Rgb {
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
            flat_color(Rgb::new(200, 100, 50), Vec3::Z),
            Rgb::new(200, 100, 50)
        );
        assert_eq!(
            flat_color(Rgb::new(200, 100, 50), Vec3::X),
            Rgb::new(60, 30, 15)
        );
    }
}

/// Flat (one colour a face) or smooth (normals interpolated across each face).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Shading {
    /// One normal per face: the frame contract's shading.
    #[default]
    Flat,
    /// Per-pixel normals, interpolated perspective-correctly from the vertex normals.
    Smooth,
}

/// Where the light comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Light {
    /// From the eye, along the view: what is faced is lit.
    #[default]
    Headlight,
    /// From a fixed world-space direction (pointing toward the light), whatever the camera does.
    Direction(Vec3),
}

/// How surfaces are lit: shading, light, the specular part of Blinn–Phong, depth cue.
///
/// It will grow, so it is built from [`Lighting::default`] and the `with_` methods, or
/// changed field by field.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct Lighting {
    /// Flat or smooth.
    pub shading: Shading,
    /// The light.
    pub light: Light,
    /// Specular strength k_s for every face (`Some(0.0)`: none at all); `None`: each
    /// material's own (`Ks`), else none.
    pub specular: Option<f32>,
    /// Specular exponent n_s for every face; `None`: each material's own (`Ns`), else 32.
    pub shininess: Option<f32>,
    /// Depth cue: how much the farthest point of the model is darkened (0: none, 1: to black).
    pub fog: f32,
}

impl Default for Lighting {
    /// The frame contract: flat headlight, no specular, no fog.
    fn default() -> Self {
        Lighting {
            shading: Shading::Flat,
            light: Light::Headlight,
            specular: None,
            shininess: None,
            fog: 0.0,
        }
    }
}

impl Lighting {
    /// This lighting with `shading` (flat or smooth).
    pub fn with_shading(mut self, shading: Shading) -> Self {
        self.shading = shading;
        self
    }

    /// This lighting with `light`.
    pub fn with_light(mut self, light: Light) -> Self {
        self.light = light;
        self
    }

    /// This lighting with specular strength `specular` for every face (`None`: each
    /// material's own).
    pub fn with_specular(mut self, specular: Option<f32>) -> Self {
        self.specular = specular;
        self
    }

    /// This lighting with specular exponent `shininess` for every face (`None`: each
    /// material's own, else 32).
    pub fn with_shininess(mut self, shininess: Option<f32>) -> Self {
        self.shininess = shininess;
        self
    }

    /// This lighting darkening the farthest point by `fog` (0: none, 1: to black).
    pub fn with_fog(mut self, fog: f32) -> Self {
        self.fog = fog;
        self
    }

    /// Whether this is the frame contract's shading, 0.3 + 0.7·|cos α| on sRGB bytes,
    /// which is kept exactly as it was; everything else is computed in linear light.
    pub fn is_classic(&self) -> bool {
        self.shading == Shading::Flat
            && self.light == Light::Headlight
            && self.specular.unwrap_or(0.0) == 0.0
            && self.fog == 0.0
    }
}

/// The sRGB transfer function inverted: encoded value v in 0..1 → linear light,
/// v/12.92 up to 0.04045, ((v + 0.055)/1.055)^2.4 above (x^2.4 = x²·(x²)^(1/5)).
const fn decode_srgb(v: f64) -> f64 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        let x = (v + 0.055) / 1.055;
        x * x * root(x * x, 5)
    }
}

/// Linear light of each sRGB byte in f64, worked out when the program is compiled.
pub(crate) const SRGB_LINEAR: [f64; 256] = {
    let mut t = [0.0; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = decode_srgb(i as f64 / 255.0);
        i += 1;
    }
    t
};

/// [`SRGB_LINEAR`] in f32, the precision lighting works in.
const SRGB_TO_LINEAR: [f32; 256] = {
    let mut t = [0.0; 256];
    let mut i = 0;
    while i < 256 {
        t[i] = SRGB_LINEAR[i] as f32;
        i += 1;
    }
    t
};

/// `SRGB_STEPS[i]`: the linear light where the rounded sRGB byte goes from i to i + 1,
/// the light of the encoded value (i + ½)/255.
const SRGB_STEPS: [f32; 255] = {
    let mut t = [0.0; 255];
    let mut i = 0;
    while i < 255 {
        t[i] = decode_srgb((i as f64 + 0.5) / 255.0) as f32;
        i += 1;
    }
    t
};

/// sRGB byte → linear light, 0..1.
pub fn srgb_to_linear(v: u8) -> f32 {
    SRGB_TO_LINEAR[v as usize]
}

/// `SRGB_BUCKETS[b]`: how many of [`SRGB_STEPS`] are at or below b/4096. The steps are
/// more than 1/4096 apart (the closest, near black, 1/(255·12.92)), so a bucket holds at
/// most one of them.
const SRGB_BUCKETS: [u8; 4096] = {
    let mut t = [0u8; 4096];
    let (mut b, mut k) = (0, 0);
    while b < 4096 {
        let start = b as f32 / 4096.0;
        while k < 255 && SRGB_STEPS[k] <= start {
            k += 1;
        }
        t[b] = k as u8;
        b += 1;
    }
    t
};

/// Linear light (clamped to 0..1) → sRGB byte, rounded: the number of steps at or below
/// `v`, found in its 1/4096 bucket and the one step that bucket may hold (the same on
/// every machine; NaN gives 0).
pub fn linear_to_srgb(v: f32) -> u8 {
    if v.is_nan() || v <= 0.0 {
        return 0; // below every step
    }
    if v >= 1.0 {
        return 255;
    }
    // v·4096 is exact (a power of two), and truncation is the floor for v > 0.
    let k = SRGB_BUCKETS[(v * 4096.0) as usize];
    k + (k < 255 && v >= SRGB_STEPS[k as usize]) as u8
}

/// Blinn–Phong in linear light, both sides of a surface lit alike:
/// c = albedo·(0.3 + 0.7·max(0, n·l)) + k_s·max(0, n·h)^n_s, with h = (l + v)/|l + v|.
///
/// `n`, `l` (toward the light) and `v` (toward the eye) are unit vectors; `albedo` is
/// linear. The normal is turned to face the eye first.
pub fn blinn_phong(albedo: [f32; 3], n: Vec3, l: Vec3, v: Vec3, ks: f32, ns: f32) -> [f32; 3] {
    let n = if n.dot(v) < 0.0 { -n } else { n };
    let diffuse = AMBIENT + DIFFUSE * n.dot(l).max(0.0);
    let h = (l + v).normalize_or_zero();
    let spec = if ks > 0.0 && n.dot(l) > 0.0 {
        ks * pow01(n.dot(h) as f64, ns as f64) as f32
    } else {
        0.0
    };
    albedo.map(|a| a * diffuse + spec)
}

/// What lighting needs for one frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightSetup {
    /// The frame contract's shading: one sRGB colour a face, no per-pixel work.
    pub(crate) classic: bool,
    pub(crate) lighting: Lighting,
    /// Toward the light in camera space; `None` for the headlight (toward the eye).
    to_light: Option<Vec3>,
    /// The nearest and farthest distance (s = −z) of the model's vertices in front.
    depth_range: (f32, f32),
    /// Linear colour the depth cue fades to (black when there is no background).
    fog_to: [f32; 3],
    /// Whether textured materials are drawn with their textures.
    pub(crate) textures: bool,
}

impl LightSetup {
    /// The frame's light in camera space, with the depth range the depth cue spans.
    pub(crate) fn new(
        lighting: &Lighting,
        view: &View,
        depth_range: (f32, f32),
        background: Option<Rgb>,
    ) -> Self {
        let to_light = match lighting.light {
            Light::Headlight => None,
            Light::Direction(d) => Some(view.direction_to_camera(d).normalize_or(Vec3::Z)),
        };
        LightSetup {
            classic: lighting.is_classic(),
            lighting: *lighting,
            to_light,
            depth_range,
            fog_to: background.map_or([0.0; 3], |c| [c.r, c.g, c.b].map(srgb_to_linear)),
            textures: true,
        }
    }
}

/// One face's constants for per-pixel lighting.
pub(crate) struct FaceShading<'a> {
    albedo: [f32; 3],
    ks: f32,
    ns: f32,
    /// The face normal in camera space (unit).
    normal: Vec3,
    smooth: bool,
    /// The two axes of the face's dominant plane, for barycentric coordinates.
    axes: (usize, usize),
    /// The texture that multiplies `albedo`, when the face has one and coordinates for it.
    texture: Option<&'a TextureMap>,
    /// The frame contract's headlight on sRGB bytes (a textured face under it).
    classic: bool,
    /// Under it, the face's brightness 0.3 + 0.7·|cos α|.
    brightness: f32,
    /// Its own colours, unlit.
    unlit: bool,
}

impl<'a> FaceShading<'a> {
    /// Also fills `corner_normals` with the face's vertex normals in camera space
    /// (smooth), each turned there from the mesh's by `to_camera`, `corner_uvs` with its
    /// corners' texture coordinates when it is drawn textured, and `corner_colours` with
    /// its vertices' colours in linear light when it has them and is lit.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        mesh: &'a Mesh,
        i: usize,
        poly: &[Vec3],
        normal: Vec3,
        to_camera: &dyn Fn(Vec3) -> Vec3,
        light: &LightSetup,
        corner_normals: &mut Vec<Vec3>,
        corner_uvs: &mut Vec<Vec2>,
        corner_colours: &mut Vec<[f32; 3]>,
    ) -> Self {
        let material = &mesh.materials()[mesh.face_material(i) as usize];
        // Lit shading blends vertex colours across the face; the one-frame headlight keeps
        // their mean, one colour a face.
        corner_colours.clear();
        if !light.classic && !mesh.vertex_colors().is_empty() && poly.len() >= 3 {
            corner_colours.extend(mesh.face(i).iter().map(|&v| {
                let c = mesh.vertex_colors()[v as usize];
                [c.r, c.g, c.b].map(srgb_to_linear)
            }));
        }
        let c = mesh.face_color(i);
        let normal = normal.normalize_or(Vec3::Z);
        let smooth = light.lighting.shading == Shading::Smooth && poly.len() >= 3;
        corner_normals.clear();
        if smooth {
            let corners = mesh.face_normals(i);
            for k in 0..poly.len() {
                let n = corners
                    .and_then(|c| c.get(k))
                    .filter(|&&n| n != crate::mesh::NO_NORMAL)
                    .map(|&n| to_camera(mesh.normals()[n as usize]).normalize_or(normal))
                    .unwrap_or(normal);
                corner_normals.push(n);
            }
        }
        let texture = textured(mesh, i, light.textures, corner_uvs);
        // Barycentrics are taken in the plane of the two axes the face is least edge-on to.
        let a = normal.abs();
        let axes = if a.x >= a.y && a.x >= a.z {
            (1, 2)
        } else if a.y >= a.z {
            (0, 2)
        } else {
            (0, 1)
        };
        FaceShading {
            albedo: [c.r, c.g, c.b].map(srgb_to_linear),
            // What the caller asks for wins over the material's own.
            ks: light.lighting.specular.or(material.specular).unwrap_or(0.0),
            ns: light
                .lighting
                .shininess
                .or(material.shininess)
                .unwrap_or(32.0)
                .max(1.0),
            normal,
            smooth,
            axes,
            texture,
            classic: light.classic,
            brightness: headlight_brightness(normal),
            unlit: material.unlit,
        }
    }

    /// The fan triangle (0, k, k + 1) of `poly` that holds camera-space point `p` (or
    /// comes nearest), and p's weights for its three corners; `None` when every fan
    /// triangle is degenerate in the face's plane.
    fn fan_weights(&self, p: Vec3, poly: &[Vec3]) -> Option<(usize, [f32; 3])> {
        let (u, v) = self.axes;
        let flat = |q: Vec3| glam::Vec2::new(q[u], q[v]);
        let p2 = flat(p);
        let mut best = (f32::NEG_INFINITY, None);
        for k in 1..poly.len() - 1 {
            let (a, b, c) = (flat(poly[0]), flat(poly[k]), flat(poly[k + 1]));
            let area = (b - a).perp_dot(c - a);
            if area == 0.0 {
                continue;
            }
            let wb = (c - b).perp_dot(p2 - b) / area; // weight of a
            let wc = (a - c).perp_dot(p2 - c) / area; // weight of b
            let wa = 1.0 - wb - wc; // weight of c
            let lowest = wb.min(wc).min(wa);
            if lowest > best.0 {
                best = (lowest, Some((k, [wb, wc, wa])));
                if lowest >= 0.0 {
                    break;
                }
            }
        }
        best.1
    }

    /// The weights of `p` for the corners of fan triangle (0, k, k + 1), as [`Self::fan_weights`].
    fn weights_in(&self, p: Vec3, poly: &[Vec3], k: usize) -> [f32; 3] {
        let (u, v) = self.axes;
        let flat = |q: Vec3| glam::Vec2::new(q[u], q[v]);
        let p2 = flat(p);
        let (a, b, c) = (flat(poly[0]), flat(poly[k]), flat(poly[k + 1]));
        let area = (b - a).perp_dot(c - a);
        if area == 0.0 {
            return [1.0, 0.0, 0.0];
        }
        let wb = (c - b).perp_dot(p2 - b) / area;
        let wc = (a - c).perp_dot(p2 - c) / area;
        [wb, wc, 1.0 - wb - wc]
    }

    /// The normal at camera-space point `p` of the face: interpolated from the corners of
    /// the fan triangle that holds it (perspective-correct, since `p` is on the face itself).
    fn normal_at(&self, p: Vec3, poly: &[Vec3], corner_normals: &[Vec3]) -> Vec3 {
        if !self.smooth {
            return self.normal;
        }
        let Some((k, [wb, wc, wa])) = self.fan_weights(p, poly) else {
            return self.normal;
        };
        let n = corner_normals[0] * wb + corner_normals[k] * wc + corner_normals[k + 1] * wa;
        n.normalize_or(self.normal)
    }

    /// The face's own colour at camera-space point `p`: its vertices' colours blended in
    /// the fan triangle that holds `p` when it has them, else its one colour.
    fn albedo_at(&self, p: Vec3, poly: &[Vec3], corner_colours: &[[f32; 3]]) -> [f32; 3] {
        if corner_colours.len() != poly.len() {
            return self.albedo;
        }
        let Some((k, w)) = self.fan_weights(p, poly) else {
            return self.albedo;
        };
        let (a, b, c) = (corner_colours[0], corner_colours[k], corner_colours[k + 1]);
        // Just outside the triangle a weight can be a little negative: no colour below 0.
        [0, 1, 2].map(|i| (a[i] * w[0] + b[i] * w[1] + c[i] * w[2]).max(0.0))
    }

    /// The lit colour at camera-space point `p` of the face (`poly`, in camera space).
    pub(crate) fn colour_at(
        &self,
        p: Vec3,
        poly: &[Vec3],
        corners: (&[Vec3], &[[f32; 3]]),
        light: &LightSetup,
    ) -> Rgb {
        let albedo = self.albedo_at(p, poly, corners.1);
        self.lit(albedo, p, poly, corners.0, light)
    }

    /// The colour of `albedo` (linear) lit at camera-space point `p` of the face.
    fn lit(
        &self,
        albedo: [f32; 3],
        p: Vec3,
        poly: &[Vec3],
        corner_normals: &[Vec3],
        light: &LightSetup,
    ) -> Rgb {
        if self.unlit {
            return Rgb::new(
                linear_to_srgb(albedo[0]),
                linear_to_srgb(albedo[1]),
                linear_to_srgb(albedo[2]),
            );
        }
        if self.classic {
            let c = Rgb::new(
                linear_to_srgb(albedo[0]),
                linear_to_srgb(albedo[1]),
                linear_to_srgb(albedo[2]),
            );
            return c.scaled(self.brightness);
        }
        let to_eye = (-p).normalize_or(Vec3::Z);
        let n = self.normal_at(p, poly, corner_normals);
        let l = light.to_light.unwrap_or(to_eye);
        let mut c = blinn_phong(albedo, n, l, to_eye, self.ks, self.ns);
        let fog = light.lighting.fog;
        if fog > 0.0 {
            let (lo, hi) = light.depth_range;
            let t = if hi > lo {
                ((-p.z - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let k = fog.min(1.0) * t;
            for (ch, to) in c.iter_mut().zip(light.fog_to) {
                *ch = *ch * (1.0 - k) + to * k;
            }
        }
        Rgb::new(
            linear_to_srgb(c[0]),
            linear_to_srgb(c[1]),
            linear_to_srgb(c[2]),
        )
    }

    /// The textured colour at `p`, whose neighbours one pixel right and one pixel down are
    /// `p_dx` and `p_dy` on the face's plane: the texture coordinates of all three,
    /// interpolated in the fan triangle that holds `p`, give the texel and the footprint.
    #[allow(clippy::too_many_arguments)]
    fn textured_colour_at(
        &self,
        texture: &TextureMap,
        (p, p_dx, p_dy): (Vec3, Vec3, Vec3),
        poly: &[Vec3],
        corners: (&[Vec3], &[[f32; 3]]),
        corner_uvs: &[Vec2],
        light: &LightSetup,
    ) -> Rgb {
        let (k, w) = self.fan_weights(p, poly).unwrap_or((1, [1.0, 0.0, 0.0]));
        let uv_of =
            |w: [f32; 3]| corner_uvs[0] * w[0] + corner_uvs[k] * w[1] + corner_uvs[k + 1] * w[2];
        let uv = uv_of(w);
        let dx = uv_of(self.weights_in(p_dx, poly, k)) - uv;
        let dy = uv_of(self.weights_in(p_dy, poly, k)) - uv;
        self.with_texel(texture, (uv, dx, dy), p, poly, corners, light)
    }

    /// The colour at `p` of the texel at `uv`, whose pixel spans `dx` and `dy` in
    /// texture coordinates, lit.
    fn with_texel(
        &self,
        texture: &TextureMap,
        (uv, dx, dy): (Vec2, Vec2, Vec2),
        p: Vec3,
        poly: &[Vec3],
        corners: (&[Vec3], &[[f32; 3]]),
        light: &LightSetup,
    ) -> Rgb {
        let t = texture.texture.sample(uv, dx, dy, texture.wrap);
        let own = self.albedo_at(p, poly, corners.1);
        let albedo = [0, 1, 2].map(|c| own[c] * t[c]);
        self.lit(albedo, p, poly, corners.0, light)
    }
}

/// Texture coordinates across a triangle as functions of the pixel: u/s, v/s and 1/s are
/// affine in screen space (s the distance along the view), so each is fitted to the
/// three projected corners, and u = (u/s)/(1/s) at every pixel: perspective-correct, and
/// with its derivatives along x and y in closed form, ∂u/∂x = (∂(u/s)/∂x − u·∂(1/s)/∂x)·s.
#[derive(Clone, Copy, Debug)]
pub(crate) struct UvPlane {
    origin: Vec2,
    /// (value at the origin, ∂/∂x, ∂/∂y) of u/s, v/s and 1/s.
    u: [f32; 3],
    v: [f32; 3],
    q: [f32; 3],
}

impl UvPlane {
    /// The plane of a triangle whose corners are at pixels `screen` and distances
    /// `s` (positive), with texture coordinates `uvs`; `None` when it is edge-on.
    pub(crate) fn new(screen: [Vec2; 3], s: [f32; 3], uvs: [Vec2; 3]) -> Option<UvPlane> {
        let (e1, e2) = (screen[1] - screen[0], screen[2] - screen[0]);
        let det = e1.perp_dot(e2);
        let r = 1.0 / det;
        if det == 0.0 || !r.is_finite() {
            return None;
        }
        // The affine function through (p_i, f_i): its gradient solves [e1; e2]·g = (f1 − f0, f2 − f0).
        let fit = |f: [f32; 3]| {
            let (d1, d2) = (f[1] - f[0], f[2] - f[0]);
            [
                f[0],
                (d1 * e2.y - d2 * e1.y) * r,
                (d2 * e1.x - d1 * e2.x) * r,
            ]
        };
        let q = s.map(|s| 1.0 / s);
        Some(UvPlane {
            origin: screen[0],
            u: fit([0, 1, 2].map(|k| uvs[k].x * q[k])),
            v: fit([0, 1, 2].map(|k| uvs[k].y * q[k])),
            q: fit(q),
        })
    }

    /// The texture coordinates at pixel position (x, y) and their change one pixel right
    /// and one pixel down.
    #[inline]
    fn at(&self, x: f32, y: f32) -> (Vec2, Vec2, Vec2) {
        let (dx, dy) = (x - self.origin.x, y - self.origin.y);
        let eval = |f: [f32; 3]| f[0] + f[1] * dx + f[2] * dy;
        // Just inside an edge, rounding can take 1/s to zero or below: keep it positive.
        let q = eval(self.q).max(f32::MIN_POSITIVE);
        let s = 1.0 / q;
        let uv = Vec2::new(eval(self.u) * s, eval(self.v) * s);
        let ddx = Vec2::new(self.u[1] - uv.x * self.q[1], self.v[1] - uv.y * self.q[1]) * s;
        let ddy = Vec2::new(self.u[2] - uv.x * self.q[2], self.v[2] - uv.y * self.q[2]) * s;
        (uv, ddx, ddy)
    }
}

/// The texture face `i` is drawn with, when textures are on, its material has one and
/// every corner has texture coordinates; `corner_uvs` gets those coordinates.
fn textured<'a>(
    mesh: &'a Mesh,
    i: usize,
    on: bool,
    corner_uvs: &mut Vec<Vec2>,
) -> Option<&'a TextureMap> {
    corner_uvs.clear();
    if !on {
        return None;
    }
    let map = mesh.materials()[mesh.face_material(i) as usize]
        .texture
        .as_ref()?;
    let corners = mesh.face_texcoords(i)?;
    for &t in corners {
        corner_uvs.push(*mesh.texcoords().get(t as usize)?);
    }
    Some(map)
}

/// The one colour face `i` is drawn in where it cannot be textured pixel by pixel (a
/// wireframe's edges): its colour times its texture's mean, in linear light.
pub(crate) fn face_colour(mesh: &Mesh, i: usize, textures: bool) -> Rgb {
    let c = mesh.face_color(i);
    let material = &mesh.materials()[mesh.face_material(i) as usize];
    match material
        .texture
        .as_ref()
        .filter(|_| needs_pixels(mesh, i, textures))
    {
        None => c,
        Some(map) => {
            let m = map.texture.mean();
            let mix = |a: u8, b: u8| linear_to_srgb(srgb_to_linear(a) * srgb_to_linear(b));
            Rgb::new(mix(c.r, m[0]), mix(c.g, m[1]), mix(c.b, m[2]))
        }
    }
}

/// Whether face `i` of `mesh` is drawn textured (or unlit), so needs the per-pixel shader
/// even under the frame contract's flat headlight.
pub(crate) fn needs_pixels(mesh: &Mesh, i: usize, textures: bool) -> bool {
    let material = &mesh.materials()[mesh.face_material(i) as usize];
    material.unlit
        || (textures
            && material.texture.is_some()
            && mesh
                .face_texcoords(i)
                .is_some_and(|c| c.iter().all(|&t| t != crate::mesh::NO_NORMAL)))
}

/// The seam between coverage and colour: the rasterizer finds which pixels of a row a
/// face covers and how its inverse depth runs along them; a shader colours those pixels.
pub(crate) trait SpanShader {
    /// Colours pixels `x0..x1` of row `y` (depth-tested in `fb`), whose inverse depth is
    /// `inv` at the centre of x0 and grows by `step` a pixel.
    fn shade_span(&self, fb: &mut Framebuffer, y: u32, x0: u32, x1: u32, inv: f32, step: f32);
}

/// One colour for the whole face: the frame contract's flat headlight, on sRGB bytes.
pub(crate) struct FlatShader(pub(crate) Rgb);

impl SpanShader for FlatShader {
    fn shade_span(&self, fb: &mut Framebuffer, y: u32, x0: u32, x1: u32, inv: f32, step: f32) {
        fb.plot_span(y, x0, x1, inv, step, self.0);
    }
}

/// Blinn–Phong per pixel, in linear light: the point of the face under each pixel centre
/// gives the view direction, the depth cue and (smooth) the interpolated normal; on a
/// textured face also the texture coordinates, perspective-correct for the same reason.
pub(crate) struct LitShader<'a> {
    /// The face's constants.
    pub(crate) face: FaceShading<'a>,
    /// The face in camera space.
    pub(crate) poly: &'a [Vec3],
    /// Its corner normals in camera space (smooth shading), as [`FaceShading::new`] made them.
    pub(crate) corner_normals: &'a [Vec3],
    /// Its corner texture coordinates (textured), as [`FaceShading::new`] made them.
    pub(crate) corner_uvs: &'a [Vec2],
    /// Its vertices' colours in linear light (lit, with vertex colours), likewise.
    pub(crate) corner_colours: &'a [[f32; 3]],
    /// How the face's inverse depth grows from one pixel row to the next.
    pub(crate) row_step: f32,
    /// A textured triangle's coordinates by pixel, when all of it is in front of the eye.
    pub(crate) uv_plane: Option<UvPlane>,
    /// The frame's light.
    pub(crate) light: &'a LightSetup,
    /// The projection, to take each pixel centre back onto the face.
    pub(crate) proj: &'a Projection,
}

impl SpanShader for LitShader<'_> {
    fn shade_span(&self, fb: &mut Framebuffer, y: u32, x0: u32, x1: u32, inv: f32, step: f32) {
        let mut inv = inv;
        let (cy, row_step) = (y as f32 + 0.5, self.row_step);
        let corners = (self.corner_normals, self.corner_colours);
        for x in x0..x1 {
            if !fb.may_win(x, y, inv) {
                inv += step;
                continue; // hidden: its colour would not be drawn
            }
            let cx = x as f32 + 0.5;
            // The camera-space point of the face seen through this pixel's centre (not
            // needed by a textured face under the headlight contract, or an unlit one).
            let p = || self.proj.unproject(cx, cy, inv);
            let colour = match (self.face.texture, &self.uv_plane) {
                (None, _) => self.face.colour_at(p(), self.poly, corners, self.light),
                (Some(texture), Some(plane)) => self.face.with_texel(
                    texture,
                    plane.at(cx, cy),
                    if self.face.classic || (self.face.unlit && corners.1.is_empty()) {
                        Vec3::ZERO
                    } else {
                        p()
                    },
                    self.poly,
                    corners,
                    self.light,
                ),
                (Some(texture), None) => {
                    let p = p();
                    // Its neighbours on the face's plane, one pixel right and one down.
                    let p_dx = self.proj.unproject(cx + 1.0, cy, inv + step);
                    let p_dy = self.proj.unproject(cx, cy + 1.0, inv + row_step);
                    self.face.textured_colour_at(
                        texture,
                        (p, p_dx, p_dy),
                        self.poly,
                        corners,
                        self.corner_uvs,
                        self.light,
                    )
                }
            };
            fb.plot(x, y, inv, colour);
            inv += step;
        }
    }
}

#[cfg(test)]
mod lighting_tests {
    use super::*;

    /// The bucketed search is the plain count of steps at or below v, everywhere: at
    /// every step, one float either side of it, and on a fine sweep.
    #[test]
    fn encoding_by_bucket_is_the_count_of_steps() {
        let count = |v: f32| SRGB_STEPS.partition_point(|&step| step <= v) as u8;
        for &step in &SRGB_STEPS {
            for v in [
                step,
                f32::from_bits(step.to_bits() - 1),
                f32::from_bits(step.to_bits() + 1),
            ] {
                assert_eq!(linear_to_srgb(v), count(v), "{v}");
            }
        }
        for i in 0..=2_000_000 {
            let v = i as f32 / 2_000_000.0;
            assert_eq!(linear_to_srgb(v), count(v), "{v}");
        }
        for v in [
            -0.0,
            -1.0,
            1.0,
            1.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
        ] {
            assert_eq!(linear_to_srgb(v), count(v), "{v}");
        }
    }

    #[test]
    fn transfer_functions_round_trip() {
        for v in [0u8, 1, 10, 50, 128, 200, 255] {
            assert_eq!(linear_to_srgb(srgb_to_linear(v)), v);
        }
        assert_eq!(linear_to_srgb(0.5), 188);
        assert_eq!(linear_to_srgb(-1.0), 0);
        assert_eq!(linear_to_srgb(2.0), 255);
        assert_eq!(linear_to_srgb(f32::NAN), 0);
    }

    /// The table gives the correctly rounded byte of the transfer function wherever the
    /// value is not within rounding of a step.
    #[test]
    fn encoding_by_table_is_the_rounded_transfer_function() {
        for i in 0..=100_000 {
            let v = i as f32 / 100_000.0;
            let x = v as f64;
            let s = if x <= 0.003_130_8 {
                x * 12.92
            } else {
                1.055 * x.powf(1.0 / 2.4) - 0.055
            } * 255.0;
            if (s - s.floor() - 0.5).abs() > 1e-4 {
                assert_eq!(linear_to_srgb(v), (s + 0.5) as u8, "{v}");
            }
        }
        for b in 0..=255u8 {
            let v = b as f64 / 255.0;
            let exact = if v <= 0.040_45 {
                v / 12.92
            } else {
                ((v + 0.055) / 1.055).powf(2.4)
            };
            assert!((srgb_to_linear(b) as f64 - exact).abs() < 1e-7, "{b}");
        }
    }

    #[test]
    fn blinn_phong_at_known_angles() {
        let white = [1.0; 3];
        // Straight toward the light (and the eye): ambient + diffuse = 1, plus the full highlight.
        let c = blinn_phong(white, Vec3::Z, Vec3::Z, Vec3::Z, 0.5, 16.0);
        assert!((c[0] - 1.5).abs() < 1e-6);
        // At 60° to the light: 0.3 + 0.7·½ = 0.65, and no specular without it.
        let at_60 = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
        let c = blinn_phong(white, at_60, Vec3::Z, Vec3::Z, 0.0, 16.0);
        assert!((c[1] - 0.65).abs() < 1e-6);
        // Facing away from the light (seen from the lit side's back): ambient only.
        let c = blinn_phong(white, Vec3::Z, -Vec3::Z, Vec3::Z, 1.0, 16.0);
        assert!((c[2] - 0.3).abs() < 1e-6);
        // The back of a surface is lit like its front.
        assert_eq!(
            blinn_phong(white, -Vec3::Z, Vec3::Z, Vec3::Z, 0.2, 8.0),
            blinn_phong(white, Vec3::Z, Vec3::Z, Vec3::Z, 0.2, 8.0)
        );
    }
}
