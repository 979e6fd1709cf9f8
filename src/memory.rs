//! Memory made present before it is written.

/// Has the system fill in the whole pages of the first `count` elements of `v`'s spare
/// capacity, which the caller is about to write: one call for all of them, rather than
/// a page fault each as they are first written (a page fault costs about 2 µs on the VMs
/// measured; filled in, a page costs about 1.3). Only on Linux, in the build with `libc`;
/// elsewhere, or on a kernel older than 5.14, the pages come by faults as before. The
/// contents do not change.
pub(crate) fn fill_in_spare<T>(v: &mut Vec<T>, count: usize) {
    let spare = v.spare_capacity_mut();
    let room = count.min(spare.len());
    let spare = &mut spare[..room];
    #[cfg(all(target_os = "linux", feature = "cli"))]
    {
        const PAGE: usize = 4096;
        let start = spare.as_mut_ptr() as usize;
        let end = start + std::mem::size_of_val(spare);
        // The whole pages inside the room (a part page at either end comes by a fault).
        let (first, last) = (start.next_multiple_of(PAGE), end / PAGE * PAGE);
        if last > first {
            // SAFETY: the range lies inside `v`'s allocation, which this borrow keeps
            // alive and unshared; MADV_POPULATE_WRITE only makes its pages present, as a
            // write of what they already hold would, and changes no byte. A kernel that
            // does not know it (before 5.14) returns EINVAL, and nothing happens.
            unsafe {
                libc::madvise(
                    first as *mut libc::c_void,
                    last - first,
                    libc::MADV_POPULATE_WRITE,
                );
            }
        }
    }
    #[cfg(not(all(target_os = "linux", feature = "cli")))]
    let _ = spare;
}

/// `v` resized to `n` elements of `value`, the room it grows by filled in first (see
/// [`fill_in_spare`]).
pub(crate) fn resize_filled_in<T: Clone>(v: &mut Vec<T>, n: usize, value: T) {
    if let Some(more) = n.checked_sub(v.len()).filter(|&more| more > 0) {
        v.reserve(more);
        fill_in_spare(v, more);
    }
    v.resize(n, value);
}

/// The calling thread's page faults so far (for tests of what is filled in).
#[cfg(all(test, target_os = "linux", feature = "cli"))]
pub(crate) fn thread_page_faults() -> i64 {
    // SAFETY: getrusage writes the plain-integer struct it is given.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        libc::getrusage(libc::RUSAGE_THREAD, &mut usage);
        usage
    };
    usage.ru_minflt
}

/// The page faults this thread takes writing `value` into one element of each page of
/// `room` (for tests of what is filled in).
#[cfg(all(test, target_os = "linux", feature = "cli"))]
pub(crate) fn faults_writing<T: Copy>(room: &mut [std::mem::MaybeUninit<T>], value: T) -> i64 {
    let before = thread_page_faults();
    for slot in room.iter_mut().step_by((4096 / size_of::<T>()).max(1)) {
        slot.write(value);
    }
    thread_page_faults() - before
}

/// Whether this kernel fills in memory when asked (MADV_POPULATE_WRITE, Linux 5.14), by
/// asking for one page of `v`'s room (for tests).
#[cfg(all(test, target_os = "linux", feature = "cli"))]
pub(crate) fn can_fill_in<T>(v: &mut Vec<T>) -> bool {
    let page = (v.spare_capacity_mut().as_mut_ptr() as usize).next_multiple_of(4096);
    // SAFETY: one whole page inside `v`'s room (at least two pages of it, as the caller
    // reserves), which nothing else uses.
    unsafe { libc::madvise(page as *mut libc::c_void, 4096, libc::MADV_POPULATE_WRITE) == 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The room filled in is written without page faults; the same room not filled in
    /// faults a page at a time. (40 MiB each, above the most that glibc's allocator
    /// serves from memory it has used before, so that both are fresh. Skipped, saying
    /// so, on a kernel without the call, or one that gives fresh memory in large pages.)
    #[cfg(all(target_os = "linux", feature = "cli"))]
    #[test]
    fn reserved_room_filled_in_is_written_without_faults() {
        const ROOM: usize = 40 << 20;
        let (mut filled, mut plain) = (Vec::<u8>::with_capacity(ROOM), Vec::with_capacity(ROOM));
        if !can_fill_in(&mut filled) {
            eprintln!("skipped: this kernel cannot fill in memory (MADV_POPULATE_WRITE)");
            return;
        }
        fill_in_spare(&mut filled, ROOM);
        let (with, without) = (
            faults_writing(filled.spare_capacity_mut(), 1),
            faults_writing(plain.spare_capacity_mut(), 1),
        );
        if without < 1000 {
            eprintln!("skipped: fresh memory came in large pages ({without} faults for 40 MiB)");
            return;
        }
        assert!(
            with < 8,
            "{with} faults writing room filled in, {without} without"
        );
    }

    /// Resizing with the room filled in is resizing.
    #[test]
    fn resizing_filled_in_is_resizing() {
        for (from, to) in [(0, 0), (0, 5), (3, 100_000), (100, 7), (10, 10)] {
            let mut v: Vec<u32> = (0..from).collect();
            let mut expected = v.clone();
            expected.resize(to, 9);
            resize_filled_in(&mut v, to, 9);
            assert_eq!(v, expected);
        }
    }
}
