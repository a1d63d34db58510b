//! Copying frames into the shards with streaming (non-temporal) stores.
//!
//! Shard slots are written once and read later by another process, usually long after they
//! left the cache. Ordinary stores first read each destination line from memory (read for
//! ownership); streaming stores skip that read, which saves a third of the memory traffic of
//! ingest. They are weakly ordered, so [`store_fence`] must separate them from the seqlock
//! stores that publish or retire a slot.

/// Copies `len` bytes from `src` to `dst`, with streaming stores where the CPU has AVX2 and
/// `dst` is 32-byte aligned.
///
/// # Safety
/// `src` must be valid for `len` reads, `dst` for `len` writes, and they must not overlap.
pub(crate) unsafe fn copy_streaming(dst: *mut u8, src: *const u8, len: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if (dst as usize).is_multiple_of(32) && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 is present (checked above); the caller's contract covers the ranges.
            unsafe { stream_avx2(dst, src, len) };
            return;
        }
    }
    // SAFETY: the caller's contract.
    unsafe { std::ptr::copy_nonoverlapping(src, dst, len) };
}

/// Orders every earlier store, streaming ones included, before every later store.
pub(crate) fn store_fence() {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: sfence has no preconditions; SSE is part of the x86-64 baseline.
        unsafe { std::arch::x86_64::_mm_sfence() };
    }
    std::sync::atomic::fence(std::sync::atomic::Ordering::SeqCst);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn stream_avx2(dst: *mut u8, src: *const u8, len: usize) {
    use std::arch::x86_64::{__m256i, _mm256_loadu_si256, _mm256_stream_si256};
    let mut i = 0;
    // SAFETY: in the whole block, i + 32 * k <= len for every access, `dst + i` stays 32-byte
    // aligned because `dst` is and i advances in multiples of 32, and the caller guarantees
    // both ranges are valid and disjoint.
    unsafe {
        while i + 128 <= len {
            let a = _mm256_loadu_si256(src.add(i).cast::<__m256i>());
            let b = _mm256_loadu_si256(src.add(i + 32).cast::<__m256i>());
            let c = _mm256_loadu_si256(src.add(i + 64).cast::<__m256i>());
            let d = _mm256_loadu_si256(src.add(i + 96).cast::<__m256i>());
            _mm256_stream_si256(dst.add(i).cast::<__m256i>(), a);
            _mm256_stream_si256(dst.add(i + 32).cast::<__m256i>(), b);
            _mm256_stream_si256(dst.add(i + 64).cast::<__m256i>(), c);
            _mm256_stream_si256(dst.add(i + 96).cast::<__m256i>(), d);
            i += 128;
        }
        while i + 32 <= len {
            let a = _mm256_loadu_si256(src.add(i).cast::<__m256i>());
            _mm256_stream_si256(dst.add(i).cast::<__m256i>(), a);
            i += 32;
        }
        if i < len {
            std::ptr::copy_nonoverlapping(src.add(i), dst.add(i), len - i);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_every_byte_at_every_length_and_alignment() {
        let src: Vec<u8> = (0..5000u32).map(|i| (i * 7 + 3) as u8).collect();
        let mut storage = vec![0u64; 800];
        let dst: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
        for (offset, len) in [
            (0, 0),
            (0, 31),
            (0, 32),
            (0, 4000),
            (32, 4097),
            (8, 1000),
            (3, 129),
        ] {
            dst.fill(0xEE);
            // SAFETY: both ranges are in bounds and disjoint.
            unsafe { copy_streaming(dst.as_mut_ptr().add(offset), src.as_ptr().add(5), len) };
            store_fence();
            assert_eq!(
                &dst[offset..offset + len],
                &src[5..5 + len],
                "offset {offset} len {len}"
            );
            assert!(dst[offset + len..].iter().all(|&b| b == 0xEE));
        }
    }
}
