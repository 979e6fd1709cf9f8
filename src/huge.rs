//! The binary's allocator: large blocks on transparent huge pages, the rest from the
//! system's allocator.
//!
//! A one-frame run of a scan fills a few megabytes once (its positions, its faces, the
//! renderer's per-vertex buffers), and each 4 KiB page first written is a page fault: on
//! the VMs measured about 2.4 µs each, 550 of them for stanford-bunny and 1,660 for igea,
//! a tenth to a fifth of the run. A block of [`LARGE`] bytes or more is mapped here on
//! its own, in whole huge pages at a huge page's boundary, and marked `MADV_HUGEPAGE`:
//! where the system's transparent huge pages are on (`always` or `madvise` in
//! `/sys/kernel/mm/transparent_hugepage/enabled`, most distributions' default), each
//! 2 MiB of it then comes in one fault. Where they are off, or none is free, it comes
//! in base pages as a large `malloc`'s does, and only the pages written are used.
//!
//! The last large block freed is kept for the next one, as a recording makes and frees
//! a frame's text every frame: without it each would be a new mapping, faulted in and
//! zeroed again (the system allocator, for its part, serves such blocks from memory it
//! has used once one is freed).
//!
//! The price is memory: a block is held in whole huge pages, so one of 300 KiB takes
//! 2 MiB once written (stanford-bunny's one frame: 22 MB resident rather than 7).

use std::alloc::{GlobalAlloc, Layout, System};
use std::ptr;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Blocks of at least this many bytes are mapped here. Below it a huge page does not
/// pay: zeroing 2 MiB costs about what faulting in 100 to 150 KiB does, and the least
/// of a one-frame run of stanford-bunny was 7.76 ms from 128 KiB, 7.56 from 256 KiB and
/// 8.01 from 1 MiB (8.48 without huge pages; igea.ply 10.83, 10.30, 10.38 and 12.86).
const LARGE: usize = 256 << 10;

/// The size of a transparent huge page on x86-64, and on aarch64 with 4 KiB pages. (With
/// other base pages the blocks are still aligned to it and whole, but get none.)
const HUGE: usize = 2 << 20;

/// Large blocks on transparent huge pages; see the module.
pub struct HugePages {
    /// The last large block freed, kept for the next one asked for (a recording makes and
    /// frees a frame's text each frame): its address, a huge page's boundary, plus its
    /// length in huge pages in the low bits; 0 for none.
    spare: AtomicUsize,
}

impl HugePages {
    /// The allocator, with no spare block.
    pub const fn new() -> HugePages {
        HugePages {
            spare: AtomicUsize::new(0),
        }
    }

    /// Frees the large block `ptr` of `len` mapped bytes: kept as the spare, and the
    /// spare it replaces unmapped.
    ///
    /// # Safety
    /// `ptr` is a block of `len` bytes made by [`map`], not used after this.
    #[inline(never)]
    unsafe fn free(&self, ptr: *mut u8, len: usize) {
        let pages = len / HUGE;
        if pages >= HUGE {
            // 4 TiB or more: its length does not fit beside its address, so not kept.
            // SAFETY: the caller's block, no one's now.
            unsafe { libc::munmap(ptr as *mut libc::c_void, len) };
            return;
        }
        let old = self.spare.swap(ptr as usize | pages, Ordering::AcqRel);
        // SAFETY: the old spare was a block of its own, and now no one's.
        unsafe { unmap_packed(old) };
    }

    /// A block of `len` mapped bytes (a multiple of [`HUGE`]): the spare, its tail given
    /// back, when it is at least as long; else a new mapping. Null when there is no room.
    ///
    /// # Safety
    /// None beyond the call's.
    #[inline(never)]
    unsafe fn take(&self, len: usize) -> *mut u8 {
        let spare = self.spare.swap(0, Ordering::AcqRel);
        let (ptr, spare_len) = unpack(spare);
        if spare != 0 && spare_len >= len {
            if spare_len > len {
                // SAFETY: the spare's own tail, from a huge page boundary.
                unsafe { libc::munmap(ptr.add(len) as *mut libc::c_void, spare_len - len) };
            }
            return ptr;
        }
        // SAFETY: the spare, too short, was no one's; see `map`.
        unsafe {
            unmap_packed(spare);
            map(len)
        }
    }
}

