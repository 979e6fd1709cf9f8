//! Smooth shading, Blinn–Phong highlights, a fixed light, depth cue, anti-aliasing:
//! values at known points, and snapshots of the sphere and the torus in each mode.

use glam::Vec3;
use insta::assert_snapshot;
use tty3d::{
    Antialias, Camera, Framebuffer, Light, Lighting, Mesh, Mode, RenderOptions, Renderer, Rgb,
    Shading,
};

use crate::common::{maybe_png, picture};

fn fitted(name: &str, smooth: bool) -> Mesh {
    let mut m = tty3d::builtin(name).unwrap();
    m.fit_to_unit_sphere();
    if smooth {
        m.compute_smooth_normals(40.0);
    }
    m
}

fn draw(mesh: &Mesh, options: &RenderOptions, cols: u32, rows: u32) -> Framebuffer {
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
        yaw: 20.0,
        pitch: 30.0,
        ..Camera::default()
    };
    let mut fb = Framebuffer::new(cols, 2 * rows);
    Renderer::new().render(mesh, &camera, options, &mut fb);
    fb
}

fn lit(shading: Shading, specular: f32, light: Light, fog: f32) -> RenderOptions {
    RenderOptions::default().with_lighting(
        Lighting::default()
            .with_shading(shading)
            .with_light(light)
            .with_specular(Some(specular))
            .with_shininess(Some(24.0))
            .with_fog(fog),
    )
}

/// A square facing the camera straight on, white, at distance 2.
fn facing_square(half: f32) -> Mesh {
    let mut m = Mesh::new();
    let white = m.add_material(tty3d::Material::new("white", Rgb::new(255, 255, 255)));
    for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
        m.add_vertex(Vec3::new(x, y, 0.0)).unwrap();
    }
    m.add_face_with_material(&[0, 1, 2, 3], white).unwrap();
    m
}

fn front(distance: f32) -> Camera {
    Camera {
        distance,
        yaw: 0.0,
        pitch: 0.0,
        fov: 90.0,
        ..Camera::default()
    }
}

#[test]
fn a_face_straight_toward_the_light_is_fully_lit_and_a_light_behind_leaves_ambient() {
    let sq = facing_square(1.0);
    // Light from the eye, no specular: 0.3 + 0.7·cos, cos ≈ 1 near the axis → white (the
    // headlight comes from the eye, so a pixel just off the axis is a hair below 1).
    let fb = tty3d::render(
        &sq,
        &front(2.0),
        &lit(Shading::Smooth, 0.0, Light::Headlight, 0.0),
        8,
        8,
    );
    assert!(
        fb.pixel(4, 4).is_some_and(|c| c.r >= 253),
        "{:?}",
        fb.pixel(4, 4)
    );
    // Straight toward a fixed light: exactly 1.
    let fb = tty3d::render(
        &sq,
        &front(2.0),
        &lit(Shading::Flat, 0.0, Light::Direction(Vec3::Z), 0.0),
        8,
        8,
    );
    assert_eq!(fb.pixel(4, 4), Some(Rgb::new(255, 255, 255)));
    // A light from behind the square: ambient 0.3 only → sRGB 149.
    let fb = tty3d::render(
        &sq,
        &front(2.0),
        &lit(Shading::Flat, 0.0, Light::Direction(-Vec3::Z), 0.0),
        8,
        8,
    );
    assert_eq!(fb.pixel(4, 4), Some(Rgb::new(149, 149, 149)));
    // A light at 60° to the normal: 0.3 + 0.7·½ = 0.65 → sRGB 211.
    let d = Vec3::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
    let fb = tty3d::render(
        &sq,
        &front(2.0),
        &lit(Shading::Flat, 0.0, Light::Direction(d), 0.0),
        8,
        8,
    );
    assert_eq!(fb.pixel(4, 4), Some(Rgb::new(211, 211, 211)));
}

