//! The orbit camera and the perspective projection: the contract every frame follows.
//!
//! World space is right-handed with +Y up. The camera orbits a target T at distance d
//! with yaw ψ and pitch θ (degrees):
//!
//! ```text
//! eye = T + d·(cos θ·sin ψ, sin θ, cos θ·cos ψ)        looking at T, up +Y
//! ```
//!
//! Camera space has the eye at the origin, +X to the right of the screen, +Y up and the
//! view along −Z. For an image of W × H pixels and a vertical field of view `fov`,
//!
//! ```text
//! f  = (H/2) / tan(fov/2)
//! px = W/2 + f·x/(−z)       py = H/2 − f·y/(−z)        (z < 0 is in front)
//! ```

use glam::{DVec3, Vec2, Vec3};

use crate::fmath::{greater, lesser, sin_cos_deg};

/// Which of a model's axes points up: the world is +Y up, and a Z-up model (most STL
/// and CAD files) lies on its side until it is turned.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum UpAxis {
    /// +X up.
    X,
    /// −X up.
    NegX,
    /// +Y up: the world's own, nothing turned (glTF's by its specification, and OBJ's by habit).
    #[default]
    Y,
    /// −Y up.
    NegY,
    /// +Z up.
    Z,
    /// −Z up.
    NegZ,
}

impl UpAxis {
    /// The order the viewer's `u` key steps through them.
    pub const CYCLE: [UpAxis; 6] = [
        UpAxis::Y,
        UpAxis::Z,
        UpAxis::NegY,
        UpAxis::NegZ,
        UpAxis::X,
        UpAxis::NegX,
    ];