impl Default for HugePages {
    fn default() -> Self {
        Self::new()
    }
}

/// A packed spare's address and mapped length.
fn unpack(packed: usize) -> (*mut u8, usize) {
    (
        (packed & !(HUGE - 1)) as *mut u8,
        (packed & (HUGE - 1)) * HUGE,
    )
}

/// Unmaps the packed block `packed` (nothing for 0).
///
/// # Safety
/// The block is mapped and no one's.
unsafe fn unmap_packed(packed: usize) {
    if packed != 0 {
        let (ptr, len) = unpack(packed);
        // SAFETY: the caller's.
        unsafe { libc::munmap(ptr as *mut libc::c_void, len) };
    }
}

/// Whether a block of `layout` is one of the large ones mapped here.
fn is_large(layout: Layout) -> bool {
    layout.size() >= LARGE && layout.align() <= HUGE
}

/// A large block's mapped length: whole huge pages, as a huge page is only used where
/// the mapping holds all of it. (No overflow: a layout's size is at most `isize::MAX`.)
fn mapped_len(size: usize) -> usize {
    size.next_multiple_of(HUGE)
}

/// Maps `len` bytes (a multiple of [`HUGE`]) from a boundary of [`HUGE`], marked for
/// huge pages; null when the system has no room.
///
/// # Safety
/// None beyond the call's: it only makes a new mapping.
#[inline(never)]
unsafe fn map(len: usize) -> *mut u8 {
    // Room for the boundary: one huge page more, whose ends are given back.
    let Some(reserve) = len.checked_add(HUGE) else {
        return ptr::null_mut();
    };
    // SAFETY: a new anonymous private mapping; no existing memory is touched.
    let base = unsafe {
        libc::mmap(
            ptr::null_mut(),
            reserve,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        )
    };
    if base == libc::MAP_FAILED {
        return ptr::null_mut();
    }
    let base = base as usize;
    let start = base.next_multiple_of(HUGE);
    let (end, reserve_end) = (start + len, base + reserve);
    // SAFETY: the parts before `start` and from `end` are the new mapping's own, and
    // page-aligned (mmap's address is, and `start` and `len` are multiples of HUGE).
    unsafe {
        if start > base {
            libc::munmap(base as *mut libc::c_void, start - base);
        }
        if reserve_end > end {
            libc::munmap(end as *mut libc::c_void, reserve_end - end);
        }
        // Advice: where it is refused (no transparent huge pages), base pages.
        libc::madvise(start as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
    start as *mut u8
}

// SAFETY: a large block is a mapping of its own, at least its size long, aligned to a
// huge page (at least the alignment it is asked for, which `is_large` holds to that);
// once freed it is the spare or unmapped, and the spare is taken by one caller alone
// (an atomic swap). A zeroed block is always a new mapping. The others are the system
// allocator's, each freed by it with the layout it was made with (a block moves between
// the two only in `realloc`, by a copy).
unsafe impl GlobalAlloc for HugePages {
    #[inline(never)]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if is_large(layout) {
            // SAFETY: see `take`.
            unsafe { self.take(mapped_len(layout.size())) }
        } else {
            // SAFETY: the caller's layout, passed on.
            unsafe { System.alloc(layout) }
        }
    }

    #[inline(never)]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if is_large(layout) {
            // A new anonymous mapping reads as zeros: nothing to clear.
            // SAFETY: see `map`.
            unsafe { map(mapped_len(layout.size())) }
        } else {
            // SAFETY: the caller's layout, passed on.
            unsafe { System.alloc_zeroed(layout) }
        }
    }

    #[inline(never)]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if is_large(layout) {
            // SAFETY: `ptr` is a block made by `map` for this size, freed by the caller.
            unsafe { self.free(ptr, mapped_len(layout.size())) };
        } else {
            // SAFETY: a block of the system allocator's, with its layout.
            unsafe { System.dealloc(ptr, layout) }
        }
    }

    #[inline(never)]
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if layout.size().max(new_size) < LARGE {
            // SAFETY: a block of the system allocator's, with its layout.
            unsafe { System.realloc(ptr, layout, new_size) }
        } else {
            // SAFETY: the caller's block, layout and new size.
            unsafe { self.realloc_large(ptr, layout, new_size) }
        }
    }
}

