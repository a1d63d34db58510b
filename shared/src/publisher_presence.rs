//! When a discovered collector's frame service counts as gone: the rule the replay and the
//! bridge's export share.

use std::time::{Duration, Instant};

/// Whether the collector of a discovered frame service is still there. A stream is gone once
/// the publisher it had has left, or when none came within [`PublisherPresence::GRACE`] of its
/// discovery (a service left behind by a dead collector that was not cleaned up yet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PublisherPresence {
    seen: bool,
    discovered: Instant,
}

impl PublisherPresence {
    /// How long a discovered service may stay without a publisher.
    pub const GRACE: Duration = Duration::from_secs(2);

    /// A service discovered at `now`.
    pub fn new(now: Instant) -> Self {
        Self {
            seen: false,
            discovered: now,
        }
    }

    /// Takes the service's publisher count at `now`; true when the stream is gone.
    pub fn is_gone(&mut self, publishers: usize, now: Instant) -> bool {
        if publishers > 0 {
            self.seen = true;
            return false;
        }
        self.seen || now.duration_since(self.discovered) > Self::GRACE
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stream_is_gone_when_its_publisher_left_or_never_came() {
        let t = Instant::now();
        let mut p = PublisherPresence::new(t);
        assert!(
            !p.is_gone(0, t + Duration::from_secs(1)),
            "within the grace"
        );
        assert!(!p.is_gone(1, t + Duration::from_secs(3)));
        assert!(
            p.is_gone(0, t + Duration::from_secs(3)),
            "its publisher left"
        );
        let mut never = PublisherPresence::new(t);
        assert!(never.is_gone(0, t + PublisherPresence::GRACE + Duration::from_millis(1)));
    }
}
