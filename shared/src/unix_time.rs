//! The wall clock as the run's records stamp it.

/// Seconds since the Unix epoch (0 on a clock set before it).
pub fn now_unix_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}
