//! Which parts of a mesh are closed and consistently oriented, and which way they face:
//! the faces of such a part that are turned away from the eye are always hidden behind
//! the part's own front faces, so they need not be drawn.
//!
//! A part is a set of faces connected through shared vertices. It is closed and
//! consistently oriented when every edge of its faces is used exactly twice, once in each
//! direction (a watertight surface whose neighbouring faces agree on their winding); its
//! signed volume V = Σ det(p₀, pₖ, pₖ₊₁)/6 over the fan triangles of its faces then says
//! whether the windings turn outward (V > 0: counter-clockwise seen from outside) or
//! inward.

use super::Mesh;

/// The closed parts of a mesh, as [`Mesh::closed_parts`] finds them.
#[derive(Clone, Debug, Default)]
pub(crate) struct ClosedParts {
    /// The part of each vertex (vertices used by no face have a part of their own).
    part_of_vertex: Vec<u32>,
    /// Per part: +1 when closed and wound outward, −1 when closed and wound inward, 0 when
    /// open, inconsistent or flat (its faces must always be drawn).
    facing: Vec<i8>,
}

impl ClosedParts {
    /// Finds the closed parts of `mesh`: O(E log E) for E edges, done once per mesh.
    pub(crate) fn of(mesh: &Mesh) -> Self {
        let n = mesh.positions.len();
        // Parts by union–find over the vertices of each face.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(parent: &mut [u32], mut v: u32) -> u32 {
            while parent[v as usize] != v {
                let up = parent[parent[v as usize] as usize];
                parent[v as usize] = up; // path halving
                v = up;
            }
            v
        }
        for f in mesh.faces() {
            let a = root(&mut parent, f[0]);
            for &v in &f[1..] {
                let b = root(&mut parent, v);
                if a != b {
                    parent[b as usize] = a;
                }
            }
        }
        let mut part_of_vertex = vec![u32::MAX; n];
        let mut parts = 0u32;
        let mut part_of_root = vec![u32::MAX; n];
        for v in 0..n as u32 {
            let r = root(&mut parent, v) as usize;
            if part_of_root[r] == u32::MAX {
                part_of_root[r] = parts;
                parts += 1;
            }
            part_of_vertex[v as usize] = part_of_root[r];
        }
        let mut facing = vec![1i8; parts as usize];
        // Every edge, as (lower vertex, higher vertex) with its direction in the lowest bit.
        let mut edges: Vec<u64> = Vec::with_capacity(mesh.indices.len());
        for f in mesh.faces() {
            for k in 0..f.len() {
                let (a, b) = (f[k], f[(k + 1) % f.len()]);
                if a == b {
                    facing[part_of_vertex[a as usize] as usize] = 0; // a degenerate edge
                }
                let (lo, hi, forward) = if a < b { (a, b, 1) } else { (b, a, 0) };
                edges.push((lo as u64) << 33 | (hi as u64) << 1 | forward);
            }
        }
        edges.sort_unstable();
        // Each undirected edge exactly twice, once each way: (lo, hi, 0) then (lo, hi, 1).
        let mut i = 0;
        while i < edges.len() {
            let edge = edges[i] >> 1;
            let mut j = i;
            while j < edges.len() && edges[j] >> 1 == edge {
                j += 1;
            }
            let paired = j - i == 2 && edges[i] & 1 == 0 && edges[i + 1] & 1 == 1;
            if !paired {
                let lo = (edge >> 32) as usize;
                facing[part_of_vertex[lo] as usize] = 0;
            }
            i = j;
        }
        // The sign of each closed part's volume, from its fan triangles, about a point of
        // the part (its first vertex) so that large coordinates cancel.
        let mut volume = vec![0f64; parts as usize];
        let mut origin = vec![None; parts as usize];
        for f in mesh.faces() {
            let part = part_of_vertex[f[0] as usize] as usize;
            if facing[part] == 0 {
                continue;
            }
            let o = *origin[part].get_or_insert(mesh.positions[f[0] as usize].as_dvec3());
            let p = |v: u32| mesh.positions[v as usize].as_dvec3() - o;
            for k in 1..f.len() - 1 {
                volume[part] += p(f[0]).dot(p(f[k]).cross(p(f[k + 1])));
            }
        }
        for (s, v) in facing.iter_mut().zip(&volume) {
            if *s != 0 {
                *s = if *v > 0.0 {
                    1
                } else if *v < 0.0 {
                    -1
                } else {
                    0
                };
            }
        }
        ClosedParts {
            part_of_vertex,
            facing,
        }
    }

    /// Whether any part is closed.
    pub(crate) fn any_closed(&self) -> bool {
        self.facing.iter().any(|&f| f != 0)
    }

    /// How many parts there are.
    pub(crate) fn parts(&self) -> usize {
        self.facing.len()
    }

    /// The part of vertex `v`.
    pub(crate) fn part_of(&self, v: u32) -> usize {
        self.part_of_vertex[v as usize] as usize
    }

    /// +1 / −1 when part `part` is closed and wound outward / inward, else 0.
    pub(crate) fn facing(&self, part: usize) -> i8 {
        self.facing[part]
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;

    fn tetra(flip: bool) -> Mesh {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let mut faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        if flip {
            for f in &mut faces {
                f.swap(1, 2);
            }
        }
        Mesh::from_faces(p, faces).unwrap()
    }

    #[test]
    fn a_closed_part_is_found_with_its_winding() {
        assert_eq!(ClosedParts::of(&tetra(false)).facing(0), 1);
        assert_eq!(ClosedParts::of(&tetra(true)).facing(0), -1);
        let cube = crate::shapes::builtin("cube").unwrap();
        let parts = ClosedParts::of(&cube);
        assert_eq!((parts.parts(), parts.facing(0)), (1, 1));
    }

    #[test]
    fn open_inconsistent_and_separate_parts_are_told_apart() {
        // A tetrahedron without a face is open.
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let open = Mesh::from_faces(p, [[0, 2, 1], [0, 1, 3], [0, 3, 2]]).unwrap();
        assert_eq!(ClosedParts::of(&open).facing(0), 0);
        // One face wound the other way: closed but inconsistent.
        let odd = Mesh::from_faces(p, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 3, 2]]).unwrap();
        assert_eq!(ClosedParts::of(&odd).facing(0), 0);
        // A closed tetrahedron beside an open square: two parts, each judged alone.
        let mut two = tetra(false);
        let q: Vec<u32> = [
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(6.0, 0.0, 0.0),
            Vec3::new(6.0, 1.0, 0.0),
        ]
        .into_iter()
        .map(|v| two.add_vertex(v).unwrap())
        .collect();
        two.add_face(&q).unwrap();
        let parts = ClosedParts::of(&two);
        assert_eq!(parts.parts(), 2);
        assert_eq!(parts.facing(parts.part_of(0)), 1);
        assert_eq!(parts.facing(parts.part_of(q[0])), 0);
    }
}
