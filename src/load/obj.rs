//! Wavefront OBJ (with MTL materials), read from bytes in one pass.
//!
//! Read: `v x y z [w]` and `v x y z r g b` (vertex colours), `vn` (normals, for smooth
//! shading), `vt u [v [w]]` (texture coordinates), `f` with any number of vertices in the
//! forms `v`, `v/vt`, `v//vn` and `v/vt/vn` (negative indices count back from the last
//! vertex), `l` polylines, `mtllib` and `usemtl` (each face takes its material's `Kd`,
//! `Ks`, `Ns` and `map_Kd` texture), comments, blank lines, LF, CRLF or CR line ends and
//! `\` line continuations. Accepted and ignored: `vp`, `o`, `g`, `s`, `p` and the
//! free-form geometry statements. Anything else is an error naming the line. A missing
//! `.mtl`, an unknown material or a texture that cannot be read is a warning.

use std::collections::{HashMap, HashSet};
use std::io::BufRead;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::lines::Lines;
use super::{LoadError, Loaded, shown};
use crate::framebuffer::Rgb;
use crate::mesh::{Material, Mesh, NO_NORMAL};

/// Statements that are valid OBJ but draw nothing here.
const IGNORED: &[&[u8]] = &[
    b"vp",
    b"o",
    b"g",
    b"s",
    b"p",
    b"mg",
    b"cstype",
    b"deg",
    b"bmat",
    b"step",
    b"curv",
    b"curv2",
    b"surf",
    b"parm",
    b"trim",
    b"hole",
    b"scrv",
    b"sp",
    b"end",
    b"con",
    b"bevel",
    b"c_interp",
    b"d_interp",
    b"lod",
    b"shadow_obj",
    b"trace_obj",
    b"ctech",
    b"stech",
    b"maplib",
    b"usemap",
    b"call",
    b"csh",
];

/// Parses OBJ text; `path` names the file in errors and locates its `mtllib` files.
#[cfg(test)]
fn parse_obj(bytes: &[u8], path: &Path) -> Result<Loaded, LoadError> {
    read_obj(bytes, Some(bytes.len() as u64), path, &mut |_| {})
}

/// Bytes of OBJ text per vertex and per face corner, about, in the models we have seen
/// (57-112 and 9-24): a file's size gives a guess at its counts.
const OBJ_BYTES_PER_VERTEX: u64 = 64;
const OBJ_BYTES_PER_CORNER: u64 = 10;
/// The most entries a guess from the size reserves (a big file may be all comments):
/// 48 MiB of vertices. Past it the buffers grow as they must, which is cheap at that
/// size (the system moves their pages rather than copying them).
const MAX_GUESSED: u64 = 1 << 22;

/// Reads OBJ text from `reader` (of `size` bytes, when known) in one pass, one line at a
/// time; `progress` hears the bytes read so far, now and then.
pub(super) fn read_obj(
    reader: impl BufRead,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let mut p = ObjParser::new(path);
    if let Some(size) = size {
        // Room for about as many vertices and faces as the size says, reserved (not
        // touched) at once: growing from nothing would copy each buffer through the
        // heap's small sizes first, and each page a copy lands on is one more page fault
        // (a tenth of the bunny's in one frame). The spare room is given back at the end.
        let guess = |per: u64| (size / per).min(MAX_GUESSED) as usize;
        // Triangles' worth of corners, so that no table of face starts is reserved.
        let (vertices, triangles) = (guess(OBJ_BYTES_PER_VERTEX), guess(OBJ_BYTES_PER_CORNER) / 3);
        p.mesh.reserve_vertices(vertices);
        p.mesh.reserve_faces(triangles, 3 * triangles);
        // Three quarters of each guess filled in at once: the guesses run 0.9 to 1.2
        // times the counts of most models, and to twice them with normals and texture
        // coordinates, where filling in a page that is never written costs what it saves.
        p.mesh
            .fill_in_reserved(vertices / 4 * 3, 3 * (triangles / 4 * 3), size as usize);
    }
    let mut lines = Lines::new(reader);
    let mut reported = 0u64;
    loop {
        // The lines of the common forms (most of a big model), read where they lie in the
        // reader's buffer; then one line the general way, and again.
        let first = lines.line_number();
        let block = lines.buffered().map_err(|e| e.into_load_error(path))?;
        let (mut at, mut count) = (0, 0);
        let mut failed = Ok(());
        loop {
            let (bytes, lines) = p.vertex_run(&block[at..]);
            (at, count) = (at + bytes, count + lines);
            let run = p.triangle_run(&block[at..]);
            (at, count) = (at + run.bytes, count + run.lines);
            if run.then_general {
                break;
            }
            let Some((len, added)) = p.in_place(&block[at..]) else {
                break;
            };
            if added.is_err() {
                failed = added;
                break;
            }
            (at, count) = (at + len, count + 1);
        }
        lines.take_lines(at, count);
        failed.map_err(|message| LoadError::Syntax {
            path: path.to_path_buf(),
            line: first + count,
            message,
        })?;
        let Some((line_no, line)) = lines.next_line().map_err(|e| e.into_load_error(path))? else {
            break;
        };
        p.statement(line, line_no)
            .map_err(|message| LoadError::Syntax {
                path: path.to_path_buf(),
                line: line_no,
                message,
            })?;
        if lines.consumed() - reported >= 1 << 20 {
            reported = lines.consumed();
            progress(reported);
        }
    }
    if p.mesh.face_count() == 0 && p.mesh.segments().is_empty() {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "no faces: expected at least one `f` (or `l`) line, found {} vertices and nothing that uses them",
                p.mesh.positions().len()
            ),
        });
    }
    let unknown = p.unknown_materials.len();
    if unknown > MAX_MATERIAL_WARNINGS {
        p.warnings.push(format!(
            "{}: and {} more unknown materials; their faces get the default colour",
            path.display(),
            unknown - MAX_MATERIAL_WARNINGS
        ));
    }
    p.mesh.shrink_to_fit();
    Ok(Loaded {
        mesh: p.mesh,
        warnings: p.warnings,
    })
}

struct ObjParser<'a> {
    path: &'a Path,
    mesh: Mesh,
    warnings: Vec<String>,
    materials: HashMap<Vec<u8>, u32>,
    /// Names used with `usemtl` that no library defines (each warned about once).
    unknown_materials: HashSet<Vec<u8>>,
    /// The material libraries read so far: each is read once, however often named.
    libraries: HashSet<std::path::PathBuf>,
    /// A `mtllib` could not be read: its materials are unknown, and that was said once already.
    missing_library: bool,
    current_material: u32,
    face: Vec<u32>,
    /// A plain face of more than three corners has been read: runs of triangles are no
    /// longer looked for (see [`ObjParser::triangle_run`]), so that no such line is read
    /// twice.
    not_all_triangles: bool,
    /// A plain vertex with more on its line has been read: runs of vertices are no
    /// longer looked for (see [`ObjParser::vertex_run`]).
    not_plain_vertices: bool,
    face_normals: Vec<u32>,
    face_texcoords: Vec<u32>,
    /// `vn` lines read so far (the numbering of normal references, zero ones included).
    normal_count: u32,
    /// `vt` lines read so far.
    texcoord_count: u32,
    /// The texture images read for `map_Kd`, each decoded once however many materials use it.
    textures: Textures,
}

/// Texture images by file, decoded once each (a failure is remembered, and warned about once).
#[derive(Default)]
pub(super) struct Textures {
    by_file: HashMap<std::path::PathBuf, Option<std::sync::Arc<crate::texture::Texture>>>,
}

/// The most bytes a texture image file may have (256 MiB).
pub(super) const MAX_IMAGE_FILE: u64 = 1 << 28;

