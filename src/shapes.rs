//! Built-in models, usable by name in place of a file, and their OBJ form for `models/`.

use std::fmt::Write as _;

use glam::Vec3;

use crate::fmath::sin_cos_deg;
use crate::mesh::Mesh;

/// The names of the built-in models.
pub const BUILTIN_NAMES: &[&str] = &["cube", "tetrahedron", "sphere", "torus"];

/// The built-in model called `name`, or `None` when there is none.
pub fn builtin(name: &str) -> Option<Mesh> {
    match name {
        "cube" => Some(cube()),
        "tetrahedron" => Some(tetrahedron()),
        "sphere" => Some(uv_sphere(32, 16)),
        "torus" => Some(torus(1.0, 0.4, 36, 18)),
        _ => None,
    }
}

fn mesh_from(positions: impl IntoIterator<Item = Vec3>, faces: &[&[u32]]) -> Mesh {
    let mut m = Mesh::new();
    for p in positions {
        // Built-in coordinates are finite by construction.
        let _ = m.add_vertex(p);
    }
    for f in faces {
        let _ = m.add_face(f);
    }
    m
}

/// The cube [−1, 1]³: 8 vertices, 6 quads wound counter-clockwise seen from outside.
pub fn cube() -> Mesh {
    let corners = (0..8).map(|i| {
        let s = |bit: u32| if i & bit != 0 { 1.0 } else { -1.0 };
        Vec3::new(s(1), s(2), s(4))
    });
    mesh_from(
        corners,
        &[
            &[0, 4, 6, 2], // −X
            &[1, 3, 7, 5], // +X
            &[0, 1, 5, 4], // −Y
            &[2, 6, 7, 3], // +Y
            &[0, 2, 3, 1], // −Z
            &[4, 5, 7, 6], // +Z
        ],
    )
}

/// The regular tetrahedron on alternate corners of the cube [−1, 1]³.
pub fn tetrahedron() -> Mesh {
    mesh_from(
        [
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(-1.0, 1.0, -1.0),
            Vec3::new(1.0, -1.0, -1.0),
        ],
        &[&[0, 1, 3], &[0, 2, 1], &[0, 3, 2], &[1, 2, 3]],
    )
}

/// The unit sphere as `slices` × `stacks` patches of longitude and latitude: quads,
/// and triangles at the poles; 2·slices·(stacks − 1) triangles in all.
///
/// `slices` is at least 3 and `stacks` at least 2 (smaller values are raised).
pub fn uv_sphere(slices: u32, stacks: u32) -> Mesh {
    let (slices, stacks) = (slices.max(3), stacks.max(2));
    let mut m = Mesh::new();
    let _ = m.add_vertex(Vec3::Y); // north pole: 0
    for j in 1..stacks {
        let (sin_polar, cos_polar) = sin_cos_deg(180.0 * j as f64 / stacks as f64);
        for i in 0..slices {
            let (sin_az, cos_az) = sin_cos_deg(360.0 * i as f64 / slices as f64);
            let p = glam::DVec3::new(sin_polar * sin_az, cos_polar, sin_polar * cos_az);
            let _ = m.add_vertex(p.as_vec3());
        }
    }
    let south = slices * (stacks - 1) + 1;
    let _ = m.add_vertex(-Vec3::Y);
    let ring = |j: u32, i: u32| 1 + (j - 1) * slices + i % slices;
    for i in 0..slices {
        let _ = m.add_face(&[0, ring(1, i), ring(1, i + 1)]);
    }
    for j in 1..stacks - 1 {
        for i in 0..slices {
            let _ = m.add_face(&[
                ring(j, i),
                ring(j + 1, i),
                ring(j + 1, i + 1),
                ring(j, i + 1),
            ]);
        }
    }
    for i in 0..slices {
        let _ = m.add_face(&[south, ring(stacks - 1, i + 1), ring(stacks - 1, i)]);
    }
    m
}

/// A torus about the Y axis: tube radius `minor` around a circle of radius `major`,
/// `segments` quads around the ring times `sides` around the tube.
pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
    let (segments, sides) = (segments.max(3), sides.max(3));
    let mut m = Mesh::new();
    for i in 0..segments {
        let (sin_u, cos_u) = sin_cos_deg(360.0 * i as f64 / segments as f64);
        for j in 0..sides {
            let (sin_v, cos_v) = sin_cos_deg(360.0 * j as f64 / sides as f64);
            let r = major as f64 + minor as f64 * cos_v;
            let p = glam::DVec3::new(r * sin_u, minor as f64 * sin_v, r * cos_u);
            let _ = m.add_vertex(p.as_vec3());
        }
    }
    let at = |i: u32, j: u32| (i % segments) * sides + j % sides;
    for i in 0..segments {
        for j in 0..sides {
            let _ = m.add_face(&[at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    m
}

/// The mesh as OBJ text (`v` and `f` lines, 1-based), as shipped in `models/`.
///
/// Coordinates use Rust's shortest round-trip form, so reading the text back gives
/// bit-identical positions.
pub fn to_obj(mesh: &Mesh, title: &str) -> String {
    let mut s = format!("# {title}, written by tty3d\n");
    for p in mesh.positions() {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for f in mesh.faces() {
        s.push('f');
        for i in f {
            let _ = write!(s, " {}", i + 1);
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shade::newell_normal;

    /// Every edge of a closed, consistently wound mesh is used once in each direction.
    fn assert_closed_and_consistent(m: &Mesh) {
        let mut edges = std::collections::HashMap::new();
        for f in m.faces() {
            for k in 0..f.len() {
                *edges.entry((f[k], f[(k + 1) % f.len()])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            assert_eq!(n, 1, "edge {a}-{b} used {n} times one way");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
        }
    }

    #[test]
    fn builtins_are_closed_and_face_outwards() {
        for name in BUILTIN_NAMES {
            let m = builtin(name).unwrap();
            assert_closed_and_consistent(&m);
            // Outward: the normal points away from the origin (true for all but the torus's inner side).
            if *name != "torus" {
                for f in m.faces() {
                    let pts: Vec<Vec3> = f.iter().map(|&i| m.positions()[i as usize]).collect();
                    let centre = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
                    assert!(
                        newell_normal(&pts).dot(centre) > 0.0,
                        "{name} face {f:?} faces inwards"
                    );
                }
            }
        }
        assert!(builtin("dodecahedron").is_none());
    }

    #[test]
    fn the_sphere_counts_its_triangles() {
        let m = uv_sphere(8, 4);
        assert_eq!(m.triangle_count(), 2 * 8 * 3);
        assert!(
            m.positions()
                .iter()
                .all(|p| (p.length() - 1.0).abs() < 1e-6)
        );
    }

    #[test]
    fn obj_text_round_trips() {
        let m = builtin("torus").unwrap();
        let text = to_obj(&m, "torus");
        let back = crate::load::parse_model(text.as_bytes(), std::path::Path::new("torus.obj"))
            .unwrap()
            .mesh;
        assert_eq!(back.positions(), m.positions());
        assert!(back.faces().eq(m.faces()));
    }
}
