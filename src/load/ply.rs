//! PLY (Stanford polygon files): ASCII, binary little- and big-endian.
//!
//! Read: the `vertex` element's `x y z` and optional `red green blue` (bytes, or floats
//! in 0..1); `face` lists (`vertex_indices` or `vertex_index`) of any size; `tristrips`
//! lists (strips with −1 restarts, as scanners write them). Other elements and
//! properties are read past. Counts and list lengths are checked against the file's size
//! before anything is allocated for them.

use std::io::BufRead;
use std::path::Path;

use glam::Vec3;

use super::lines::Lines;
use super::{LoadError, Loaded, shown};
use crate::framebuffer::Rgb;
use crate::mesh::Mesh;

/// A scalar type of the format.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &[u8]) -> Option<Scalar> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

/// What a model takes from a property, found once from its name in the header.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    /// `x`, `y` or `z`: axis 0, 1 or 2 of a vertex.
    Axis(usize),
    /// `red`, `green` or `blue` (or `r`, `g`, `b`): channel 0, 1 or 2 of its colour.
    Colour(usize),
    /// The list `vertex_indices` (or `vertex_index`) of a face or strip.
    Indices,
    /// Anything else: read past.
    Unused,
}

impl Role {
    fn of(name: &[u8], list: bool) -> Role {
        match (name, list) {
            (b"x", false) => Role::Axis(0),
            (b"y", false) => Role::Axis(1),
            (b"z", false) => Role::Axis(2),
            (b"red" | b"r", false) => Role::Colour(0),
            (b"green" | b"g", false) => Role::Colour(1),
            (b"blue" | b"b", false) => Role::Colour(2),
            (b"vertex_indices" | b"vertex_index", true) => Role::Indices,
            _ => Role::Unused,
        }
    }
}

#[derive(Clone, Debug)]
enum Property {
    Scalar(Vec<u8>, Scalar, Role),
    /// A list: its length type, item type and role (its name is needed no more).
    List(Scalar, Scalar, Role),
}

#[derive(Clone, Debug)]
struct Element {
    name: Vec<u8>,
    count: u64,
    /// The header line that declares it.
    line: usize,
    properties: Vec<Property>,
    /// The bytes of one binary record when all its properties are scalars.
    scalar_bytes: Option<usize>,
}

impl Element {
    /// Where `x`, `y` and `z` are in a binary record when it is scalars only, its axes
    /// 32-bit floats (once each) and it has no colour: the layout most scans have, read
    /// by [`Body::plain_vertices`] a buffer at a time.
    fn float_axes(&self) -> Option<[usize; 3]> {
        self.scalar_bytes?;
        let (mut at, mut axes) = (0, [None; 3]);
        for p in &self.properties {
            let &Property::Scalar(_, ty, role) = p else {
                return None;
            };
            match role {
                Role::Axis(k) if ty == Scalar::F32 && axes[k].is_none() => axes[k] = Some(at),
                Role::Axis(_) | Role::Colour(_) => return None,
                Role::Indices | Role::Unused => {}
            }
            at += ty.size();
        }
        let [x, y, z] = axes;
        Some([x?, y?, z?])
    }

