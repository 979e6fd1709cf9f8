//! Properties of whole frames: face order does not matter, shared edges leave no cracks.

use glam::Vec3;
use proptest::prelude::*;
use tty3d::{Camera, Mesh, Mode};

use crate::common::render_with;

fn with_faces_in_order(mesh: &Mesh, order: &[usize]) -> Mesh {
    let mut m = Mesh::new();
    for &p in mesh.positions() {
        m.add_vertex(p).unwrap();
    }
    for &i in order {
        m.add_face(mesh.face(i)).unwrap();
    }
    m
}

fn camera(yaw: f32, pitch: f32, distance: f32) -> Camera {
    Camera {
        distance,
        yaw,
        pitch,
        ..Camera::default()
    }
}

/// A square of n × n quads in the plane z = 0, interior corners jittered in x, y and z.
fn jittered_grid(n: usize, jitter: &[(f32, f32, f32)]) -> Mesh {
    let mut m = Mesh::new();
    for j in 0..=n {
        for i in 0..=n {
            let border = i == 0 || j == 0 || i == n || j == n;
            let (dx, dy, dz) = if border {
                (0.0, 0.0, 0.0)
            } else {
                jitter[(j * (n + 1) + i) % jitter.len()]
            };
            let at = |k: usize, d: f32| (k as f32 + d) / n as f32 * 2.0 - 1.0;
            m.add_vertex(Vec3::new(at(i, dx), at(j, dy), dz * 0.2))
                .unwrap();
        }
    }
    let v = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            m.add_face(&[v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)])
                .unwrap();
        }
    }
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn face_order_never_changes_the_image(
        order in Just((0..tty3d::builtin("torus").unwrap().face_count()).collect::<Vec<_>>()).prop_shuffle(),
        yaw in -180f32..180.0,
        pitch in -89f32..89.0,
        wire in any::<bool>(),
    ) {
        let torus = tty3d::builtin("torus").unwrap();
        let mode = if wire { Mode::Wireframe } else { Mode::Solid };
        let cam = camera(yaw, pitch, 3.5);
        let a = render_with(&torus, &cam, 48, 16, mode);
        let b = render_with(&with_faces_in_order(&torus, &order), &cam, 48, 16, mode);
        prop_assert_eq!(&a, &b, "\n{}\n{}", a, b);
    }

    /// Through the whole pipeline (camera, projection, fixed point), a jittered grid leaves
    /// no background pixel inside the square it tiles. Its border is the square's, so its
    /// projection covers the projected square's inside however the jitter folds it.
    #[test]
    fn shared_edges_leave_no_cracks(
        jitter in prop::collection::vec((-0.4f32..0.4, -0.4f32..0.4, -1f32..1.0), 49),
        yaw in -60f32..60.0,
        pitch in -60f32..60.0,
        distance in 1.3f32..4.0,
    ) {
        let grid = jittered_grid(7, &jitter);
        let mut square = Mesh::new();
        for p in [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]] {
            square.add_vertex(Vec3::from(p)).unwrap();
        }
        square.add_face(&[0, 1, 2, 3]).unwrap();
        let cam = camera(yaw, pitch, distance);
        let g = render_with(&grid, &cam, 60, 20, Mode::Solid);
        let s = render_with(&square, &cam, 60, 20, Mode::Solid);
        // Inside the square: a pixel covered together with its eight neighbours, so that
        // sub-pixel differences along the border do not count.
        for y in 1..39 {
            for x in 1..59 {
                let interior = (-1i32..=1).all(|dy| (-1i32..=1).all(|dx| {
                    s.pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32).is_some()
                }));
                if interior {
                    prop_assert!(g.pixel(x, y).is_some(), "crack at ({}, {})\n{}", x, y, g);
                }
            }
        }
    }
}
