//! The model: world-space vertices, polygon faces of any size, line segments and materials.

use glam::{Vec2, Vec3};

use crate::fmath::{greater, lesser};
use crate::framebuffer::Rgb;
use crate::memory::fill_in_spare;
use crate::texture::TextureMap;

mod closed;

pub(crate) use closed::ClosedParts;

/// The colour given to faces that have no material: a soft sky blue.
pub const DEFAULT_COLOR: Rgb = Rgb::new(120, 180, 240);

/// A named surface colour, as read from an MTL `newmtl` / `Kd` pair.
///
/// It will grow (textures), so it is built by [`Material::new`] and the `with_` methods.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct Material {
    /// The material's name (`newmtl NAME`).
    pub name: String,
    /// Diffuse colour (`Kd`), in sRGB bytes.
    pub diffuse: Rgb,
    /// Specular strength (the luma of `Ks`, 0 to 1), when the material gives one.
    pub specular: Option<f32>,
    /// Specular exponent (`Ns`), when the material gives one.
    pub shininess: Option<f32>,
    /// The diffuse texture (`map_Kd`, glTF `baseColorTexture`), which multiplies the
    /// diffuse colour where a face has texture coordinates.
    pub texture: Option<TextureMap>,
    /// Drawn in its own colours, without lighting (glTF `KHR_materials_unlit`).
    pub unlit: bool,
}

impl Material {
    /// A material with the given name and diffuse colour.
    pub fn new(name: impl Into<String>, diffuse: Rgb) -> Self {
        Material {
            name: name.into(),
            diffuse,
            specular: None,
            shininess: None,
            texture: None,
            unlit: false,
        }
    }

    /// This material with diffuse texture `texture`.
    pub fn with_texture(mut self, texture: TextureMap) -> Self {
        self.texture = Some(texture);
        self
    }

    /// This material drawn without lighting (`true`) or lit as usual.
    pub fn with_unlit(mut self, unlit: bool) -> Self {
        self.unlit = unlit;
        self
    }

    /// This material with specular strength `specular` (0 to 1).
    pub fn with_specular(mut self, specular: f32) -> Self {
        self.specular = Some(specular);
        self
    }

    /// This material with specular exponent `shininess`.
    pub fn with_shininess(mut self, shininess: f32) -> Self {
        self.shininess = Some(shininess);
        self
    }
}

/// Why a face or a segment could not be added to a [`Mesh`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// A face needs at least three vertices.
    #[error("a face needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// An index does not name a vertex of the mesh.
    #[error("vertex index {index} is out of range: the mesh has {count} vertices")]
    IndexOutOfRange {
        /// The offending (zero-based) index.
        index: u32,
        /// How many vertices the mesh has.
        count: usize,
    },
    /// A material index does not name a material of the mesh.
    #[error("material index {0} is out of range")]
    MaterialOutOfRange(u32),
    /// A coordinate is NaN or infinite.
    #[error("vertex coordinates must be finite, got {0}")]
    NonFinite(Vec3),
}

/// A polygon mesh in world space.
///
/// Faces are stored flat: face `i` is the vertex list
/// `indices[face_starts[i]..face_starts[i + 1]]`, so a million triangles cost a few
/// allocations, not a million; while every face is a triangle, face `i` is
/// `indices[3i..3i + 3]` and no starts are kept at all. Material 0 always exists and is
/// the default colour.
///
/// Guarantees: every index names a vertex, every face has at least three vertices,
/// every coordinate is finite, every face's material exists.
#[derive(Clone, Debug)]
pub struct Mesh {
    positions: Vec<Vec3>,
    /// Per-vertex colours (OBJ `v x y z r g b`, PLY `red green blue`): empty, or one per vertex.
    colours: Vec<Rgb>,
    indices: Vec<u32>,
    /// Where each face's vertices start in `indices`, and after the last face where it
    /// ends: empty while every face is a triangle, so that a triangle mesh (most big
    /// models) keeps no table of them and a one-frame run touches 4 bytes a face less.
    face_starts: Vec<u32>,
    /// Runs of faces with one material: (first face, material), by first face. A model
    /// changes material rarely, so this costs a few entries, not one per face.
    material_runs: Vec<(u32, u32)>,
    /// Vertex normals as read (OBJ `vn`), for smooth shading.
    normals: Vec<Vec3>,
    /// Empty, or one per entry of `indices`: the normal of that face corner, or [`Mesh::NO_NORMAL`].
    normal_indices: Vec<u32>,
    /// Texture coordinates as read (OBJ `vt`, glTF `TEXCOORD_n`): u right, v down.
    texcoords: Vec<Vec2>,
    /// Empty, or one per entry of `indices`: the texture coordinates of that face corner,
    /// or [`Mesh::NO_NORMAL`] for none.
    texcoord_indices: Vec<u32>,
    segments: Vec<[u32; 2]>,
    /// Whether a face or segment uses each vertex, marked as they are added while every
    /// face comes in runs of triangles (see [`Mesh::add_triangles`]), so that fitting a
    /// loaded scan needs no pass over every corner: the first `positions.len()` are the
    /// vertices' (those past its length, added since a face was, are used by none), and
    /// any past those are room. `None`, not kept, once a face comes another way.
    used: Option<Vec<bool>>,
    materials: Vec<Material>,
    /// Its closed parts, found when first asked for; forgotten when faces or positions change.
    closed: std::sync::OnceLock<ClosedParts>,
}

