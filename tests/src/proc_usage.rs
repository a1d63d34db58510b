//! What a running process has used so far: CPU time and resident memory, from `/proc`.

use std::time::Duration;

/// CPU time and resident memory of one process at one moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProcUsage {
    /// User plus system CPU time since the process started.
    pub cpu: Duration,
    /// Resident set size in bytes.
    pub rss_bytes: u64,
}

impl ProcUsage {
    /// Reads `/proc/PID/stat` and `/proc/PID/status`; `None` when the process is gone.
    pub fn of(pid: i32) -> Option<Self> {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        // The command name (field 2) is in parentheses and may hold spaces: count from after it.
        let fields: Vec<&str> = stat
            .get(stat.rfind(')')? + 1..)?
            .split_whitespace()
            .collect();
        // Fields 14 and 15 (utime, stime) of proc(5), counted from field 3 here.
        let ticks: u64 =
            fields.get(11)?.parse::<u64>().ok()? + fields.get(12)?.parse::<u64>().ok()?;
        // SAFETY: sysconf has no memory-safety preconditions.
        let per_s = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
        let per_s = u64::try_from(per_s).ok().filter(|&t| t > 0)?;
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
        let rss_kib: u64 = status
            .lines()
            .find_map(|l| l.strip_prefix("VmRSS:"))?
            .trim()
            .trim_end_matches("kB")
            .trim()
            .parse()
            .ok()?;
        Some(Self {
            cpu: Duration::from_secs_f64(ticks as f64 / per_s as f64),
            rss_bytes: rss_kib * 1024,
        })
    }
}