impl Textures {
    /// The texture in `file`, decoded on first use; `None` (with a warning the first time,
    /// naming `named_at`) when it cannot be read or decoded.
    pub(super) fn get(
        &mut self,
        file: &Path,
        named_at: &str,
        warnings: &mut Vec<String>,
    ) -> Option<std::sync::Arc<crate::texture::Texture>> {
        let key = std::fs::canonicalize(file).unwrap_or_else(|_| file.to_path_buf());
        if let Some(known) = self.by_file.get(&key) {
            return known.clone();
        }
        let texture = read_image(file).map(std::sync::Arc::new);
        let texture = match texture {
            Ok(t) => Some(t),
            Err(problem) => {
                warnings.push(format!(
                    "{named_at}: cannot use texture {}: {problem}; its faces keep their colour",
                    file.display()
                ));
                None
            }
        };
        self.by_file.insert(key, texture.clone());
        texture
    }
}

/// Reads and decodes one image file, at most [`MAX_IMAGE_FILE`] bytes of it.
fn read_image(file: &Path) -> Result<crate::texture::Texture, String> {
    let opened = std::fs::File::open(file).map_err(|e| e.to_string())?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(opened, MAX_IMAGE_FILE + 1),
        &mut bytes,
    )
    .map_err(|e| e.to_string())?;
    if bytes.len() as u64 > MAX_IMAGE_FILE {
        return Err(format!("larger than {} MiB", MAX_IMAGE_FILE >> 20));
    }
    super::decode_image(&bytes)
}

impl<'a> ObjParser<'a> {
    /// A parser of the file `path` before its first line.
    fn new(path: &'a Path) -> Self {
        ObjParser {
            path,
            mesh: Mesh::new(),
            warnings: Vec::new(),
            materials: HashMap::new(),
            unknown_materials: HashSet::new(),
            libraries: HashSet::new(),
            missing_library: false,
            current_material: 0,
            face: Vec::new(),
            not_all_triangles: false,
            not_plain_vertices: false,
            face_normals: Vec::new(),
            face_texcoords: Vec::new(),
            normal_count: 0,
            texcoord_count: 0,
            textures: Textures::default(),
        }
    }

    /// Handles one logical line; an `Err` is the message for a syntax error on it.
    fn statement(&mut self, line: &[u8], line_no: usize) -> Result<(), String> {
        // Most lines of a big model: a face of plain vertex numbers, or a vertex.
        if let [b'f', b' ' | b'\t', corners @ ..] = line
            && let Some((_, added)) = self.plain_face::<false>(corners)
        {
            return added;
        }
        if let [b'v', b' ' | b'\t', coordinates @ ..] = line
            && let Some((xyz, rest)) = plain_xyz::<false>(coordinates)
        {
            return self.vertex_at(xyz, Tokens(rest));
        }
        self.any_statement(line, line_no)
    }

    /// The line at the start of `block` (see [`Lines::buffered`]) read where it lies, when
    /// it is a plain face or a plain vertex ([`ObjParser::statement`]'s fast paths) whose
    /// LF is in `block`: its length with the LF, and what [`ObjParser::statement`] gives
    /// for it. `None`, having added nothing, for any other line, which is then read by
    /// [`Lines::next_line`]: a face or a vertex of another form, one cut off by the
    /// block's end, one that goes on past its LF (ending in `\`), any other statement.
    #[inline]
    fn in_place(&mut self, block: &[u8]) -> Option<(usize, Result<(), String>)> {
        match block {
            [b'f', b' ' | b'\t', corners @ ..] => {
                let (len, added) = self.plain_face::<true>(corners)?;
                Some((2 + len + 1, added))
            }
            [b'v', b' ' | b'\t', coordinates @ ..] => {
                let (xyz, rest) = plain_xyz::<true>(coordinates)?;
                let lf = rest.iter().position(|&b| b == b'\n')?;
                // The rest of the line as `Lines` hands it out: without the CR of a CRLF.
                let tail = &rest[..lf];
                let tail = tail.strip_suffix(b"\r").unwrap_or(tail);
                if tail.last() == Some(&b'\\') {
                    return None; // continued on the next line
                }
                let len = block.len() - rest.len() + lf + 1;
                Some((len, self.vertex_at(xyz, Tokens(tail))))
            }
            _ => None,
        }
    }

    /// [`ObjParser::statement`] without the fast path for plain faces.
    fn any_statement(&mut self, line: &[u8], line_no: usize) -> Result<(), String> {
        let mut tokens = Tokens(line);
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword {
            b"v" => self.vertex(tokens)?,
            b"vn" => {
                let xyz = parse_xyz(&mut tokens, "vn")?;
                self.mesh
                    .add_normal(Vec3::from(xyz))
                    .map_err(|e| e.to_string())?;
                self.normal_count += 1;
            }
            b"vt" => {
                let u = tokens
                    .next()
                    .ok_or("expected `vt u [v [w]]`, the u coordinate is missing")?;
                let u = parse_finite(u, "u")?;
                let v = match tokens.next() {
                    Some(t) => parse_finite(t, "v")?,
                    None => 0.0,
                };
                // OBJ's v runs up from the image's bottom edge; ours runs down from its top.
                self.mesh
                    .add_texcoord(Vec2::new(u, 1.0 - v))
                    .map_err(|e| e.to_string())?;
                self.texcoord_count += 1;
            }
            b"f" => self.face(tokens)?,
            b"l" => self.polyline(tokens)?,
            b"mtllib" => {
                for name in tokens {
                    self.material_library(name, line_no);
                }
            }
            b"usemtl" => self.use_material(tokens.next().unwrap_or_default(), line_no),
            k if IGNORED.contains(&k) => {}
            k => {
                return Err(format!(
                    "expected an OBJ statement (v, vt, vn, f, l, o, g, s, usemtl, mtllib), found `{}`",
                    shown(k)
                ));
            }
        }
        Ok(())
    }

