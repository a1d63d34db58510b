//! How fast one session takes steps: a token bucket against key storms.

use std::time::Instant;

/// A token bucket: up to `burst` steps at once, then `per_second` steps a second. A key
/// held down in a browser repeats about 30 times a second and a stuck one without end; a
/// person needs a few steps a second.
#[derive(Debug, Clone)]
pub struct KeyRate {
    per_second: f64,
    burst: f64,
    tokens: f64,
    last: Instant,
}

impl KeyRate {
    /// A bucket that refills at `per_second` and holds `burst` (both at least 1).
    pub fn new(per_second: f64, burst: f64) -> Self {
        let burst = burst.max(1.0);
        Self {
            per_second: per_second.max(1.0),
            burst,
            tokens: burst,
            last: Instant::now(),
        }
    }

    /// Takes one step's token at `now`; `false` when the bucket is empty (the step is
    /// refused, nothing is taken).
    pub fn take(&mut self, now: Instant) -> bool {
        let elapsed = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + elapsed * self.per_second).min(self.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }

    /// Steps a second it allows.
    pub fn per_second(&self) -> f64 {
        self.per_second
    }
}