/// The axis-aligned bounds (min, max) of `points`, `None` when there are none.
fn bounds_of(mut points: impl Iterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    let first = points.next()?;
    Some(points.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// The largest distance of `points` from `centre`, in f64: the root of the largest
/// squared distance (the root is monotonic, so it is the largest root, bit for bit), one
/// square root in all.
fn farthest(points: impl Iterator<Item = Vec3>, centre: glam::DVec3) -> f64 {
    points
        .map(|p| p.as_dvec3().distance_squared(centre))
        .fold(0.0, f64::max)
        .sqrt()
}

/// [`bounds_of`] of the points of `points` that `used` marks (all of them without marks),
/// four at a time in four sets of extremes, so that each step does not wait on the one
/// before. A point not used stands in as the first used one, which changes no extreme.
/// The least and greatest of finite numbers are the same whatever the order; only which
/// of +0 and −0 is kept can differ, which [`Mesh::fit_to_unit_sphere`] looks after.
fn bounds_of_used(points: &[Vec3], used: Option<&[bool]>) -> Option<(Vec3, Vec3)> {
    let seed = match used {
        None => *points.first()?,
        Some(marks) => points[marks.iter().position(|&u| u)?],
    };
    let less = |a: Vec3, b: Vec3| Vec3::new(lesser(a.x, b.x), lesser(a.y, b.y), lesser(a.z, b.z));
    let more =
        |a: Vec3, b: Vec3| Vec3::new(greater(a.x, b.x), greater(a.y, b.y), greater(a.z, b.z));
    let (mut lo, mut hi) = ([seed; 4], [seed; 4]);
    each_used(points, used, |k, p, used| {
        let p = if used { p } else { seed };
        lo[k] = less(lo[k], p);
        hi[k] = more(hi[k], p);
    });
    Some((lo.into_iter().reduce(less)?, hi.into_iter().reduce(more)?))
}

/// [`farthest`] of the points of `points` that `used` marks, in four sets at a time (the
/// greatest of squared distances, which are never NaN or −0, is the same bits in any
/// order). A point not used counts as at distance 0.
fn farthest_of_used(points: &[Vec3], used: Option<&[bool]>, centre: glam::DVec3) -> f64 {
    let mut far = [0.0f64; 4];
    each_used(points, used, |k, p, used| {
        let d = if used {
            p.as_dvec3().distance_squared(centre)
        } else {
            0.0
        };
        far[k] = greater(far[k], d);
    });
    far.into_iter().fold(0.0, greater).sqrt()
}

/// `each(k, p, used)` for every point `p` of `points`, `k` cycling through 0..4, and
/// whether `used` marks it (every point without marks).
#[inline(always)]
fn each_used(points: &[Vec3], used: Option<&[bool]>, mut each: impl FnMut(usize, Vec3, bool)) {
    let mut fours = points.chunks_exact(4);
    match used {
        None => {
            for four in &mut fours {
                for (k, &p) in four.iter().enumerate() {
                    each(k, p, true);
                }
            }
            for &p in fours.remainder() {
                each(0, p, true);
            }
        }
        Some(marks) => {
            let mut marked = marks.chunks_exact(4);
            for (four, marks) in (&mut fours).zip(&mut marked) {
                for (k, (&p, &u)) in four.iter().zip(marks).enumerate() {
                    each(k, p, u);
                }
            }
            for (&p, &u) in fours.remainder().iter().zip(marked.remainder()) {
                each(0, p, u);
            }
        }
    }
}

/// A face corner without a normal, in [`Mesh::face_normals`].
pub(crate) const NO_NORMAL: u32 = u32::MAX;

/// Where [`Mesh::add_triangles`]' caller puts its triangles.
pub(crate) struct Triangles<'a> {
    indices: &'a mut Vec<u32>,
    /// The mesh's marks of used vertices, one for each of its vertices while they are
    /// kept, else none.
    used: &'a mut [bool],
    /// The mesh's vertices: every corner must be one of them.
    count: usize,
}

impl Triangles<'_> {
    /// Adds the triangle `[a, b, c]`, unless a corner is not a vertex of the mesh (the
    /// error names the greatest corner).
    #[inline(always)]
    pub(crate) fn push(&mut self, [a, b, c]: [u32; 3]) -> Result<(), MeshError> {
        let most = a.max(b).max(c);
        if most as usize >= self.count {
            return Err(MeshError::IndexOutOfRange {
                index: most,
                count: self.count,
            });
        }
        self.indices.extend([a, b, c]);
        for v in [a, b, c] {
            if let Some(used) = self.used.get_mut(v as usize) {
                *used = true;
            }
        }
        Ok(())
    }
}

/// Where [`Mesh::add_vertices`]' caller puts its vertices.
pub(crate) struct Positions<'a> {
    positions: &'a mut Vec<Vec3>,
}

impl Positions<'_> {
    /// Adds the vertex `p`, unless a coordinate is NaN or infinite.
    #[inline(always)]
    pub(crate) fn push(&mut self, p: Vec3) -> Result<(), MeshError> {
        if !p.is_finite() {
            return Err(MeshError::NonFinite(p));
        }
        self.positions.push(p);
        Ok(())
    }
}

impl Default for Mesh {
    fn default() -> Self {
        Self::new()
    }
}

impl Mesh {
    /// A face corner without a normal, in [`Mesh::face_normals`] and
    /// [`Mesh::add_face_with_normals`].
    pub const NO_NORMAL: u32 = NO_NORMAL;

    /// An empty mesh whose only material is the default colour.
    pub fn new() -> Self {
        Mesh {
            positions: Vec::new(),
            colours: Vec::new(),
            indices: Vec::new(),
            face_starts: Vec::new(),
            material_runs: Vec::new(),
            normals: Vec::new(),
            normal_indices: Vec::new(),
            texcoords: Vec::new(),
            texcoord_indices: Vec::new(),
            segments: Vec::new(),
            used: Some(Vec::new()),
            materials: vec![Material::new("default", DEFAULT_COLOR)],
            closed: std::sync::OnceLock::new(),
        }
    }

    /// A mesh in one call: its vertex positions, and its faces as lists of zero-based
    /// indices into them (polygons of three or more vertices, any winding).
    ///
    /// ```
    /// use tty3d::{Mesh, glam::Vec3};
    /// let square = Mesh::from_faces(
    ///     [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
    ///     [[0, 1, 2, 3]],
    /// )?;
    /// assert_eq!((square.positions().len(), square.face_count()), (4, 1));
    /// # Ok::<(), tty3d::MeshError>(())
    /// ```
    pub fn from_faces<F: AsRef<[u32]>>(
        positions: impl IntoIterator<Item = Vec3>,
        faces: impl IntoIterator<Item = F>,
    ) -> Result<Mesh, MeshError> {
        let mut mesh = Mesh::new();
        for p in positions {
            mesh.add_vertex(p)?;
        }
        for f in faces {
            mesh.add_face(f.as_ref())?;
        }
        Ok(mesh)
    }

    /// Forgets the closed parts found for the mesh as it was, which a change makes stale.
    /// While a loader adds to the mesh there are none, and this is a load and a branch
    /// (`OnceLock::take` alone is a call, and the drop of what it takes another, for
    /// every vertex and face).
    #[inline(always)]
    fn forget_closed(&mut self) {
        if self.closed.get().is_some() {
            self.closed.take();
        }
    }

    /// Adds a vertex and returns its index; refuses NaN and infinite coordinates.
    #[inline]
    pub fn add_vertex(&mut self, p: Vec3) -> Result<u32, MeshError> {
        // (One vertex of `add_vertices`, which keeps what goes with it.)
        self.add_vertices(|positions| positions.push(p))?;
        Ok((self.positions.len() - 1) as u32)
    }

    /// Gives vertex `v` its own colour; faces with coloured vertices take their average
    /// instead of their material's colour. Vertices never coloured keep the default colour.
    pub fn set_vertex_color(&mut self, v: u32, colour: Rgb) -> Result<(), MeshError> {
        self.check_indices(&[v])?;
        if self.colours.is_empty() {
            self.colours.resize(self.positions.len(), DEFAULT_COLOR);
        }
        self.colours[v as usize] = colour;
        Ok(())
    }

    /// The per-vertex colours: empty when the model has none.
    pub fn vertex_colors(&self) -> &[Rgb] {
        &self.colours
    }

    /// Adds a vertex normal, normalised, and returns its index; a zero one stays zero (no
    /// direction), a non-finite one is refused.
    pub fn add_normal(&mut self, n: Vec3) -> Result<u32, MeshError> {
        if !n.is_finite() {
            return Err(MeshError::NonFinite(n));
        }
        self.normals.push(n.normalize_or_zero());
        Ok((self.normals.len() - 1) as u32)
    }