    /// `v x y z [w]`, or `v x y z r g b` with a colour in 0..1 or 0..255.
    #[inline]
    fn vertex<'t>(&mut self, mut tokens: impl Iterator<Item = &'t [u8]>) -> Result<(), String> {
        let xyz = parse_xyz(&mut tokens, "v")?;
        self.vertex_at(xyz, tokens)
    }

    /// A `v` line's vertex at `xyz`, and what follows it on the line (`tokens`).
    #[inline]
    fn vertex_at<'t>(
        &mut self,
        xyz: [f32; 3],
        tokens: impl Iterator<Item = &'t [u8]>,
    ) -> Result<(), String> {
        let v = self
            .mesh
            .add_vertex(Vec3::from(xyz))
            .map_err(|e| e.to_string())?;
        // What follows: nothing, a weight (unused), or three colour channels.
        let mut rest = [&b""[..]; 3];
        let mut n = 0;
        for tok in tokens {
            if n < 3 {
                rest[n] = tok;
            }
            n += 1;
        }
        if n != 3 {
            return Ok(());
        }
        let mut rgb = [0.0f32; 3];
        for (name, (slot, tok)) in ["red", "green", "blue"]
            .iter()
            .zip(rgb.iter_mut().zip(rest))
        {
            *slot = parse_finite(tok, name)?;
        }
        let scale = if rgb.iter().any(|&c| c > 1.0) {
            1.0 / 255.0
        } else {
            1.0
        };
        let [r, g, b] = rgb.map(|c| unit_to_byte(c * scale));
        self.mesh
            .set_vertex_color(v, Rgb::new(r, g, b))
            .map_err(|e| e.to_string())
    }

    /// `f` with three or more corners, in the current material.
    #[inline]
    fn face<'t>(&mut self, tokens: impl Iterator<Item = &'t [u8]>) -> Result<(), String> {
        self.face.clear();
        self.face_normals.clear();
        self.face_texcoords.clear();
        let (mut normals, mut texcoords) = (false, false);
        for tok in tokens {
            let (v, t, n) = self.corner(tok)?;
            self.face.push(v);
            self.face_texcoords.push(t);
            self.face_normals.push(n);
            normals |= n != NO_NORMAL;
            texcoords |= t != NO_NORMAL;
        }
        if self.face.len() < 3 {
            return Err(format!(
                "expected at least 3 vertices after `f`, found {}",
                self.face.len()
            ));
        }
        let added = if !normals && !texcoords {
            self.mesh
                .add_face_with_material(&self.face, self.current_material)
        } else {
            self.mesh.add_face_with_corners(
                &self.face,
                if normals { &self.face_normals } else { &[] },
                if texcoords { &self.face_texcoords } else { &[] },
                self.current_material,
            )
        };
        added.map_err(|e| e.to_string())
    }

    /// The face `f` whose `corners` are three or more plain vertex numbers (1 to the
    /// vertices so far, at most 10 digits, between ASCII whitespace), added in one pass
    /// over the bytes; `None`, having added nothing, for any other line, which the
    /// general reader then reads (and gives its error). `IN_PLACE`: `corners` go on past
    /// the line, which ends at the first LF (`None` if there is none); with it, the
    /// length of the corners before it.
    #[inline]
    fn plain_face<const IN_PLACE: bool>(
        &mut self,
        corners: &[u8],
    ) -> Option<(usize, Result<(), String>)> {
        self.face.clear();
        let vertices = self.mesh.positions().len() as u64;
        let face = &mut self.face;
        let len = plain_corners::<IN_PLACE>(corners, vertices, |v| face.push(v))?;
        if self.face.len() < 3 {
            return None;
        }
        let added = match *self.face {
            // As a run of one, which keeps the mesh's marks of used vertices (a triangle
            // added alone drops them): the line a block ends in comes here.
            [a, b, c] => self
                .mesh
                .add_triangles(self.current_material, |t| t.push([a, b, c]))
                .and_then(|pushed| pushed),
            _ => {
                self.not_all_triangles = true;
                self.mesh
                    .add_face_with_material(&self.face, self.current_material)
            }
        };
        Some((len, added.map_err(|e| e.to_string())))
    }

    /// The plain triangles (faces of three plain vertex numbers, as
    /// [`ObjParser::plain_face`] reads them) on the lines at the start of `block` (see
    /// [`Lines::buffered`]), added at once by [`Mesh::add_triangles`], which checks and
    /// records for all of them what [`Mesh::add_triangle`] does for each. It stops at
    /// the first other line, and at the first face of more corners, after which it reads
    /// none again.
    fn triangle_run(&mut self, block: &[u8]) -> TriangleRun {
        let none = TriangleRun {
            bytes: 0,
            lines: 0,
            then_general: false,
        };
        if self.not_all_triangles || !matches!(block, [b'f', b' ' | b'\t', ..]) {
            return none;
        }
        let vertices = self.mesh.positions().len() as u64;
        let mut more_corners = false;
        let run = self.mesh.add_triangles(self.current_material, |triangles| {
            let mut run = none;
            while let [b'f', b' ' | b'\t', corners @ ..] = &block[run.bytes..] {
                let (mut abc, mut k) = ([0u32; 3], 0);
                let corner = |v: u32| {
                    if let Some(slot) = abc.get_mut(k) {
                        *slot = v;
                    }
                    k += 1;
                };
                match plain_corners::<true>(corners, vertices, corner) {
                    Some(len) if k == 3 => {
                        if triangles.push(abc).is_err() {
                            break; // (every corner is a vertex: not reached)
                        }
                        (run.bytes, run.lines) = (run.bytes + 2 + len + 1, run.lines + 1);
                    }
                    // More corners: `plain_face`'s, and no run is looked for again.
                    Some(_) if k > 3 => {
                        more_corners = true;
                        break;
                    }
                    // Not plain, fewer corners, or no LF in the block: the general reader's.
                    _ => {
                        run.then_general = true;
                        break;
                    }
                }
            }
            run
        });
        self.not_all_triangles |= more_corners;
        // (The current material is always one of the mesh's.)
        run.unwrap_or(none)
    }

    /// The plain vertices (`v` and three coordinates, as [`plain_xyz`] reads them, and
    /// nothing after them but blanks) on the lines at the start of `block`, added at once
    /// by [`Mesh::add_vertices`]: their length in bytes and lines. It stops at the first
    /// other line; after a vertex with more on its line (a weight, a colour, a comment:
    /// [`ObjParser::in_place`]'s), it reads none again, so that no such line is read twice.
    fn vertex_run(&mut self, block: &[u8]) -> (usize, usize) {
        if self.not_plain_vertices || !matches!(block, [b'v', b' ' | b'\t', ..]) {
            return (0, 0);
        }
        let mut more_on_line = false;
        let run = self.mesh.add_vertices(|positions| {
            let (mut bytes, mut lines) = (0, 0);
            while let [b'v', b' ' | b'\t', coordinates @ ..] = &block[bytes..] {
                let Some((xyz, rest)) = plain_xyz::<true>(coordinates) else {
                    break; // not plain: the general reader's, with its error
                };
                let Some(lf) = rest.iter().position(|&b| b == b'\n') else {
                    break; // cut off by the block's end
                };
                if !rest[..lf]
                    .iter()
                    .all(|&b| matches!(b, b' ' | b'\t' | b'\r'))
                {
                    more_on_line = true;
                    break;
                }
                if positions.push(Vec3::from(xyz)).is_err() {
                    break; // (every coordinate read is finite: not reached)
                }
                bytes = block.len() - rest.len() + lf + 1;
                lines += 1;
            }
            (bytes, lines)
        });
        self.not_plain_vertices |= more_on_line;
        run
    }

    /// `l` with two or more vertices: a segment between each pair in turn.
    fn polyline<'t>(&mut self, tokens: impl Iterator<Item = &'t [u8]>) -> Result<(), String> {
        self.face.clear();
        for tok in tokens {
            let (v, _, _) = self.corner(tok)?;
            self.face.push(v);
        }
        if self.face.len() < 2 {
            return Err(format!(
                "expected at least 2 vertices after `l`, found {}",
                self.face.len()
            ));
        }
        for w in self.face.windows(2) {
            self.mesh
                .add_segment(w[0], w[1])
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// `usemtl NAME`: the faces that follow take that material; an unknown one is a
    /// warning (once a name, and only the first few by name) and the default colour.
    fn use_material(&mut self, name: &[u8], line_no: usize) {
        self.current_material = match self.materials.get(name) {
            Some(&m) => m,
            None => {
                if !self.missing_library && self.unknown_materials.insert(name.to_vec()) {
                    let n = self.unknown_materials.len();
                    if n <= MAX_MATERIAL_WARNINGS {
                        self.warnings.push(format!(
                            "{}:{line_no}: unknown material `{}`; its faces get the default colour",
                            self.path.display(),
                            shown(name)
                        ));
                    }
                }
                0
            }
        };
    }

    /// The zero-based vertex, texture-coordinate and normal indices ([`NO_NORMAL`] when
    /// none) of one `f` or `l` element: `v`, `v/vt`, `v//vn` or `v/vt/vn`.
    #[inline]
    fn corner(&self, tok: &[u8]) -> Result<(u32, u32, u32), String> {
        // The common form: a plain positive index, read in one pass.
        if tok.len() <= 10 && !tok.is_empty() && tok.iter().all(u8::is_ascii_digit) {
            let i = tok.iter().fold(0i64, |n, &d| n * 10 + (d - b'0') as i64);
            if i > 0 && i <= self.mesh.positions().len() as i64 {
                return Ok(((i - 1) as u32, NO_NORMAL, NO_NORMAL));
            }
        }
        let bad = || {
            format!(
                "expected a vertex index (v, v/vt, v//vn or v/vt/vn), found `{}`",
                shown(tok)
            )
        };
        let mut parts = tok.split(|&b| b == b'/');
        let v = parse_index(parts.next().unwrap_or_default()).ok_or_else(bad)?;
        // The texture reference must be a number or empty.
        let vt = match parts.next() {
            None | Some(b"") => None,
            Some(t) => Some(parse_index(t).ok_or_else(bad)?),
        };
        let vn = match parts.next() {
            None => None,
            Some(n) => Some(parse_index(n).ok_or_else(bad)?),
        };
        if parts.next().is_some() {
            return Err(bad());
        }
        let v = resolve(v, self.mesh.positions().len(), "vertex")?;
        let n = match vn {
            Some(n) => resolve(n, self.normal_count as usize, "normal")?,
            None => NO_NORMAL,
        };
        let t = match vt {
            Some(t) => resolve(t, self.texcoord_count as usize, "texture coordinate")?,
            None => NO_NORMAL,
        };
        Ok((v, t, n))
    }

    /// Reads one MTL file named by `mtllib`, relative to the OBJ file's folder, unless
    /// it was read already.
    fn material_library(&mut self, name: &[u8], line_no: usize) {
        let name = String::from_utf8_lossy(name);
        let file = self
            .path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(name.as_ref());
        // The same file by another name (`./m.mtl`, a link) is the same library.
        let same = std::fs::canonicalize(&file).unwrap_or_else(|_| file.clone());
        if !self.libraries.insert(same) {
            return;
        }
        match read_mtl(&file, &mut self.warnings, &mut self.textures) {
            Ok(materials) => {
                for (name, material) in materials {
                    let id = self.mesh.add_material(material);
                    self.materials.insert(name, id);
                }
            }
            Err(problem) => {
                self.missing_library = true;
                self.warnings.push(format!(
                    "{}:{line_no}: cannot read material library {} ({problem}); using the default colour",
                    self.path.display(),
                    file.display()
                ));
            }
        }
    }
}

/// The most a material library may hold: far beyond any real one, and a bound on what
/// `mtllib /dev/zero` or `/dev/urandom` can cost.
const MAX_MTL: u64 = 16 << 20;

/// Unknown materials past this many are counted, not named one by one.
const MAX_MATERIAL_WARNINGS: usize = 20;

/// The materials of an MTL file by name: `Kd` (diffuse colour), `Ks` (specular, its luma
/// the strength), `Ns` (specular exponent) and `map_Kd` (a texture, relative to the MTL's
/// folder); problems in it become warnings, and a file that cannot be read, or is larger
/// than [`MAX_MTL`], is the error.
fn read_mtl(
    file: &Path,
    found: &mut Vec<String>,
    textures: &mut Textures,
) -> Result<Vec<(Vec<u8>, Material)>, String> {
    // Its warnings count only if the library is read whole.
    let mut warnings = Vec::new();
    let opened = std::fs::File::open(file).map_err(|e| e.to_string())?;
    let mut lines = Lines::new(std::io::BufReader::new(std::io::Read::take(
        opened,
        MAX_MTL + 1,
    )));
    let mut out: Vec<(Vec<u8>, Material)> = Vec::new();
    while let Some((line_no, line)) = lines.next_line().map_err(|e| e.to_string())? {
        let line = line.split(|&b| b == b'#').next().unwrap_or_default();
        let mut tokens = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        let keyword = tokens.next();
        if keyword == Some(b"newmtl") {
            let name = tokens.next().unwrap_or_default().to_vec();
            let shown_name = String::from_utf8_lossy(&name).into_owned();
            out.push((name, Material::new(shown_name, crate::mesh::DEFAULT_COLOR)));
            continue;
        }
        if keyword == Some(b"map_Kd") {
            let at = format!("{}:{line_no}", file.display());
            let Some((_, m)) = out.last_mut() else {
                warnings.push(format!("{at}: `map_Kd` before any `newmtl`; ignored"));
                continue;
            };
            let rest: Vec<&[u8]> = tokens.collect();
            match texture_statement(&rest) {
                Ok((name, wrap, ignored)) => {
                    if !ignored.is_empty() {
                        warnings.push(format!(
                            "{at}: map_Kd option {} is not read; ignored",
                            ignored.join(", ")
                        ));
                    }
                    let folder = file.parent().unwrap_or_else(|| Path::new(""));
                    let mut image = folder.join(&name);
                    // Files written on Windows name their folders with backslashes.
                    if !image.exists() && name.contains('\\') {
                        image = folder.join(name.replace('\\', "/"));
                    }
                    if let Some(t) = textures.get(&image, &at, &mut warnings) {
                        m.texture = Some(crate::texture::TextureMap::new(t).with_wrap([wrap; 2]));
                    }
                }
                Err(problem) => warnings.push(format!("{at}: {problem}; ignored")),
            }
            continue;
        }
        let Some(keyword @ (b"Kd" | b"Ks" | b"Ns")) = keyword else {
            continue;
        };
        let parsed: Option<Vec<f32>> = tokens
            .map(|t| {
                std::str::from_utf8(t)
                    .ok()?
                    .parse::<f32>()
                    .ok()
                    .filter(|v| v.is_finite())
            })
            .collect();
        let warn = |what: &str| format!("{}:{line_no}: {what}; ignored", file.display());
        let Some((_, m)) = out.last_mut() else {
            warnings.push(warn(&format!(
                "`{}` before any `newmtl`",
                String::from_utf8_lossy(keyword)
            )));
            continue;
        };
        let rgb = match parsed.as_deref() {
            Some(&[r, g, b]) => Some((r, g, b)),
            Some(&[k]) => Some((k, k, k)),
            _ => None,
        };
        match (keyword, rgb) {
            (b"Kd", Some((r, g, b))) => {
                m.diffuse = Rgb::new(unit_to_byte(r), unit_to_byte(g), unit_to_byte(b))
            }
            (b"Ks", Some((r, g, b))) => {
                m.specular = Some((0.2126 * r + 0.7152 * g + 0.0722 * b).clamp(0.0, 1.0))
            }
            (b"Ns", Some((n, _, _))) if parsed.as_deref().is_some_and(|v| v.len() == 1) => {
                m.shininess = Some(n.clamp(1.0, 1000.0))
            }
            (b"Ns", _) => warnings.push(warn("expected `Ns n`, a number")),
            (k, _) => warnings.push(warn(&format!(
                "expected `{} r g b` with numbers from 0 to 1",
                String::from_utf8_lossy(k)
            ))),
        }
    }
    // Reading stopped one byte past the limit: a library that large is not read at all.
    if lines.consumed() > MAX_MTL {
        return Err(format!("larger than {} MiB", MAX_MTL >> 20));
    }
    found.append(&mut warnings);
    Ok(out)
}

/// The image file of a `map_Kd [options] file` statement (the rest of the line, spaces
/// and all), its wrap mode (`-clamp on`), and the options given that are not read.
fn texture_statement(
    tokens: &[&[u8]],
) -> Result<(String, crate::texture::Wrap, Vec<String>), String> {
    use crate::texture::Wrap;
    let mut wrap = Wrap::Repeat;
    let mut ignored = Vec::new();
    let mut i = 0;
    while let Some(&opt) = tokens.get(i).filter(|t| t.starts_with(b"-")) {
        // How many values each option takes (-o, -s and -t take up to three numbers).
        let takes = match opt {
            b"-blendu" | b"-blendv" | b"-cc" | b"-clamp" | b"-boost" | b"-texres" | b"-imfchan"
            | b"-bm" => 1,
            b"-mm" => 2,
            b"-o" | b"-s" | b"-t" => {
                let numbers = tokens[i + 1..]
                    .iter()
                    .take(3)
                    .take_while(|t| std::str::from_utf8(t).is_ok_and(|s| s.parse::<f32>().is_ok()))
                    .count();
                numbers.max(1)
            }
            _ => return Err(format!("unknown map_Kd option `{}`", shown(opt))),
        };
        if opt == b"-clamp" {
            if tokens.get(i + 1) == Some(&&b"on"[..]) {
                wrap = Wrap::ClampToEdge;
            }
        } else {
            ignored.push(String::from_utf8_lossy(opt).into_owned());
        }
        i += 1 + takes;
    }
    let name: Vec<String> = tokens
        .get(i..)
        .unwrap_or_default()
        .iter()
        .map(|t| String::from_utf8_lossy(t).into_owned())
        .collect();
    if name.is_empty() {
        return Err("expected `map_Kd [options] file`, the file is missing".into());
    }
    Ok((name.join(" "), wrap, ignored))
}

fn unit_to_byte(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// A 1-based (or negative, counting back from the last) OBJ reference as a zero-based index.
fn resolve(i: i64, count: usize, what: &str) -> Result<u32, String> {
    let count = count as i64;
    let zero_based = if i > 0 { i - 1 } else { count + i };
    if zero_based < 0 || zero_based >= count {
        let s = match what {
            "vertex" => "vertices",
            "normal" => "normals",
            _ => "texture coordinates",
        };
        return Err(format!(
            "{what} index {i} is out of range: {count} {s} are defined before this line"
        ));
    }
    Ok(zero_based as u32)
}

/// The words of a line up to its comment: runs of bytes between ASCII whitespace,
/// ending at the first `#`. (The same words as cutting the line at its first `#` and
/// splitting the rest at whitespace, in one pass with no search ahead.)
struct Tokens<'a>(&'a [u8]);

impl<'a> Iterator for Tokens<'a> {
    type Item = &'a [u8];

    #[inline]
    fn next(&mut self) -> Option<&'a [u8]> {
        let start = self.0.iter().position(|b| !b.is_ascii_whitespace())?;
        let rest = &self.0[start..];
        if rest[0] == b'#' {
            self.0 = &[];
            return None;
        }
        let len = rest
            .iter()
            .position(|&b| b.is_ascii_whitespace() || b == b'#')
            .unwrap_or(rest.len());
        self.0 = &rest[len..];
        Some(&rest[..len])
    }
}