    /// The rotation (model → world, a quarter or half turn) that takes this axis to +Y.
    ///
    /// Its entries are 0 and ±1, so it moves coordinates exactly: Z up turns −90° about
    /// X, (x, y, z) ↦ (x, z, −y), so a Z-up model's −Y front faces +Z, toward the
    /// default camera.
    pub fn to_world(self) -> glam::Mat4 {
        use glam::{Mat4, Vec4};
        let m = |x: [f32; 3], y: [f32; 3], z: [f32; 3]| {
            // Columns: where model X, Y and Z go.
            Mat4::from_cols(
                Vec4::new(x[0], x[1], x[2], 0.0),
                Vec4::new(y[0], y[1], y[2], 0.0),
                Vec4::new(z[0], z[1], z[2], 0.0),
                Vec4::W,
            )
        };
        match self {
            UpAxis::Y => Mat4::IDENTITY,
            UpAxis::Z => m([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
            UpAxis::NegY => m([1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
            UpAxis::NegZ => m([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
            UpAxis::X => m([0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
            UpAxis::NegX => m([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        }
    }

    /// The next axis in [`UpAxis::CYCLE`].
    pub fn next(self) -> UpAxis {
        let i = Self::CYCLE.iter().position(|&a| a == self).unwrap_or(0);
        Self::CYCLE[(i + 1) % Self::CYCLE.len()]
    }

    /// The axis as `--up` spells it: `y`, `-z`, ….
    pub fn name(self) -> &'static str {
        match self {
            UpAxis::X => "x",
            UpAxis::NegX => "-x",
            UpAxis::Y => "y",
            UpAxis::NegY => "-y",
            UpAxis::Z => "z",
            UpAxis::NegZ => "-z",
        }
    }
}

/// An orbit camera: where it looks, from how far, from which direction, how wide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The point looked at (T).
    pub target: Vec3,
    /// Distance from the target to the eye (d > 0).
    pub distance: f32,
    /// Yaw ψ in degrees, about +Y; 0 puts the eye on +Z of the target.
    pub yaw: f32,
    /// Pitch θ in degrees, clamped to ±[`Camera::PITCH_LIMIT`]; positive looks down from above.
    pub pitch: f32,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov: f32,
}

impl Default for Camera {
    /// Looking at the origin from the default three-quarter view, framing the unit sphere.
    fn default() -> Self {
        Camera {
            target: Vec3::ZERO,
            distance: 3.0,
            yaw: Camera::DEFAULT_YAW,
            pitch: Camera::DEFAULT_PITCH,
            fov: Camera::DEFAULT_FOV,
        }
    }
}

impl Camera {
    /// The pitch is kept within ±`PITCH_LIMIT` degrees, just under straight up or down.
    pub const PITCH_LIMIT: f32 = 89.9;
    /// The default yaw: a three-quarter view, so a cube shows three faces.
    pub const DEFAULT_YAW: f32 = 35.0;
    /// The default pitch: looking slightly down.
    pub const DEFAULT_PITCH: f32 = 25.0;
    /// The default vertical field of view.
    pub const DEFAULT_FOV: f32 = 50.0;

    /// The orbit camera at `eye` looking at `target` with vertical field of view `fov`
    /// (up is +Y): distance |eye − target|, yaw ψ = atan2(dx, dz), pitch θ = atan2(dy,
    /// √(dx² + dz²)). Straight above or below the target the pitch is kept at
    /// ±[`Camera::PITCH_LIMIT`], as the orbit keeps it.
    ///
    /// ```
    /// use tty3d::{Camera, glam::Vec3};
    /// let c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, 40.0);
    /// assert_eq!((c.yaw, c.pitch, c.distance, c.fov), (0.0, 0.0, 5.0, 40.0));
    /// assert!((c.view().eye() - Vec3::new(0.0, 0.0, 5.0)).length() < 1e-5);
    /// ```
    pub fn look_at(eye: Vec3, target: Vec3, fov: f32) -> Camera {
        let d = (eye - target).as_dvec3();
        let flat = (d.x * d.x + d.z * d.z).sqrt();
        Camera {
            target,
            distance: d.length() as f32,
            yaw: crate::fmath::atan2_deg(d.x, d.z) as f32,
            pitch: (crate::fmath::atan2_deg(d.y, flat) as f32)
                .clamp(-Camera::PITCH_LIMIT, Camera::PITCH_LIMIT),
            fov,
        }
    }

    /// The distance at which a sphere of `radius` about the target just fits a
    /// `width × height` image of square pixels at vertical field of view `fov`, with a 5%
    /// margin: d = 1.05·r / sin(α), α the smaller of the vertical and horizontal half-angles.
    pub fn framing_distance(radius: f32, fov: f32, width: u32, height: u32) -> f32 {
        Self::framing_distance_for_aspect(radius, fov, width, height, 1.0)
    }

    /// [`Camera::framing_distance`] for pixels `aspect` times as tall as they are wide
    /// (the horizontal focal length is f·aspect).
    pub fn framing_distance_for_aspect(
        radius: f32,
        fov: f32,
        width: u32,
        height: u32,
        aspect: f32,
    ) -> f32 {
        // Half angles v (vertical) and h (horizontal, tan h = (W/2)/(f·aspect)); the
        // narrower one α frames the sphere: d = 1.05·r / sin α, and since both are in
        // [0°, 90°), sin α = min(sin v, sin h) with sin h = tan h/√(1 + tan² h).
        let (sin_v, cos_v) = sin_cos_deg(fov as f64 / 2.0);
        let f = (height.max(1) as f64 / 2.0) * cos_v / sin_v;
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect as f64
        } else {
            1.0
        };
        let tan_h = width.max(1) as f64 / 2.0 / (f * aspect);
        let sin_h = tan_h / (1.0 + tan_h * tan_h).sqrt();
        let r = if radius > 0.0 { radius as f64 } else { 1.0 };
        (1.05 * r / sin_v.min(sin_h)) as f32
    }

    /// How much of the frame a filled view's limiting dimension the model spans: 95%, a
    /// margin of 2.5% each side.
    pub const FILL: f32 = 0.95;

    /// This camera's view direction (yaw, pitch) and field of view, with the target and
    /// distance that make `points` (each placed by `transform`) fill a `width × height`
    /// image of pixels `aspect` times as tall as wide: their projection centred, spanning
    /// [`Camera::FILL`] of the width or of the height, whichever limits.
    ///
    /// The maths: with the view's basis (R, U, B) and D the eye's depth along B, a point
    /// p is inside the image when |p·R − t_R| ≤ a·(D − p·B), a = FILL·(W/2)/(f·aspect),
    /// and alike along U with b = FILL·(H/2)/f. The smallest D for which some t_R fits
    /// every point is D_R = (max(p·R + a·p·B) − min(p·R − a·p·B))/(2a), at the centre
    /// t_R = (max(p·R + a·p·B) + min(p·R − a·p·B))/2; the larger of D_R and D_U limits.
    /// `None` when there are no points, or they are all one point.
    pub fn filling(
        self,
        points: &[Vec3],
        transform: glam::Mat4,
        (width, height): (u32, u32),
        aspect: f32,
    ) -> Option<Camera> {
        let view = Camera {
            target: Vec3::ZERO,
            distance: 1.0,
            ..self
        }
        .view();
        let (a, b) = self.fill_slopes(width, height, aspect);
        let basis = [view.right, view.up, view.back].map(|v| v.as_dvec3());
        // (The identity, as a one-frame run of a Y-up model has, is left out: x·1 + 0 is x,
        // but that −0 becomes +0, which the sums and extremes below never tell apart.)
        let identity = transform == glam::Mat4::IDENTITY;
        let place = |p: Vec3| {
            let p = if identity {
                p
            } else {
                transform.transform_point3(p)
            }
            .as_dvec3();
            [p.dot(basis[0]), p.dot(basis[1]), p.dot(basis[2])]
        };
        // One pass: each axis's bounds at its slope, and the depth range. (Kept by a
        // comparison, which skips a NaN as `f64::max` does and is one instruction, two
        // points at a time; `max` spends three or four on NaN.)
        let (mut hi_r, mut lo_r, mut hi_u, mut lo_u) = (f64::MIN, f64::MAX, f64::MIN, f64::MAX);
        let (mut max_b, mut min_b) = (f64::MIN, f64::MAX);
        for &p in points {
            let [r, u, back] = place(p);
            hi_r = greater(hi_r, r + a * back);
            lo_r = lesser(lo_r, r - a * back);
            hi_u = greater(hi_u, u + b * back);
            lo_u = lesser(lo_u, u - b * back);
            max_b = greater(max_b, back);
            min_b = lesser(min_b, back);
        }
        if points.is_empty() || !(hi_r.is_finite() && lo_r.is_finite()) {
            return None;
        }
        let (d_r, d_u) = ((hi_r - lo_r) / (2.0 * a), (hi_u - lo_u) / (2.0 * b));
        let size = (hi_r - lo_r).max(hi_u - lo_u).max(max_b - min_b);
        if size.is_nan() || size <= 0.0 || !d_r.is_finite() || !d_u.is_finite() {
            return None;
        }
        // Every point in front of the near plane, however flat the model is seen.
        let depth = d_r.max(d_u).max(max_b + size * 1e-3);
        // The limiting direction is centred by its own bounds; the other spans less than
        // its slope allows at this depth: the slope k at which it would just fill,
        // (hi(k) − lo(k))/(2k) = depth, centres it the same way. It is found by bisection
        // (the left side falls as k grows) over a second pass's candidates: in each of
        // 1024 slices of depth, the points highest and lowest along each axis. Within a
        // slice another point may lead by k times its thickness at most, a few
        // hundredths of a percent of the model: far under a pixel.
        const SLICES: usize = 1024;
        let thickness = (max_b - min_b) / SLICES as f64;
        let slice = |back: f64| {
            if thickness > 0.0 {
                // (Through i64, which converts in one instruction: the same slice as
                // through usize for every quotient, NaN and out of range included.)
                (((back - min_b) / thickness) as i64).clamp(0, SLICES as i64 - 1) as usize
            } else {
                0
            }
        };
        // Only an axis that does not limit needs them (see `centre` below); most often
        // that is one of the two, and a model that fills both needs no second pass.
        let fills = |k: f64, (hi, lo): (f64, f64)| (hi - lo) / (2.0 * k) >= depth;
        let need = [!fills(a, (hi_r, lo_r)), !fills(b, (hi_u, lo_u))];
        // A loop for each axis that needs them, so that each point is compared only
        // where it counts.
        let kept = match need {
            [true, true] => extremes_by_slice::<true, true>(points, place, slice, SLICES),
            [true, false] => extremes_by_slice::<true, false>(points, place, slice, SLICES),
            [false, true] => extremes_by_slice::<false, true>(points, place, slice, SLICES),
            [false, false] => Vec::new(),
        };
        // Per axis: (coordinate along it, depth) of each slice's highest and lowest point.
        let candidates = candidates(&kept);
        // (max(c + k·back), min(c − k·back)) along `axis` for slope k, over its candidates.
        let bounds = |axis: usize, k: f64| {
            candidates[axis]
                .iter()
                .fold((f64::MIN, f64::MAX), |(hi, lo), p| {
                    (hi.max(p[0] + k * p[1]), lo.min(p[0] - k * p[1]))
                })
        };
        let centre = |axis: usize, k: f64, (hi, lo): (f64, f64)| {
            if fills(k, (hi, lo)) {
                return (hi + lo) / 2.0;
            }
            let (mut small, mut large) = (0.0f64, k);
            for _ in 0..40 {
                let mid = (small + large) / 2.0;
                let (hi, lo) = bounds(axis, mid);
                if mid > 0.0 && (hi - lo) / (2.0 * mid) > depth {
                    small = mid;
                } else {
                    large = mid;
                }
                if large - small <= k * 1e-4 {
                    break;
                }
            }
            let (hi, lo) = bounds(axis, large);
            (hi + lo) / 2.0
        };
        let (t_r, t_u) = (centre(0, a, (hi_r, lo_r)), centre(1, b, (hi_u, lo_u)));
        // The target on the model's middle depth, so that zooming and turning stay near it.
        let t_b = (max_b + min_b) / 2.0;
        let target = basis[0] * t_r + basis[1] * t_u + basis[2] * t_b;
        Some(Camera {
            target: target.as_vec3(),
            distance: (depth - t_b) as f32,
            ..self
        })
    }

    /// The distance from `target` at which `points` (placed by `transform`) stay inside
    /// the image, with [`Camera::FILL`]'s margin, at every yaw of a turn about the vertical
    /// axis through `target` at this camera's pitch: the distance a turntable keeps, so
    /// that the picture does not pulse as the model turns.
    ///
    /// A point turning about the axis sweeps a circle of radius ρ at height y, and a
    /// wider circle at the same height needs at least the distance of a narrower one (its
    /// positions along the view include the other's). So only the widest circle of each
    /// of 1024 slices of height counts, taken at both ends of its slice (never nearer
    /// than the points need); each is tried every 5° of yaw, and the result padded by 1%
    /// for the angles between.
    pub fn turntable_distance(
        &self,
        points: &[Vec3],
        transform: glam::Mat4,
        (width, height): (u32, u32),
        aspect: f32,
    ) -> Option<f32> {
        let (a, b) = self.fill_slopes(width, height, aspect);
        let target = self.target.as_dvec3();
        let placed = || {
            points
                .iter()
                .map(move |&p| transform.transform_point3(p).as_dvec3() - target)
        };
        let (lo_y, hi_y) = placed().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
        if !(lo_y.is_finite() && hi_y.is_finite()) {
            return None;
        }
        const SLICES: usize = 1024;
        let thickness = (hi_y - lo_y) / SLICES as f64;
        // Per slice: the widest radius, and the lowest and highest height in it.
        let mut slices = vec![(f64::MIN, f64::MAX, f64::MIN); SLICES];
        for p in placed() {
            let k = if thickness > 0.0 {
                (((p.y - lo_y) / thickness) as usize).min(SLICES - 1)
            } else {
                0
            };
            let rho = (p.x * p.x + p.z * p.z).sqrt();
            let s = &mut slices[k];
            *s = (s.0.max(rho), s.1.min(p.y), s.2.max(p.y));
        }
        let circles: Vec<glam::DVec3> = slices
            .iter()
            .filter(|s| s.0 >= 0.0)
            .flat_map(|&(rho, lo, hi)| {
                [
                    glam::DVec3::new(0.0, lo, rho),
                    glam::DVec3::new(0.0, hi, rho),
                ]
            })
            .collect();
        let mut depth = f64::MIN;
        for k in 0..72 {
            let view = Camera {
                target: Vec3::ZERO,
                distance: 1.0,
                yaw: k as f32 * 5.0,
                ..*self
            }
            .view();
            let basis = [view.right, view.up, view.back].map(|v| v.as_dvec3());
            for p in &circles {
                let (r, u, back) = (p.dot(basis[0]), p.dot(basis[1]), p.dot(basis[2]));
                // |r| ≤ a·(D − back) and |u| ≤ b·(D − back).
                depth = depth.max(back + r.abs() / a).max(back + u.abs() / b);
            }
        }
        (depth.is_finite() && depth > 0.0).then_some((depth * 1.01) as f32)
    }

    /// a = FILL·(W/2)/(f·aspect) and b = FILL·(H/2)/f: the slopes the view's edges allow,
    /// less the margin.
    fn fill_slopes(&self, width: u32, height: u32, aspect: f32) -> (f64, f64) {
        let (sin_v, cos_v) = sin_cos_deg(self.fov as f64 / 2.0);
        let f = (height.max(1) as f64 / 2.0) * cos_v / sin_v;
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect as f64
        } else {
            1.0
        };
        let fill = Self::FILL as f64;
        (
            fill * (width.max(1) as f64 / 2.0) / (f * aspect),
            fill * (height.max(1) as f64 / 2.0) / f,
        )
    }

    /// The camera's basis and position, fixed for one frame.
    pub fn view(&self) -> View {
        // Trigonometry in f64, and our own (the same bits on every machine): the frame must
        // not move when only the last bit of a sine would.
        let (sin_yaw, cos_yaw) = sin_cos_deg(self.yaw as f64);
        let (sin_pitch, cos_pitch) =
            sin_cos_deg(self.pitch.clamp(-Camera::PITCH_LIMIT, Camera::PITCH_LIMIT) as f64);
        let dir = DVec3::new(cos_pitch * sin_yaw, sin_pitch, cos_pitch * cos_yaw);
        let target = self.target.as_dvec3();
        let eye = target + dir * self.distance as f64;
        // back = −forward = dir; right = forward × up; up' = right × forward (= back × right).
        let back = dir;
        let right = DVec3::Y.cross(back).normalize();
        let up = back.cross(right);
        View {
            eye,
            right: right.as_vec3(),
            up: up.as_vec3(),
            back: back.as_vec3(),
            near: self.near(),
        }
    }

    /// The near-plane distance: one thousandth of the orbit distance.
    ///
    /// Geometry nearer than this is clipped away, so nothing is ever divided by a z near zero.
    pub fn near(&self) -> f32 {
        (self.distance * 1e-3).max(1e-6)
    }

    /// The focal length in pixels for an image `height` pixels tall: f = (H/2)/tan(fov/2).
    pub fn focal_length(&self, height: u32) -> f32 {
        let (sin, cos) = sin_cos_deg(self.fov as f64 / 2.0);
        ((height as f64 / 2.0) * cos / sin) as f32
    }
}

/// The world-to-camera transform of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    eye: DVec3,
    right: Vec3,
    up: Vec3,
    back: Vec3,
    near: f32,
}

impl View {
    /// World → camera space: (x, y, z) = ((p − eye)·right, (p − eye)·up, (p − eye)·back).
    #[inline]
    pub fn to_camera(&self, p: Vec3) -> Vec3 {
        // Subtract in f64 so that a model far from the origin (--no-fit) keeps its precision.
        let d = (p.as_dvec3() - self.eye).as_vec3();
        Vec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.back))
    }

    /// [`View::to_camera`] of four points at once, lane by lane: the same operations in
    /// the same order on each, so the same bits, laid out so that the compiler does the
    /// four together.
    #[inline]
    pub(crate) fn four_to_camera(&self, p: [Vec3; 4]) -> [Vec3; 4] {
        let (e, r, u, b) = (self.eye, self.right, self.up, self.back);
        let d = |v: [f32; 4], e: f64| {
            [
                (v[0] as f64 - e) as f32,
                (v[1] as f64 - e) as f32,
                (v[2] as f64 - e) as f32,
                (v[3] as f64 - e) as f32,
            ]
        };
        let x = d([p[0].x, p[1].x, p[2].x, p[3].x], e.x);
        let y = d([p[0].y, p[1].y, p[2].y, p[3].y], e.y);
        let z = d([p[0].z, p[1].z, p[2].z, p[3].z], e.z);
        // d·a as `Vec3::dot` sums it: (x·ax + y·ay) + z·az.
        let dot = |a: Vec3| {
            [
                x[0] * a.x + y[0] * a.y + z[0] * a.z,
                x[1] * a.x + y[1] * a.y + z[1] * a.z,
                x[2] * a.x + y[2] * a.y + z[2] * a.z,
                x[3] * a.x + y[3] * a.y + z[3] * a.z,
            ]
        };
        let (cx, cy, cz) = (dot(r), dot(u), dot(b));
        [
            Vec3::new(cx[0], cy[0], cz[0]),
            Vec3::new(cx[1], cy[1], cz[1]),
            Vec3::new(cx[2], cy[2], cz[2]),
            Vec3::new(cx[3], cy[3], cz[3]),
        ]
    }

    /// The eye position in world space.
    pub fn eye(&self) -> Vec3 {
        self.eye.as_vec3()
    }

    /// A world-space direction in camera space (rotation only).
    pub fn direction_to_camera(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.right), v.dot(self.up), v.dot(self.back))
    }

    /// The near-plane distance: points with z > −near are clipped.
    pub fn near(&self) -> f32 {
        self.near
    }
}

/// The perspective projection of camera space onto a `width × height` pixel image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projection {
    /// Image width W in pixels.
    pub width: u32,
    /// Image height H in pixels.
    pub height: u32,
    /// Focal length f in pixels (vertical).
    pub focal: f32,
    /// Pixel height over width a: the horizontal focal length is f·a (1 for square pixels).
    pub aspect: f32,
}