    /// The vertex normals read from the file.
    pub fn normals(&self) -> &[Vec3] {
        &self.normals
    }

    /// The normal index of each corner of face `i` ([`Mesh::NO_NORMAL`] where it has none), or
    /// `None` when the model has no normals at all.
    pub fn face_normals(&self, i: usize) -> Option<&[u32]> {
        self.corners_of(&self.normal_indices, i)
    }

    /// Face `i`'s entries of a per-corner list (normals, texture coordinates), or `None`
    /// when the list is empty (the model has none).
    fn corners_of<'m>(&self, list: &'m [u32], i: usize) -> Option<&'m [u32]> {
        if list.is_empty() {
            return None;
        }
        Some(&list[self.corners(i)])
    }

    /// Adds a polygon whose corners have the given normals (one per vertex, [`Mesh::NO_NORMAL`] for none).
    pub fn add_face_with_normals(
        &mut self,
        vertices: &[u32],
        normals: &[u32],
        material: u32,
    ) -> Result<(), MeshError> {
        self.add_face_with_corners(vertices, normals, &[], material)
    }

    /// Adds a polygon whose corners have the given normals and texture coordinates: each
    /// list empty (none) or one index per vertex, [`Mesh::NO_NORMAL`] for a corner without.
    pub fn add_face_with_corners(
        &mut self,
        vertices: &[u32],
        normals: &[u32],
        texcoords: &[u32],
        material: u32,
    ) -> Result<(), MeshError> {
        for (list, count) in [
            (normals, self.normals.len()),
            (texcoords, self.texcoords.len()),
        ] {
            if !list.is_empty() && list.len() != vertices.len() {
                return Err(MeshError::TooFewVertices(list.len().min(vertices.len())));
            }
            if let Some(&bad) = list
                .iter()
                .find(|&&n| n != NO_NORMAL && n as usize >= count)
            {
                return Err(MeshError::IndexOutOfRange { index: bad, count });
            }
        }
        self.add_face_with_material(vertices, material)?;
        let before = self.indices.len() - vertices.len();
        for (list, corners) in [
            (normals, &mut self.normal_indices),
            (texcoords, &mut self.texcoord_indices),
        ] {
            if list.is_empty() {
                continue; // add_face_with_material gave it NO_NORMAL corners, if it exists
            }
            if corners.is_empty() {
                corners.resize(before, NO_NORMAL);
            } else {
                corners.truncate(before);
            }
            corners.extend_from_slice(list);
        }
        Ok(())
    }

    /// Adds texture coordinates (u right, v down from the image's top-left corner, 1 its
    /// width or height) and returns their index; refuses NaN and infinite ones.
    pub fn add_texcoord(&mut self, uv: Vec2) -> Result<u32, MeshError> {
        if !uv.is_finite() {
            return Err(MeshError::NonFinite(uv.extend(0.0)));
        }
        self.texcoords.push(uv);
        Ok((self.texcoords.len() - 1) as u32)
    }

    /// The texture coordinates read from the file.
    pub fn texcoords(&self) -> &[Vec2] {
        &self.texcoords
    }

    /// The texture-coordinate index of each corner of face `i` ([`Mesh::NO_NORMAL`] where
    /// it has none), or `None` when the model has no texture coordinates at all.
    pub fn face_texcoords(&self, i: usize) -> Option<&[u32]> {
        self.corners_of(&self.texcoord_indices, i)
    }

    /// Gives every face corner without a normal a smooth one: the average of the normals
    /// of the faces around its vertex, each weighted by its angle at the vertex (which
    /// accounts for how much of the surface around the vertex it covers), over the faces whose normal is within `crease_degrees` of this face's (so
    /// a cube's edges stay sharp and a sphere turns smooth). Normals read from the file
    /// are kept.
    pub fn compute_smooth_normals(&mut self, crease_degrees: f32) {
        let faces = self.face_count();
        if faces == 0 {
            return;
        }
        // Face normals (Newell: length twice the area) and each corner's angle.
        let mut face_normal = Vec::with_capacity(faces);
        let mut corner_angle = vec![0.0f32; self.indices.len()];
        let mut pts: Vec<Vec3> = Vec::new();
        for i in 0..faces {
            let corners = self.corners(i);
            let a = corners.start;
            pts.clear();
            pts.extend(
                self.indices[corners]
                    .iter()
                    .map(|&v| self.positions[v as usize]),
            );
            face_normal.push(crate::shade::newell_normal(&pts));
            let n = pts.len();
            for k in 0..n {
                let (prev, cur, next) = (pts[(k + n - 1) % n], pts[k], pts[(k + 1) % n]);
                corner_angle[a + k] = (prev - cur).angle_between(next - cur);
                if !corner_angle[a + k].is_finite() {
                    corner_angle[a + k] = 0.0;
                }
            }
        }
        // The corners around each vertex: (face, corner index into `indices`).
        let mut start = vec![0u32; self.positions.len() + 1];
        for &v in &self.indices {
            start[v as usize + 1] += 1;
        }
        for k in 1..start.len() {
            start[k] += start[k - 1];
        }
        let mut fill = start.clone();
        let mut around = vec![(0u32, 0u32); self.indices.len()];
        for i in 0..faces {
            for c in self.corners(i) {
                let v = self.indices[c] as usize;
                around[fill[v] as usize] = (i as u32, c as u32);
                fill[v] += 1;
            }
        }
        let cos_crease = crate::fmath::sin_cos_deg(crease_degrees as f64).1 as f32;
        if self.normal_indices.is_empty() {
            self.normal_indices = vec![NO_NORMAL; self.indices.len()];
        }
        for i in 0..faces {
            let own = face_normal[i].normalize_or_zero();
            for c in self.corners(i) {
                if self.normal_indices[c] != NO_NORMAL {
                    continue;
                }
                let v = self.indices[c] as usize;
                let mut sum = Vec3::ZERO;
                for &(g, gc) in &around[start[v] as usize..start[v + 1] as usize] {
                    let ng = face_normal[g as usize].normalize_or_zero();
                    if ng.dot(own) >= cos_crease {
                        sum += ng * corner_angle[gc as usize];
                    }
                }
                let n = if sum.length_squared() > 0.0 { sum } else { own };
                self.normals.push(n.normalize_or_zero());
                self.normal_indices[c] = (self.normals.len() - 1) as u32;
            }
        }
    }

    /// The colour face `i` is drawn in: the average of its vertices' colours when the model
    /// has vertex colours, else its material's diffuse colour.
    pub fn face_color(&self, i: usize) -> Rgb {
        if self.colours.is_empty() {
            return self.materials[self.face_material(i) as usize].diffuse;
        }
        let f = self.face(i);
        let sum = f.iter().fold([0u32; 3], |[r, g, b], &v| {
            let c = self.colours[v as usize];
            [r + c.r as u32, g + c.g as u32, b + c.b as u32]
        });
        let n = f.len() as u32;
        let avg = |s: u32| ((s + n / 2) / n) as u8;
        Rgb::new(avg(sum[0]), avg(sum[1]), avg(sum[2]))
    }

    /// The colour every face is drawn in ([`Mesh::face_color`]), when it is one: no vertex
    /// colours and one material for all. (A renderer asks once a frame, not once a face.)
    pub(crate) fn one_face_color(&self) -> Option<Rgb> {
        if !self.colours.is_empty() {
            return None;
        }
        match self.material_runs[..] {
            [] => Some(self.materials[0].diffuse),
            [(0, m)] => Some(self.materials[m as usize].diffuse),
            _ => None,
        }
    }

    /// Makes room for `vertices` more vertices, so that a loader that knows its size
    /// grows the buffer once (as [`Vec::reserve`]: asked again and again, it still grows
    /// geometrically).
    pub fn reserve_vertices(&mut self, vertices: usize) {
        self.positions.reserve(vertices);
    }

    /// Makes room for `faces` more faces with `corners` vertex indices in all, so that a
    /// loader that knows its size (binary STL) grows the buffers once (as
    /// [`Vec::reserve`]).
    pub fn reserve_faces(&mut self, faces: usize, corners: usize) {
        // Triangles alone keep no starts (see `face_starts`).
        if !self.face_starts.is_empty() || corners != 3 * faces {
            self.face_starts.reserve(faces + 1);
        }
        self.indices.reserve(corners);
    }

    /// Has the memory of the next `vertices` positions and `corners` face indices of the
    /// room reserved filled in at once (see [`fill_in_spare`]), for a loader that knows
    /// or guesses its counts and is about to write them: at most what is reserved, and
    /// at most `most_bytes` a buffer (a file's size: a header's counts are only known to
    /// fit in the file, a byte a record, and what is filled in is memory taken at once).
    pub(crate) fn fill_in_reserved(&mut self, vertices: usize, corners: usize, most_bytes: usize) {
        let most = |each: usize| most_bytes / each;
        fill_in_spare(&mut self.positions, vertices.min(most(size_of::<Vec3>())));
        fill_in_spare(&mut self.indices, corners.min(most(size_of::<u32>())));
    }

    /// Gives back the spare capacity of every buffer, once a model is complete.
    pub fn shrink_to_fit(&mut self) {
        self.positions.shrink_to_fit();
        self.colours.shrink_to_fit();
        self.indices.shrink_to_fit();
        self.face_starts.shrink_to_fit();
        self.material_runs.shrink_to_fit();
        self.normals.shrink_to_fit();
        self.normal_indices.shrink_to_fit();
        self.texcoords.shrink_to_fit();
        self.texcoord_indices.shrink_to_fit();
        self.segments.shrink_to_fit();
        if let Some(used) = &mut self.used {
            used.truncate(self.positions.len());
            used.shrink_to_fit();
        }
    }

    /// Adds a material and returns its index, for [`Mesh::add_face_with_material`].
    pub fn add_material(&mut self, material: Material) -> u32 {
        self.materials.push(material);
        (self.materials.len() - 1) as u32
    }

    /// Adds a polygon (three or more vertex indices, in order around its boundary) with the default material.
    pub fn add_face(&mut self, vertices: &[u32]) -> Result<(), MeshError> {
        self.add_face_with_material(vertices, 0)
    }

    /// Adds a polygon with the given material index.
    pub fn add_face_with_material(
        &mut self,
        vertices: &[u32],
        material: u32,
    ) -> Result<(), MeshError> {
        self.push_face(vertices, material)
    }

    /// [`Mesh::add_face_with_material`] of a triangle passed by value, inlined into the
    /// loaders' per-face loops (a slice of three just stored would be read back whole,
    /// across the stores, which stalls).
    #[inline]
    pub(crate) fn add_triangle(
        &mut self,
        vertices: [u32; 3],
        material: u32,
    ) -> Result<(), MeshError> {
        self.push_face(&vertices, material)
    }

    /// Adds the vertices that `fill` pushes to its [`Positions`]: what
    /// [`Mesh::add_vertex`] keeps besides a vertex (the closed parts forgotten, a default
    /// colour when vertices are coloured) is done once for them all. `fill`'s result is
    /// given back.
    pub(crate) fn add_vertices<T>(&mut self, fill: impl FnOnce(&mut Positions<'_>) -> T) -> T {
        let before = self.positions.len();
        let result = fill(&mut Positions {
            positions: &mut self.positions,
        });
        if self.positions.len() > before {
            self.forget_closed();
            if !self.colours.is_empty() {
                self.colours.resize(self.positions.len(), DEFAULT_COLOR);
            }
        }
        result
    }

    /// Adds the triangles that `fill` pushes to its [`Triangles`], all of `material`: the
    /// checks and tables that [`Mesh::add_triangle`] keeps a face are done once for them
    /// all, so a loader's loop over many triangles (a scan's strips) pushes only their
    /// corners. `fill`'s result is given back.
    pub(crate) fn add_triangles<T>(
        &mut self,
        material: u32,
        fill: impl FnOnce(&mut Triangles<'_>) -> T,
    ) -> Result<T, MeshError> {
        if material as usize >= self.materials.len() {
            return Err(MeshError::MaterialOutOfRange(material));
        }
        let (faces, corners) = (self.face_count(), self.indices.len());
        self.grow_used_marks();
        let result = fill(&mut Triangles {
            indices: &mut self.indices,
            used: self.used.as_deref_mut().unwrap_or_default(),
            count: self.positions.len(),
        });
        let added = self.indices.len() - corners;
        if added == 0 {
            return Ok(result);
        }
        self.forget_closed();
        if !self.face_starts.is_empty() {
            self.face_starts
                .extend((1..=added / 3).map(|k| (corners + 3 * k) as u32));
        }
        for table in [&mut self.normal_indices, &mut self.texcoord_indices] {
            if !table.is_empty() {
                table.extend(std::iter::repeat_n(NO_NORMAL, added));
            }
        }
        if self
            .material_runs
            .last()
            .is_none_or(|&(_, m)| m != material)
        {
            self.material_runs.push((faces as u32, material));
        }
        Ok(result)
    }

    #[inline(always)]
    fn push_face(&mut self, vertices: &[u32], material: u32) -> Result<(), MeshError> {
        if vertices.len() < 3 {
            return Err(MeshError::TooFewVertices(vertices.len()));
        }
        if material as usize >= self.materials.len() {
            return Err(MeshError::MaterialOutOfRange(material));
        }
        self.check_indices(vertices)?;
        self.forget_closed();
        // The marks of used vertices are not kept for faces one by one: for a loader's
        // loop over faces (the STL welder's) the stores cost more than the pass that
        // finds them when asked (the 1,000,000-triangle STL's load 43 -> 54-64 ms).
        self.used = None;
        if vertices.len() != 3 && self.face_starts.is_empty() {
            // The first face that is not a triangle: from now on every start is kept, the
            // triangles' before it too.
            let triangles = self.indices.len() as u32 / 3;
            self.face_starts.extend((0..=triangles).map(|k| 3 * k));
        }
        match *vertices {
            // Most faces: three stores, no call. (`extend` of the array became a call
            // to `memcpy` where the OBJ reader inlines this, a tenth of the bunny's load;
            // `extend_from_slice` a call that reads the three stores back as one, which
            // stalls: 0.1 ms of the bunny's one frame.)
            [a, b, c] => {
                self.indices.reserve(3);
                self.indices.push(a);
                self.indices.push(b);
                self.indices.push(c);
            }
            _ => self.indices.extend_from_slice(vertices),
        }
        if !self.normal_indices.is_empty() {
            self.normal_indices
                .extend(std::iter::repeat_n(NO_NORMAL, vertices.len()));
        }
        if !self.texcoord_indices.is_empty() {
            self.texcoord_indices
                .extend(std::iter::repeat_n(NO_NORMAL, vertices.len()));
        }
        if !self.face_starts.is_empty() {
            self.face_starts.push(self.indices.len() as u32);
        }
        if self
            .material_runs
            .last()
            .is_none_or(|&(_, m)| m != material)
        {
            self.material_runs
                .push((self.face_count() as u32 - 1, material));
        }
        Ok(())
    }

    /// Adds a line segment between two vertices (drawn in every mode, like an OBJ `l`).
    pub fn add_segment(&mut self, a: u32, b: u32) -> Result<(), MeshError> {
        self.check_indices(&[a, b])?;
        self.segments.push([a, b]);
        self.grow_used_marks();
        if let Some(used) = &mut self.used {
            (used[a as usize], used[b as usize]) = (true, true);
        }
        Ok(())
    }

    /// Grows the kept marks of used vertices, if they are kept, to at least one for
    /// every vertex (those added since the last face or segment, and the room past
    /// them, marked unused).
    #[inline]
    fn grow_used_marks(&mut self) {
        if let Some(used) = &mut self.used
            && used.len() < self.positions.len()
        {
            // As far as the positions have room: a loader that adds vertices and
            // triangles in turn then grows the marks as seldom as the positions, not at
            // every run.
            used.resize(self.positions.capacity(), false);
        }
    }

    fn check_indices(&self, vertices: &[u32]) -> Result<(), MeshError> {
        let count = self.positions.len();
        match vertices.iter().find(|&&i| i as usize >= count) {
            Some(&index) => Err(MeshError::IndexOutOfRange { index, count }),
            None => Ok(()),
        }
    }

    /// The vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The number of faces (polygons).
    pub fn face_count(&self) -> usize {
        match self.face_starts.len() {
            0 => self.indices.len() / 3,
            n => n - 1,
        }
    }

    /// Where face `i`'s vertices are in `indices` (see `face_starts`).
    #[inline]
    fn corners(&self, i: usize) -> std::ops::Range<usize> {
        if self.face_starts.is_empty() {
            3 * i..3 * i + 3
        } else {
            self.face_starts[i] as usize..self.face_starts[i + 1] as usize
        }
    }

    /// The number of triangles the faces amount to: a face of n vertices counts n − 2.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() - 2 * self.face_count()
    }

    /// Every face's three vertex indices when every face is a triangle, `None` otherwise:
    /// for loops over the faces that can then take each as three numbers.
    pub(crate) fn triangles(&self) -> Option<&[[u32; 3]]> {
        let (triangles, rest) = self.indices.as_chunks::<3>();
        (self.face_starts.is_empty() && rest.is_empty()).then_some(triangles)
    }

    /// The vertex indices of face `i`.
    ///
    /// # Panics
    /// When `i >= face_count()`.
    pub fn face(&self, i: usize) -> &[u32] {
        &self.indices[self.corners(i)]
    }

    /// The material index of face `i`.
    pub fn face_material(&self, i: usize) -> u32 {
        // The last run that starts at or before face i.
        let k = self
            .material_runs
            .partition_point(|&(first, _)| first as usize <= i);
        self.material_runs
            .get(k.wrapping_sub(1))
            .map_or(0, |&(_, m)| m)
    }

    /// Every face's vertex indices, in order.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = &[u32]> + '_ {
        (0..self.face_count()).map(|i| self.face(i))
    }

    /// The line segments.
    pub fn segments(&self) -> &[[u32; 2]] {
        &self.segments
    }

    /// The materials; index 0 is the default.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The axis-aligned bounds (min, max) of the vertices that faces or segments use,
    /// or `None` when nothing uses a vertex.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds_of(self.used_positions(&self.used()))
    }

    /// Which vertices faces or segments use: `None` when all are (the common case),
    /// from the marks kept as they were added, or else found in one pass over the
    /// indices.
    fn used(&self) -> Option<Vec<bool>> {
        let n = self.positions.len();
        if let Some(kept) = &self.used {
            let marks = &kept[..kept.len().min(n)];
            let count = marks.iter().filter(|&&u| u).count();
            return (count < n).then(|| {
                let mut used = marks.to_vec();
                used.resize(n, false);
                used
            });
        }
        let mut used = vec![false; n];
        // Stores only (a count kept alongside would read each mark back first).
        for &i in &self.indices {
            used[i as usize] = true;
        }
        for &i in self.segments.iter().flatten() {
            used[i as usize] = true;
        }
        let count = used.iter().filter(|&&u| u).count();
        (count < n).then_some(used)
    }

    /// The vertices that faces or segments use (`used`, from [`Mesh::used`]), each once,
    /// in order: so that the passes over them read the positions in order rather than
    /// once a face corner.
    fn used_positions<'a>(
        &'a self,
        used: &'a Option<Vec<bool>>,
    ) -> impl Iterator<Item = Vec3> + 'a {
        // All of them, or those marked: one of the two is empty. (Folded, each is its own
        // loop; all of them, the common case, is a plain walk over the positions.)
        let (all, marked) = match used {
            None => (Some(self.positions.iter().copied()), None),
            Some(marks) => {
                let marked = self.positions.iter().zip(marks);
                (None, Some(marked.filter(|&(_, &u)| u).map(|(&p, _)| p)))
            }
        };
        all.into_iter()
            .flatten()
            .chain(marked.into_iter().flatten())
    }

    /// The radius of the smallest sphere about `centre` holding every used vertex.
    ///
    /// Computed in f64, so that coordinates of 1e30 do not overflow and of 1e-30 do not
    /// vanish when squared.
    pub fn radius_about(&self, centre: Vec3) -> f32 {
        farthest(self.used_positions(&self.used()), centre.as_dvec3()) as f32
    }

    /// Centres the model on its bounding box and scales it to fit the unit sphere.
    ///
    /// p ↦ (p − c)·(1/r), with c the centre of the bounding box and r the largest
    /// distance of a used vertex from c, all in f64. A model that is a single point is
    /// only moved; a flat one is scaled like any other.
    pub fn fit_to_unit_sphere(&mut self) {
        let used = self.used();
        let Some((mut lo, mut hi)) = bounds_of_used(&self.positions, used.as_deref()) else {
            return;
        };
        // Where both ends of an axis are zero, the centre's zero keeps the sign that one
        // pass in order gives it (elsewhere a zero end is added to a number that is not).
        if (lo.cmpeq(Vec3::ZERO) & hi.cmpeq(Vec3::ZERO)).any() {
            (lo, hi) = bounds_of(self.used_positions(&used)).unwrap_or((lo, hi));
        }
        let centre = (lo.as_dvec3() + hi.as_dvec3()) * 0.5;
        let r = farthest_of_used(&self.positions, used.as_deref(), centre);
        let scale = if r > 0.0 && r.is_finite() {
            1.0 / r
        } else {
            1.0
        };
        self.forget_closed();
        for p in &mut self.positions {
            *p = ((p.as_dvec3() - centre) * scale).as_vec3();
        }
    }

    /// Its closed, consistently oriented parts (found on the first call, then kept until
    /// a face or a position changes).
    pub(crate) fn closed_parts(&self) -> &ClosedParts {
        self.closed.get_or_init(|| ClosedParts::of(self))
    }

    /// Whether it keeps marks of its used vertices as faces are added (see `used`).
    #[cfg(test)]
    pub(crate) fn keeps_used_marks(&self) -> bool {
        self.used.is_some()
    }

    /// Whether its closed parts have been found (and are kept).
    #[cfg(test)]
    pub(crate) fn closed_parts_found(&self) -> bool {
        self.closed.get().is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_face_colour_is_every_faces_colour_or_none() {
        let red = Material::new("red", Rgb::new(200, 0, 0));
        let blue = Material::new("blue", Rgb::new(0, 0, 200));
        let mut mesh = Mesh::new();
        for k in 0..6 {
            mesh.add_vertex(Vec3::new(k as f32, (k % 2) as f32, 0.0))
                .unwrap();
        }
        let every = |mesh: &Mesh| {
            let first = mesh.face_color(0);
            (0..mesh.face_count())
                .all(|i| mesh.face_color(i) == first)
                .then_some(first)
        };
        // Default material only; then one of its own for all; then two.
        mesh.add_face(&[0, 1, 2]).unwrap();
        assert_eq!(mesh.one_face_color(), every(&mesh));
        let (r, b) = (mesh.add_material(red), mesh.add_material(blue));
        let mut own = Mesh::new();
        for k in 0..6 {
            own.add_vertex(Vec3::new(k as f32, (k % 2) as f32, 0.0))
                .unwrap();
        }
        let r2 = own.add_material(Material::new("red", Rgb::new(200, 0, 0)));
        own.add_face_with_material(&[0, 1, 2], r2).unwrap();
        own.add_face_with_material(&[3, 4, 5], r2).unwrap();
        assert_eq!(own.one_face_color(), Some(Rgb::new(200, 0, 0)));
        assert_eq!(own.one_face_color(), every(&own));
        mesh.add_face_with_material(&[3, 4, 5], r).unwrap();
        mesh.add_face_with_material(&[1, 2, 3], b).unwrap();
        assert_eq!(mesh.one_face_color(), None);
        // Vertex colours: the faces' own averages.
        own.set_vertex_color(0, Rgb::new(0, 255, 0)).unwrap();
        assert_eq!(own.one_face_color(), None);
        assert_ne!(own.face_color(0), own.face_color(1));
    }

    fn square() -> Mesh {
        let mut m = Mesh::new();
        for p in [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
        ] {
            m.add_vertex(Vec3::from(p)).unwrap();
        }
        m.add_face(&[0, 1, 2, 3]).unwrap();
        m
    }

    /// Filling in reserved room changes nothing a mesh holds or has room for, however
    /// much is asked for (more than is reserved too), with room of any size.
    #[test]
    fn filling_in_reserved_room_changes_nothing() {
        for (reserved, asked) in [(0, 5), (10, 3), (5_000, 5_000), (100_000, 1 << 30)] {
            let mut m = square();
            m.reserve_vertices(reserved);
            m.reserve_faces(reserved, 3 * reserved);
            let (positions, indices) = (m.positions.capacity(), m.indices.capacity());
            let before = m.clone();
            m.fill_in_reserved(asked, 3 * asked, usize::MAX);
            assert_eq!(m.positions, before.positions);
            assert_eq!(m.indices, before.indices);
            assert_eq!(
                (m.positions.capacity(), m.indices.capacity()),
                (positions, indices)
            );
            // The room is still the vectors' to write.
            m.add_vertex(Vec3::ONE).unwrap();
            m.add_face(&[0, 1, 4]).unwrap();
            assert_eq!(m.positions.len(), 5);
        }
    }

    /// Filling in stops at the bytes allowed: the room past them is written a fault a
    /// page, the room before them without. (Skipped as the fill-in test of `memory` is.)
    #[cfg(all(target_os = "linux", feature = "cli"))]
    #[test]
    fn filling_in_stops_at_the_bytes_allowed() {
        use crate::memory::{can_fill_in, faults_writing};
        const VERTICES: usize = 4 << 20; // 48 MiB: fresh memory
        const ALLOWED: usize = 8 << 20;
        let mut m = Mesh::new();
        m.reserve_vertices(VERTICES);
        if !can_fill_in(&mut m.positions) {
            eprintln!("skipped: this kernel cannot fill in memory (MADV_POPULATE_WRITE)");
            return;
        }
        m.fill_in_reserved(VERTICES, 0, ALLOWED);
        let per = size_of::<Vec3>();
        let mut faults_in = |bytes: std::ops::Range<usize>| {
            let room = &mut m.positions.spare_capacity_mut()[bytes.start / per..bytes.end / per];
            faults_writing(room, Vec3::ONE)
        };
        let beyond = faults_in(ALLOWED + 8192..2 * ALLOWED);
        let inside = faults_in(8192..ALLOWED - 8192);
        // The same 8 MiB not filled in, in memory of its own, for what a page costs here.
        let mut plain = Vec::<u8>::with_capacity(40 << 20);
        if faults_writing(&mut plain.spare_capacity_mut()[..ALLOWED], 1) < 1000 {
            eprintln!("skipped: fresh memory comes in large pages here");
            return;
        }
        assert!(inside < 8, "{inside} faults inside the bytes allowed");
        assert!(beyond > 1000, "{beyond} faults beyond the bytes allowed");
    }

    #[test]
    fn faces_are_stored_flat_and_counted_as_triangles() {
        let mut m = square();
        m.add_face(&[0, 1, 2]).unwrap();
        assert_eq!(m.face_count(), 2);
        assert_eq!(m.triangle_count(), 3);
        assert_eq!(m.face(0), &[0, 1, 2, 3]);
        assert_eq!(m.faces().nth(1).unwrap(), &[0, 1, 2]);
    }

    #[test]
    fn triangles_then_other_polygons_keep_every_face_and_its_corners() {
        // Triangles alone keep no starts; the first quad makes them, for the triangles
        // before it too. Each face, its material and its corners' normals must survive.
        let mut m = Mesh::new();
        for k in 0..6 {
            m.add_vertex(Vec3::new(k as f32, (k * k) as f32, 0.0))
                .unwrap();
        }
        let red = m.add_material(Material::new("red", Rgb::new(200, 0, 0)));
        let faces: [&[u32]; 6] = [
            &[0, 1, 2],
            &[1, 2, 3],
            &[0, 1, 2, 3],
            &[2, 3, 4],
            &[0, 1, 2, 3, 4, 5],
            &[3, 4, 5],
        ];
        let materials = [0, red, red, 0, 0, red];
        for (k, (f, &mat)) in faces.iter().zip(&materials).enumerate() {
            if k == 1 {
                let normal = m.add_normal(Vec3::Z).unwrap();
                m.add_face_with_normals(f, &[normal, Mesh::NO_NORMAL, normal], mat)
                    .unwrap();
            } else {
                m.add_face_with_material(f, mat).unwrap();
            }
            assert_eq!(m.face_count(), k + 1);
        }
        assert_eq!(m.triangle_count(), 1 + 1 + 2 + 1 + 4 + 1);
        let stored: Vec<&[u32]> = m.faces().collect();
        assert_eq!(stored, faces);
        for (i, f) in faces.iter().enumerate() {
            assert_eq!(m.face(i), *f);
            assert_eq!(m.face_material(i), materials[i]);
            let normals = m.face_normals(i).unwrap();
            assert_eq!(normals.len(), f.len());
            assert_eq!(normals[0] == Mesh::NO_NORMAL, i != 1, "face {i}");
        }
    }

    #[test]
    fn bad_faces_are_refused() {
        let mut m = square();
        assert_eq!(m.add_face(&[0, 1]), Err(MeshError::TooFewVertices(2)));
        assert_eq!(
            m.add_face(&[0, 1, 4]),
            Err(MeshError::IndexOutOfRange { index: 4, count: 4 })
        );
        assert_eq!(
            m.add_face_with_material(&[0, 1, 2], 7),
            Err(MeshError::MaterialOutOfRange(7))
        );
        assert!(m.add_vertex(Vec3::new(f32::NAN, 0.0, 0.0)).is_err());
        assert!(m.add_vertex(Vec3::new(0.0, f32::INFINITY, 0.0)).is_err());
        assert_eq!(m.face_count(), 1);
    }

    #[test]
    fn fit_centres_on_the_box_and_scales_to_the_unit_sphere() {
        let mut m = square();
        m.fit_to_unit_sphere();
        let s = 1.0 / 2f32.sqrt();
        assert_eq!(m.positions()[0], Vec3::new(-s, -s, 0.0));
        assert_eq!(m.positions()[2], Vec3::new(s, s, 0.0));
        assert!((m.radius_about(Vec3::ZERO) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn fit_handles_huge_tiny_and_flat_models() {
        for scale in [1e30f32, 1e-30, 1.0] {
            let mut m = Mesh::new();
            for p in [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0]] {
                m.add_vertex(Vec3::from(p) * scale).unwrap();
            }
            m.add_face(&[0, 1, 2]).unwrap();
            m.fit_to_unit_sphere();
            assert!(
                (m.radius_about(Vec3::ZERO) - 1.0).abs() < 1e-5,
                "scale {scale}: {:?}",
                m.positions()
            );
        }
    }

    #[test]
    fn vertex_colours_average_over_a_face_and_win_over_the_material() {
        let mut m = square();
        let red = m.add_material(Material::new("red", Rgb::new(255, 0, 0)));
        m.add_face_with_material(&[0, 1, 2], red).unwrap();
        assert_eq!(m.face_color(1), Rgb::new(255, 0, 0));
        m.set_vertex_color(0, Rgb::new(0, 0, 0)).unwrap();
        m.set_vertex_color(1, Rgb::new(90, 30, 3)).unwrap();
        m.set_vertex_color(2, Rgb::new(0, 0, 0)).unwrap();
        assert_eq!(m.face_color(1), Rgb::new(30, 10, 1));
        m.add_vertex(Vec3::ONE).unwrap();
        assert_eq!(m.vertex_colors()[4], DEFAULT_COLOR);
    }

    #[test]
    fn normals_are_kept_per_face_corner() {
        let mut m = square();
        assert_eq!(m.face_normals(0), None);
        let n = m.add_normal(Vec3::new(0.0, 0.0, 2.0)).unwrap();
        assert_eq!(m.normals()[0], Vec3::Z);
        m.add_face_with_normals(&[0, 1, 2], &[n, NO_NORMAL, n], 0)
            .unwrap();
        m.add_face(&[0, 2, 3]).unwrap();
        assert_eq!(m.face_normals(0), Some(&[NO_NORMAL; 4][..]));
        assert_eq!(m.face_normals(1), Some(&[0, NO_NORMAL, 0][..]));
        assert_eq!(m.face_normals(2), Some(&[NO_NORMAL; 3][..]));
        assert!(m.add_face_with_normals(&[0, 1, 2], &[5, 5, 5], 0).is_err());
        assert!(m.add_normal(Vec3::NAN).is_err());
        assert_eq!(m.add_normal(Vec3::ZERO), Ok(1));
    }

    #[test]
    fn smooth_normals_keep_a_cube_flat_and_follow_a_sphere() {
        let mut cube = crate::shapes::cube();
        cube.compute_smooth_normals(40.0);
        for i in 0..cube.face_count() {
            let pts: Vec<Vec3> = cube
                .face(i)
                .iter()
                .map(|&v| cube.positions()[v as usize])
                .collect();
            let flat = crate::shade::newell_normal(&pts).normalize();
            for &n in cube.face_normals(i).unwrap() {
                assert!(
                    (cube.normals()[n as usize] - flat).length() < 1e-5,
                    "face {i}"
                );
            }
        }
        let mut sphere = crate::shapes::uv_sphere(48, 24);
        sphere.compute_smooth_normals(40.0);
        for i in 0..sphere.face_count() {
            for (&v, &n) in sphere.face(i).iter().zip(sphere.face_normals(i).unwrap()) {
                let analytic = sphere.positions()[v as usize].normalize();
                let angle = sphere.normals()[n as usize]
                    .angle_between(analytic)
                    .to_degrees();
                assert!(angle < 1.0, "vertex {v}: {angle}° from the analytic normal");
            }
        }
    }

    #[test]
    fn fit_ignores_unused_vertices_and_survives_a_point() {
        let mut m = Mesh::new();
        for _ in 0..3 {
            m.add_vertex(Vec3::splat(5.0)).unwrap();
        }
        m.add_vertex(Vec3::splat(1000.0)).unwrap();
        m.add_face(&[0, 1, 2]).unwrap();
        m.fit_to_unit_sphere();
        assert_eq!(m.positions()[0], Vec3::ZERO);
    }
    #[test]
    fn a_mesh_from_faces_in_one_call_checks_what_it_is_given() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let m = Mesh::from_faces(p, [vec![0, 1, 2]]).unwrap();
        assert_eq!(m.face(0), &[0, 1, 2]);
        assert!(matches!(
            Mesh::from_faces(p, [[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange { index: 3, count: 3 })
        ));
        assert!(matches!(
            Mesh::from_faces(p, [[0u32, 1]]),
            Err(MeshError::TooFewVertices(2))
        ));
        assert!(matches!(
            Mesh::from_faces([Vec3::NAN], Vec::<[u32; 3]>::new()),
            Err(MeshError::NonFinite(_))
        ));
    }

    /// Each face after the first used to get the normals of the face before it (its
    /// own NO_NORMAL corners were stored and then its normals after them), so every model
    /// with `vn` shaded smooth with its normals one face off.
    #[test]
    fn each_face_keeps_its_own_corner_normals_and_texcoords() {
        let mut m = Mesh::new();
        for p in [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z] {
            m.add_vertex(p).unwrap();
        }
        for n in [Vec3::X, Vec3::Y, Vec3::Z] {
            m.add_normal(n).unwrap();
        }
        m.add_face_with_normals(&[0, 1, 2], &[0, 1, 2], 0).unwrap();
        m.add_face(&[0, 2, 3]).unwrap();
        m.add_face_with_normals(&[1, 2, 3], &[2, 2, NO_NORMAL], 0)
            .unwrap();
        m.add_texcoord(Vec2::new(0.5, 0.25)).unwrap();
        m.add_face_with_corners(&[0, 1, 3], &[1, 0, 2], &[0, NO_NORMAL, 0], 0)
            .unwrap();
        assert_eq!(m.face_normals(0), Some(&[0, 1, 2][..]));
        assert_eq!(m.face_normals(1), Some(&[NO_NORMAL; 3][..]));
        assert_eq!(m.face_normals(2), Some(&[2, 2, NO_NORMAL][..]));
        assert_eq!(m.face_normals(3), Some(&[1, 0, 2][..]));
        assert_eq!(m.face_texcoords(2), Some(&[NO_NORMAL; 3][..]));
        assert_eq!(m.face_texcoords(3), Some(&[0, NO_NORMAL, 0][..]));
        assert!(
            m.add_face_with_corners(&[0, 1, 2], &[], &[1, 1, 1], 0)
                .is_err()
        );
        assert!(m.add_texcoord(Vec2::NAN).is_err());
    }

    /// One step of building a mesh, for the test of the used marks.
    #[derive(Clone, Debug)]
    enum Step {
        Vertices(usize),
        Face(Vec<usize>),
        Triangles(Vec<[usize; 3]>),
        Segment(usize, usize),
    }

    fn steps() -> impl proptest::strategy::Strategy<Value = Vec<Step>> {
        use proptest::prelude::*;
        let step = prop_oneof![
            (1usize..6).prop_map(Step::Vertices),
            proptest::collection::vec(0usize..1000, 3..6).prop_map(Step::Face),
            proptest::collection::vec(proptest::array::uniform3(0usize..1000), 0..5)
                .prop_map(Step::Triangles),
            (0usize..1000, 0usize..1000).prop_map(|(a, b)| Step::Segment(a, b)),
        ];
        proptest::collection::vec(step, 0..40)
    }

    proptest::proptest! {
        /// The marks of used vertices kept as faces and segments are added are what a
        /// pass over every corner and segment end finds: however the mesh is built
        /// (faces one at a time, runs of triangles, segments, vertices added between
        /// and after them), and in a clone.
        #[test]
        fn the_used_marks_kept_are_those_of_a_pass_over_the_corners(steps in steps()) {
            let mut mesh = Mesh::new();
            for step in steps {
                let n = mesh.positions().len();
                let at = |v: usize| (v % n.max(1)) as u32;
                match step {
                    Step::Vertices(k) => {
                        for i in 0..k {
                            mesh.add_vertex(Vec3::new(i as f32, n as f32, 0.0)).unwrap();
                        }
                    }
                    Step::Face(f) if n > 0 => {
                        mesh.add_face(&f.iter().map(|&v| at(v)).collect::<Vec<_>>()).unwrap();
                    }
                    Step::Triangles(ts) if n > 0 => {
                        mesh.add_triangles(0, |t| {
                            for f in &ts {
                                t.push(f.map(at)).unwrap();
                            }
                        })
                        .unwrap();
                    }
                    Step::Segment(a, b) if n > 0 => mesh.add_segment(at(a), at(b)).unwrap(),
                    _ => {}
                }
            }
            let mut expected = vec![false; mesh.positions().len()];
            for &v in mesh.faces().flatten().chain(mesh.segments().iter().flatten()) {
                expected[v as usize] = true;
            }
            let expected = expected.iter().any(|&u| !u).then_some(expected);
            proptest::prop_assert_eq!(&mesh.used(), &expected);
            proptest::prop_assert_eq!(&mesh.clone().used(), &expected);
        }

        /// Fitting by four sets of extremes at a time moves every vertex to the bits that
        /// one pass in order over the used vertices gives: with unused vertices, zeros of
        /// both signs, axes flat at zero, and a single point.
        #[test]
        fn fitting_four_at_a_time_is_fitting_in_order(
            points in proptest::collection::vec(
                proptest::array::uniform3(proptest::prop_oneof![
                    4 => -3.0f32..3.0,
                    1 => proptest::strategy::Just(0.0f32),
                    1 => proptest::strategy::Just(-0.0f32),
                    1 => proptest::strategy::Just(2.5f32),
                ]),
                1..30,
            ),
            faces in proptest::collection::vec(proptest::array::uniform3(0usize..30), 1..12),
            flat: proptest::sample::Index,
        ) {
            let mut points: Vec<Vec3> = points.into_iter().map(Vec3::from).collect();
            // Now and then an axis all zeros of either sign.
            if flat.index(4) < 3 {
                let axis = flat.index(4);
                for (k, p) in points.iter_mut().enumerate() {
                    p[axis] = if k % 3 == 0 { -0.0 } else { 0.0 };
                }
            }
            let n = points.len();
            let faces: Vec<[u32; 3]> = faces.iter().map(|f| f.map(|v| (v % n) as u32)).collect();
            let mesh = Mesh::from_faces(points.clone(), faces.iter()).unwrap();
            let mut fitted = mesh.clone();
            fitted.fit_to_unit_sphere();
            // The fit as one pass in order.
            let used = mesh.used();
            let (lo, hi) = bounds_of(mesh.used_positions(&used)).unwrap();
            let centre = (lo.as_dvec3() + hi.as_dvec3()) * 0.5;
            let r = farthest(mesh.used_positions(&used), centre);
            let scale = if r > 0.0 && r.is_finite() { 1.0 / r } else { 1.0 };
            let expected: Vec<[u32; 3]> = points
                .iter()
                .map(|p| ((p.as_dvec3() - centre) * scale).as_vec3().to_array().map(f32::to_bits))
                .collect();
            let got: Vec<[u32; 3]> =
                fitted.positions().iter().map(|p| p.to_array().map(f32::to_bits)).collect();
            proptest::prop_assert_eq!(got, expected);
        }
    }
}