/// What [`ObjParser::triangle_run`] read: `lines` plain triangles, in `bytes` bytes.
#[derive(Clone, Copy)]
struct TriangleRun {
    bytes: usize,
    lines: usize,
    /// The line after them is a face that only the general reader reads (so that
    /// [`ObjParser::in_place`] need not read it first, to the same end).
    then_general: bool,
}

/// The plain vertex numbers of a face line's `corners` (1 to `vertices`, at most 10
/// digits, between ASCII whitespace; see [`ObjParser::plain_face`]), each given to
/// `corner` as a vertex index from 0, in one pass over the bytes: the length of the
/// corners (before the LF, when `IN_PLACE`). `None` for any other line, perhaps after
/// some corners were given.
#[inline(always)]
fn plain_corners<const IN_PLACE: bool>(
    corners: &[u8],
    vertices: u64,
    mut corner: impl FnMut(u32),
) -> Option<usize> {
    // One pass over the bytes: a number grows by its digits and ends at whitespace.
    let (mut n, mut digits) = (0u64, 0u32);
    let mut end_number = |n: u64, digits: u32| -> Option<()> {
        if digits > 0 {
            if n == 0 || n > vertices {
                return None;
            }
            corner((n - 1) as u32);
        }
        Some(())
    };
    let mut len = corners.len();
    let mut k = 0;
    while let Some(&b) = corners.get(k) {
        if b.is_ascii_digit() {
            // A number's start with eight bytes to read: its digits all at once, when
            // they are fewer than eight (a byte at a time costs a mispredicted branch
            // at each number's end).
            if digits == 0
                && let Some(word) = corners[k..].first_chunk::<8>()
                && let Some((value, run)) = short_number(u64::from_le_bytes(*word))
            {
                (n, digits) = (value, run);
                k += run as usize;
                continue;
            }
            if digits == 10 {
                return None; // a long number
            }
            (n, digits) = (n * 10 + (b - b'0') as u64, digits + 1);
        } else if IN_PLACE && b == b'\n' {
            len = k;
            break;
        } else if b.is_ascii_whitespace() {
            end_number(n, digits)?;
            (n, digits) = (0, 0);
        } else {
            return None; // `/`, `-`, `#`, `\`, a bad number
        }
        k += 1;
    }
    if IN_PLACE && len == corners.len() {
        return None; // no LF: the line goes on past the block
    }
    end_number(n, digits)?;
    Some(len)
}

