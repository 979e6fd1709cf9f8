//! STL, binary and ASCII, told apart by content: a binary file is exactly
//! 84 + 50·n bytes for the n triangles its header announces, whatever its first word
//! (many binary files begin with `solid` too).
//!
//! STL repeats each vertex in every triangle that uses it; equal positions are merged,
//! so the mesh has shared vertices (and a third of the memory).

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
///
/// An open-addressing table of vertex numbers, the keys being the positions the mesh
/// already holds: 4 bytes a slot, at most half full, linear probing. (A `HashMap` of
/// positions to numbers took 40% of loading a 10-million-triangle STL and twice the
/// memory: the key stored again, and SipHash on each.)
///
/// A table of 2^k slots holds at most 2^(k−1) vertices, so a vertex number needs only
/// the low k bits of its slot; the high 32 − k bits hold a tag, bits of the position's
/// hash that the slot's place does not give. A probe passes a slot whose tag differs
/// without reading that vertex's position, which is a cache miss at a random place
/// (half the loading time of a 1-million-triangle STL, before the tags).
struct Welder {
    mesh: Mesh,
    /// Vertex numbers with their tags, [`EMPTY`] for a free slot; the length a power of two.
    slots: Vec<u32>,
    /// k, the bits of a slot that are the vertex number: log2 of the slots' length.
    bits: u32,
}

const EMPTY: u32 = u32::MAX;

impl Welder {
    /// A welder with room for about `expected` vertices before it grows.
    fn new(expected: usize) -> Self {
        let len = (2 * expected).clamp(1024, 1 << 28).next_power_of_two();
        Welder {
            mesh: Mesh::new(),
            slots: vec![EMPTY; len],
            bits: len.trailing_zeros(),
        }
    }

    /// The bits of a slot that are the vertex number.
    #[inline]
    fn vertex_mask(&self) -> u32 {
        ((1u64 << self.bits) - 1) as u32
    }

    /// The tag of a hash, where a slot holds it: the hash's high word above the vertex
    /// number's k bits (none when k = 32).
    #[inline]
    fn tag(&self, hash: usize) -> u32 {
        (((hash as u64) >> 32) << self.bits) as u32
    }

    /// The vertex at `p`; `None` for a NaN or infinite coordinate.
    fn vertex(&mut self, p: Vec3) -> Option<u32> {
        if !p.is_finite() {
            return None;
        }
        // +0.0 and −0.0 are one position.
        let p = p + Vec3::ZERO;
        let key = key(p);
        let h = hash(key);
        let (tag, vertex) = (self.tag(h), self.vertex_mask());
        let mask = self.slots.len() - 1;
        let mut i = h & mask;
        loop {
            match self.slots[i] {
                EMPTY => break,
                s if s & !vertex == tag && key_of_vertex(&self.mesh, s & vertex) == key => {
                    return Some(s & vertex);
                }
                _ => i = (i + 1) & mask,
            }
        }
        let v = self.mesh.add_vertex(p).ok()?;
        // The number fits the low k bits, and is not all ones there (so the slot is not
        // EMPTY): at most half the 2^k slots are used, so v ≤ 2^(k−1).
        self.slots[i] = v | tag;
        if 2 * self.mesh.positions().len() > self.slots.len() {
            self.grow();
        }
        Some(v)
    }