impl Projection {
    /// The projection of `camera` onto a `width × height` image.
    pub fn new(camera: &Camera, width: u32, height: u32) -> Self {
        Projection {
            width,
            height,
            focal: camera.focal_length(height),
            aspect: 1.0,
        }
    }

    /// The same projection for pixels `aspect` times as tall as they are wide.
    pub fn with_aspect(self, aspect: f32) -> Self {
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        Projection { aspect, ..self }
    }

    /// The camera-space point at distance 1/`inv_depth` along the eye ray through pixel
    /// position (px, py): the inverse of [`Projection::project`].
    #[inline]
    pub fn unproject(&self, px: f32, py: f32, inv_depth: f32) -> Vec3 {
        let s = 1.0 / inv_depth;
        let x = (px - self.width as f32 * 0.5) / (self.focal * self.aspect);
        let y = -(py - self.height as f32 * 0.5) / self.focal;
        Vec3::new(x * s, y * s, -s)
    }

    /// Pixel coordinates of a camera-space point in front of the camera (z < 0):
    /// px = W/2 + f·a·x/(−z), py = H/2 − f·y/(−z), with a = 1 for square pixels.
    #[inline]
    pub fn project(&self, p: Vec3) -> Vec2 {
        let k = self.focal / -p.z;
        Vec2::new(
            self.width as f32 * 0.5 + p.x * k * self.aspect,
            self.height as f32 * 0.5 - p.y * k,
        )
    }
}