/// The number written by the digits that start `word` (its eight bytes in memory order,
/// the first the lowest), and how many digits they are; `None` unless they are 1 to 7.
///
/// Each byte less `'0'` is its digit; a byte is a digit when that is at most 9. The first
/// non-digit's high bit is set by `x | (x + 0x76)` in its byte; a carry out of a byte goes
/// only into the ones after it, so it cannot move the first. The `run` digits, shifted to
/// the top bytes, read as eight digits with leading zeros `d₀…d₇` (d₀ first, in the
/// lowest byte), combined in pairs three times: `10·d₀ + d₁` in each even byte,
/// `100·p₀ + p₁` in each even 16 bits, `10⁴·q₀ + q₁` in the low 32; no lane overflows,
/// so no carry crosses lanes.
#[inline]
fn short_number(word: u64) -> Option<(u64, u32)> {
    const ONES: u64 = 0x0101_0101_0101_0101;
    let x = word ^ (ONES * b'0' as u64);
    let non_digit = (x | x.wrapping_add(ONES * 0x76)) & (ONES * 0x80);
    let run = non_digit.trailing_zeros() / 8;
    if !(1..8).contains(&run) {
        return None;
    }
    let d = x << (64 - 8 * run);
    let p = (d * 10 + (d >> 8)) & 0x00ff_00ff_00ff_00ff;
    let q = (p * 100 + (p >> 16)) & 0x0000_ffff_0000_ffff;
    Some(((q * 10_000 + (q >> 32)) & 0xffff_ffff, run))
}

/// [`parse_xyz`] of `v` read straight off the line, the three coordinates and what follows
/// them: each number is parsed where it starts (as [`super::parse_f64`] parses a whole
/// word: that is its prefix parse and a check that it took the word) and must end a word
/// ([`Tokens`]' words end at whitespace or `#`). `None` for anything else, which the
/// general reader then reads, with its error. `IN_PLACE`: `line` goes on past the line,
/// whose LF no coordinate is looked for beyond.
///
/// (Inlined into each caller: out of line, as the compiler left it once two called it,
/// each coordinate's result came back through memory, and the bunny's load took 3.9
/// rather than 3.6 ms. The bytes are walked by one index, not by a slice cut at each
/// step: from the cut slices the compiler kept several running pointers, in memory across
/// the parser's calls, and each blank skipped added to each of them; the bunny's vertex
/// lines alone took 2.19–2.21 rather than 2.06–2.07 ms.)
#[inline(always)]
fn plain_xyz<const IN_PLACE: bool>(line: &[u8]) -> Option<([f32; 3], &[u8])> {
    let mut at = 0;
    let mut xyz = [0.0f32; 3];
    for slot in &mut xyz {
        while line
            .get(at)
            .is_some_and(|&b| b.is_ascii_whitespace() && !(IN_PLACE && b == b'\n'))
        {
            at += 1;
        }
        match line.get(at) {
            None => return None,
            Some(b'\n') if IN_PLACE => return None, // a coordinate missing
            Some(_) => {}
        }
        let (v, len) = fast_float2::parse_partial::<f64, _>(line.get(at..)?).ok()?;
        at += len;
        if line
            .get(at)
            .is_some_and(|&b| !b.is_ascii_whitespace() && b != b'#')
        {
            return None;
        }
        *slot = super::to_f32(v).ok()?;
    }
    Some((xyz, line.get(at..)?))
}

/// The three finite coordinates after `keyword`, or a message naming the one missing or bad.
fn parse_xyz<'t>(
    tokens: &mut impl Iterator<Item = &'t [u8]>,
    keyword: &str,
) -> Result<[f32; 3], String> {
    let mut xyz = [0.0f32; 3];
    for (axis, slot) in ["x", "y", "z"].iter().zip(&mut xyz) {
        let tok = tokens.next().ok_or_else(|| {
            format!("expected 3 coordinates after `{keyword}`, the {axis} coordinate is missing")
        })?;
        *slot = parse_finite(tok, axis)?;
    }
    Ok(xyz)
}

/// A finite float, or a message naming what the token should have been.
fn parse_finite(tok: &[u8], what: &str) -> Result<f32, String> {
    let v = super::parse_f64(tok).ok_or_else(|| {
        format!(
            "expected a number for the {what} coordinate, found `{}`",
            shown(tok)
        )
    })?;
    super::to_f32(v).map_err(|problem| {
        format!(
            "{problem} for the {what} coordinate, found `{}`",
            shown(tok)
        )
    })
}

