//! Model loaders: one file per format, each giving a [`Mesh`] or an error that names the
//! file, the line and what was expected.

#[cfg(feature = "gltf")]
mod gltf;
#[cfg(feature = "images")]
mod image;
mod lines;
mod obj;
mod ply;
mod stl;

use std::fmt;
use std::path::{Path, PathBuf};

use crate::mesh::Mesh;

/// The formats [`load`] reads, by extension.
#[cfg(feature = "gltf")]
pub const SUPPORTED_FORMATS: &[&str] = &["obj", "stl", "ply", "gltf", "glb"];
/// The formats [`load`] reads, by extension.
#[cfg(not(feature = "gltf"))]
pub const SUPPORTED_FORMATS: &[&str] = &["obj", "stl", "ply"];

/// A model read from a file, with the problems that did not stop it from loading.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub struct Loaded {
    /// The model.
    pub mesh: Mesh,
    /// One line per problem that was worked around (a missing `.mtl`, an unknown material).
    pub warnings: Vec<String>,
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: cannot read the file")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A line of the file is not what its format allows.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The line number, from 1.
        line: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// The file was read but does not make a model.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The file's extension names no supported format.
    #[error("{path}: unknown model format (supported: {})", SupportedList)]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
}

impl LoadError {
    /// The file could not be read.
    pub(crate) fn io(path: &Path, source: std::io::Error) -> LoadError {
        LoadError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

struct SupportedList;

impl fmt::Display for SupportedList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> = SUPPORTED_FORMATS.iter().map(|e| format!(".{e}")).collect();
        f.write_str(&names.join(", "))
    }
}

/// A token as shown in a message: printable ASCII, at most 40 characters.
pub(crate) fn shown(tok: &[u8]) -> String {
    let mut s: String = tok
        .iter()
        .take(40)
        .flat_map(|b| b.escape_ascii())
        .map(char::from)
        .collect();
    if tok.len() > 40 {
        s.push('…');
    }
    s
}

/// Decodes a texture image (PNG or JPEG) held in memory; the message says what is wrong.
pub(crate) fn decode_image(bytes: &[u8]) -> Result<crate::texture::Texture, String> {
    #[cfg(feature = "images")]
    return image::decode_image(bytes);
    #[cfg(not(feature = "images"))]
    {
        let _ = bytes;
        Err("textures are not read: tty3d was built without the `images` feature".into())
    }
}

/// A coordinate read as f64 as the mesh holds it, or what is wrong with it: not finite,
/// or beyond what a 32-bit float holds (±3.4·10³⁸; `1e39` is finite, but not here).
/// A decimal number read from bytes with the syntax and the value of Rust's
/// `str::parse::<f64>` (sign, digits, point, exponent, `inf`, `infinity`, `nan` in any
/// case), by `fast-float2`: no UTF-8 check and no `str` on the way. `None` where
/// `str::parse` would fail (a test holds the two to the same answers).
#[inline]
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    fast_float2::parse(tok).ok()
}

pub(crate) fn to_f32(v: f64) -> Result<f32, &'static str> {
    if !v.is_finite() {
        Err("expected a finite number")
    } else if v.abs() > f32::MAX as f64 {
        Err("expected a number within ±3.4e38 (a 32-bit float)")
    } else {
        Ok(v as f32)
    }
}

/// Loads a model file; the format is chosen by content first, then by extension.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    load_with_progress(path, &mut |_, _| {})
}

/// [`load`], calling `progress(bytes_read, file_size)` now and then while it reads.
///
/// The file is read once, front to back, through a buffer: a text model is never held
/// in memory whole, so memory is about the size of the mesh. A binary STL of 524,288
/// triangles or more is read on a second thread, where the machine has a second CPU,
/// while this one merges its corners: the mesh is the same either way.
pub fn load_with_progress(
    path: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Loaded, LoadError> {
    let io = |source| LoadError::io(path, source);
    let file = std::fs::File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if meta.is_dir() {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: "is a folder, not a model file".into(),
        });
    }
    // A pipe, a FIFO or a device has no size: it is read as a stream, its counts checked
    // as the data comes.
    let size = meta.is_file().then_some(meta.len());
    let mut reader = std::io::BufReader::with_capacity(1 << 16, file);
    // The format from the first block, where it lies (not copied: 16 pages of a one-frame run).
    let head = std::io::BufRead::fill_buf(&mut reader).map_err(io)?;
    let format = detect(head, size, path);
    let mut report = |done: u64| progress(done, size.unwrap_or(0));
    read_as(format, reader, size, path, &mut report)
}

