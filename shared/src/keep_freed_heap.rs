//! Freed memory stays with the process, so large buffers are reused instead of mapped afresh.
//!
//! An update of the learner allocates and frees hundreds of tensors of several megabytes each
//! (a batch of 640 steps of 64 × 64 images is 10 MB a channel group). glibc's allocator serves
//! a block above its mmap threshold (128 KiB at first, raised as such blocks are freed) with a
//! fresh `mmap` and unmaps it again on free, and hands free memory at the top of its heaps back
//! to the kernel beyond its trim threshold: the next tensor of the same size is then faulted in
//! and zeroed page by page. Measured with `sacnav-learner bench --preset small` on 2 cores, that
//! page work was about a tenth of the profile (`clear_page_erms`), and the update took 1.3–1.8 ×
//! as long as with the settings below.

/// The block size from which glibc maps a block of its own instead of carving it from a heap:
/// above every tensor the learner makes.
pub const MMAP_THRESHOLD: usize = 1 << 30;

/// How much free memory at the top of a heap glibc keeps before it returns some to the kernel.
pub const TRIM_THRESHOLD: usize = (1 << 31) - 1;

/// Tells the C allocator to keep what the process frees: blocks up to [`MMAP_THRESHOLD`] come
/// from its heaps, and up to [`TRIM_THRESHOLD`] of free heap memory is kept for reuse rather
/// than returned to the kernel. The process's resident memory then stays near its peak instead
/// of following each allocation. Call it first in a process that allocates large buffers over
/// and over (the learner); returns whether both settings took (always `false` where the C
/// library is not glibc, which then keeps its own policy).
pub fn keep_freed_heap() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // Both values fit a C int (`MMAP_THRESHOLD` < `TRIM_THRESHOLD` = i32::MAX).
        let set = |param: libc::c_int, value: usize| {
            let value = libc::c_int::try_from(value).unwrap_or(libc::c_int::MAX);
            // SAFETY: mallopt(3) only changes glibc's allocator parameters (it takes the
            // allocator's own lock); it reads no memory of the caller and returns 1 on success,
            // 0 for a value it refuses.
            unsafe { libc::mallopt(param, value) == 1 }
        };
        let mmap = set(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        let trim = set(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
        mmap && trim
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(all(test, target_os = "linux", target_env = "gnu"))]
mod tests {
    use super::*;

    /// Minor page faults of the calling thread so far (`/proc/thread-self/stat`, field 10).
    fn minor_faults() -> u64 {
        let stat = std::fs::read_to_string("/proc/thread-self/stat").unwrap();
        // The command name (field 2) is in parentheses and may hold spaces: count after it.
        let rest = &stat[stat.rfind(')').unwrap() + 2..];
        rest.split(' ').nth(7).unwrap().parse().unwrap()
    }

    /// Allocates `bytes`, writes every page, frees it; returns the faults that took.
    fn touch(bytes: usize) -> u64 {
        let before = minor_faults();
        let mut v = vec![0u8; bytes];
        for i in (0..bytes).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        drop(v);
        minor_faults() - before
    }

    #[test]
    fn a_large_block_freed_and_taken_again_is_not_faulted_in_again() {
        assert!(keep_freed_heap(), "glibc takes both settings");
        let bytes = 40 << 20; // 10,240 pages
        let pages = (bytes / 4096) as u64;
        let first = touch(bytes);
        let again: Vec<u64> = (0..3).map(|_| touch(bytes)).collect();
        assert!(
            first >= pages / 2,
            "the first block is new memory: {first} faults for {pages} pages"
        );
        for faults in again {
            assert!(
                faults < pages / 20,
                "the freed block is reused, not mapped again: {faults} faults for {pages} \
                 pages (first time {first})"
            );
        }
    }
}