/// A slice's extremes: the (coordinate, depth) of its highest and lowest point along R,
/// then along U.
type SliceExtremes = [[f64; 2]; 4];

/// The extremes of a slice no point has fallen in yet (which no point's coordinate
/// reaches: they are f32 at most, however placed).
const NO_EXTREMES: SliceExtremes = [
    [f64::MIN, 0.0],
    [f64::MAX, 0.0],
    [f64::MIN, 0.0],
    [f64::MAX, 0.0],
];

/// Below this many points, [`extremes_by_slice`] sorts them by slice rather than filling
/// a table of every slice (64 KiB, written and then walked whole: the cube's framing
/// took 11 µs with it, 1.4 µs without).
const FEW_POINTS: usize = 256;

/// [`slice_extremes`] of the points that fall in each slice, for the slices `0..slices`
/// that some point falls in, in order: by a table of all of them, or for few points by
/// sorting them by slice. The same extremes either way.
fn extremes_by_slice<const R: bool, const U: bool>(
    points: &[Vec3],
    place: impl Fn(Vec3) -> [f64; 3],
    slice: impl Fn(f64) -> usize,
    slices: usize,
) -> Vec<SliceExtremes> {
    if points.len() < FEW_POINTS {
        return few_slice_extremes::<R, U>(points, place, slice);
    }
    let mut table = vec![NO_EXTREMES; slices];
    slice_extremes::<R, U>(points, place, slice, &mut table);
    table
}