    /// Asks for the slots where `corners` would start, so that their memory is at hand
    /// for [`Welder::vertex`]. On x86_64 by prefetches, which hold nothing up while the
    /// memory comes, so a whole batch's misses are under way at once (plain reads, as
    /// elsewhere, each wait to retire: the 1-million-triangle load took 61 ms with them,
    /// 53 with prefetches).
    #[inline]
    fn touch(&self, corners: &[Vec3]) {
        let mask = self.slots.len() - 1;
        #[cfg(target_arch = "x86_64")]
        for &p in corners {
            let slot: *const u32 = &self.slots[hash(key(p + Vec3::ZERO)) & mask];
            // SAFETY: SSE is in every x86_64 target, and a prefetch reads nothing and
            // cannot fault; the address is in the slots anyway.
            unsafe {
                core::arch::x86_64::_mm_prefetch::<{ core::arch::x86_64::_MM_HINT_T0 }>(
                    slot.cast(),
                );
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            // Independent reads, so they overlap; used once, so none is waited for alone.
            let seen = corners.iter().fold(0u32, |acc, &p| {
                acc ^ self.slots[hash(key(p + Vec3::ZERO)) & mask]
            });
            std::hint::black_box(seen);
        }
    }

    /// Four times the slots, every vertex placed again (four, not two: each growth costs a
    /// random write a vertex).
    fn grow(&mut self) {
        let len = self.slots.len() * 4;
        self.slots.clear();
        self.slots.resize(len, EMPTY);
        self.bits = len.trailing_zeros();
        let mask = len - 1;
        for (v, &p) in self.mesh.positions().iter().enumerate() {
            let h = hash(key(p));
            let mut i = h & mask;
            while self.slots[i] != EMPTY {
                i = (i + 1) & mask;
            }
            self.slots[i] = v as u32 | self.tag(h);
        }
    }
}

/// A position's bits, packed: x and y in the low word, z in the high.
#[inline]
fn key(p: Vec3) -> (u64, u64) {
    let [x, y, z] = p.to_array().map(f32::to_bits);
    (x as u64 | (y as u64) << 32, z as u64)
}

#[inline]
fn key_of_vertex(mesh: &Mesh, v: u32) -> (u64, u64) {
    key(mesh.positions()[v as usize])
}

/// The slot a key starts at: a folded 128-bit multiply (as in wyhash), whose low bits
/// depend on every bit of the key.
#[inline]
fn hash((lo, hi): (u64, u64)) -> usize {
    let full = (lo ^ 0x243f_6a88_85a3_08d3) as u128 * (hi ^ 0x1319_8a2e_0370_7344) as u128;
    (full as u64 ^ (full >> 64) as u64) as usize
}

/// Reads a binary STL of `size` bytes (a file, whose size is checked against its header
/// before anything is allocated) or of unknown size (a stream, read as its triangles come).
pub(super) fn read_binary<R: Read + Send>(
    mut reader: R,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
    mode: Reading,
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
    let ended = |t: u64| {
        invalid(format!(
            "the header announces {n} triangles, but the file ends after {t}"
        ))
    };
    if let Some(size) = size.filter(|&size| HEADER + RECORD * n != size) {
        return Err(invalid(format!(
            "the header announces {n} triangles, which take {} bytes, but the file has {size}",
            HEADER + RECORD * n
        )));
    }
    // A file's size matched the header, so n is what it holds: reserve it once (a
    // closed mesh has about half as many vertices as triangles). A stream may end
    // sooner; it grows as its triangles come.
    let reserve = if size.is_some() { n } else { n.min(1 << 16) } as usize;
    let mut w = Welder::new(reserve / 2);
    w.mesh.reserve_faces(reserve, 3 * reserve);
    if let Some(size) = size {
        w.mesh.fill_in_reserved(0, 3 * reserve, size as usize);
    }
    let mut skipped = 0usize;
    let mut t = 0u64;
    // Each run of triangles read is welded in order, so the mesh is the same either way.
    let mut weld = |corners: &[Vec3]| {
        // A batch at a time: every corner's slot is looked up first, so that the memory
        // reads of a batch overlap instead of waiting one after another.
        for batch in corners.chunks(3 * BATCH) {
            w.touch(batch);
            for c in batch.chunks_exact(3) {
                match [c[0], c[1], c[2]].map(|p| w.vertex(p)) {
                    [Some(a), Some(b), Some(c)] => {
                        let _ = w.mesh.add_triangle([a, b, c], 0);
                    }
                    _ => skipped += 1,
                }
            }
            if t % 65536 < BATCH as u64 {
                progress(HEADER + RECORD * t);
            }
            t += (batch.len() / 3) as u64;
        }
    };
    // The next run of at most `records.len()` triangles, from triangle `from`.
    let read = |reader: &mut R, from: u64, records: &mut [u8], corners: &mut Vec<Vec3>| {
        let most = (records.len() / RECORD as usize) as u64;
        let k = (n - from).min(most) as usize;
        let records = &mut records[..RECORD as usize * k];
        read_corners(reader, records, corners).map_err(|got| match got {
            Got::Triangles(got) => ended(from + got as u64),
            Got::Error(e) => LoadError::io(path, e),
        })
    };
    let alongside = match mode {
        #[cfg(test)]
        Reading::InTurn => false,
        #[cfg(test)]
        Reading::Alongside => true,
        Reading::AsTheMachineAllows => {
            n >= ALONGSIDE_FROM
                && std::thread::available_parallelism().is_ok_and(|cpus| cpus.get() > 1)
        }
    };
    // (Without a thread to be had, nothing was read alongside: then it is read here.)
    if !(alongside && read_alongside(&mut reader, n, &read, &mut weld)?) {
        // A batch at a time, in buffers that touch no fresh memory.
        let mut records = [0u8; RECORD as usize * BATCH];
        let mut corners = Vec::with_capacity(3 * BATCH);
        let mut from = 0;
        while from < n {
            read(&mut reader, from, &mut records, &mut corners)?;
            weld(&corners);
            from += (corners.len() / 3) as u64;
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

/// Triangles welded a batch at a time ([`Welder::touch`]).
const BATCH: usize = 64;

/// Triangles read at a time by the thread that reads alongside: 200 KiB of records.
const CHUNK: usize = 4096;

/// The fewest triangles read alongside. Below, a load in a fresh process (a one-frame
/// run, the viewer's start), whose first touches of the mesh's memory stay on the
/// welding thread, was no faster for the thread's CPU (200,000 to 400,000 triangles) or
/// slower (a 6,000-triangle file's frame by 0.9 ms); at 1,000,000 it was 15–25% faster.
const ALONGSIDE_FROM: u64 = 1 << 19;

/// How a binary STL's records are read and decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Reading {
    /// On the thread that welds them, a run at a time (the tests' choice: the loaders
    /// ask the machine).
    #[cfg(test)]
    InTurn,
    /// On a thread of their own, while the caller's welds the runs read before (the
    /// kernel's copy of the file and the decoding, a third of the load, then take none
    /// of the welding's time).
    #[cfg(test)]
    Alongside,
    /// Alongside for a file of [`ALONGSIDE_FROM`] triangles or more where the machine
    /// has a second CPU for it, else in turn.
    AsTheMachineAllows,
}

/// Why [`read_corners`] stopped short.
enum Got {
    /// The input ended after this many whole triangles.
    Triangles(usize),
    /// Reading failed.
    Error(std::io::Error),
}

/// Fills `records` with whole triangles' records and leaves their corners in `corners`,
/// three a triangle in order.
fn read_corners(
    reader: &mut impl Read,
    records: &mut [u8],
    corners: &mut Vec<Vec3>,
) -> Result<(), Got> {
    let want = records.len();
    let got = read_full(reader, records).map_err(Got::Error)?;
    if got < want {
        return Err(Got::Triangles(got / RECORD as usize));
    }
    corners.clear();
    corners.reserve(3 * (want / RECORD as usize));
    for record in records.chunks_exact(RECORD as usize) {
        let f =
            |k: usize| f32::from_le_bytes([record[k], record[k + 1], record[k + 2], record[k + 3]]);
        // Bytes 0..12 are the facet normal, recomputed from the vertices anyway.
        for j in 0..3 {
            corners.push(Vec3::new(f(12 + 12 * j), f(16 + 12 * j), f(20 + 12 * j)));
        }
    }
    Ok(())
}

/// Reads the `n` triangles by `read` on a thread of its own, and hands each run of them
/// to `weld` here, in order: two runs read ahead at most, their buffers passed back to
/// be filled again. An error stops both where `read` met it (the runs before it were
/// welded, which changes nothing: the load fails). `false`, having read nothing, when
/// no thread is to be had.
fn read_alongside<R: Read + Send>(
    reader: &mut R,
    n: u64,
    read: &(impl Fn(&mut R, u64, &mut [u8], &mut Vec<Vec3>) -> Result<(), LoadError> + Sync),
    weld: &mut impl FnMut(&[Vec3]),
) -> Result<bool, LoadError> {
    use std::sync::mpsc;
    let (full, runs) = mpsc::sync_channel::<Result<Vec<Vec3>, LoadError>>(2);
    let (give_back, returned) = mpsc::channel::<Vec<Vec3>>();
    let caller = crate::pool::CallerCpu::here();
    std::thread::scope(|scope| {
        let reading = std::thread::Builder::new().spawn_scoped(scope, move || {
            caller.keep_this_thread_off();
            let mut records = vec![0u8; RECORD as usize * CHUNK];
            let mut from = 0;
            while from < n {
                let mut corners = returned.try_recv().unwrap_or_default();
                let run = read(reader, from, &mut records, &mut corners).map(|()| corners);
                let failed = run.is_err();
                from += CHUNK as u64;
                // The welder gone (it stopped) or an error sent: nothing more to read.
                if full.send(run).is_err() || failed {
                    return;
                }
            }
        });
        if reading.is_err() {
            return Ok(false);
        }
        for run in runs {
            let corners = run?;
            weld(&corners);
            let _ = give_back.send(corners);
        }
        Ok(true)
    })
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
    let mut w = Welder::new(0);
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
                    let v: f64 = super::parse_f64(tok).ok_or_else(|| {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A binary STL read alongside (on a thread of its own) gives the mesh, the warnings
    /// and the progress, or the error, of reading it in turn: files of one run and of
    /// several (a last one short; past 65,536 triangles, a second progress call), with
    /// shared corners, −0.0 and NaN among them, whole, and as a stream cut off inside a
    /// run, at a run's end, and inside the header's count.
    #[test]
    fn a_binary_stl_read_alongside_is_read_as_in_turn() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            // xorshift64*: enough to scatter corners over a small pool of positions.
            seed ^= seed >> 12;
            seed ^= seed << 25;
            seed ^= seed >> 27;
            seed.wrapping_mul(0x2545_f491_4f6c_dd1d)
        };
        let pool = [0.0, -0.0, 1.0, 0.5, -2.25, 3.0e-3, f32::NAN];
        for triangles in [5usize, CHUNK, CHUNK + 1, 2 * CHUNK + 77, (1 << 16) + 5] {
            let mut file = vec![7u8; 80];
            file.extend_from_slice(&(triangles as u32).to_le_bytes());
            for _ in 0..triangles {
                file.extend_from_slice(&[0u8; 12]);
                for _ in 0..9 {
                    let r = next();
                    // Mostly pool values (shared corners), NaN rarely, else anything finite.
                    let c = match r % 64 {
                        0 => pool[6],
                        1..=40 => pool[(r >> 8) as usize % 6],
                        _ => ((r >> 16) % 1000) as f32 * 0.125,
                    };
                    file.extend_from_slice(&c.to_le_bytes());
                }
                file.extend_from_slice(&[0, 0]);
            }
            let whole = file.len();
            let cuts = [
                whole,
                whole - 1,
                whole - 50,
                84 + 50 * CHUNK.min(triangles),
                84 + 17,
                84,
            ];
            for cut in cuts {
                for size in [Some(cut as u64).filter(|_| cut == whole), None] {
                    let read = |mode| {
                        let mut calls = Vec::new();
                        let loaded = read_binary(
                            &file[..cut],
                            size,
                            Path::new("t.stl"),
                            &mut |b| calls.push(b),
                            mode,
                        );
                        let summary = match loaded {
                            Ok(l) => {
                                let m = &l.mesh;
                                let xyz: Vec<[u32; 3]> = m
                                    .positions()
                                    .iter()
                                    .map(|p| p.to_array().map(f32::to_bits))
                                    .collect();
                                let faces: Vec<Vec<u32>> =
                                    (0..m.face_count()).map(|i| m.face(i).to_vec()).collect();
                                format!("{xyz:?} {faces:?} {:?}", l.warnings)
                            }
                            // (A failed load's progress is not compared: read alongside,
                            // the run that fails is read whole before any of it is welded.)
                            Err(e) => {
                                calls.clear();
                                e.to_string()
                            }
                        };
                        (summary, calls)
                    };
                    let in_turn = read(Reading::InTurn);
                    assert_eq!(
                        read(Reading::Alongside),
                        in_turn,
                        "{triangles} triangles cut at {cut} of {whole}, size {size:?}"
                    );
                    if cut == whole {
                        assert!(!in_turn.0.contains("ends"), "{}", in_turn.0);
                    }
                }
            }
        }
    }

    /// Equal positions are one vertex, +0.0 and −0.0 too, however often the table grows;
    /// different ones never are.
    #[test]
    fn the_welder_merges_equal_positions_through_growth() {
        let mut w = Welder::new(0);
        let p = |i: u32| Vec3::new(i as f32, (i % 7) as f32, -(i as f32) * 0.5);
        let first: Vec<u32> = (0..5000).map(|i| w.vertex(p(i)).unwrap()).collect();
        assert!(w.slots.len() > 1024, "it grew");
        let again: Vec<u32> = (0..5000).map(|i| w.vertex(p(i)).unwrap()).collect();
        assert_eq!(first, again);
        assert_eq!(w.mesh.positions().len(), 5000);
        let zero = w.vertex(Vec3::new(0.0, 0.0, 0.0)).unwrap();
        assert_eq!(w.vertex(Vec3::new(-0.0, 0.0, -0.0)), Some(zero));
        assert_eq!(w.vertex(Vec3::new(f32::NAN, 0.0, 0.0)), None);
        assert_eq!(w.mesh.positions().len(), 5000);
    }
}
