//! What the benchmarks that time whole processes share (each uses part of it).
#![allow(dead_code)]

use std::ffi::OsStr;
use std::process::Command;
use std::time::Duration;

/// A command to run `exe` as a user's shell would: without the `LD_LIBRARY_PATH` that
/// `cargo bench` sets (four directories of the toolchain and `target/`, in each of
/// which, and in their CPU-level subfolders, the dynamic loader would look for libc
/// first: 80 failed lookups, about 0.2 ms of every run).
pub fn as_a_shell_runs(exe: impl AsRef<OsStr>) -> Command {
    let mut command = Command::new(exe);
    command.env_remove("LD_LIBRARY_PATH");
    command
}

/// User + system time of the child processes waited for so far.
#[cfg(unix)]
pub fn children_cpu() -> Duration {
    // SAFETY: `rusage` is plain integers, for which all zeros is a value, and getrusage
    // only writes the one it is given.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage);
        usage
    };
    let time = |t: libc::timeval| Duration::new(t.tv_sec as u64, t.tv_usec as u32 * 1000);
    time(usage.ru_utime) + time(usage.ru_stime)
}