/// For each point (as `place` puts it, in `slice` of depth), keeps in `extremes[slice]`
/// the (coordinate, depth) of the highest and lowest point along R (entries 0 and 1,
/// when `R`) and along U (entries 2 and 3, when `U`). The first of equals is kept.
#[inline(always)]
fn slice_extremes<const R: bool, const U: bool>(
    points: &[Vec3],
    place: impl Fn(Vec3) -> [f64; 3],
    slice: impl Fn(f64) -> usize,
    extremes: &mut [SliceExtremes],
) {
    // A run of points placed and sliced first, then their extremes kept: the placing and
    // the division, with no branch, run several points at a time, and a mispredicted
    // comparison below waits on no division.
    let mut run = [(0usize, [0.0f64; 3]); 256];
    for points in points.chunks(run.len()) {
        for (q, &p) in run.iter_mut().zip(points) {
            let placed = place(p);
            *q = (slice(placed[2]), placed);
        }
        for &(s, [r, u, back]) in &run[..points.len()] {
            if let Some(e) = extremes.get_mut(s) {
                keep_extremes::<R, U>(e, [r, u], back);
            }
        }
    }
}

/// [`slice_extremes`] with no table of every slice: the points sorted by slice (stably,
/// so that a slice's points keep their order and the first of equals is the same one),
/// each slice's extremes kept as its points pass. Only the slices some point falls in.
fn few_slice_extremes<const R: bool, const U: bool>(
    points: &[Vec3],
    place: impl Fn(Vec3) -> [f64; 3],
    slice: impl Fn(f64) -> usize,
) -> Vec<SliceExtremes> {
    let mut placed: Vec<(usize, [f64; 3])> = points
        .iter()
        .map(|&p| {
            let q = place(p);
            (slice(q[2]), q)
        })
        .collect();
    placed.sort_by_key(|&(s, _)| s);
    let mut kept: Vec<SliceExtremes> = Vec::new();
    let mut current = None;
    for (s, [r, u, back]) in placed {
        if current != Some(s) {
            current = Some(s);
            kept.push(NO_EXTREMES);
        }
        if let Some(e) = kept.last_mut() {
            keep_extremes::<R, U>(e, [r, u], back);
        }
    }
    kept
}

