//! Where the process starts on Linux with glibc: a C `main` of the binary's own, in place
//! of the Rust runtime's start-up.
//!
//! That start-up reads `/proc/self/maps` to find the main thread's stack, maps an
//! alternate signal stack and installs handlers that report a stack overflow by name: 0.1
//! ms of CPU and wall time, a tenth of a one-frame run of the cube, paid again by every
//! preview a file manager or fzf starts. The binary needs only the rest of it: the
//! standard descriptors made valid (by an ELF constructor in `output`, which runs on every
//! Linux build) and `SIGPIPE` ignored, here (so a closed pipe is an error from `write`,
//! which `main` takes for a quiet success). The arguments are still read by the standard
//! library (glibc hands them to its ELF constructor), and `main` flushes its standard
//! output and turns a panic into exit status 101 as the runtime did. A stack overflow is
//! now a plain `SIGSEGV`, past the kernel's guard gap, rather than a message first. On
//! other systems, musl's among them (whose constructors get no arguments), the runtime
//! starts the process as usual.

/// What the runtime's start-up did that the binary relies on and that no ELF constructor
/// has done before `main` (the standard descriptors are made valid by one in `output`).
pub fn begin() {
    // SAFETY: setting a signal's disposition to "ignore" runs no code of ours.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_IGN) };
}

// The unwinder (for panics and backtraces) linked into the binary from gcc's static
// archive, as `cc -static-libgcc` links it, rather than loaded at start from
// `libgcc_s.so.1`: one shared object fewer to map and relocate, 0.06-0.17 ms of a run
// of the cube's one frame. Only the binary's: the library, its tests and the programs built on it link as the
// toolchain chooses. (A `crt-static` build links this archive already.)
#[cfg(not(target_feature = "crt-static"))]
#[link(name = "gcc_eh", kind = "static", modifiers = "-bundle")]
unsafe extern "C" {}
