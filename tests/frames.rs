//! Whole frames as snapshots: the plain picture (one character per pixel) for every
//! scene, and the exact ANSI bytes (escapes shown as `\x1b`) where the encoder matters.

use glam::Vec3;
use insta::assert_snapshot;
use tty3d::{Camera, Mesh, Mode};

use crate::common::{frame, maybe_png, picture, render_with, visible_ansi};

fn builtin(name: &str) -> Mesh {
    tty3d::builtin(name).unwrap()
}

#[test]
fn cube() {
    let fb = frame(
        &builtin("cube"),
        40,
        12,
        Camera::DEFAULT_YAW,
        Camera::DEFAULT_PITCH,
        Mode::Solid,
    );
    maybe_png(&fb, "cube");
    assert_snapshot!("cube_text", picture(&fb));
    assert_snapshot!("cube_ansi", visible_ansi(&fb));
}

#[test]
fn tetrahedron() {
    let fb = frame(&builtin("tetrahedron"), 40, 12, 20.0, 10.0, Mode::Solid);
    maybe_png(&fb, "tetrahedron");
    assert_snapshot!("tetrahedron_text", picture(&fb));
}

#[test]
fn sphere() {
    let fb = frame(
        &builtin("sphere"),
        40,
        12,
        Camera::DEFAULT_YAW,
        Camera::DEFAULT_PITCH,
        Mode::Solid,
    );
    maybe_png(&fb, "sphere");
    assert_snapshot!("sphere_text", picture(&fb));
}

#[test]
fn torus() {
    let fb = frame(&builtin("torus"), 48, 14, 10.0, 35.0, Mode::Solid);
    maybe_png(&fb, "torus");
    assert_snapshot!("torus_text", picture(&fb));
}

#[test]
fn wireframe() {
    let cube = frame(
        &builtin("cube"),
        40,
        12,
        Camera::DEFAULT_YAW,
        Camera::DEFAULT_PITCH,
        Mode::Wireframe,
    );
    maybe_png(&cube, "cube_wireframe");
    assert_snapshot!("cube_wireframe_text", picture(&cube));
    assert_snapshot!("cube_wireframe_ansi", visible_ansi(&cube));
    let torus = frame(&builtin("torus"), 48, 14, 10.0, 35.0, Mode::Wireframe);
    maybe_png(&torus, "torus_wireframe");
    assert_snapshot!("torus_wireframe_text", picture(&torus));
}

/// A five-pointed star as one concave 10-gon, seen from the front and from an angle.
#[test]
fn concave_ngon() {
    let mut star = Mesh::new();
    let ring: Vec<u32> = (0..10)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / 10.0;
            let r = if k % 2 == 0 { 1.0 } else { 0.4 };
            star.add_vertex(Vec3::new(r * a.sin(), r * a.cos(), 0.0))
                .unwrap()
        })
        .collect();
    star.add_face(&ring).unwrap();
    let front = frame(&star, 32, 12, 0.0, 0.0, Mode::Solid);
    maybe_png(&front, "star_front");
    assert_snapshot!("star_front_text", picture(&front));
    // From behind and above: an open surface shows from both sides.
    let behind = frame(&star, 32, 12, 150.0, 30.0, Mode::Solid);
    assert_snapshot!("star_behind_text", picture(&behind));
}

/// The camera inside the cube: the near faces are clipped away, the far ones seen from inside.
#[test]
fn camera_partly_inside_the_model() {
    let mut cube = builtin("cube");
    cube.fit_to_unit_sphere();
    let camera = Camera {
        distance: 0.5,
        fov: 90.0,
        ..Camera::default()
    };
    let fb = render_with(&cube, &camera, 40, 12, Mode::Solid);
    maybe_png(&fb, "inside_cube");
    assert_snapshot!("inside_cube_text", picture(&fb));
    // Every pixel is covered: inside a closed box there is no background to see.
    assert!(
        (0..24).all(|y| (0..40).all(|x| fb.pixel(x, y).is_some())),
        "{fb}"
    );
}

/// Two boxes that pass through each other: the depth buffer draws their intersection.
#[test]
fn intersecting_surfaces() {
    let mut m = Mesh::new();
    let red = m.add_material(tty3d::Material::new("red", tty3d::Rgb::new(230, 80, 60)));
    for (offset, scale, material) in [
        (Vec3::ZERO, Vec3::new(1.0, 0.4, 0.4), 0),
        (Vec3::ZERO, Vec3::new(0.4, 1.0, 0.6), red),
    ] {
        let cube = tty3d::builtin("cube").expect("a built-in");
        let base = m.positions().len() as u32;
        for &p in cube.positions() {
            m.add_vertex(p * scale + offset).unwrap();
        }
        for f in cube.faces() {
            let f: Vec<u32> = f.iter().map(|i| i + base).collect();
            m.add_face_with_material(&f, material).unwrap();
        }
    }
    let fb = frame(&m, 40, 12, 30.0, 20.0, Mode::Solid);
    maybe_png(&fb, "intersecting");
    assert_snapshot!("intersecting_text", picture(&fb));
}
