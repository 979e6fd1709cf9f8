//! Model loaders: one file per format, each giving a [`Mesh`] or an error that names the
//! file, the line and what was expected.

mod obj;

use std::fmt;
use std::path::{Path, PathBuf};

use crate::mesh::Mesh;

pub use obj::parse_obj;

/// The formats [`load`] reads, by extension.
pub const SUPPORTED_FORMATS: &[&str] = &["obj"];

/// A model read from a file, with the problems that did not stop it from loading.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The model.
    pub mesh: Mesh,
    /// One line per problem that was worked around (a missing `.mtl`, an unknown material).
    pub warnings: Vec<String>,
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{path}: cannot read the file: {source}")]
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

struct SupportedList;

impl fmt::Display for SupportedList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<String> = SUPPORTED_FORMATS.iter().map(|e| format!(".{e}")).collect();
        f.write_str(&names.join(", "))
    }
}

/// Loads a model file, choosing the format by its extension.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => {
            let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
                path: path.to_path_buf(),
                source,
            })?;
            parse_obj(&bytes, path)
        }
        _ => Err(LoadError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Opens a model by the name a user gives: a built-in name ([`crate::BUILTIN_NAMES`])
/// or else a path to a model file.
pub fn open_model(spec: &str) -> Result<Loaded, LoadError> {
    if let Some(mesh) = crate::shapes::builtin(spec) {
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
    load(path)
}