    /// Whether it has a scalar property called `name`.
    fn has(&self, name: &[u8]) -> bool {
        self.properties
            .iter()
            .any(|p| matches!(p, Property::Scalar(n, ..) if n == name))
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

/// Reads a PLY file of `size` bytes, or a stream of unknown size.
pub(super) fn read_ply(
    reader: impl BufRead,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let mut lines = Lines::new(reader);
    let Header {
        format,
        elements,
        lines: header_lines,
    } = read_header(&mut lines, size, path)?;
    let header_bytes = lines.consumed();
    let mut body = match format {
        Format::Ascii => Body::Ascii {
            lines,
            text: Vec::new(),
            tokens: Vec::new(),
            at: 0,
            line: header_lines,
        },
        Format::BinaryLe | Format::BinaryBe => Body::Binary {
            reader: lines.into_inner(),
            big_endian: format == Format::BinaryBe,
            offset: header_bytes,
        },
    };
    let mut built = Builder {
        fill_in_most: size.unwrap_or(0) as usize,
        ..Builder::default()
    };
    let mut record = Record::default();
    for e in &elements {
        let kind = Kind::of(&e.name);
        // Room for what the counts promise, once they are known to fit in the file (a
        // record takes at least a byte); a stream's buffers grow as its data comes.
        if let Some(count) = size.map(|_| e.count as usize) {
            // (Filled in at once too: see `Mesh::fill_in_reserved`.)
            match kind {
                Kind::Vertex => {
                    built.mesh.reserve_vertices(count);
                    built.mesh.fill_in_reserved(count, 0, built.fill_in_most);
                }
                Kind::Face => {
                    built.mesh.reserve_faces(count, 3 * count);
                    built
                        .mesh
                        .fill_in_reserved(0, 3 * count, built.fill_in_most);
                }
                Kind::Strips | Kind::Other => {}
            }
        }
        let float_axes = (kind == Kind::Vertex).then(|| e.float_axes()).flatten();
        let mut k = 0;
        while k < e.count {
            if k % 65536 == 0 {
                progress(body.position_bytes());
            }
            // Plain vertices as far as the buffer holds them whole and finite, up to the
            // next progress report; the record that stops them is read below, with its
            // error if it has one.
            if let (Some(axes), Some(size)) = (float_axes, e.scalar_bytes) {
                let most = (65536 - k % 65536).min(e.count - k);
                let read = body.plain_vertices(axes, size, most, &mut built.mesh);
                if read > 0 {
                    k += read;
                    continue;
                }
            }
            let strips = (kind == Kind::Strips).then_some(&mut built);
            read_record(&mut body, e, k, size, path, &mut record, strips)?;
            let at = |m: String| body.error(path, m);
            match kind {
                Kind::Vertex => built
                    .vertex(&record)
                    .map_err(|m| at(format!("vertex {k}: {m}")))?,
                Kind::Face if record.has_list => built
                    .face(&record)
                    .map_err(|m| at(format!("face {k}: {m}")))?,
                Kind::Strips if record.has_list => built
                    .end_strips()
                    .map_err(|m| at(format!("tristrips {k}: {m}")))?,
                _ => {}
            }
            k += 1;
        }
    }
    built.finish(path)
}

/// The elements a model is built from, told apart by name once an element.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Vertex,
    Face,
    Strips,
    Other,
}

impl Kind {
    fn of(name: &[u8]) -> Kind {
        match name {
            b"vertex" => Kind::Vertex,
            b"face" => Kind::Face,
            b"tristrips" => Kind::Strips,
            _ => Kind::Other,
        }
    }
}

/// What the header says: the body's format and the elements it holds, and how many
/// lines the header took.
struct Header {
    format: Format,
    elements: Vec<Element>,
    lines: usize,
}

/// Reads the header: text lines from `ply` up to `end_header`.
fn read_header<R: BufRead>(
    lines: &mut Lines<R>,
    size: Option<u64>,
    path: &Path,
) -> Result<Header, LoadError> {
    let fail = |line: usize, message: String| LoadError::Syntax {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut header_lines = 0;
    loop {
        let Some((no, line)) = lines.next_line().map_err(|e| e.into_load_error(path))? else {
            return Err(fail(
                header_lines + 1,
                "expected `end_header`, found the end of the file".into(),
            ));
        };
        header_lines = no;
        let mut t = line
            .split(|b| b.is_ascii_whitespace())
            .filter(|t| !t.is_empty());
        match (no, t.next()) {
            (1, Some(b"ply")) => {}
            (1, _) => return Err(fail(1, "expected `ply` on the first line".into())),
            (_, Some(b"format")) => {
                format = Some(match t.next() {
                    Some(b"ascii") => Format::Ascii,
                    Some(b"binary_little_endian") => Format::BinaryLe,
                    Some(b"binary_big_endian") => Format::BinaryBe,
                    _ => {
                        return Err(fail(
                            no,
                            "expected `format ascii`, `binary_little_endian` or `binary_big_endian`".into(),
                        ));
                    }
                })
            }
            (_, Some(b"comment" | b"obj_info") | None) => {}
            (_, Some(b"element")) => {
                let name = t
                    .next()
                    .ok_or_else(|| fail(no, "expected `element NAME COUNT`".into()))?;
                let count = t
                    .next()
                    .and_then(|c| std::str::from_utf8(c).ok()?.parse::<u64>().ok())
                    .ok_or_else(|| {
                        fail(
                            no,
                            "expected `element NAME COUNT` with a whole number".into(),
                        )
                    })?;
                // Every element takes at least one byte: more than a file holds cannot be.
                // (A stream's counts are checked as its data comes.)
                if let Some(size) = size.filter(|&size| count > size) {
                    return Err(fail(
                        no,
                        format!("element count {count} is larger than the file ({size} bytes)"),
                    ));
                }
                elements.push(Element {
                    name: name.to_vec(),
                    count,
                    line: no,
                    properties: Vec::new(),
                    scalar_bytes: Some(0),
                });
            }
            (_, Some(b"property")) => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| fail(no, "expected `element` before `property`".into()))?;
                let bad = || {
                    fail(no, "expected `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME` with types such as uchar, int, float".into())
                };
                let first = t.next().ok_or_else(bad)?;
                let prop = if first == b"list" {
                    let len = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                    let item = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                    let name = t.next().ok_or_else(bad)?;
                    Property::List(len, item, Role::of(name, true))
                } else {
                    let ty = Scalar::parse(first).ok_or_else(bad)?;
                    let name = t.next().ok_or_else(bad)?;
                    Property::Scalar(name.to_vec(), ty, Role::of(name, false))
                };
                e.scalar_bytes = match prop {
                    Property::Scalar(_, ty, _) => e.scalar_bytes.map(|n| n + ty.size()),
                    Property::List(..) => None,
                };
                e.properties.push(prop);
            }
            (_, Some(b"end_header")) => break,
            (_, Some(other)) => {
                return Err(fail(
                    no,
                    format!(
                        "expected a PLY header line (format, element, property, comment, end_header), found `{}`",
                        shown(other)
                    ),
                ));
            }
        }
    }
    let format = format.ok_or_else(|| {
        fail(
            header_lines,
            "expected a `format` line in the header".into(),
        )
    })?;
    if let Some(v) = elements.iter().find(|e| e.name == b"vertex")
        && let Some(axis) = ["x", "y", "z"].into_iter().find(|a| !v.has(a.as_bytes()))
    {
        return Err(fail(
            v.line,
            format!("expected properties x, y and z in the vertex element, found no `{axis}`"),
        ));
    }
    Ok(Header {
        format,
        elements,
        lines: header_lines,
    })
}

