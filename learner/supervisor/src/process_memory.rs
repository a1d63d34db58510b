//! A process's memory as the kernel counts it (`/proc/PID/status`).

use serde::Serialize;

/// Resident and anonymous memory of one process, in KiB.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ProcessMemory {
    /// Resident memory (`VmRSS`): every page it touched, the store's shared ones included.
    pub rss_kib: u64,
    /// Anonymous resident memory (`RssAnon`): its heap and stacks, without shared pages.
    pub anon_kib: u64,
}

impl ProcessMemory {
    /// The memory of process `pid` now; `None` when it is gone or its status cannot be read.
    pub fn of(pid: u32) -> Option<Self> {
        let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        Some(Self::parse(&text))
    }

    /// The `VmRSS` and `RssAnon` fields of a `/proc/PID/status` text (0 where missing).
    pub fn parse(status: &str) -> Self {
        let field = |name: &str| {
            status
                .lines()
                .find_map(|l| l.strip_prefix(name))
                .and_then(|rest| rest.split_whitespace().next())
                .and_then(|n| n.parse().ok())
                .unwrap_or(0)
        };
        Self {
            rss_kib: field("VmRSS:"),
            anon_kib: field("RssAnon:"),
        }
    }

    /// Whether growing from `self` to `later` counts as a leak: resident memory grew by 10 %
    /// or more, or anonymous memory did and by at least 1 MiB (a few KiB of allocator noise on a
    /// small heap is not a leak). A first sample with no resident memory cannot be judged and
    /// counts as one.
    pub fn leaked_to(self, later: Self) -> bool {
        let grew_10_percent = |from: u64, to: u64| to * 10 >= from * 11;
        self.rss_kib == 0
            || grew_10_percent(self.rss_kib, later.rss_kib)
            || (grew_10_percent(self.anon_kib, later.anon_kib)
                && later.anon_kib.saturating_sub(self.anon_kib) >= 1024)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rss_kib: u64, anon_kib: u64) -> ProcessMemory {
        ProcessMemory { rss_kib, anon_kib }
    }

    #[test]
    fn the_status_fields_are_read_in_kib() {
        let text = "Name:\tsacnav-replay\nVmPeak:\t  900 kB\nVmRSS:\t  123456 kB\nRssAnon:\t    2800 kB\nRssFile:\t 10 kB\n";
        assert_eq!(ProcessMemory::parse(text), m(123_456, 2_800));
        assert_eq!(ProcessMemory::parse("Name:\tx\n"), m(0, 0));
        let me = ProcessMemory::of(std::process::id()).unwrap();
        assert!(me.rss_kib > 0 && me.anon_kib > 0, "{me:?}");
    }

    #[test]
    fn ten_percent_of_resident_or_of_anonymous_and_a_mib_is_a_leak() {
        assert!(!m(1000, 500).leaked_to(m(1099, 500)));
        assert!(m(1000, 500).leaked_to(m(1100, 500)));
        // Anonymous memory doubling by 600 KiB is noise; by 1 MiB it is a leak.
        assert!(!m(100_000, 600).leaked_to(m(100_000, 1200)));
        assert!(m(100_000, 1024).leaked_to(m(100_000, 2048)));
        // Growing 1 MiB but under 10 % is not.
        assert!(!m(100_000, 40_000).leaked_to(m(100_000, 41_100)));
        // Shrinking never is; an empty first sample always is.
        assert!(!m(2000, 2000).leaked_to(m(10, 10)));
        assert!(m(0, 0).leaked_to(m(0, 0)));
    }
}