/// Parses a model held in memory, choosing the format as [`load`] does; `path` names it
/// in messages, gives the extension, and locates OBJ material libraries.
pub fn parse_model(bytes: &[u8], path: &Path) -> Result<Loaded, LoadError> {
    let size = Some(bytes.len() as u64);
    read_as(detect(bytes, size, path), bytes, size, path, &mut |_| {})
}

/// Reads a model from `reader` (of `size` bytes; none for a stream) in `format`, as
/// [`detect`] told it from the first bytes, the size and `path`'s extension.
fn read_as(
    format: Option<Format>,
    reader: impl std::io::BufRead + Send,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    match format {
        Some(Format::Ply) => ply::read_ply(reader, size, path, progress),
        Some(Format::StlBinary) => stl::read_binary(
            reader,
            size,
            path,
            progress,
            stl::Reading::AsTheMachineAllows,
        ),
        Some(Format::StlAscii) => stl::read_ascii(reader, path, progress),
        Some(Format::Obj) => obj::read_obj(reader, size, path, progress),
        Some(Format::Gltf) => read_gltf(reader, size, path, progress),
        None => Err(LoadError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// The formats, as told apart by [`detect`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Format {
    Obj,
    StlBinary,
    StlAscii,
    Ply,
    /// glTF JSON or GLB: read whole, then parsed.
    Gltf,
}

/// The most bytes a glTF or GLB file may have (1 GiB): it is read into memory whole.
const MAX_GLTF: u64 = 1 << 30;

/// Reads a whole glTF or GLB file, then parses it.
fn read_gltf(
    mut reader: impl std::io::BufRead,
    size: Option<u64>,
    path: &Path,
    progress: &mut dyn FnMut(u64),
) -> Result<Loaded, LoadError> {
    let too_big = || LoadError::Invalid {
        path: path.to_path_buf(),
        message: format!(
            "larger than {} MiB, the most a glTF file may have",
            MAX_GLTF >> 20
        ),
    };
    if size.is_some_and(|s| s > MAX_GLTF) {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(size.unwrap_or(0) as usize);
    std::io::Read::read_to_end(
        &mut std::io::Read::take(&mut reader, MAX_GLTF + 1),
        &mut bytes,
    )
    .map_err(|e| LoadError::io(path, e))?;
    if bytes.len() as u64 > MAX_GLTF {
        return Err(too_big());
    }
    progress(bytes.len() as u64);
    #[cfg(feature = "gltf")]
    return gltf::read_gltf(&bytes, path);
    #[cfg(not(feature = "gltf"))]
    Err(LoadError::Invalid {
        path: path.to_path_buf(),
        message: "glTF is not read: tty3d was built without the `gltf` feature".into(),
    })
}

/// The format of a file from its first bytes, its size and its extension.
///
/// Content first: `ply` starts a PLY; a size of exactly 84 + 50·n for the n triangles its
/// header announces is a binary STL even when it starts with `solid`; `solid … facet` is
/// an ASCII STL. Then the extension (a `.stl` that fits neither is read as binary, so the
/// size mismatch is reported). Then OBJ when the first statement is an OBJ one. Last, a
/// stream (no size, and often no extension: `<(cat model.stl)`) that holds NUL bytes is
/// a binary STL.
fn detect(raw: &[u8], size: Option<u64>, path: &Path) -> Option<Format> {
    // A UTF-8 byte-order mark before text says nothing of the format.
    let head = raw.strip_prefix(b"\xef\xbb\xbf").unwrap_or(raw);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if head.starts_with(b"ply\n") || head.starts_with(b"ply\r\n") {
        return Some(Format::Ply);
    }
    if raw.starts_with(b"glTF") || matches!(ext.as_deref(), Some("gltf" | "glb")) {
        return Some(Format::Gltf);
    }
    if size.is_some_and(|size| stl::is_binary(raw, size)) {
        return Some(Format::StlBinary);
    }
    // Text never holds a NUL: a binary STL whose header begins with `solid` does.
    if stl::is_ascii(head) && !head.contains(&0) {
        return Some(Format::StlAscii);
    }
    match ext.as_deref() {
        Some("stl") => return Some(Format::StlBinary),
        Some("ply") => return Some(Format::Ply),
        Some("obj") => return Some(Format::Obj),
        _ => {}
    }
    let first_statement = head
        .split(|&b| b == b'\n')
        .map(|l| {
            l.split(|&b| b == b'#')
                .next()
                .unwrap_or_default()
                .trim_ascii()
        })
        .find(|l| !l.is_empty())
        .and_then(|l| l.split(|b| b.is_ascii_whitespace()).next());
    match first_statement {
        Some(b"v" | b"vn" | b"vt" | b"f" | b"o" | b"g" | b"s" | b"mtllib" | b"usemtl" | b"l") => {
            Some(Format::Obj)
        }
        _ if size.is_none() && raw.len() >= 84 && raw.contains(&0) => Some(Format::StlBinary),
        // JSON with an `asset` object: glTF by another name.
        _ if head.trim_ascii_start().starts_with(b"{")
            && head.windows(7).any(|w| w == b"\"asset\"") =>
        {
            Some(Format::Gltf)
        }
        _ => None,
    }
}

/// Opens a model by the name a user gives: a built-in name ([`crate::BUILTIN_NAMES`])
/// or else a path to a model file.
///
/// The name need not be UTF-8: a file's path is whatever the system allows.
pub fn open_model(spec: impl AsRef<std::ffi::OsStr>) -> Result<Loaded, LoadError> {
    open_model_with_progress(spec, &mut |_, _| {})
}

/// [`open_model`], calling `progress(bytes_read, file_size)` now and then while it reads
/// a file (never for a built-in).
pub fn open_model_with_progress(
    spec: impl AsRef<std::ffi::OsStr>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<Loaded, LoadError> {
    let spec = spec.as_ref();
    if let Some(mesh) = spec.to_str().and_then(crate::shapes::builtin) {
        return Ok(Loaded {
            mesh,
            warnings: Vec::new(),
        });
    }
    let path = Path::new(spec);
    let bare_name = path.extension().is_none() && path.components().count() == 1;
    if bare_name && !path.exists() {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            message: format!(
                "no such file, and not a built-in model (built-ins: {})",
                crate::shapes::BUILTIN_NAMES.join(", ")
            ),
        });
    }
    load_with_progress(path, progress)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    /// What `str::parse::<f64>` makes of `tok`, as bits (NaN as one value).
    fn std_bits(tok: &[u8]) -> Option<u64> {
        let v = std::str::from_utf8(tok).ok()?.parse::<f64>().ok()?;
        Some(if v.is_nan() {
            f64::NAN.to_bits()
        } else {
            v.to_bits()
        })
    }

    fn fast_bits(tok: &[u8]) -> Option<u64> {
        let v = super::parse_f64(tok)?;
        Some(if v.is_nan() {
            f64::NAN.to_bits()
        } else {
            v.to_bits()
        })
    }

    #[test]
    fn the_fast_float_parser_reads_what_str_parse_reads() {
        for tok in [
            "0",
            "-0",
            "+1.5",
            ".5",
            "5.",
            ".",
            "+",
            "-",
            "e5",
            "1e",
            "1e+",
            "1e-400",
            "1e400",
            "1.7976931348623157e308",
            "1.8e308",
            "inf",
            "+inf",
            "-Infinity",
            "INF",
            "infin",
            "nan",
            "NaN",
            "-nan",
            "1_0",
            "0x10",
            " 1",
            "1 ",
            "",
            "00012",
            "4.9e-324",
            "123456789012345678901234567890",
            "0.1e-5",
            "1,5",
            "١",
        ] {
            assert_eq!(
                fast_bits(tok.as_bytes()),
                std_bits(tok.as_bytes()),
                "{tok:?}"
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20_000))]

        #[test]
        fn the_fast_float_parser_agrees_on_any_token(tok in "[0-9.eE+\\-infatyINFATY_ x]{0,14}") {
            prop_assert_eq!(fast_bits(tok.as_bytes()), std_bits(tok.as_bytes()));
        }

        #[test]
        fn the_fast_float_parser_agrees_on_numbers(
            neg in any::<bool>(), int in 0u64..1_000_000_000, frac in 0u64..u64::MAX, exp in -330i32..330,
        ) {
            let tok = format!("{}{int}.{frac}e{exp}", if neg { "-" } else { "" });
            prop_assert_eq!(fast_bits(tok.as_bytes()), std_bits(tok.as_bytes()));
        }
    }
}