/// The values of one element that a model uses.
#[derive(Default)]
struct Record {
    xyz: [f64; 3],
    rgb: [Option<f64>; 3],
    /// Whether the colour properties are floats in 0..1 (else bytes).
    float_colour: bool,
    /// The `vertex_indices` (or `vertex_index`) list, and whether there was one.
    list: Vec<f64>,
    has_list: bool,
}

/// Reads element `e`'s `k`-th record into `r` (the properties a model uses; the others
/// read past). With `strips`, the indices go straight to its strips instead of `r.list`
/// (a scan's one strip record holds its whole mesh: no list of it is kept).
fn read_record<R: BufRead>(
    body: &mut Body<R>,
    e: &Element,
    k: u64,
    size: Option<u64>,
    path: &Path,
    r: &mut Record,
    mut strips: Option<&mut Builder>,
) -> Result<(), LoadError> {
    // A value that is missing or bad, with the element it belongs to.
    let within = |m: String| {
        format!(
            "{} {} of {}: {m}",
            String::from_utf8_lossy(&e.name),
            k + 1,
            e.count
        )
    };
    r.xyz = [f64::NAN; 3];
    r.rgb = [None; 3];
    r.float_colour = false;
    r.has_list = false;
    r.list.clear();
    // A binary record of scalars only (vertices, mostly) decoded from the reader's buffer
    // at once when it is all there.
    if let Some(size) = e.scalar_bytes
        && let Some((bytes, big_endian)) = body.buffered(size)
    {
        let mut at = 0;
        for p in &e.properties {
            if let &Property::Scalar(_, ty, role) = p {
                let v = decode(ty, &bytes[at..at + ty.size()], big_endian);
                at += ty.size();
                r.scalar(role, ty, v);
            }
        }
        body.consume(size);
        return Ok(());
    }
    for p in &e.properties {
        match *p {
            Property::Scalar(_, ty, role) => {
                let v = body.value(ty).map_err(|m| body.error(path, within(m)))?;
                r.scalar(role, ty, v);
            }
            Property::List(len_ty, item_ty, role) => {
                let len = body
                    .value(len_ty)
                    .map_err(|m| body.error(path, within(m)))?;
                // A list cannot hold more items than the file has bytes.
                let most = size.unwrap_or(u32::MAX as u64) as f64;
                if !(0.0..=most).contains(&len) || len.fract() != 0.0 {
                    return Err(body.error(
                        path,
                        format!("a list length of {len} does not fit in the file"),
                    ));
                }
                let (n, list) = (len as u64, &mut r.list);
                match (role, strips.as_deref_mut()) {
                    // Integers are whole, so they are checked as integers.
                    (Role::Indices, Some(built)) if item_ty.is_integer() => {
                        built.strip_room(n);
                        built.strip_indices(body, item_ty, n)
                    }
                    (Role::Indices, Some(built)) => {
                        built.strip_room(n);
                        body.values(item_ty, n, |v: f64| built.strip_item(v))
                    }
                    (Role::Indices, None) => body.values(item_ty, n, |v| list.push(v)),
                    _ => body.values(item_ty, n, |_: f64| {}),
                }
                .map_err(|m| body.error(path, within(m)))?;
                r.has_list |= role == Role::Indices;
            }
        }
    }
    Ok(())
}

impl Record {
    /// Keeps the value `v` of a scalar property of type `ty` if a model uses it (`role`).
    #[inline]
    fn scalar(&mut self, role: Role, ty: Scalar, v: f64) {
        match role {
            Role::Axis(k) => self.xyz[k] = v,
            Role::Colour(k) => {
                self.rgb[k] = Some(v);
                self.float_colour |= matches!(ty, Scalar::F32 | Scalar::F64);
            }
            Role::Indices | Role::Unused => {}
        }
    }
}

