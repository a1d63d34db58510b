//! How a viewer is set up: its episodes, its sessions' limits.

use std::time::Duration;

use sacnav_eval::SplitArg;
use sacnav_shared::CollisionMode;

/// The choices a viewer starts with.
#[derive(Debug, Clone, PartialEq)]
pub struct ViewerOptions {
    /// The split episodes come from (default the test homes).
    pub split: SplitArg,
    /// The collision mode (default stuck).
    pub mode: CollisionMode,
    /// Episodes a floor in the set, as `sacnav-eval --episodes-per-floor` (default 10, the
    /// set the policies are scored on).
    pub episodes_per_floor: usize,
    /// Episodes a home in the raters' set: the first of each home in the set (default 1, as
    /// the paper's raters drove).
    pub per_home: usize,
    /// How long a session waits for its next request before it closes (default 120 s): a tab
    /// closed without a word frees its episode after this.
    pub idle: Duration,
    /// Steps a second one session takes at most (default 20); keys beyond are refused.
    pub steps_per_second: f64,
    /// Sessions open at once at most (default 8): each has its own renderer and thread.
    pub max_sessions: usize,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        Self {
            split: SplitArg::Test,
            mode: CollisionMode::Stuck,
            episodes_per_floor: 10,
            per_home: 1,
            idle: Duration::from_secs(120),
            steps_per_second: 20.0,
            max_sessions: 8,
        }
    }
}