/// Keeps a point at `[r, u]`, `back` in `e` where it is higher or lower than what `e`
/// holds along R (when `R`) and along U (when `U`); an equal point is not kept.
///
/// (By a branch a comparison: chosen without one, each store waits on the one before
/// wherever points run on in one slice, and igea's framing took 1.10 → 1.40 ms, though
/// the bunny's, whose extremes change more often, 0.45 → 0.35.)
#[inline(always)]
fn keep_extremes<const R: bool, const U: bool>(e: &mut SliceExtremes, [r, u]: [f64; 2], back: f64) {
    for (k, v, high, wanted) in [
        (0, r, true, R),
        (1, r, false, R),
        (2, u, true, U),
        (3, u, false, U),
    ] {
        if wanted && ((high && v > e[k][0]) || (!high && v < e[k][0])) {
            e[k] = [v, back];
        }
    }
}

/// Per axis (R, then U), the (coordinate, depth) of each slice's highest and lowest
/// point, slice by slice; none for a slice no point fell in, or an axis not asked for.
fn candidates(kept: &[SliceExtremes]) -> [Vec<[f64; 2]>; 2] {
    [0, 2].map(|k| {
        kept.iter()
            .flat_map(|e| [e[k], e[k + 1]])
            .filter(|c| c[0].abs() < f64::MAX / 2.0) // a slice no point fell in
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn at_zero_yaw_and_pitch_the_eye_is_on_plus_z_with_x_to_the_right() {
        let cam = Camera {
            target: Vec3::ZERO,
            distance: 4.0,
            yaw: 0.0,
            pitch: 0.0,
            fov: 90.0,
        };
        let v = cam.view();
        assert!(close(v.eye(), Vec3::new(0.0, 0.0, 4.0)));
        assert!(close(v.to_camera(Vec3::ZERO), Vec3::new(0.0, 0.0, -4.0)));
        assert!(close(v.to_camera(Vec3::X), Vec3::new(1.0, 0.0, -4.0)));
        assert!(close(v.to_camera(Vec3::Y), Vec3::new(0.0, 1.0, -4.0)));
    }

    #[test]
    fn yaw_90_puts_the_eye_on_plus_x_and_pitch_looks_down() {
        let cam = Camera {
            yaw: 90.0,
            pitch: 0.0,
            distance: 2.0,
            ..Camera::default()
        };
        assert!(close(cam.view().eye(), Vec3::new(2.0, 0.0, 0.0)));
        let cam = Camera {
            yaw: 0.0,
            pitch: 30.0,
            distance: 2.0,
            ..Camera::default()
        };
        assert!(close(cam.view().eye(), Vec3::new(0.0, 1.0, 3f32.sqrt())));
        // the target is still straight ahead
        assert!(close(
            cam.view().to_camera(Vec3::ZERO),
            Vec3::new(0.0, 0.0, -2.0)
        ));
    }

    #[test]
    fn pitch_is_clamped_just_under_straight_up() {
        let cam = Camera {
            pitch: 120.0,
            ..Camera::default()
        };
        let v = cam.view();
        assert!(v.eye().is_finite());
        assert!(v.eye().y < cam.distance);
        assert!(v.eye().y > cam.distance * 0.9999);
    }

    #[test]
    fn each_up_axis_turns_exactly_onto_plus_y_without_a_mirror() {
        let axes = [
            (UpAxis::X, Vec3::X),
            (UpAxis::NegX, -Vec3::X),
            (UpAxis::Y, Vec3::Y),
            (UpAxis::NegY, -Vec3::Y),
            (UpAxis::Z, Vec3::Z),
            (UpAxis::NegZ, -Vec3::Z),
        ];
        for (up, v) in axes {
            let m = up.to_world();
            assert_eq!(m.transform_vector3(v), Vec3::Y, "{up:?}");
            assert_eq!(m.determinant(), 1.0, "{up:?} must turn, not mirror");
            assert_eq!(
                m.transform_point3(Vec3::new(0.25, -3.5, 7.0))
                    .abs()
                    .to_array()
                    .map(|c| c.to_bits())
                    .iter()
                    .copied()
                    .collect::<std::collections::BTreeSet<_>>(),
                [0.25f32, 3.5, 7.0].map(f32::to_bits).into_iter().collect(),
                "coordinates move exactly"
            );
        }
        // A Z-up model's front (−Y) faces the default camera (+Z).
        assert_eq!(UpAxis::Z.to_world().transform_vector3(-Vec3::Y), Vec3::Z);
        let mut a = UpAxis::Y;
        for _ in 0..6 {
            a = a.next();
        }
        assert_eq!(a, UpAxis::Y);
    }

    #[test]
    fn projection_follows_the_contract() {
        let cam = Camera {
            fov: 90.0,
            ..Camera::default()
        };
        // H = 48 → f = 24 / tan(45°) = 24.
        let p = Projection::new(&cam, 80, 48);
        assert!((p.focal - 24.0).abs() < 1e-5);
        assert_eq!(p.project(Vec3::new(0.0, 0.0, -5.0)), Vec2::new(40.0, 24.0));
        // x' = x·f/(−z): 1·24/2 = 12 right of centre; y up is screen up.
        assert_eq!(p.project(Vec3::new(1.0, 1.0, -2.0)), Vec2::new(52.0, 12.0));
    }

    #[test]
    fn framing_distance_fits_the_sphere_in_the_narrower_direction() {
        // A wide image: the vertical half-angle of 30° limits, d = 1.05 / sin 30° = 2.1.
        let d = Camera::framing_distance(1.0, 60.0, 200, 48);
        assert!((d - 2.1).abs() < 1e-5);
        // A tall, narrow image: the horizontal half-angle is smaller, so the camera backs off.
        assert!(Camera::framing_distance(1.0, 60.0, 10, 48) > 2.1 * 2.0);
    }
    /// `look_at` puts the eye where it was asked, from every side and height.
    #[test]
    fn look_at_puts_the_eye_where_it_was_asked() {
        let target = Vec3::new(1.0, -2.0, 0.5);
        for eye in [
            Vec3::new(3.0, 1.0, -4.0),
            Vec3::new(-7.0, 0.0, 0.0),
            Vec3::new(0.0, 5.0, 0.1),
            Vec3::new(-2.0, -3.0, -6.0),
        ] {
            let c = Camera::look_at(eye, target, 50.0);
            let got = c.view().eye();
            assert!(
                (got - eye).length() < 1e-4 * (eye - target).length(),
                "{eye}: {got}"
            );
        }
    }

    /// Points for the slice tests: coordinates in −2..2, with repeated 0.5 and −0.
    fn sliced_points(most: usize) -> impl proptest::strategy::Strategy<Value = Vec<Vec3>> {
        use proptest::strategy::Strategy;
        proptest::collection::vec(
            proptest::array::uniform3(proptest::prop_oneof![
                3 => -2.0f32..2.0,
                1 => proptest::strategy::Just(0.5f32),
                1 => proptest::strategy::Just(-0.0f32),
            ]),
            0..most,
        )
        .prop_map(|ps| ps.into_iter().map(Vec3::from).collect())
    }

    /// The slice tests' placement: x and y as they are, depth a third of z.
    fn test_place(p: Vec3) -> [f64; 3] {
        [p.x as f64, p.y as f64, p.z as f64 * 0.3]
    }

    /// The slice tests' eight slices of depth.
    fn test_slice(back: f64) -> usize {
        ((back + 1.0) * 3.0).clamp(0.0, 7.0) as usize
    }

    /// [`slice_extremes`] of `points` into a table of the eight slices, for the axes `need`s.
    fn table_extremes(points: &[Vec3], need: [bool; 2]) -> Vec<SliceExtremes> {
        let (place, slice) = (test_place, test_slice);
        let mut table = vec![NO_EXTREMES; 8];
        match need {
            [true, true] => slice_extremes::<true, true>(points, place, slice, &mut table),
            [true, false] => slice_extremes::<true, false>(points, place, slice, &mut table),
            [false, true] => slice_extremes::<false, true>(points, place, slice, &mut table),
            [false, false] => slice_extremes::<false, false>(points, place, slice, &mut table),
        }
        table
    }

    /// Extremes as bits, to compare exactly.
    fn bits(extremes: &[SliceExtremes]) -> Vec<u64> {
        extremes
            .iter()
            .flatten()
            .flatten()
            .map(|v| v.to_bits())
            .collect()
    }

    proptest::proptest! {
        /// The identity placement is left out of the framing's passes, and that changes
        /// nothing: the camera is the one framing the points as the identity places them
        /// (−0 made +0), bit for bit, at any view.
        #[test]
        fn framing_without_a_placement_is_framing_with_the_identity(
            points in proptest::collection::vec(
                proptest::array::uniform3(proptest::prop_oneof![
                    3 => -2.0f32..2.0,
                    1 => proptest::strategy::Just(0.0f32),
                    1 => proptest::strategy::Just(-0.0f32),
                ]),
                1..40,
            ),
            yaw in -180.0f32..180.0,
            pitch in -89.0f32..89.0,
            (width, height) in (1u32..300, 1u32..200),
        ) {
            let points: Vec<Vec3> = points.into_iter().map(Vec3::from).collect();
            let placed: Vec<Vec3> = points
                .iter()
                .map(|&p| glam::Mat4::IDENTITY.transform_point3(p))
                .collect();
            let camera = Camera { yaw, pitch, ..Camera::default() };
            let frame = |ps: &[Vec3]| {
                camera
                    .filling(ps, glam::Mat4::IDENTITY, (width, height), 1.0)
                    .map(|c| (c.target.to_array().map(f32::to_bits), c.distance.to_bits()))
            };
            proptest::prop_assert_eq!(frame(&points), frame(&placed));
        }

        /// Each axis's own loop of the framing's second pass keeps what one loop for
        /// both kept, comparing only the axes asked for: the first of equal points too,
        /// across the runs of points it places before it compares (up to three of them).
        #[test]
        fn a_loop_per_axis_keeps_the_extremes_one_loop_kept(
            points in sliced_points(700),
            need in proptest::array::uniform2(proptest::bool::ANY),
        ) {
            let mut expected = vec![NO_EXTREMES; 8];
            for &p in &points {
                let [r, u, back] = test_place(p);
                let e = &mut expected[test_slice(back)];
                for (k, (v, high)) in [(r, true), (r, false), (u, true), (u, false)]
                    .into_iter()
                    .enumerate()
                {
                    if need[k / 2] && ((high && v > e[k][0]) || (!high && v < e[k][0])) {
                        e[k] = [v, back];
                    }
                }
            }
            proptest::prop_assert_eq!(bits(&table_extremes(&points, need)), bits(&expected));
        }

        /// A few points' extremes, sorted into their slices, are the table's for the slices
        /// they fall in, bit for bit, and give the same candidates: the first of equal
        /// points too, and points in any order of depth.
        #[test]
        fn few_points_sorted_by_slice_keep_what_the_table_keeps(
            points in sliced_points(80),
            need in proptest::array::uniform2(proptest::bool::ANY),
        ) {
            let (place, slice) = (test_place, test_slice);
            let few = match need {
                [true, true] => few_slice_extremes::<true, true>(&points, place, slice),
                [true, false] => few_slice_extremes::<true, false>(&points, place, slice),
                [false, true] => few_slice_extremes::<false, true>(&points, place, slice),
                [false, false] => few_slice_extremes::<false, false>(&points, place, slice),
            };
            let table = table_extremes(&points, need);
            let mut fallen_in: Vec<usize> = points.iter().map(|&p| slice(place(p)[2])).collect();
            fallen_in.sort();
            fallen_in.dedup();
            let table_fallen_in: Vec<SliceExtremes> = fallen_in.iter().map(|&k| table[k]).collect();
            proptest::prop_assert_eq!(bits(&few), bits(&table_fallen_in));
            let [few, table] = [candidates(&few), candidates(&table)].map(|c| {
                c.iter().flatten().flatten().map(|v| v.to_bits()).collect::<Vec<u64>>()
            });
            proptest::prop_assert_eq!(few, table);
        }
    }
}
