//! The range of one action component and the affine map between it and the policy's [−1, 1].

/// One action component's range in the environment's units (m/s, rad/s, N·m, …): a policy
/// acts in [−1, 1], which [`ActionBound::to_env`] maps onto `[low, high]` end to end, and
/// [`ActionBound::normalize`] maps a stored action back. The two are inverses on the range, so
/// the learner's critics see exactly the actions the actor chose, also where the range is not
/// symmetric (a robot that reverses slower than it drives forward).
///
/// ```
/// use sacnav_shared::ActionBound;
///
/// let linear = ActionBound::new(-0.1, 0.5);
/// assert_eq!(linear.to_env(-1.0), -0.1);
/// assert_eq!(linear.to_env(1.0), 0.5);
/// assert!((linear.normalize(linear.to_env(0.3)) - 0.3).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionBound {
    /// Smallest value (the policy's −1).
    pub low: f32,
    /// Largest value (the policy's +1).
    pub high: f32,
}

impl ActionBound {
    /// The range `[low, high]`.
    pub const fn new(low: f32, high: f32) -> Self {
        Self { low, high }
    }

    /// The range `[−limit, limit]`.
    pub const fn symmetric(limit: f32) -> Self {
        Self {
            low: -limit,
            high: limit,
        }
    }

    /// Whether both ends are finite and `low < high`.
    pub fn is_valid(self) -> bool {
        self.low.is_finite() && self.high.is_finite() && self.low < self.high
    }

    /// The value in the environment's units of policy action `a` (clamped to [−1, 1]; a
    /// non-finite `a` gives the middle of the range).
    pub fn to_env(self, a: f32) -> f32 {
        let a = if a.is_finite() {
            a.clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let mid = 0.5 * (self.low + self.high);
        let half = 0.5 * (self.high - self.low);
        (mid + half * a).clamp(self.low, self.high)
    }

    /// The policy action in [−1, 1] of value `v` (clamped to the range first; 0 for a range of
    /// zero width or a non-finite `v`).
    pub fn normalize(self, v: f32) -> f32 {
        let half = 0.5 * (self.high - self.low);
        if !v.is_finite() || half <= 0.0 {
            return 0.0;
        }
        let mid = 0.5 * (self.low + self.high);
        ((v.clamp(self.low, self.high) - mid) / half).clamp(-1.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_and_middle_of_an_asymmetric_range() {
        let b = ActionBound::new(-0.1, 0.5);
        assert_eq!(b.to_env(-1.0).to_bits(), (-0.1f32).to_bits());
        assert_eq!(b.to_env(1.0).to_bits(), 0.5f32.to_bits());
        assert!((b.to_env(0.0) - 0.2).abs() < 1e-7);
        assert_eq!(b.normalize(-0.1), -1.0);
        assert_eq!(b.normalize(0.5), 1.0);
        // Outside the range clamps to its ends, both ways.
        assert_eq!(b.to_env(-3.0).to_bits(), (-0.1f32).to_bits());
        assert_eq!(b.normalize(-0.4), -1.0);
        assert_eq!(b.normalize(9.0), 1.0);
    }

    #[test]
    fn the_round_trip_holds_over_the_whole_range() {
        for b in [
            ActionBound::new(-0.1, 0.5),
            ActionBound::symmetric(1.5),
            ActionBound::new(0.0, 3.0),
        ] {
            for i in 0..=2000 {
                let a = -1.0 + i as f32 / 1000.0;
                let v = b.to_env(a);
                assert!(v >= b.low && v <= b.high, "{b:?}: {a} -> {v}");
                let back = b.normalize(v);
                assert!((back - a).abs() < 2e-6, "{b:?}: {a} -> {v} -> {back}");
            }
        }
    }

    #[test]
    fn degenerate_input_gives_no_nan() {
        let flat = ActionBound::new(0.0, 0.0);
        assert!(!flat.is_valid());
        assert_eq!(flat.normalize(0.0), 0.0);
        assert_eq!(flat.to_env(0.7), 0.0);
        let b = ActionBound::symmetric(2.0);
        assert_eq!(b.to_env(f32::NAN), 0.0);
        assert_eq!(b.normalize(f32::INFINITY), 0.0);
    }
}