/// The mesh as the records build it.
#[derive(Default)]
struct Builder {
    mesh: Mesh,
    /// Faces with fewer than 3 vertices, left out.
    skipped: usize,
    poly: Vec<u32>,
    /// The strip being read; and the first bad index of the record (reported once the
    /// record is read whole, so that a read error in it comes first, as for faces).
    strip: Strip,
    strip_error: Option<String>,
    /// The most bytes a buffer's reserved room may be filled in with at once (the
    /// file's size; none for a stream).
    fill_in_most: usize,
}

/// A triangle strip as it is read: its last two vertices and its length so far.
#[derive(Clone, Copy, Debug, Default)]
struct Strip {
    last: [u32; 2],
    len: usize,
}

impl Strip {
    /// Vertex `v` ends the strip: with the two before it, the triangle it makes (wound as
    /// the strip's parity wants), unless two of its corners are one vertex.
    #[inline(always)]
    fn then(&mut self, v: u32) -> Option<[u32; 3]> {
        let [p, q] = self.last;
        let triangle = match self.len {
            0 | 1 => None,
            len if len.is_multiple_of(2) => Some([p, q, v]),
            _ => Some([q, p, v]),
        };
        self.last = [q, v];
        self.len += 1;
        triangle.filter(|&[a, b, v]| a != b && b != v && a != v)
    }

    /// A new strip starts.
    fn end(&mut self) {
        self.len = 0;
    }
}

impl Builder {
    /// A vertex, with its colour when it has one.
    fn vertex(&mut self, r: &Record) -> Result<(), String> {
        let mut p = [0.0f32; 3];
        for ((slot, v), axis) in p.iter_mut().zip(r.xyz).zip(["x", "y", "z"]) {
            *slot =
                super::to_f32(v).map_err(|problem| format!("{problem} for {axis}, found {v}"))?;
        }
        let v = self
            .mesh
            .add_vertex(Vec3::from(p))
            .map_err(|e| e.to_string())?;
        if let [Some(red), Some(green), Some(blue)] = r.rgb {
            let scale = if r.float_colour { 255.0 } else { 1.0 };
            let byte = |c: f64| (c * scale).round().clamp(0.0, 255.0) as u8;
            let _ = self
                .mesh
                .set_vertex_color(v, Rgb::new(byte(red), byte(green), byte(blue)));
        }
        Ok(())
    }

    /// A face: a polygon of any size; fewer than 3 vertices is skipped.
    fn face(&mut self, r: &Record) -> Result<(), String> {
        self.poly.clear();
        for &i in &r.list {
            self.poly.push(index(i, self.mesh.positions().len())?);
        }
        if self.poly.len() >= 3 {
            let _ = self.mesh.add_face(&self.poly);
        } else {
            self.skipped += 1;
        }
        Ok(())
    }

    /// Makes room for the triangles of a strip list of `items` indices: at most one
    /// an index, so the buffers grow once a list (once a file, for a scan).
    fn strip_room(&mut self, items: u64) {
        let items = items.min(u32::MAX as u64) as usize;
        self.mesh.reserve_faces(items, 3 * items);
        self.mesh.fill_in_reserved(0, 3 * items, self.fill_in_most);
    }

    /// The next index of a record's triangle strips: v0 v1 v2 v3 … make (v0 v1 v2),
    /// (v2 v1 v3), …, alternating to keep the winding; −1 restarts.
    #[inline]
    fn strip_item(&mut self, i: f64) {
        if self.strip_error.is_some() {
            return;
        }
        if i < 0.0 || i.is_nan() {
            return self.end_strip();
        }
        match index(i, self.mesh.positions().len()) {
            Ok(v) => {
                if let Some(t) = self.strip.then(v) {
                    let _ = self.mesh.add_triangle(t, 0);
                }
            }
            Err(m) => self.strip_error = Some(m),
        }
    }

    /// [`Builder::strip_item`] of each of the `n` integer items of type `ty` that `body`
    /// holds next, in one loop: its triangles are added to the mesh together, so that
    /// each index costs a few instructions (a scan's strips hold its whole mesh).
    fn strip_indices<R: BufRead>(
        &mut self,
        body: &mut Body<R>,
        ty: Scalar,
        n: u64,
    ) -> Result<(), String> {
        let count = self.mesh.positions().len();
        let (mut strip, mut error) = (self.strip, self.strip_error.take());
        let read = self.mesh.add_triangles(0, |triangles| {
            body.integer_batches(ty, n, |batch| {
                if error.is_some() {
                    return; // the rest of the record is read past
                }
                // The strip in a local for the batch, so that it stays in registers.
                let mut s = strip;
                for &i in batch {
                    if i < 0 {
                        s.end();
                    } else if (i as u64) < count as u64 {
                        if let Some(t) = s.then(i as u32) {
                            let _ = triangles.push(t);
                        }
                    } else if let Err(m) = index(i as f64, count) {
                        error = Some(m);
                        break;
                    }
                }
                strip = s;
            })
        });
        (self.strip, self.strip_error) = (strip, error);
        read.map_err(|e| e.to_string())?
    }

