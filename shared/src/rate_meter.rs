//! Frames per second between two status periods.

use std::time::Instant;

/// Measures frames/s and GB/s from one status period to the next.
#[derive(Debug, Clone, Copy)]
pub struct RateMeter {
    then: Instant,
    frames_then: u64,
    frame_bytes: usize,
}

impl RateMeter {
    /// Starts at `now` with no frames, for frames of `frame_bytes` bytes.
    pub fn new(now: Instant, frame_bytes: usize) -> Self {
        Self {
            then: now,
            frames_then: 0,
            frame_bytes,
        }
    }

    /// (frames/s, GB/s) since the last call, `frames` being the count at `now`.
    pub fn tick(&mut self, frames: u64, now: Instant) -> (f64, f64) {
        let dt = now.duration_since(self.then).as_secs_f64().max(1e-9);
        let df = frames.saturating_sub(self.frames_then) as f64;
        self.then = now;
        self.frames_then = frames;
        (df / dt, df * self.frame_bytes as f64 / dt / 1e9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn rates_count_only_the_frames_since_the_last_tick() {
        let t = Instant::now();
        let mut m = RateMeter::new(t, 1_000_000);
        let (fps, gbps) = m.tick(500, t + Duration::from_millis(500));
        assert!((fps - 1000.0).abs() < 1e-6 && (gbps - 1.0).abs() < 1e-9);
        let (fps, _) = m.tick(600, t + Duration::from_secs(1));
        assert!((fps - 200.0).abs() < 1e-6);
    }
}
