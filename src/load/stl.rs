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
use super::{LoadError, Loaded, shown};
use crate::mesh::Mesh;

/// Bytes of a binary STL before the first triangle: an 80-byte header and a u32 count.
const HEADER: u64 = 84;
/// Bytes of one binary triangle: normal, three vertices (12 f32), attribute count (u16).
const RECORD: u64 = 50;

/// Whether a file of `size` bytes starting with `head` is a binary STL.
pub(super) fn is_binary(head: &[u8], size: u64) -> bool {
    size >= HEADER && head.len() >= 84 && HEADER + RECORD * triangle_count(head) as u64 == size
}

/// Whether the text looks like an ASCII STL: `solid`, then (soon) `facet`, in any case
/// (some exporters write `SOLID … FACET NORMAL … OUTER LOOP`).
pub(super) fn is_ascii(head: &[u8]) -> bool {
    let text = head.trim_ascii_start();
    let solid = text
        .get(..5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"));
    solid && (head.windows(5).any(|w| w.eq_ignore_ascii_case(b"facet")) || text.len() < 512)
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

/// Reads a binary STL of `size` bytes (a file, whose size is checked against its header
/// before anything is allocated) or of unknown size (a stream, read as its triangles come).
pub(super) fn read_binary(
    mut reader: impl Read,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let invalid = |message: String| LoadError::Invalid {
        path: path.to_path_buf(),
        message: format!("binary STL: {message}"),
    };
    let mut header = [0u8; HEADER as usize];
    let got = read_full(&mut reader, &mut header).map_err(|e| LoadError::io(path, e))?;
    if got < header.len() {
        return Err(invalid(format!(
            "expected an 84-byte header (80 bytes, then the triangle count), found {got} bytes"
        )));
    }
    let n = triangle_count(&header) as u64;
    if let Some(size) = size.filter(|&size| HEADER + RECORD * n != size) {
        return Err(invalid(format!(
            "the header announces {n} triangles, which take {} bytes, but the file has {size}",
            HEADER + RECORD * n
        )));
    }
    let mut w = Welder::new();
    // A file's size matched the header, so n is what it holds: reserve it once. A stream
    // may end sooner; it grows as its triangles come.
    let reserve = if size.is_some() { n } else { n.min(1 << 16) };
    w.mesh.reserve_faces(reserve as usize, 3 * reserve as usize);
    let mut skipped = 0usize;
    let mut record = [0u8; RECORD as usize];
    for t in 0..n {
        let got = read_full(&mut reader, &mut record).map_err(|e| LoadError::io(path, e))?;
        if got < record.len() {
            return Err(invalid(format!(
                "the header announces {n} triangles, but the file ends after {t}"
            )));
        }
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
    let none = if n == 0 {
        "the header announces 0 triangles".to_string()
    } else {
        format!("all {n} triangles have NaN or infinite coordinates")
    };
    finish(
        w.mesh,
        skipped,
        path,
        "triangles with NaN or infinite coordinates",
        Vec::new(),
        &none,
    )
}

/// Reads into `buf` until it is full or the input ends; the bytes read.
fn read_full(reader: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match reader.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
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
    let mut loop_line = 0;
    let mut bad_facet = false;
    let mut skipped = 0usize;
    let mut reported = 0;
    let syntax = |line: usize, message: String| LoadError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };
    while let Some((no, line)) = lines.next_line().map_err(|e| e.into_load_error(path))? {
        let mut tokens = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        // Keywords in any case: `SOLID`, `Outer Loop`.
        let mut word = [0u8; 8];
        let keyword = tokens.next().map(|t| match t.len() {
            n @ ..=8 => {
                word[..n].copy_from_slice(t);
                word[..n].make_ascii_lowercase();
                &word[..n]
            }
            _ => t,
        });
        match keyword {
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
                loop_line = no;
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
                    let shown = || {
                        tok.iter()
                            .take(40)
                            .flat_map(|b| b.escape_ascii())
                            .map(char::from)
                            .collect::<String>()
                    };
                    let v: f64 = std::str::from_utf8(tok)
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| {
                            syntax(
                                no,
                                format!(
                                    "expected a number for the {axis} coordinate, found `{}`",
                                    shown()
                                ),
                            )
                        })?;
                    // NaN and infinity skip the facet (below); a finite number too large
                    // for the mesh is an error.
                    *slot = match super::to_f32(v) {
                        Ok(v) => v,
                        Err(_) if !v.is_finite() => v as f32,
                        Err(problem) => {
                            return Err(syntax(
                                no,
                                format!("{problem} for the {axis} coordinate, found `{}`", shown()),
                            ));
                        }
                    };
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
                        shown(other)
                    ),
                ));
            }
        }
        if lines.consumed() - reported >= 1 << 20 {
            reported = lines.consumed();
            progress(reported);
        }
    }
    // Cut off inside a facet: said, with the line where that facet began.
    let mut warnings = Vec::new();
    let mut none = if skipped > 0 {
        format!("all {skipped} facets have fewer than 3 vertices or NaN or infinite coordinates")
    } else {
        "expected at least one `facet … outer loop … vertex … endloop`".to_string()
    };
    if in_loop {
        let cut = format!(
            "the file ends inside the facet that begins on line {loop_line} (expected `endloop`)"
        );
        warnings.push(format!("{}: {cut}; that facet is left out", path.display()));
        none = cut;
    }
    finish(
        w.mesh,
        skipped,
        path,
        "facets with fewer than 3 vertices or NaN or infinite coordinates",
        warnings,
        &none,
    )
}

/// The mesh, with a warning for what was skipped; an error saying why (`none`) when
/// nothing is left to draw.
fn finish(
    mut mesh: Mesh,
    skipped: usize,
    path: &Path,
    what: &str,
    mut warnings: Vec<String>,
    none: &str,
) -> Result<Loaded, LoadError> {
    mesh.shrink_to_fit();
    if mesh.face_count() == 0 {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: format!("no faces: {none}"),
        });
    }
    if skipped > 0 {
        warnings.insert(0, format!("{}: skipped {skipped} {what}", path.display()));
    }
    Ok(Loaded { mesh, warnings })
}
