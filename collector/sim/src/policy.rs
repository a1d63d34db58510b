//! Scripted policies for collecting without a learner.

use sacnav_shared::{SimConfig, SplitMix64};

use crate::observation::Observation;

/// A policy that maps observations to twists.
pub trait Policy {
    /// The twist (linear m/s, angular rad/s) for `obs`.
    fn act(&mut self, obs: &Observation) -> [f32; 2];
}

/// Uniformly random twists within the robot's limits.
#[derive(Debug, Clone)]
pub struct RandomPolicy {
    rng: SplitMix64,
    limits: (f32, f32, f32),
}

impl RandomPolicy {
    /// A seeded random policy for `config`'s limits.
    pub fn new(seed: u64, config: &SimConfig) -> Self {
        Self {
            rng: SplitMix64::new(seed),
            limits: (config.max_reverse, config.max_linear, config.max_angular),
        }
    }
}

impl Policy for RandomPolicy {
    fn act(&mut self, _obs: &Observation) -> [f32; 2] {
        let (rev, fwd, ang) = self.limits;
        [
            -rev + (rev + fwd) * self.rng.unit_f32(),
            ang * (2.0 * self.rng.unit_f32() - 1.0),
        ]
    }
}

/// The Roomba baseline's exploration: drive straight until a collision, then turn in a random
/// direction until the way ahead is free, then straight again.
#[derive(Debug, Clone)]
pub struct RoombaPolicy {
    rng: SplitMix64,
    speed: f32,
    turn: f32,
    turning: Option<(f32, u32)>,
}

/// Free distance ahead (m) the Roomba wants before driving on.
const ROOMBA_CLEARANCE: f32 = 0.6;

impl RoombaPolicy {
    /// A seeded Roomba policy for `config`'s limits.
    pub fn new(seed: u64, config: &SimConfig) -> Self {
        Self {
            rng: SplitMix64::new(seed),
            speed: config.max_linear,
            turn: config.max_angular,
            turning: None,
        }
    }
}

impl Policy for RoombaPolicy {
    fn act(&mut self, obs: &Observation) -> [f32; 2] {
        if obs.collided && self.turning.is_none() {
            // Turn a random way for a random while (at least a sixth of a turn's worth of
            // steps), then on until the way ahead is clear.
            let dir = if self.rng.below(2) == 0 { 1.0 } else { -1.0 };
            let steps = 2 + self.rng.below(6) as u32;
            self.turning = Some((dir * self.turn, steps));
        }
        if let Some((w, left)) = self.turning {
            if left == 0 && obs.front_clearance() > ROOMBA_CLEARANCE {
                self.turning = None;
            } else {
                self.turning = Some((w, left.saturating_sub(1)));
                return [0.0, w];
            }
        }
        [self.speed, 0.0]
    }
}