    /// A new strip starts.
    fn end_strip(&mut self) {
        self.strip.end();
    }

    /// The end of a strip record: its last strip, or the first bad index it held.
    fn end_strips(&mut self) -> Result<(), String> {
        match self.strip_error.take() {
            Some(m) => Err(m),
            None => {
                self.end_strip();
                Ok(())
            }
        }
    }

    /// The model, or why there is none.
    fn finish(mut self, path: &Path) -> Result<Loaded, LoadError> {
        let skipped = self.skipped;
        if self.mesh.face_count() == 0 {
            let message = if skipped > 0 {
                format!("no faces: all {skipped} faces have fewer than 3 vertices")
            } else {
                "no faces: expected a `face` or `tristrips` element with vertex_indices".into()
            };
            return Err(LoadError::Invalid {
                path: path.to_path_buf(),
                message,
            });
        }
        self.mesh.shrink_to_fit();
        let warnings = if skipped > 0 {
            vec![format!(
                "{}: skipped {skipped} faces with fewer than 3 vertices",
                path.display()
            )]
        } else {
            Vec::new()
        };
        Ok(Loaded {
            mesh: self.mesh,
            warnings,
        })
    }
}

fn index(i: f64, n: usize) -> Result<u32, String> {
    // Whole (the truncation gives it back) and in range, without a call to libm's trunc.
    // (Through i64, which converts to and from f64 in one instruction each; usize does
    // not. In range, i < n ≤ 2³² and the two truncations agree.)
    if i >= 0.0 && i < n as i64 as f64 && (i as i64) as f64 == i {
        Ok(i as u32)
    } else {
        Err(format!(
            "vertex index {i} is out of range: {n} vertices come before it"
        ))
    }
}

/// `each(batch)`, out of line: so that the loop that fills the batches stays small.
#[inline(never)]
fn hand_on(each: &mut impl FnMut(&[i64]), batch: &[i64]) {
    each(batch)
}

/// A binary value of `ty` from its `bytes` (as many as its size), in the file's byte order.
#[inline]
fn decode(ty: Scalar, bytes: &[u8], big_endian: bool) -> f64 {
    let mut value = 0.0;
    decode_all(ty, &bytes[..ty.size()], big_endian, &mut |v: f64| value = v);
    value
}

/// [`decode`] of each value of `ty` in `bytes` (a whole number of them), in order, as
/// `T`: the type is matched once, not once a value. (Each value's bytes go into an array
/// of its size: a copy of known length, not a call to `memcpy`.)
#[inline]
fn decode_all<T: Item>(ty: Scalar, bytes: &[u8], big_endian: bool, each: &mut impl FnMut(T)) {
    let (b, e) = (bytes, big_endian);
    let int = T::from_integer;
    match ty {
        Scalar::I8 => each_of(b, e, each, |v: [u8; 1]| int(i8::from_le_bytes(v) as i64)),
        Scalar::U8 => each_of(b, e, each, |v: [u8; 1]| int(v[0] as i64)),
        Scalar::I16 => each_of(b, e, each, |v| int(i16::from_le_bytes(v) as i64)),
        Scalar::U16 => each_of(b, e, each, |v| int(u16::from_le_bytes(v) as i64)),
        Scalar::I32 => each_of(b, e, each, |v| int(i32::from_le_bytes(v) as i64)),
        Scalar::U32 => each_of(b, e, each, |v| int(u32::from_le_bytes(v) as i64)),
        Scalar::F32 => each_of(b, e, each, |v| T::from_value(f32::from_le_bytes(v) as f64)),
        Scalar::F64 => each_of(b, e, each, |v| T::from_value(f64::from_le_bytes(v))),
    }
}

/// Each `N`-byte value of `bytes` through `value`, which reads little-endian bytes: big-endian
/// ones are reversed first. (The byte order is tested once, outside the loop, so that
/// each loop is a plain load, a byte swap at most, and the conversion.)
#[inline(always)]
fn each_of<const N: usize, T>(
    bytes: &[u8],
    big_endian: bool,
    each: &mut impl FnMut(T),
    value: impl Fn([u8; N]) -> T,
) {
    let le = |b: &[u8]| {
        let mut le = [0u8; N];
        le.copy_from_slice(b);
        le
    };
    if big_endian {
        for b in bytes.chunks_exact(N) {
            let mut v = le(b);
            v.reverse();
            each(value(v));
        }
    } else {
        for b in bytes.chunks_exact(N) {
            each(value(le(b)));
        }
    }
}

/// How values are handed on: as floats, whatever their type, or as integers (for an
/// integer type, exact and cheaper to check as an index; a float is truncated).
trait Item: Copy {
    fn from_value(v: f64) -> Self;
    /// A value of an integer type (at most 32 bits, so exact as either).
    fn from_integer(v: i64) -> Self;
}