#[test]
fn a_fixed_light_stays_put_while_the_camera_orbits() {
    let sphere = fitted("sphere", true);
    let from_above = lit(Shading::Smooth, 0.0, Light::Direction(Vec3::Y), 0.0);
    // Looking from above and from below: the top is lit, the bottom in ambient light.
    let top = draw(&sphere, &from_above, 30, 10);
    let camera_below = Camera {
        pitch: -60.0,
        ..Camera::default()
    };
    let mut below = Framebuffer::new(30, 20);
    Renderer::new().render(&sphere, &camera_below, &from_above, &mut below);
    let mean_luma = |fb: &Framebuffer| {
        let px: Vec<u32> = (0..fb.height())
            .flat_map(|y| (0..fb.width()).filter_map(move |x| fb.pixel(x, y)))
            .map(|c| c.luma() as u32)
            .collect();
        px.iter().sum::<u32>() / px.len().max(1) as u32
    };
    assert!(
        mean_luma(&top) > mean_luma(&below) + 30,
        "{} vs {}",
        mean_luma(&top),
        mean_luma(&below)
    );
}

#[test]
fn anti_aliased_coverage_of_a_half_covered_pixel_is_half() {
    // A white square whose right edge runs down the middle of pixel column 6 (x = 6.5).
    // fov 90°, H = 8 → f = 4; distance 2 puts x = 1 at 4 + 4·1/2 = 6: so half = 1.25 → 6.5.
    let sq = facing_square(1.25);
    let options = RenderOptions::default()
        .with_antialias(Antialias::new(4).unwrap())
        .with_background(Some(Rgb::new(0, 0, 0)));
    let fb = tty3d::render(&sq, &front(2.0), &options, 8, 8);
    // Half white, half black, averaged in linear light: 0.5 → sRGB 188.
    assert_eq!(fb.pixel(6, 4), Some(Rgb::new(188, 188, 188)));
    assert_eq!(fb.pixel(4, 4), Some(Rgb::new(255, 255, 255)));
    assert_eq!(
        fb.pixel(7, 4),
        Some(Rgb::new(0, 0, 0)),
        "the background is painted"
    );
    // Without a background the edge keeps hard coverage: drawn where most samples are.
    let hard = RenderOptions::default().with_antialias(Antialias::new(4).unwrap());
    let fb = tty3d::render(&sq, &front(2.0), &hard, 8, 8);
    assert_eq!(
        fb.pixel(6, 4),
        Some(Rgb::new(255, 255, 255)),
        "8 of 16 samples: drawn"
    );
    assert_eq!(fb.pixel(7, 4), None);
    // --aa 1 is exactly the plain frame.
    let plain = tty3d::render(&sq, &front(2.0), &RenderOptions::default(), 8, 8);
    let one = RenderOptions::default().with_antialias(Antialias::new(1).unwrap());
    assert_eq!(tty3d::render(&sq, &front(2.0), &one, 8, 8), plain);
}

#[test]
fn the_depth_cue_darkens_the_far_side() {
    let torus = fitted("torus", false);
    let fogged = draw(
        &torus,
        &lit(Shading::Flat, 0.0, Light::Headlight, 0.9),
        40,
        12,
    );
    let clear = draw(
        &torus,
        &lit(Shading::Flat, 0.0, Light::Direction(Vec3::Z), 0.0),
        40,
        12,
    );
    let sum = |fb: &Framebuffer| {
        (0..24)
            .flat_map(|y| (0..40).map(move |x| (x, y)))
            .filter_map(|(x, y)| fb.pixel(x, y))
            .map(|c| c.luma() as u32)
            .sum::<u32>()
    };
    assert!(
        sum(&fogged) < sum(&clear),
        "{} vs {}",
        sum(&fogged),
        sum(&clear)
    );
}

