//! The classic pendulum swing-up, with the dynamics, limits, reward and episode length of
//! Gym's `Pendulum-v1`: the reference task on which the SAC implementation is checked.

use sacnav_shared::SplitMix64;

/// Gravity, m/s².
const G: f32 = 10.0;
/// Mass, kg.
const M: f32 = 1.0;
/// Length, m.
const L: f32 = 1.0;
/// Time step, s.
const DT: f32 = 0.05;
/// Largest angular speed, rad/s.
pub const MAX_SPEED: f32 = 8.0;
/// Largest torque, N·m.
pub const MAX_TORQUE: f32 = 2.0;
/// Steps per episode (then it is truncated).
pub const EPISODE_STEPS: u32 = 200;
/// Floats of the observation: cos θ, sin θ, θ̇.
pub const OBS_DIM: usize = 3;

/// One step's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PendulumStep {
    /// Reward of the step: −(θ² + 0.1 θ̇² + 0.001 u²), θ normalised to [−π, π).
    pub reward: f32,
    /// The episode reached [`EPISODE_STEPS`] (never terminal: the task has no end state).
    pub truncated: bool,
}

/// A pendulum: θ = 0 is upright; the start is uniform in θ ∈ [−π, π], θ̇ ∈ [−1, 1].
#[derive(Debug, Clone)]
pub struct Pendulum {
    theta: f32,
    theta_dot: f32,
    steps: u32,
    rng: SplitMix64,
}

impl Pendulum {
    /// A pendulum whose episode starts are drawn from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut p = Self {
            theta: 0.0,
            theta_dot: 0.0,
            steps: 0,
            rng: SplitMix64::new(seed),
        };
        p.reset();
        p
    }

    /// Starts a new episode.
    pub fn reset(&mut self) {
        self.theta = (self.rng.unit_f32() * 2.0 - 1.0) * std::f32::consts::PI;
        self.theta_dot = self.rng.unit_f32() * 2.0 - 1.0;
        self.steps = 0;
    }

    /// The observation (cos θ, sin θ, θ̇).
    pub fn observation(&self) -> [f32; OBS_DIM] {
        [self.theta.cos(), self.theta.sin(), self.theta_dot]
    }

    /// Steps taken in this episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Applies `torque` (clipped to ±[`MAX_TORQUE`]) for one time step.
    pub fn step(&mut self, torque: f32) -> PendulumStep {
        let u = if torque.is_finite() {
            torque.clamp(-MAX_TORQUE, MAX_TORQUE)
        } else {
            0.0
        };
        let th = angle_normalize(self.theta);
        let reward = -(th * th + 0.1 * self.theta_dot * self.theta_dot + 0.001 * u * u);
        let new_dot =
            self.theta_dot + (3.0 * G / (2.0 * L) * self.theta.sin() + 3.0 / (M * L * L) * u) * DT;
        self.theta_dot = new_dot.clamp(-MAX_SPEED, MAX_SPEED);
        self.theta += self.theta_dot * DT;
        self.steps += 1;
        PendulumStep {
            reward,
            truncated: self.steps >= EPISODE_STEPS,
        }
    }
}

/// `x` wrapped into [−π, π).
fn angle_normalize(x: f32) -> f32 {
    use std::f32::consts::PI;
    (x + PI).rem_euclid(2.0 * PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanging_still_scores_minus_pi_squared_and_upright_scores_zero() {
        let mut p = Pendulum::new(1);
        p.theta = std::f32::consts::PI;
        p.theta_dot = 0.0;
        let s = p.step(0.0);
        assert!(
            (s.reward + std::f32::consts::PI.powi(2)).abs() < 1e-4,
            "{s:?}"
        );
        p.theta = 0.0;
        p.theta_dot = 0.0;
        assert_eq!(p.step(0.0).reward, 0.0);
        // Upright and still is an equilibrium.
        assert_eq!(p.observation(), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn dynamics_match_the_reference_update() {
        let mut p = Pendulum::new(3);
        p.theta = 1.0;
        p.theta_dot = 0.5;
        p.step(1.5);
        let dot = 0.5 + (15.0 * 1.0f32.sin() + 3.0 * 1.5) * 0.05;
        assert!((p.theta_dot - dot).abs() < 1e-6);
        assert!((p.theta - (1.0 + dot * 0.05)).abs() < 1e-6);
        // Torque and speed limits.
        p.theta_dot = 7.9;
        p.step(100.0);
        assert_eq!(p.theta_dot, MAX_SPEED);
    }

    #[test]
    fn episodes_are_truncated_after_200_steps() {
        let mut p = Pendulum::new(5);
        for i in 1..=EPISODE_STEPS {
            assert_eq!(p.step(0.3).truncated, i == EPISODE_STEPS);
        }
        p.reset();
        assert_eq!(p.steps(), 0);
        let [c, s, d] = p.observation();
        assert!((c * c + s * s - 1.0).abs() < 1e-5 && (-1.0..=1.0).contains(&d));
    }
}