impl Item for f64 {
    #[inline]
    fn from_value(v: f64) -> f64 {
        v
    }
    #[inline]
    fn from_integer(v: i64) -> f64 {
        v as f64
    }
}

impl Item for i64 {
    #[inline]
    fn from_value(v: f64) -> i64 {
        v as i64
    }
    #[inline]
    fn from_integer(v: i64) -> i64 {
        v
    }
}

/// The body of the file, read value by value.
enum Body<R> {
    Ascii {
        lines: Lines<R>,
        /// The current line, copied (the reader's buffer moves on).
        text: Vec<u8>,
        /// Its tokens, as ranges of `text`: no allocation a token.
        tokens: Vec<(usize, usize)>,
        at: usize,
        line: usize,
    },
    Binary {
        reader: R,
        big_endian: bool,
        offset: u64,
    },
}

impl<R: BufRead> Body<R> {
    fn value(&mut self, ty: Scalar) -> Result<f64, String> {
        match self {
            Body::Ascii {
                lines,
                text,
                tokens,
                at,
                line,
            } => {
                while *at >= tokens.len() {
                    let Some((no, next)) = lines.next_line().map_err(|e| e.to_string())? else {
                        return Err("expected more values, found the end of the file".into());
                    };
                    *line = no;
                    text.clear();
                    text.extend_from_slice(next);
                    tokens.clear();
                    let mut start = None;
                    for (i, b) in text.iter().chain([&b' ']).enumerate() {
                        match (b.is_ascii_whitespace(), start) {
                            (false, None) => start = Some(i),
                            (true, Some(s)) => {
                                tokens.push((s, i));
                                start = None;
                            }
                            _ => {}
                        }
                    }
                    *at = 0;
                }
                let (start, end) = tokens[*at];
                let tok = &text[start..end];
                *at += 1;
                let v = super::parse_f64(tok);
                v.ok_or_else(|| format!("expected a number ({ty:?}), found `{}`", shown(tok)))
            }
            Body::Binary {
                reader,
                big_endian,
                offset,
            } => {
                let mut b = [0u8; 8];
                let n = ty.size();
                reader.read_exact(&mut b[..n]).map_err(|_| {
                    format!("expected {n} more bytes ({ty:?}), found the end of the file")
                })?;
                *offset += n as u64;
                Ok(decode(ty, &b[..n], *big_endian))
            }
        }
    }

    /// `count` values of `ty` in a row, each handed to `each`: in binary, decoded
    /// straight from the reader's buffer as far as it holds whole values (a value cut
    /// by the buffer's end, or by the file's, is read as [`Body::value`] reads it, with
    /// its error).
    fn values<T: Item>(
        &mut self,
        ty: Scalar,
        count: u64,
        mut each: impl FnMut(T),
    ) -> Result<(), String> {
        let mut left = count;
        while left > 0 {
            // (A read error is left to `Body::value`, which reports it as it always has.)
            if let Body::Binary {
                reader,
                big_endian,
                offset,
            } = self
                && let Ok(buf) = reader.fill_buf()
            {
                let n = ty.size();
                let whole = (buf.len() / n).min(left.min(usize::MAX as u64) as usize);
                if whole > 0 {
                    decode_all(ty, &buf[..whole * n], *big_endian, &mut each);
                    reader.consume(whole * n);
                    *offset += (whole * n) as u64;
                    left -= whole as u64;
                    continue;
                }
            }
            each(T::from_value(self.value(ty)?));
            left -= 1;
        }
        Ok(())
    }

    /// [`Body::values`] of integers, handed to `each` a batch at a time: so that the
    /// loop over them is the caller's own, rather than a call a value.
    fn integer_batches(
        &mut self,
        ty: Scalar,
        count: u64,
        mut each: impl FnMut(&[i64]),
    ) -> Result<(), String> {
        const BATCH: usize = 256;
        let mut batch = [0i64; BATCH];
        let mut k = 0;
        let read = self.values(ty, count, |v: i64| {
            batch[k] = v;
            k += 1;
            if k == BATCH {
                hand_on(&mut each, &batch);
                k = 0;
            }
        });
        each(&batch[..k]);
        read
    }

