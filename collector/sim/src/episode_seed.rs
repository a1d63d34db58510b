//! The seed each episode of a collector's stream is reset with.

/// The reset seed of episode `episode_id` of collector `collector_id`.
pub fn episode_seed(collector_id: u32, episode_id: u64) -> u64 {
    let mut rng = sacnav_shared::SplitMix64::new(episode_id ^ (u64::from(collector_id) << 48));
    rng.next_u64()
}