/// A non-zero decimal integer with an optional sign, or `None`.
fn parse_index(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.split_first()? {
        (b'-', rest) => (true, rest),
        (b'+', rest) => (false, rest),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 12 || !digits.iter().all(u8::is_ascii_digit) {
        return None;
    }
    let n = digits.iter().fold(0i64, |n, &d| n * 10 + (d - b'0') as i64);
    match n {
        0 => None,
        n if neg => Some(-n),
        n => Some(n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Loaded, LoadError> {
        parse_obj(text.as_bytes(), Path::new("test.obj"))
    }

    fn error(text: &str) -> String {
        parse(text).err().map(|e| e.to_string()).unwrap_or_default()
    }

    proptest::proptest! {
        /// Face lines read by the fast path for plain vertex numbers give the faces, or
        /// the errors, of the general reader: numbers out of range, zero, signs, slashes,
        /// comments, long numbers, odd whitespace, too few corners.
        #[test]
        fn plain_faces_read_as_the_general_reader_reads_them(
            words in proptest::collection::vec(
                proptest::sample::select(vec![
                    "1", "2", "3", "4", "5", "6", "05", "0", "-1", "12345678901", "0000000004",
                    "1234", "1299", "1300", "1301", "0001234", "00000005", "000000012", "987",
                    "9999999", "12345678",
                    "18446744073709551619", // 2⁶⁴ + 3
                    "1/2", "2//1", "#", "3#", "x", "", " ", "\t", "\x0c", "\x0b", "\r",
                ]),
                0..9,
            ),
            start in proptest::sample::select(vec!["f ", "f\t", "f", " f "]),
        ) {
            let line = format!("{start}{}", words.join(" "));
            let path = Path::new("t.obj");
            let (mut fast, mut general) = (ObjParser::new(path), ObjParser::new(path));
            for p in [&mut fast, &mut general] {
                for v in 0..1300 {
                    p.statement(format!("v {v} 0 {}", v * v).as_bytes(), v + 1).unwrap();
                }
                p.statement(b"vn 0 0 1", 1301).unwrap();
            }
            // Read where it lies too, with what follows it in a block (eight bytes and
            // more past the last number, so that each is read at once).
            let block = format!("{line}\nv 1 2 3\n");
            let mut in_place = ObjParser::new(path);
            in_place.mesh = fast.mesh.clone();
            let c = in_place.in_place(block.as_bytes()).map(|(len, added)| (block[..len].to_string(), added));
            let a = fast.statement(line.as_bytes(), 1302);
            let b = general.any_statement(line.as_bytes(), 1302);
            let c_read = c.is_some();
            if let Some((read, added)) = c {
                proptest::prop_assert_eq!(read, format!("{line}\n"));
                proptest::prop_assert_eq!(&added, &b, "{:?}", line);
            }
            proptest::prop_assert_eq!(&a, &b, "{:?}", line);
            let faces = |p: &ObjParser| (0..p.mesh.face_count()).map(|i| p.mesh.face(i).to_vec()).collect::<Vec<_>>();
            if b.is_ok() && c_read {
                proptest::prop_assert_eq!(faces(&in_place), faces(&general));
            }
            proptest::prop_assert_eq!(faces(&fast), faces(&general));
        }

        /// Vertex lines read by the fast path give the positions, colours and errors of
        /// the general reader: plain, signed and exponent numbers, infinities and NaN,
        /// numbers beyond f32, numbers cut by a letter, a slash or a comment, a weight,
        /// colours (bytes or fractions, some bad), missing coordinates, odd whitespace.
        #[test]
        fn plain_vertices_read_as_the_general_reader_reads_them(
            words in proptest::collection::vec(
                proptest::sample::select(vec![
                    "1", "-2.5", "+0.125", "0.127940", "-0.037830", "1e3", "1E-3", "-0.0", ".5",
                    "5.", "1e39", "-3.5e38", "1e-50", "inf", "-infinity", "NaN", "1e", "1x",
                    "1/2", "2#", "#", "3 #c", "x", "255", "0.5", "", " ", "\t", "\x0c", "\r",
                ]),
                0..8,
            ),
            start in proptest::sample::select(vec!["v ", "v\t", "v", " v ", "v  "]),
        ) {
            let line = format!("{start}{}", words.join(" "));
            let path = Path::new("t.obj");
            let (mut fast, mut general) = (ObjParser::new(path), ObjParser::new(path));
            let a = fast.statement(line.as_bytes(), 1);
            let b = general.any_statement(line.as_bytes(), 1);
            proptest::prop_assert_eq!(&a, &b, "{:?}", line);
            let bits = |p: &ObjParser| {
                let m = &p.mesh;
                let xyz: Vec<[u32; 3]> =
                    m.positions().iter().map(|p| p.to_array().map(f32::to_bits)).collect();
                format!("{xyz:?} {:?}", m.vertex_colors())
            };
            proptest::prop_assert_eq!(bits(&fast), bits(&general), "{:?}", line);
        }

        /// Lines read where they lie in the reader's buffer give the meshes, and the
        /// errors with their line numbers, of reading every line by `Lines::next_line`
        /// (the reader before): whatever the buffer's size, wherever lines cross its end,
        /// with CRLF, continued lines, comments, bad and odd forms among them.
        #[test]
        fn lines_read_in_place_read_as_each_line_is_read(
            lines in proptest::collection::vec(
                (
                    proptest::sample::select(vec![
                        "v 1 2 3", "v -0.5 2.25 1e3", "v\t0.127940 -0.037830 0", "v 1 2",
                        "v 1 2 3 0.5 0.25 1", "v 1 2 3 255 0 0", "v 1 2 3 # c", "v 1 2 3 \\",
                        "v 1 2 3\\", "v 1 2 3#\\", "v 1 2 x", "v 1e39 0 0", "v 1 2 3 ",
                        "v 1 2\r3", "v 1 2 3 0 x 1", "f 1 2 3", "f 3 2 1 4", "f 1 2", "f 1/1 2/2 3/3",
                        "f 1 2 9", "f 1 2 3 \\", "f 1 2 3\\", "f 1 2 3#", "f -1 -2 -3",
                        "f 1 2 3 ", "f\t1\t2\t3", "f 01 2 0000000003", "f 1 2 12345678901",
                        "", "# comment", "vn 0 0 1", "bogus", "   ", "3", "f", "v",
                        "f 1//1 2//1 3//1", "usemtl red", "usemtl blue",
                    ]),
                    proptest::sample::select(vec!["\n", "\r\n"]),
                ),
                0..40,
            ),
            last_end in proptest::bool::ANY,
            capacity in 4usize..48,
        ) {
            // An LF in the first block, whatever its size: the kind of line break is the
            // same for every buffer.
            let mut text = b"#\n".to_vec();
            for (k, (line, end)) in lines.iter().enumerate() {
                text.extend_from_slice(line.as_bytes());
                if k + 1 < lines.len() || last_end {
                    text.extend_from_slice(end.as_bytes());
                }
            }
            read_in_place_as_by_lines(&text, capacity)?;
        }

        /// The same for models of good lines alone, which are read to their end: so that
        /// long runs of plain triangles, among vertices, faces of other forms and
        /// materials, are compared face by face rather than up to an early error.
        #[test]
        fn good_lines_read_in_place_read_as_each_line_is_read(
            lines in proptest::collection::vec(
                proptest::sample::select(vec![
                    "v 1 2 3", "v -0.5 2.25 1e3", "v\t0.127940 -0.037830 0", "v 1 2 3 # c",
                    "v 1 2 3 ", "f 1 2 3", "f 3 2 1", "f 2 3 1", "f 3 2 1 4", "f 1 2 3#",
                    "f -1 -2 -3", "f 1 2 3 ", "f\t1\t2\t3", "f 01 2 0000000003",
                    "f 1 2 3\r", "f 1//1 2//1 3//1", "f 4 1 2 \\", "", "# comment",
                    "usemtl red", "g part", "   ", "v 1 2 3 0.5 0.25 1", "v 1 2 3 255 0 0",
                    "v 1 2 3 1", "v 1 2 3\r", "v 0.5 0.5 0.5",
                ]),
                0..80,
            ),
            capacity in 4usize..64,
        ) {
            let mut text = b"#\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n".to_vec();
            for line in &lines {
                text.extend_from_slice(line.as_bytes());
                text.push(b'\n');
            }
            read_in_place_as_by_lines(&text, capacity)?;
        }

        /// A number's digits read eight bytes at once are those read one at a time.
        #[test]
        fn short_numbers_are_their_digits(
            bytes in proptest::collection::vec(proptest::sample::select(b"0123456789 \n\t/#-:x\xb0\xff".to_vec()), 8),
        ) {
            let word: [u8; 8] = bytes.clone().try_into().unwrap();
            let run = bytes.iter().take_while(|b| b.is_ascii_digit()).count();
            let value = bytes[..run].iter().fold(0u64, |n, &d| n * 10 + (d - b'0') as u64);
            let expected = (1..8).contains(&run).then_some((value, run as u32));
            proptest::prop_assert_eq!(short_number(u64::from_le_bytes(word)), expected);
        }

        /// The words of a line are those of cutting it at its first `#` and splitting at
        /// whitespace.
        #[test]
        fn tokens_are_the_words_before_the_comment(
            line in proptest::collection::vec(proptest::sample::select(b"ab1 \t\x0c#/".to_vec()), 0..40),
        ) {
            let cut = match line.iter().position(|&b| b == b'#') {
                Some(i) => &line[..i],
                None => &line[..],
            };
            let words: Vec<&[u8]> =
                cut.split(|b| b.is_ascii_whitespace()).filter(|t| !t.is_empty()).collect();
            proptest::prop_assert_eq!(Tokens(&line).collect::<Vec<_>>(), words);
        }
    }

    /// Reads `text` as the loader does (with buffers of `capacity` bytes and of 64 KiB) and
    /// line by line by [`ObjParser::statement`] alone, as the reader before the fast
    /// paths did: the same positions, faces (corners, normals, materials), colours and
    /// normals, or the same error on the same line.
    fn read_in_place_as_by_lines(
        text: &[u8],
        capacity: usize,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        let path = Path::new("t.obj");
        let summary = |m: &Mesh| {
            let xyz: Vec<[u32; 3]> = m
                .positions()
                .iter()
                .map(|p| p.to_array().map(f32::to_bits))
                .collect();
            let faces: Vec<_> = (0..m.face_count())
                .map(|i| (m.face(i).to_vec(), m.face_normals(i), m.face_material(i)))
                .collect();
            format!(
                "{xyz:?} {faces:?} {:?} {:?}",
                m.vertex_colors(),
                m.normals()
            )
        };
        let by_lines = {
            let mut p = ObjParser::new(path);
            let mut lines = Lines::new(text);
            let mut read = Ok(());
            while let Some((n, line)) = lines.next_line().unwrap() {
                if let Err(message) = p.statement(line, n) {
                    read = Err(format!("line {n}: {message}"));
                    break;
                }
            }
            read.map(|()| summary(&p.mesh))
        };
        for capacity in [capacity, 1 << 16] {
            let reader = std::io::BufReader::with_capacity(capacity, text);
            let in_place = match read_obj(reader, Some(text.len() as u64), path, &mut |_| {}) {
                Ok(loaded) => Ok(summary(&loaded.mesh)),
                Err(LoadError::Syntax { line, message, .. }) => {
                    Err(format!("line {line}: {message}"))
                }
                // No faces: compared as the mesh read so far.
                Err(LoadError::Invalid { .. }) => by_lines.clone(),
                Err(e) => Err(e.to_string()),
            };
            proptest::prop_assert_eq!(&in_place, &by_lines, "{:?}", String::from_utf8_lossy(text));
        }
        Ok(())
    }

    /// A face on the line a reader's block ends in is read by itself, and it used to be
    /// added as a lone triangle, which drops the mesh's marks of used vertices: every
    /// model bigger than a block (stanford-bunny) then had them found again by a pass
    /// over its 208,000 corners when fitted. Read through a small buffer, so that many
    /// faces are cut by a block's end, the marks are kept, and are the corners' own.
    #[test]
    fn marks_of_used_vertices_are_kept_across_faces_cut_by_a_block_end() {
        let mut text = String::new();
        for k in 0..200 {
            text += &format!("v {k} {} 0.125\n", k % 7);
        }
        for k in 1..190 {
            text += &format!("f {k} {} {}\n", k + 1, k + 9);
        }
        for capacity in [64, 100, 257, 4096] {
            let reader = std::io::BufReader::with_capacity(capacity, text.as_bytes());
            let loaded = read_obj(
                reader,
                Some(text.len() as u64),
                Path::new("t.obj"),
                &mut |_| {},
            )
            .unwrap();
            let m = &loaded.mesh;
            assert_eq!(m.face_count(), 189);
            assert!(m.keeps_used_marks(), "a buffer of {capacity} bytes");
            // Vertices 199 and 200, the farthest along x, are used by no face: the fit
            // leaves them out.
            let mut fitted = m.clone();
            fitted.fit_to_unit_sphere();
            let mut by_pass = m.clone();
            by_pass.add_face(&[0, 1, 2]).unwrap(); // drops the marks: found by the pass
            assert!(!by_pass.keeps_used_marks());
            by_pass.fit_to_unit_sphere();
            assert_eq!(by_pass.positions(), fitted.positions());
        }
    }

    /// Plain vertices on the lines of a block are added as a run, each as written; a
    /// coloured vertex among them gets its colour and the others the default, and
    /// after it (more on its line) the vertices are read line by line, the same.
    #[test]
    fn runs_of_plain_vertices_are_the_vertices_as_written() {
        let text = "v 0 0 0\nv 1 0 0\r\nv 0 1 0 \t\nv 1 1 0 1 0 0\nv 2 0 0\nv 0 2 0\n\
                    f 1 2 3\nf 4 5 6";
        let loaded = parse(text).unwrap();
        let m = &loaded.mesh;
        let expected = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        assert_eq!(m.positions(), expected.map(Vec3::from));
        let red = Rgb::new(255, 0, 0);
        let d = crate::mesh::DEFAULT_COLOR;
        let colours = [d, d, d, red, d, d];
        assert_eq!(m.vertex_colors(), colours);
    }

    /// Plain triangles on the lines of a block are added as a run, each as written,
    /// with the material of its place, until a face of another form; after a quad the
    /// triangles are read line by line, the same.
    #[test]
    fn runs_of_plain_triangles_are_the_faces_as_written() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 3 1 4\n\
                    vn 0 0 1\nf 1//1 2//1 3//1\nf 4 3 2\nf 1 2 4 3\nf 2 3 4\nf 1 3 2";
        let loaded = parse(text).unwrap();
        let m = &loaded.mesh;
        let faces: Vec<&[u32]> = (0..m.face_count()).map(|i| m.face(i)).collect();
        let expected: [&[u32]; 7] = [
            &[0, 1, 2],
            &[1, 3, 2],
            &[2, 0, 3],
            &[0, 1, 2],
            &[3, 2, 1],
            &[0, 1, 3, 2],
            &[1, 2, 3],
        ];
        assert_eq!(&faces[..7], &expected[..]);
        assert_eq!(faces[7], &[0, 2, 1]);
        assert_eq!(m.face_normals(3), Some(&[0, 0, 0][..]));
        assert_eq!(m.face_normals(4), Some(&[NO_NORMAL; 3][..]));
    }

    /// The common lines are taken where they lie, LF and all; a line they cannot tell
    /// is whole (no LF, or continued) is left to the general reader.
    #[test]
    fn plain_lines_are_read_in_place_up_to_their_lf() {
        let mut p = ObjParser::new(Path::new("t.obj"));
        let text = b"v 1 2 3\r\nv 0 1 0 # c\nv 0 0 1\nf 1 2 3\nf 1 2 3 \\\nf 1 2 3";
        let mut at = 0;
        let mut lens = Vec::new();
        while let Some((len, added)) = p.in_place(&text[at..]) {
            added.unwrap();
            lens.push(len);
            at += len;
        }
        assert_eq!(lens, [9, 12, 8, 8]);
        assert_eq!(&text[at..], b"f 1 2 3 \\\nf 1 2 3");
        assert_eq!(p.mesh.positions().len(), 3);
        assert_eq!(p.mesh.face(0), &[0, 1, 2]);
        assert!(p.in_place(b"f 1 2 3").is_none());
        assert!(p.in_place(b"v 1 2 3").is_none());
    }

    #[test]
    fn index_forms_and_negative_indices() {
        let m = parse(
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
             f 1 2 3\nf 1/1 2/1 3/1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -2 -1\n",
        )
        .unwrap()
        .mesh;
        assert_eq!(m.face_count(), 5);
        assert_eq!(m.face(3), &[0, 1, 2, 3]);
        assert_eq!(m.face(4), &[0, 1, 2, 3]);
    }

    #[test]
    fn comments_blank_lines_crlf_tabs_groups_and_continuations() {
        let m = parse(
            "# a comment\r\n\r\no thing\r\ng part\r\nv\t0 0 0 # trailing\r\nv 1  0 0\r\nv 0 1 0\r\ns off\r\nf 1 2 \\\r\n 3\r\n",
        )
        .unwrap()
        .mesh;
        assert_eq!(m.positions().len(), 3);
        assert_eq!(m.face(0), &[0, 1, 2]);
    }

    /// A vertex line short of a coordinate is an error on that line, whatever the next
    /// line holds: the reader that parses vertices where they lie, in a run, must not
    /// take the next line's number (a line of one number, itself an error) for the z.
    #[test]
    fn a_missing_coordinate_is_not_read_from_the_next_line() {
        for next in ["3", "3\r", " 3", "3 "] {
            let text = format!("v 0 0 0\nv 1 0 0\nv 1 2\n{next}\nv 0 1 0\nf 1 2 3\n");
            assert_eq!(
                error(&text),
                "test.obj:3: expected 3 coordinates after `v`, the z coordinate is missing",
                "{text:?}"
            );
        }
    }

    #[test]
    fn polylines_become_segments() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nl 1 2 3\n").unwrap().mesh;
        assert_eq!(m.segments(), &[[0, 1], [1, 2]]);
    }

    #[test]
    fn errors_name_the_file_the_line_and_what_was_expected() {
        assert_eq!(
            error("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 9\n"),
            "test.obj:4: vertex index 9 is out of range: 3 vertices are defined before this line"
        );
        assert_eq!(
            error("v 0 0\n"),
            "test.obj:1: expected 3 coordinates after `v`, the z coordinate is missing"
        );
        assert_eq!(
            error("v 0 zero 0\n"),
            "test.obj:1: expected a number for the y coordinate, found `zero`"
        );
        assert_eq!(
            error("v 0 0 nan\n"),
            "test.obj:1: expected a finite number for the z coordinate, found `nan`"
        );
        assert_eq!(
            error("v 0 0 0\nf 1 1\n"),
            "test.obj:2: expected at least 3 vertices after `f`, found 2"
        );
        assert_eq!(
            error("v 0 0 0\nf 1 x 1\n"),
            "test.obj:2: expected a vertex index (v, v/vt, v//vn or v/vt/vn), found `x`"
        );
        assert_eq!(
            error("v 0 0 0\nf 0 1 1\n"),
            "test.obj:2: expected a vertex index (v, v/vt, v//vn or v/vt/vn), found `0`"
        );
        assert_eq!(
            error("\u{89}PNG\r\n"),
            "test.obj:1: expected an OBJ statement (v, vt, vn, f, l, o, g, s, usemtl, mtllib), found `\\xc2\\x89PNG`"
        );
        assert_eq!(
            error("# nothing\nv 0 0 0\n"),
            "test.obj: no faces: expected at least one `f` (or `l`) line, found 1 vertices and nothing that uses them"
        );
    }

    #[test]
    fn a_huge_index_is_an_error_not_an_overflow() {
        assert!(
            error("v 0 0 0\nf 1 1 99999999999999999999\n")
                .starts_with("test.obj:2: expected a vertex index")
        );
        assert!(
            error("v 0 0 0\nf 1 1 -999999999999\n")
                .starts_with("test.obj:2: vertex index -999999999999 is out of range")
        );
    }

    #[test]
    fn materials_colour_faces_and_missing_ones_warn() {
        let dir = std::env::temp_dir().join(format!("tty3d-obj-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("m.mtl"),
            "newmtl red\nKd 1 0 0\nKs 1 1 1\nNs 50\nnewmtl grey\nKd 0.5\nnewmtl bad\nKd x\n",
        )
        .unwrap();
        let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n\
                   f 1 2 3\nusemtl red\nf 1 2 3\nusemtl grey\nf 1 2 3\nusemtl nope\nf 1 2 3\nusemtl nope\n";
        let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
        let m = &loaded.mesh;
        let colour = |f: usize| m.materials()[m.face_material(f) as usize].diffuse;
        assert_eq!(colour(0), crate::mesh::DEFAULT_COLOR);
        assert_eq!(colour(1), Rgb::new(255, 0, 0));
        assert_eq!(colour(2), Rgb::new(128, 128, 128));
        assert_eq!(colour(3), crate::mesh::DEFAULT_COLOR);
        assert_eq!(loaded.warnings.len(), 2, "{:?}", loaded.warnings);
        assert!(
            loaded.warnings[0].contains("m.mtl:8: expected `Kd r g b`"),
            "{:?}",
            loaded.warnings
        );
        let red = &m.materials()[m.face_material(1) as usize];
        assert_eq!((red.specular, red.shininess), (Some(1.0), Some(50.0)));
        assert!(loaded.warnings[1].contains("x.obj:10: unknown material `nope`"));
        // A library that cannot be read is one warning; its materials are not warned again.
        let obj =
            "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 2 3\n";
        let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
        assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
        assert!(loaded.warnings[0].contains("x.obj:1: cannot read material library"));
        assert_eq!(loaded.mesh.face_count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    /// Regressions: a library named again was read again, its materials added again
    /// and its warnings repeated; `mtllib /dev/zero` was read without end; unknown
    /// materials were searched in a list (quadratic), and each was a warning.
    #[test]
    fn each_library_is_read_once_and_what_is_read_is_bounded() {
        let dir = std::env::temp_dir().join(format!("tty3d-mtl-once-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("m.mtl"), "newmtl red\nKd 1 0 0\nKd x\n").unwrap();
        let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        for _ in 0..50 {
            obj += "mtllib m.mtl\nmtllib ./m.mtl\n";
        }
        obj += "usemtl red\nf 1 2 3\n";
        let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
        // `m.mtl` and `./m.mtl` are two names: read twice at most, not a hundred times.
        assert!(
            loaded.mesh.materials().len() <= 3,
            "{}",
            loaded.mesh.materials().len()
        );
        assert!(loaded.warnings.len() <= 2, "{:?}", loaded.warnings);
        let obj = "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n";
        if Path::new("/dev/zero").exists() {
            let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
            assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
            assert!(
                loaded.warnings[0].contains(
                    "cannot read material library /dev/zero (line 1: the line is longer than 1 MiB"
                ),
                "{:?}",
                loaded.warnings
            );
        }
        // A library larger than the limit is not read at all.
        let big = "newmtl a\nKd 1 0 0\n".repeat((MAX_MTL as usize / 18) + 10);
        std::fs::write(dir.join("big.mtl"), big).unwrap();
        let obj = "mtllib big.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
        assert!(
            loaded.warnings[0].contains("(larger than 16 MiB)"),
            "{:?}",
            loaded.warnings
        );
        // Many unknown materials: a warning for each of the first 20, then a count.
        let mut obj = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
        for k in 0..5000 {
            obj += &format!("usemtl m{k}\nf 1 2 3\nusemtl m{k}\n");
        }
        let loaded = parse_obj(obj.as_bytes(), &dir.join("x.obj")).unwrap();
        assert_eq!(loaded.warnings.len(), MAX_MATERIAL_WARNINGS + 1);
        assert!(
            loaded
                .warnings
                .last()
                .unwrap()
                .ends_with(": and 4980 more unknown materials; their faces get the default colour")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