    /// Up to `most` binary vertex records of `size` bytes whose 32-bit float axes are at
    /// byte offsets `axes`, added to `mesh` straight from the reader's buffer while they
    /// are whole there and finite; how many were read.
    fn plain_vertices(&mut self, axes: [usize; 3], size: usize, most: u64, mesh: &mut Mesh) -> u64 {
        let Body::Binary {
            reader,
            big_endian,
            offset,
        } = self
        else {
            return 0;
        };
        let Ok(buf) = reader.fill_buf() else {
            return 0;
        };
        let whole = (buf.len() / size).min(most.min(usize::MAX as u64) as usize);
        let big_endian = *big_endian;
        // Added at once (see `Mesh::add_vertices`), not a call a vertex.
        let read = mesh.add_vertices(|positions| {
            let mut read = 0;
            for record in buf[..whole * size].chunks_exact(size) {
                let [x, y, z] = axes.map(|at| {
                    let mut b = [0u8; 4];
                    b.copy_from_slice(&record[at..at + 4]);
                    if big_endian {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    }
                });
                if positions.push(Vec3::new(x, y, z)).is_err() {
                    break; // not finite: read as a record, with its error
                }
                read += 1;
            }
            read
        });
        reader.consume(read * size);
        *offset += (read * size) as u64;
        read as u64
    }

    /// The next `n` bytes of a binary body when the reader's buffer already holds them
    /// (filling it first if it is empty), without consuming them; `None` otherwise.
    fn buffered(&mut self, n: usize) -> Option<(&[u8], bool)> {
        match self {
            Body::Binary {
                reader, big_endian, ..
            } => {
                let buf = reader.fill_buf().ok()?;
                (buf.len() >= n).then(|| (&buf[..n], *big_endian))
            }
            Body::Ascii { .. } => None,
        }
    }

    /// Moves a binary body past `n` bytes that [`Body::buffered`] showed.
    fn consume(&mut self, n: usize) {
        if let Body::Binary { reader, offset, .. } = self {
            reader.consume(n);
            *offset += n as u64;
        }
    }

    fn position_bytes(&self) -> u64 {
        match self {
            Body::Ascii { lines, .. } => lines.consumed(),
            Body::Binary { offset, .. } => *offset,
        }
    }

