//! The store's counters.

/// The store's counters, as the writer last published them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StoreCounters {
    /// Frames in live (committed, not evicted) unrolls.
    pub live_frames: u64,
    /// Live unrolls.
    pub live_unrolls: u64,
    /// Unrolls committed over the store's life.
    pub committed_unrolls: u64,
    /// Frames committed over the store's life.
    pub committed_frames: u64,
    /// Unrolls evicted over the store's life.
    pub evicted_unrolls: u64,
}