impl HugePages {
    /// [`GlobalAlloc::realloc`] where either size is large. (Out of line, as are the other
    /// large paths, so that the small ones inlined at every allocation stay small: inlined
    /// whole, the allocator made the binary's code 285 KB larger.)
    ///
    /// # Safety
    /// As for [`GlobalAlloc::realloc`].
    #[inline(never)]
    unsafe fn realloc_large(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's new size (at most isize::MAX once rounded up to the
        // alignment, as `realloc` requires) with the block's own alignment.
        let new = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        match (is_large(layout), is_large(new)) {
            // SAFETY: a block of the system allocator's, with its layout.
            (false, false) => unsafe { System.realloc(ptr, layout, new_size) },
            (true, true) if mapped_len(new_size) <= mapped_len(layout.size()) => {
                // It fits where it is; the huge pages it no longer needs are given back.
                let (old_len, new_len) = (mapped_len(layout.size()), mapped_len(new_size));
                if new_len < old_len {
                    // SAFETY: the block's own mapping from a huge page boundary on.
                    unsafe {
                        libc::munmap(ptr.add(new_len) as *mut libc::c_void, old_len - new_len)
                    };
                }
                ptr
            }
            _ => {
                // Elsewhere: a new block, the bytes both hold copied, the old one freed.
                // SAFETY: `new` is a valid layout of non-zero size (the old one's size
                // or more, or a large one's); the two blocks are distinct.
                unsafe {
                    let to = self.alloc(new);
                    if !to.is_null() {
                        ptr::copy_nonoverlapping(ptr, to, layout.size().min(new_size));
                        self.dealloc(ptr, layout);
                    }
                    to
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Whether the mapping that holds `ptr` is marked for huge pages: its `VmFlags` line
    /// in `/proc/self/smaps` has `hg`.
    fn marked_for_huge_pages(ptr: *const u8) -> bool {
        let smaps = std::fs::read_to_string("/proc/self/smaps").expect("/proc/self/smaps");
        let at = ptr as usize;
        let mut inside = false;
        for line in smaps.lines() {
            let range = line
                .split_whitespace()
                .next()
                .and_then(|r| r.split_once('-'));
            if let Some((from, to)) = range
                && let (Ok(from), Ok(to)) = (
                    usize::from_str_radix(from, 16),
                    usize::from_str_radix(to, 16),
                )
            {
                inside = (from..to).contains(&at);
            } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                return flags.split_whitespace().any(|f| f == "hg");
            }
        }
        false
    }

    /// The bytes of a block of `len` that the tests write and read: its first and last
    /// pages, and every 509th between (a whole block in a debug build is slow).
    fn probes(len: usize) -> impl Iterator<Item = usize> {
        let head = len.min(4096);
        let tail = len.saturating_sub(4096).max(head);
        (0..head)
            .chain((head.next_multiple_of(509)..tail).step_by(509))
            .chain(tail..len)
    }

    /// Writes `seed`'s pattern into the probed bytes of the `len` at `ptr`.
    fn fill(ptr: *mut u8, len: usize, seed: u8) {
        for k in probes(len) {
            // SAFETY: the caller's block holds `len` bytes.
            unsafe { *ptr.add(k) = seed.wrapping_add((k % 251) as u8) };
        }
    }

    /// Whether the bytes of the first `kept` at `ptr` that [`fill`] wrote for a block of
    /// `len` hold `seed`'s pattern.
    fn holds(ptr: *const u8, len: usize, kept: usize, seed: u8) -> bool {
        // SAFETY: the caller's block holds `kept` bytes.
        probes(len)
            .take_while(|&k| k < kept)
            .all(|k| unsafe { *ptr.add(k) } == seed.wrapping_add((k % 251) as u8))
    }

    #[test]
    fn a_large_block_starts_on_a_huge_page_marked_for_huge_pages() {
        // A kernel built without transparent huge pages refuses the advice.
        let thp = std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists();
        for size in [LARGE, HUGE - 1, HUGE, 5 * HUGE + 12_345] {
            let layout = Layout::from_size_align(size, 8).unwrap();
            let a = HugePages::new();
            // SAFETY: a layout of non-zero size; the block is freed with it.
            unsafe {
                let p = a.alloc(layout);
                assert!(!p.is_null());
                assert_eq!(p as usize % HUGE, 0, "{size} bytes");
                if thp {
                    assert!(marked_for_huge_pages(p), "{size} bytes");
                } else {
                    eprintln!("not asked: this kernel has no transparent huge pages");
                }
                fill(p, size, 3);
                assert!(holds(p, size, size, 3));
                a.dealloc(p, layout);
            }
        }
    }

    #[test]
    fn a_small_block_is_the_system_allocators() {
        let a = HugePages::new();
        let layout = Layout::from_size_align(LARGE - 1, 8).unwrap();
        // SAFETY: as above.
        unsafe {
            let p = a.alloc(layout);
            assert!(!p.is_null());
            assert!(!marked_for_huge_pages(p));
            a.dealloc(p, layout);
        }
    }

    #[test]
    fn a_block_aligned_past_a_huge_page_is_the_system_allocators() {
        let a = HugePages::new();
        let layout = Layout::from_size_align(4 * HUGE, 2 * HUGE).unwrap();
        // SAFETY: as above.
        unsafe {
            let p = a.alloc(layout);
            assert!(!p.is_null());
            assert_eq!(p as usize % (2 * HUGE), 0);
            assert!(!marked_for_huge_pages(p));
            a.dealloc(p, layout);
        }
    }

    #[test]
    fn a_large_zeroed_block_reads_as_zeros() {
        let a = HugePages::new();
        let layout = Layout::from_size_align(3 * HUGE + 7, 16).unwrap();
        // SAFETY: as above.
        unsafe {
            let p = a.alloc_zeroed(layout);
            assert!(!p.is_null());
            assert!(probes(layout.size()).all(|k| *p.add(k) == 0));
            a.dealloc(p, layout);
        }
    }

    /// Vectors that grow past the threshold and back, as a loader's do, through the
    /// global allocator (this one, in the binary's tests too).
    #[test]
    fn vectors_keep_their_elements_across_the_threshold() {
        let mut v: Vec<u32> = Vec::new();
        for k in 0..(3 * HUGE / 4) as u32 {
            v.push(k);
        }
        v.truncate(1000);
        v.shrink_to_fit();
        assert!(v.iter().copied().eq(0..1000));
        let zeros = vec![0u64; HUGE];
        assert!(zeros.iter().all(|&z| z == 0));
    }

    /// Whether no page of `len` bytes from `ptr` is mapped.
    fn unmapped(ptr: *mut u8, len: usize) -> bool {
        // SAFETY: msync only reports on the range; ENOMEM is its word for unmapped.
        let r = unsafe { libc::msync(ptr as *mut libc::c_void, len, libc::MS_ASYNC) };
        r == -1 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ENOMEM)
    }

    #[test]
    fn a_freed_block_is_the_next_one_and_its_tail_given_back() {
        let a = HugePages::new();
        let big = Layout::from_size_align(2 * HUGE + 1, 8).unwrap();
        let small = Layout::from_size_align(LARGE, 8).unwrap();
        // SAFETY: layouts of non-zero size; each block freed with its own.
        unsafe {
            let p = a.alloc(big);
            fill(p, big.size(), 5);
            a.dealloc(p, big);
            assert!(!unmapped(p, 3 * HUGE), "kept as the spare");
            let q = a.alloc(small);
            assert_eq!(q, p, "the spare");
            assert!(unmapped(p.add(HUGE), 2 * HUGE), "its tail given back");
            // A zeroed block is never the spare, whose bytes are the last owner's.
            a.dealloc(q, small);
            let z = a.alloc_zeroed(small);
            assert!(probes(small.size()).all(|k| *z.add(k) == 0));
            a.dealloc(z, small);
            // One longer than the spare is a new one, and the spare is given back.
            let r = a.alloc(big);
            assert!(!r.is_null());
            fill(r, big.size(), 6);
            assert!(holds(r, big.size(), big.size(), 6));
            a.dealloc(r, big);
        }
    }

    #[test]
    fn the_spare_is_one_block_and_the_one_it_replaces_is_given_back() {
        let a = HugePages::new();
        let layout = Layout::from_size_align(HUGE, 8).unwrap();
        // SAFETY: as above.
        unsafe {
            let (p, q) = (a.alloc(layout), a.alloc(layout));
            a.dealloc(p, layout);
            a.dealloc(q, layout);
            assert!(unmapped(p, HUGE), "replaced by the second");
            assert_eq!(a.alloc(layout), q);
            a.dealloc(q, layout);
        }
    }

    /// Threads that make, write and free large blocks at once, through one allocator:
    /// the spare is taken by one of them alone, so no block is handed out twice and each
    /// keeps its own bytes.
    #[test]
    fn threads_sharing_the_spare_keep_their_own_bytes() {
        let a = HugePages::new();
        std::thread::scope(|scope| {
            for t in 0..4u8 {
                let a = &a;
                scope.spawn(move || {
                    for k in 0..100usize {
                        let size = LARGE + (k % 3) * HUGE + t as usize * 4096;
                        let layout = Layout::from_size_align(size, 8).unwrap();
                        let seed = t.wrapping_mul(64).wrapping_add(k as u8);
                        // SAFETY: a layout of non-zero size; the block freed with it.
                        unsafe {
                            let p = a.alloc(layout);
                            assert!(!p.is_null());
                            fill(p, size, seed);
                            std::thread::yield_now();
                            assert!(holds(p, size, size, seed), "thread {t}, block {k}");
                            a.dealloc(p, layout);
                        }
                    }
                });
            }
        });
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// Any block, grown or shrunk to any size on either side of the threshold and of
        /// huge page boundaries, keeps the bytes both sizes hold, stays aligned, and is
        /// freed by the layout it ends with.
        #[test]
        fn realloc_keeps_the_bytes_both_sizes_hold(
            first in size(),
            next in prop::collection::vec(size(), 1..5),
            align in prop::sample::select(vec![1usize, 8, 64, 4096]),
            seed in any::<u8>(),
        ) {
            let a = HugePages::new();
            // SAFETY: every layout has a non-zero size; each pointer is the block's
            // latest, with the layout of its latest size.
            unsafe {
                let mut layout = Layout::from_size_align(first, align).unwrap();
                let mut p = a.alloc(layout);
                prop_assert!(!p.is_null());
                let mut seed = seed;
                fill(p, first, seed);
                for &size in &next {
                    let q = a.realloc(p, layout, size);
                    prop_assert!(!q.is_null());
                    prop_assert_eq!(q as usize % align, 0);
                    let kept = layout.size().min(size);
                    prop_assert!(
                        holds(q, layout.size(), kept, seed),
                        "{} -> {} bytes",
                        layout.size(),
                        size
                    );
                    seed = seed.wrapping_add(1);
                    fill(q, size, seed);
                    layout = Layout::from_size_align(size, align).unwrap();
                    p = q;
                }
                a.dealloc(p, layout);
            }
        }
    }

    /// Sizes about the threshold and the huge page's boundaries.
    fn size() -> impl Strategy<Value = usize> {
        prop_oneof![
            1usize..4096,
            (LARGE - 64)..(LARGE + 64),
            (HUGE - 4096)..(HUGE + 4096),
            (2 * HUGE - 64)..(2 * HUGE + 64),
            LARGE..(3 * HUGE),
        ]
    }
}