    /// An error at the current place: the line for ASCII, the byte offset for binary.
    fn error(&self, path: &Path, message: String) -> LoadError {
        match self {
            Body::Ascii { line, .. } => LoadError::Syntax {
                path: path.to_path_buf(),
                line: *line,
                message,
            },
            Body::Binary { offset, .. } => LoadError::Invalid {
                path: path.to_path_buf(),
                message: format!("byte {offset}: {message}"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// What a read gives: every position's bits, the faces and colours, or the error.
    fn outcome(read: Result<Loaded, LoadError>) -> Result<String, String> {
        let m = read.map_err(|e| e.to_string())?.mesh;
        let bits: Vec<[u32; 3]> = m
            .positions()
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        let faces: Vec<&[u32]> = m.faces().collect();
        Ok(format!("{bits:?} {faces:?} {:?}", m.vertex_colors()))
    }

    /// A binary PLY of `vertices` (x, a double, y and z as floats, then a colour's three
    /// bytes if `coloured`) and of `lists` (as `face` or `tristrips`, length type uchar or
    /// int, items int or ushort), in either byte order.
    fn binary(
        big_endian: bool,
        vertices: &[[f32; 3]],
        coloured: bool,
        lists: &[Vec<i16>],
        strips: bool,
        wide: bool,
    ) -> Vec<u8> {
        let order = if big_endian { "big" } else { "little" };
        let (element, len, item) = (
            if strips { "tristrips" } else { "face" },
            if wide { "int" } else { "uchar" },
            if wide { "ushort" } else { "int" },
        );
        let mut b = format!(
            "ply\nformat binary_{order}_endian 1.0\nelement vertex {}\nproperty float x\nproperty double w\nproperty float y\nproperty float z\n{}element {element} {}\nproperty list {len} {item} vertex_indices\nend_header\n",
            vertices.len(),
            if coloured {
                "property uchar red\nproperty uchar green\nproperty uchar blue\n"
            } else {
                ""
            },
            lists.len()
        )
        .into_bytes();
        let put = |b: &mut Vec<u8>, le: &[u8]| {
            let mut v = le.to_vec();
            if big_endian {
                v.reverse();
            }
            b.extend_from_slice(&v);
        };
        for (k, v) in vertices.iter().enumerate() {
            put(&mut b, &v[0].to_le_bytes());
            put(&mut b, &(k as f64).to_le_bytes());
            put(&mut b, &v[1].to_le_bytes());
            put(&mut b, &v[2].to_le_bytes());
            if coloured {
                b.extend_from_slice(&[k as u8, 7, 200]);
            }
        }
        for list in lists {
            if wide {
                put(&mut b, &(list.len() as i32).to_le_bytes());
            } else {
                b.push(list.len() as u8);
            }
            for &i in list {
                if wide {
                    put(&mut b, &(i as u16).to_le_bytes());
                } else {
                    put(&mut b, &(i as i32).to_le_bytes());
                }
            }
        }
        b
    }

    /// The triangles that strips `lists` of a mesh of `n` vertices make by the format's
    /// definition (v0 v1 v2, then v2 v1 v3, …; −1 restarts; two corners alike make
    /// none), or the first index out of range.
    fn strip_triangles(lists: &[Vec<i32>], n: usize) -> Result<Vec<[u32; 3]>, i32> {
        let mut triangles = Vec::new();
        for list in lists {
            let mut strip: Vec<u32> = Vec::new();
            for &i in list {
                if i < 0 {
                    strip.clear();
                    continue;
                }
                if i as usize >= n {
                    return Err(i);
                }
                strip.push(i as u32);
                if let [.., a, b, c] = strip[..] {
                    let t = if strip.len() % 2 == 1 {
                        [a, b, c]
                    } else {
                        [b, a, c]
                    };
                    if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                        triangles.push(t);
                    }
                }
            }
        }
        Ok(triangles)
    }

    proptest! {
        /// Strips of any length (across the batches the reader hands them on in), with
        /// restarts, repeated corners and bad indices, after a quad or not: the mesh has
        /// the quad and then the triangles the definition makes, or the error names the
        /// first bad index.
        #[test]
        fn strips_make_the_triangles_of_their_definition(
            (n, lists) in (1usize..9).prop_flat_map(|n| {
                // Mostly vertices, some restarts, now and then one past the last vertex.
                let item = prop_oneof![2000 => 0..n as i32, 40 => Just(-1), 1 => Just(n as i32)];
                (Just(n), prop::collection::vec(prop::collection::vec(item, 0..700), 1..4))
            }),
            quad: bool,
        ) {
            let quad = quad && n >= 4;
            let mut b = format!(
                "ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nelement tristrips {}\nproperty list int int vertex_indices\nend_header\n",
                quad as u32,
                lists.len()
            )
            .into_bytes();
            for k in 0..n {
                for c in [k as f32, (k * k) as f32, 1.0] {
                    b.extend_from_slice(&c.to_le_bytes());
                }
            }
            if quad {
                b.push(4);
                for i in [0i32, 1, 2, 3] {
                    b.extend_from_slice(&i.to_le_bytes());
                }
            }
            for list in &lists {
                b.extend_from_slice(&(list.len() as i32).to_le_bytes());
                for &i in list {
                    b.extend_from_slice(&i.to_le_bytes());
                }
            }
            let size = Some(b.len() as u64);
            let read = read_ply(&b[..], size, Path::new("s.ply"), &mut |_| {});
            let mut expected: Vec<Vec<u32>> = if quad { vec![vec![0, 1, 2, 3]] } else { Vec::new() };
            match (strip_triangles(&lists, n), read) {
                (Ok(triangles), Ok(loaded)) => {
                    expected.extend(triangles.iter().map(|t| t.to_vec()));
                    let faces: Vec<Vec<u32>> = loaded.mesh.faces().map(|f| f.to_vec()).collect();
                    prop_assert_eq!(faces, expected);
                }
                (Ok(triangles), Err(e)) => {
                    // No face at all is an error of its own.
                    prop_assert!(triangles.is_empty() && !quad, "{}", e);
                }
                (Err(bad), read) => {
                    let e = read.err().map(|e| e.to_string()).unwrap_or_default();
                    let named = format!("vertex index {bad} is out of range");
                    prop_assert!(e.contains(&named), "{}", e);
                }
            }
        }

        /// Records and lists decoded straight from the reader's buffer give what reading
        /// value by value gives (a reader with a one-byte buffer never holds a whole
        /// value): the same mesh, or the same error at the same byte, for files cut
        /// anywhere, in both byte orders, with NaN and infinite coordinates, and with
        /// uncoloured vertices (read a buffer at a time) or coloured ones (a record at a time).
        #[test]
        fn buffered_binary_values_read_as_one_value_at_a_time(
            big_endian: bool,
            vertices in prop::collection::vec(prop::array::uniform3(prop_oneof![
                8 => -1e3f32..1e3,
                1 => Just(f32::NAN),
                1 => Just(f32::NEG_INFINITY),
            ]), 1..6),
            coloured: bool,
            lists in prop::collection::vec(prop::collection::vec(-1i16..8, 0..7), 1..5),
            strips: bool,
            wide: bool,
            cut in 0.0f64..1.2,
            capacity in 2usize..40,
        ) {
            let bytes = binary(big_endian, &vertices, coloured, &lists, strips, wide);
            let header = bytes.iter().position(|&b| b == b'\n').unwrap_or(0);
            let keep = ((bytes.len() as f64 * cut) as usize).clamp(header, bytes.len());
            let bytes = &bytes[..keep];
            let size = Some(bytes.len() as u64);
            let path = Path::new("t.ply");
            let read = |capacity: usize| {
                let reader = std::io::BufReader::with_capacity(capacity, bytes);
                outcome(read_ply(reader, size, path, &mut |_| {}))
            };
            let one_at_a_time = read(1);
            prop_assert_eq!(&outcome(read_ply(bytes, size, path, &mut |_| {})), &one_at_a_time);
            prop_assert_eq!(&read(capacity), &one_at_a_time);
        }
    }
}
