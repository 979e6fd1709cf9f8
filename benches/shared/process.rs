//! What the benchmarks that time whole processes share.

use std::time::Duration;

/// User + system time of the child processes waited for so far.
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
