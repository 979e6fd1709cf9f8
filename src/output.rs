//! Standard output and standard error as the binary uses them: every failure to write a
//! frame is reported, and no failure to write a diagnostic can stop the program.
//!
//! The standard library's `Stdout` takes a write to a descriptor that is not open for
//! writing (`EBADF`) as success, and the Rust runtime puts `/dev/null` in place of a
//! closed descriptor before `main`, so `tty3d --frame >&-` would print nothing and
//! succeed. Frames are written to the descriptor directly, and whether it was closed at
//! start is asked before the runtime's start-up (Linux: from the constructor list).

use std::io::{self, Write};

/// Writes all of `bytes` to standard output; an error if it cannot be written, was
/// closed when the program started, or is opened for reading only.
pub fn write_stdout(bytes: &[u8]) -> io::Result<()> {
    if closed_at_start() {
        return Err(io::Error::other("standard output is closed"));
    }
    write_fd(libc::STDOUT_FILENO, bytes)
}

/// Writes all of `bytes` to descriptor `fd` itself, in as few `write` calls as the
/// kernel allows, without a lock (the viewer's restore may run while another thread
/// is stuck writing) and with every error reported.
pub fn write_fd(fd: libc::c_int, mut bytes: &[u8]) -> io::Result<()> {
    while !bytes.is_empty() {
        // SAFETY: the pointer and length describe a live slice; a bad descriptor is an
        // error from write, not undefined behaviour.
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        if n < 0 {
            let e = io::Error::last_os_error();
            if e.kind() == io::ErrorKind::Interrupted {
                continue;
            }
            return Err(e);
        }
        if n == 0 {
            return Err(io::ErrorKind::WriteZero.into());
        }
        bytes = &bytes[n as usize..];
    }
    Ok(())
}

/// Writes a message to standard error, and carries on whatever happens: a full or closed
/// stderr must not end the program, nor cost the frame.
pub fn diagnostic(message: std::fmt::Arguments) {
    let _ = io::stderr().lock().write_fmt(message);
}

/// Whether standard output was closed when the process started.
fn closed_at_start() -> bool {
    #[cfg(target_os = "linux")]
    {
        start::STDOUT_CLOSED.load(std::sync::atomic::Ordering::Relaxed)
    }
    #[cfg(not(target_os = "linux"))]
    {
        false
    }
}

#[cfg(target_os = "linux")]
mod start {
    use std::sync::atomic::{AtomicBool, Ordering};

    /// Set before `main` when descriptor 1 was not open.
    pub static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

    /// Runs with the other ELF constructors, before `main` and before anything opens a
    /// file: notes whether stdout was closed, then gives each closed standard descriptor
    /// `/dev/null`, so that no file opened later takes its number and its output (a
    /// warning written into the `--output` file). The Rust runtime's start-up would do
    /// the same; the binary's own start on glibc (`crate::start`) does not.
    extern "C" fn check_standard_descriptors() {
        for fd in [libc::STDIN_FILENO, libc::STDOUT_FILENO, libc::STDERR_FILENO] {
            // SAFETY: F_GETFD on any descriptor number only reads its flags, or fails.
            if unsafe { libc::fcntl(fd, libc::F_GETFD) } == -1 {
                if fd == libc::STDOUT_FILENO {
                    STDOUT_CLOSED.store(true, Ordering::Relaxed);
                }
                // The lowest free number is this one, as the ones before it are open. If
                // the open fails, the descriptor stays closed, and writing to it fails.
                // SAFETY: a NUL-terminated path and plain flags.
                unsafe { libc::open(c"/dev/null".as_ptr(), libc::O_RDWR) };
            }
        }
    }

    #[used]
    #[unsafe(link_section = ".init_array")]
    static CHECK_STANDARD_DESCRIPTORS: extern "C" fn() = check_standard_descriptors;
}

/// Where a frame goes: standard output, or a file named by `--output` that was opened
/// (so known to be writable) before anything was rendered.
pub enum OutputFile {
    /// Standard output (no `--output`, or `--output -`).
    Stdout,
    /// A file.
    File {
        /// Its name, as given.
        path: std::path::PathBuf,
        /// Open for writing, not yet truncated.
        file: std::fs::File,
        /// It did not exist before: removed again if no frame is written.
        created: bool,
    },
}

impl OutputFile {
    /// Opens `path` for writing (`None` or `-`: standard output); an error names it.
    pub fn open(path: Option<&std::path::Path>) -> anyhow::Result<OutputFile> {
        let Some(path) = path.filter(|p| p.as_os_str() != "-") else {
            return Ok(OutputFile::Stdout);
        };
        let created = !path.exists();
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(false)
            .open(path)
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
        Ok(OutputFile::File {
            path: path.to_path_buf(),
            file,
            created,
        })
    }

    /// Whether the frame is written as a PNG image (the file's name ends in `.png`).
    pub fn is_png(&self) -> bool {
        self.has_extension(&["png"])
    }

    /// Whether the frame is written as an HTML page (`.html` or `.htm`).
    pub fn is_html(&self) -> bool {
        self.has_extension(&["html", "htm"])
    }

    fn has_extension(&self, names: &[&str]) -> bool {
        match self {
            OutputFile::Stdout => false,
            OutputFile::File { path, .. } => path
                .extension()
                .is_some_and(|e| names.iter().any(|n| e.eq_ignore_ascii_case(n))),
        }
    }

    /// Writes the frame, replacing what the file held.
    pub fn write(&self, bytes: &[u8]) -> anyhow::Result<()> {
        use anyhow::Context;
        match self {
            OutputFile::Stdout => write_stdout(bytes).context("cannot write the frame to stdout"),
            OutputFile::File { path, file, .. } => {
                let mut f = file;
                f.set_len(0)
                    .and_then(|()| f.write_all(bytes))
                    .and_then(|()| f.flush())
                    .with_context(|| format!("cannot write {}", path.display()))
            }
        }
    }

    /// Removes the file again if it was made for a frame that was never written.
    pub fn abandon(&self) {
        if let OutputFile::File {
            path,
            created: true,
            ..
        } = self
        {
            let _ = std::fs::remove_file(path);
        }
    }
}
