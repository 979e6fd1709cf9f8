//! STL, binary and ASCII, told apart by content: a binary file is exactly
//! 84 + 50·n bytes for the n triangles its header announces, whatever its first word
//! (many binary files begin with `solid` too).
//!
//! STL repeats each vertex in every triangle that uses it; equal positions are merged,
//! so the mesh has shared vertices (and a third of the memory).

use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::Path;

use glam::Vec3;

use super::lines::Lines;
use super::{LoadError, Loaded};
use crate::mesh::Mesh;

/// Bytes of a binary STL before the first triangle: an 80-byte header and a u32 count.
const HEADER: u64 = 84;
/// Bytes of one binary triangle: normal, three vertices (12 f32), attribute count (u16).
const RECORD: u64 = 50;

/// Whether a file of `size` bytes starting with `head` is a binary STL.
pub(super) fn is_binary(head: &[u8], size: u64) -> bool {
    size >= HEADER && head.len() >= 84 && HEADER + RECORD * triangle_count(head) as u64 == size
}

/// Whether the text looks like an ASCII STL: `solid`, then (soon) `facet`.
pub(super) fn is_ascii(head: &[u8]) -> bool {
    let text = head.trim_ascii_start();
    text.starts_with(b"solid") && (head.windows(5).any(|w| w == b"facet") || text.len() < 512)
}

fn triangle_count(head: &[u8]) -> u32 {
    u32::from_le_bytes([head[80], head[81], head[82], head[83]])
}

/// Merges equal positions into shared vertices.
struct Welder {
    mesh: Mesh,
    index: HashMap<[u32; 3], u32>,
}

impl Welder {
    fn new() -> Self {
        Welder {
            mesh: Mesh::new(),
            index: HashMap::new(),
        }
    }

    /// The vertex at `p`; `None` for a NaN or infinite coordinate.
    fn vertex(&mut self, p: Vec3) -> Option<u32> {
        if !p.is_finite() {
            return None;
        }
        // +0.0 and −0.0 are one position.
        let key = (p + Vec3::ZERO).to_array().map(f32::to_bits);
        if let Some(&i) = self.index.get(&key) {
            return Some(i);
        }
        let i = self.mesh.add_vertex(p).ok()?;
        self.index.insert(key, i);
        Some(i)
    }
}

/// Reads a binary STL of `size` bytes (whose size was checked against its header).
pub(super) fn read_binary(
    mut reader: impl Read,
    size: u64,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let io = |source| LoadError::io(path, source);
    let mut header = [0u8; HEADER as usize];
    reader.read_exact(&mut header).map_err(io)?;
    let n = triangle_count(&header) as u64;
    if HEADER + RECORD * n != size {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "binary STL: the header announces {n} triangles, which take {} bytes, but the file has {size}",
                HEADER + RECORD * n
            ),
        });
    }
    let mut w = Welder::new();
    // The size matched the header, so n is what the file holds: reserve it once.
    w.mesh.reserve_faces(n as usize, 3 * n as usize);
    let mut skipped = 0usize;
    let mut record = [0u8; RECORD as usize];
    for t in 0..n {
        reader.read_exact(&mut record).map_err(io)?;
        let f =
            |k: usize| f32::from_le_bytes([record[k], record[k + 1], record[k + 2], record[k + 3]]);
        // Bytes 0..12 are the facet normal, recomputed from the vertices anyway.
        let corner = |c: usize| Vec3::new(f(12 + 12 * c), f(16 + 12 * c), f(20 + 12 * c));
        let ids = [corner(0), corner(1), corner(2)].map(|p| w.vertex(p));
        match ids {
            [Some(a), Some(b), Some(c)] => {
                let _ = w.mesh.add_face(&[a, b, c]);
            }
            _ => skipped += 1,
        }
        if t % 65536 == 0 {
            progress(HEADER + RECORD * t);
        }
    }
    finish(
        w.mesh,
        skipped,
        path,
        "triangles with NaN or infinite coordinates",
    )
}

/// Reads an ASCII STL: `solid`, then `facet normal … outer loop vertex ×3 endloop endfacet`,
/// then `endsolid`. Facets with more than three vertices are read as polygons.
pub(super) fn read_ascii(
    reader: impl BufRead,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let mut lines = Lines::new(reader);
    let mut w = Welder::new();
    let mut facet: Vec<u32> = Vec::new();
    let mut in_loop = false;
    let mut bad_facet = false;
    let mut skipped = 0usize;
    let mut reported = 0;
    let syntax = |line: usize, message: String| LoadError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };
    while let Some((no, line)) = lines
        .next_line()
        .map_err(|source| LoadError::io(path, source))?
    {
        let mut tokens = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        match tokens.next() {
            None => {}
            Some(b"solid" | b"endsolid" | b"facet" | b"endfacet") => {}
            Some(b"outer") => {
                if in_loop {
                    return Err(syntax(
                        no,
                        "expected `endloop` before another `outer loop`".into(),
                    ));
                }
                in_loop = true;
                facet.clear();
                bad_facet = false;
            }
            Some(b"vertex") => {
                if !in_loop {
                    return Err(syntax(no, "expected `outer loop` before `vertex`".into()));
                }
                let mut xyz = [0.0f32; 3];
                for (axis, slot) in ["x", "y", "z"].iter().zip(&mut xyz) {
                    let tok = tokens.next().ok_or_else(|| {
                        syntax(no, format!("expected 3 coordinates after `vertex`, the {axis} coordinate is missing"))
                    })?;
                    *slot = std::str::from_utf8(tok)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| {
                            syntax(
                                no,
                                format!(
                                    "expected a number for the {axis} coordinate, found `{}`",
                                    tok.escape_ascii()
                                ),
                            )
                        })?;
                }
                match w.vertex(Vec3::from(xyz)) {
                    Some(v) => facet.push(v),
                    None => bad_facet = true,
                }
            }
            Some(b"endloop") => {
                if !in_loop {
                    return Err(syntax(no, "expected `outer loop` before `endloop`".into()));
                }
                in_loop = false;
                if bad_facet || facet.len() < 3 {
                    skipped += 1;
                } else {
                    let _ = w.mesh.add_face(&facet);
                }
            }
            Some(other) => {
                return Err(syntax(
                    no,
                    format!(
                        "expected an STL keyword (solid, facet, outer loop, vertex, endloop, endfacet, endsolid), found `{}`",
                        other
                            .iter()
                            .take(40)
                            .flat_map(|b| b.escape_ascii())
                            .map(char::from)
                            .collect::<String>()
                    ),
                ));
            }
        }
        if lines.consumed() - reported >= 1 << 20 {
            reported = lines.consumed();
            progress(reported);
        }
    }
    finish(
        w.mesh,
        skipped,
        path,
        "facets with fewer than 3 vertices or NaN or infinite coordinates",
    )
}

fn finish(mut mesh: Mesh, skipped: usize, path: &Path, what: &str) -> Result<Loaded, LoadError> {
    mesh.shrink_to_fit();
    if mesh.face_count() == 0 {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: "no faces: expected at least one triangle".into(),
        });
    }
    let warnings = if skipped > 0 {
        vec![format!("{}: skipped {skipped} {what}", path.display())]
    } else {
        Vec::new()
    };
    Ok(Loaded { mesh, warnings })
}
