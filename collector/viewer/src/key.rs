//! The rater's keys: `W`, `A` and `D` as the paper's human raters drove.

use sacnav_shared::SimConfig;
use serde::{Deserialize, Serialize};

/// One key press of a person driving: a discrete twist at the robot's limits for one control
/// period.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Key {
    /// `W`: forward at the fastest forward speed, no turn.
    #[serde(rename = "w")]
    Forward,
    /// `A`: turn left (counter-clockwise) at the fastest turn, in place.
    #[serde(rename = "a")]
    Left,
    /// `D`: turn right at the fastest turn, in place.
    #[serde(rename = "d")]
    Right,
}

impl Key {
    /// Every key, in the order `W`, `A`, `D`.
    pub const ALL: [Key; 3] = [Key::Forward, Key::Left, Key::Right];

    /// The key named `name` (`w`, `a` or `d`, either case).
    pub fn from_name(name: &str) -> Option<Key> {
        match name {
            "w" | "W" => Some(Key::Forward),
            "a" | "A" => Some(Key::Left),
            "d" | "D" => Some(Key::Right),
            _ => None,
        }
    }

    /// Its name: `w`, `a` or `d`.
    pub fn name(self) -> &'static str {
        match self {
            Key::Forward => "w",
            Key::Left => "a",
            Key::Right => "d",
        }
    }

    /// The twist it applies, `[linear m/s, angular rad/s]`, at `config`'s limits.
    pub fn action(self, config: &SimConfig) -> [f32; 2] {
        match self {
            Key::Forward => [config.max_linear, 0.0],
            Key::Left => [0.0, config.max_angular],
            Key::Right => [0.0, -config.max_angular],
        }
    }

    /// The key a person would press to follow the twist `action`: a turn when the heading it
    /// asks for over one control period is more than half a key's turn away, else forward.
    /// A test drives an episode through the viewer with it, following the oracle.
    pub fn following(action: [f32; 2], config: &SimConfig) -> Key {
        let turn = action[1] * config.control_period_s;
        let half_key_turn = 0.5 * config.max_angular * config.control_period_s;
        if turn > half_key_turn {
            Key::Left
        } else if turn < -half_key_turn {
            Key::Right
        } else {
            Key::Forward
        }
    }
}