#[test]
fn snapshots_in_each_mode() {
    for name in ["sphere", "torus"] {
        let modes: [(&str, RenderOptions, bool); 6] = [
            ("flat", RenderOptions::default(), false),
            (
                "smooth",
                lit(Shading::Smooth, 0.0, Light::Headlight, 0.0),
                true,
            ),
            (
                "smooth_specular",
                lit(Shading::Smooth, 0.5, Light::Headlight, 0.0),
                true,
            ),
            (
                "light_from_above",
                lit(
                    Shading::Smooth,
                    0.3,
                    Light::Direction(Vec3::new(0.3, 1.0, 0.2)),
                    0.0,
                ),
                true,
            ),
            (
                "fog",
                lit(Shading::Smooth, 0.0, Light::Headlight, 0.7),
                true,
            ),
            (
                "aa4_background",
                lit(Shading::Smooth, 0.0, Light::Headlight, 0.0)
                    .with_antialias(Antialias::new(4).unwrap())
                    .with_background(Some(Rgb::new(16, 16, 32))),
                true,
            ),
        ];
        let mut all = String::new();
        for (mode, options, smooth) in modes {
            let fb = draw(&fitted(name, smooth), &options, 36, 10);
            maybe_png(&fb, &format!("{name}_{mode}"));
            all += &format!("--- {mode}\n{}", picture(&fb));
        }
        assert_snapshot!(format!("{name}_lighting_modes"), all);
    }
    let _ = Mode::Solid;
}

/// What the caller asks for wins over a material's own highlight. Regression: an MTL's
/// `Ks`/`Ns` overrode `--specular`/`--shininess`, and `--specular 0` could not turn a
/// material's highlight off.
#[test]
fn the_options_specular_wins_over_the_materials() {
    let dir = crate::common::scratch().join(format!("tty3d-ks-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sphere = tty3d::uv_sphere(24, 16);
    let mut obj = String::from("mtllib shiny.mtl\nusemtl shiny\n");
    for p in sphere.positions() {
        obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for f in sphere.faces() {
        obj += &format!(
            "f {}\n",
            f.iter()
                .map(|i| (i + 1).to_string())
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    std::fs::write(
        dir.join("shiny.mtl"),
        "newmtl shiny\nKd 0.6 0.6 0.6\nKs 1 1 1\nNs 8\n",
    )
    .unwrap();
    std::fs::write(dir.join("plain.mtl"), "newmtl shiny\nKd 0.6 0.6 0.6\n").unwrap();
    std::fs::write(dir.join("shiny.obj"), &obj).unwrap();
    std::fs::write(dir.join("plain.obj"), obj.replace("shiny.mtl", "plain.mtl")).unwrap();
    let load = |name: &str| {
        let mut m = tty3d::load(&dir.join(name)).unwrap().mesh;
        m.fit_to_unit_sphere();
        m.compute_smooth_normals(40.0);
        m
    };
    let (shiny, plain) = (load("shiny.obj"), load("plain.obj"));
    let with = |specular: Option<f32>, shininess: Option<f32>| {
        RenderOptions::default().with_lighting(
            Lighting::default()
                .with_shading(Shading::Smooth)
                .with_specular(specular)
                .with_shininess(shininess),
        )
    };
    let frame = |m: &Mesh, o: RenderOptions| {
        picture(&draw(m, &o, 40, 12)) + &tty3d::to_ansi(&draw(m, &o, 40, 12))
    };
    // The material's own highlight, unless told otherwise...
    let own = frame(&shiny, with(None, None));
    assert!(
        own != frame(&plain, with(None, None)),
        "no highlight from Ks"
    );
    // ...and `Some(0.0)` turns it off: the same as a material without one.
    assert!(
        frame(&shiny, with(Some(0.0), None)) == frame(&plain, with(None, None)),
        "specular 0 left the material's highlight on"
    );
    // A strength and an exponent given win over Ks 1 and Ns 8.
    let given = frame(&shiny, with(Some(0.3), Some(50.0)));
    assert!(
        given == frame(&plain, with(Some(0.3), Some(50.0))),
        "the material's Ks or Ns won over the options"
    );
    assert!(given != own);
    let _ = std::fs::remove_dir_all(&dir);
}
