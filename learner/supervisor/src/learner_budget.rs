//! What a learner may spend before it ends its run: updates, environment steps, or both.

use std::ffi::OsString;

/// The learner's budget: the run ends when it has made `updates` updates in all, or when the
/// replay has stored `env_steps` environment steps in all, whichever comes first (`None`:
/// no such limit). With neither set the learner trains until stopped. A study file's
/// `[budget]` reads as one (`updates = N` or `env_steps = N`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerBudget {
    /// Updates in all (a resumed learner counts those of its checkpoint).
    #[serde(default)]
    pub updates: Option<u64>,
    /// Environment steps stored by the replay in all.
    #[serde(default)]
    pub env_steps: Option<u64>,
}

impl LearnerBudget {
    /// Whether any limit is set: then a learner that exits cleanly has spent it.
    pub fn is_set(&self) -> bool {
        self.updates.is_some() || self.env_steps.is_some()
    }

    /// The learner's options that carry the budget (`--updates N`, `--env-steps N`).
    pub fn learner_args(&self) -> Vec<OsString> {
        let mut args = Vec::new();
        if let Some(n) = self.updates {
            args.extend(["--updates".into(), n.to_string().into()]);
        }
        if let Some(n) = self.env_steps {
            args.extend(["--env-steps".into(), n.to_string().into()]);
        }
        args
    }

    /// Whether a learner that stopped after `updates` updates on a replay of `env_steps`
    /// stored steps has spent the budget (an unset budget is never spent).
    pub fn spent(&self, updates: u64, env_steps: u64) -> bool {
        self.updates.is_some_and(|n| updates >= n) || self.env_steps.is_some_and(|n| env_steps >= n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learner_gets_each_limit_set_and_spends_the_first_reached() {
        let none = LearnerBudget::default();
        assert!(!none.is_set() && none.learner_args().is_empty());
        assert!(!none.spent(u64::MAX, u64::MAX));
        let both = LearnerBudget {
            updates: Some(40),
            env_steps: Some(5000),
        };
        assert!(both.is_set());
        assert_eq!(
            both.learner_args(),
            ["--updates", "40", "--env-steps", "5000"].map(OsString::from)
        );
        assert!(!both.spent(39, 4999));
        assert!(both.spent(40, 0));
        assert!(both.spent(0, 5000));
        let steps = LearnerBudget {
            updates: None,
            env_steps: Some(10),
        };
        assert_eq!(
            steps.learner_args(),
            ["--env-steps", "10"].map(OsString::from)
        );
        assert!(!steps.spent(1_000_000, 9));
    }
}
