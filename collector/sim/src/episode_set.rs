//! The fixed, seeded episode sets of the splits.

use sacnav_shared::HomeConfig;
use serde::{Deserialize, Serialize};

use crate::home::{Split, generate_home, test_seeds};

/// Homes of a split's evaluation set: until they hold this many floors (as the paper's
/// 12 test floors).
const EVAL_FLOORS: usize = Split::TEST_FLOORS;

/// One evaluation episode: where, and the seed of its goal and start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// Position in the set.
    pub index: usize,
    /// Home seed.
    pub home: u64,
    /// Floor of the home.
    pub floor: u32,
    /// Seed of the goal class and start pose.
    pub seed: u64,
}

/// The episode set of `split`: `per_floor` episodes on each floor of its evaluation homes
/// (the fixed test homes for `Test`; for the others, the first homes of their seed range that
/// hold 12 floors).
pub fn episode_set(split: Split, per_floor: usize, config: &HomeConfig) -> Vec<EpisodeSpec> {
    let homes = match split {
        Split::Test => test_seeds(config),
        Split::Train | Split::Validation => {
            let first = if split == Split::Train {
                0
            } else {
                Split::TRAIN_END
            };
            let mut seeds = Vec::new();
            let mut floors = 0;
            let mut seed = first;
            while floors < EVAL_FLOORS {
                floors += generate_home(seed, config).floors.len();
                seeds.push(seed);
                seed += 1;
            }
            seeds
        }
    };
    let mut set = Vec::new();
    for home in homes {
        let floors = generate_home(home, config).floors.len() as u32;
        for floor in 0..floors {
            for k in 0..per_floor {
                let seed = home
                    .wrapping_mul(0x9E37_79B9)
                    .wrapping_add(u64::from(floor) << 32)
                    .wrapping_add(k as u64);
                set.push(EpisodeSpec {
                    index: set.len(),
                    home,
                    floor,
                    seed,
                });
            }
        }
    }
    set
}
