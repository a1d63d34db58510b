//! Where in an unroll the sampler may start a crop (`sampler.crop_starts`).

use std::fmt;

/// The steps of an unroll of `L` steps a crop of `T` may start at.
///
/// With [`CropStarts::Inside`] every crop lies inside its unroll: `L − T + 1` starts, so an
/// unroll's last step (where an episode succeeds or fails) is in one crop of them and a
/// middle step in `T`. With [`CropStarts::EveryStep`] a crop may start at each of the `L`
/// steps and is padded where the unroll ends first: every step from the `T`-th on is in `T`
/// crops, the last one included. Crops whose first `burn_in` steps would reach the unroll's
/// end are left out (they would train nothing).
///
/// ```
/// use sacnav_shared::CropStarts;
///
/// assert_eq!(CropStarts::Inside.positions(100, 20, 0), 81);
/// assert_eq!(CropStarts::EveryStep.positions(100, 20, 0), 100);
/// // With 5 steps of burn-in a crop must start 5 steps before the end or earlier.
/// assert_eq!(CropStarts::EveryStep.positions(100, 25, 5), 95);
/// // An unroll shorter than a crop has one position inside it.
/// assert_eq!(CropStarts::Inside.positions(7, 20, 0), 1);
/// assert_eq!(CropStarts::EveryStep.positions(7, 20, 0), 7);
/// assert_eq!("every_step".parse::<CropStarts>(), Ok(CropStarts::EveryStep));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CropStarts {
    /// Crops lie inside their unroll (one padded crop when the unroll is shorter than `T`).
    #[default]
    Inside,
    /// A crop may start at every step; one that reaches past the unroll's end is padded.
    EveryStep,
}

impl CropStarts {
    /// The name in the config file.
    pub fn name(self) -> &'static str {
        match self {
            Self::Inside => "inside",
            Self::EveryStep => "every_step",
        }
    }

    /// Crop starts in an unroll of `len` steps for crops of `t` steps whose first `burn_in`
    /// only warm up the LSTM (at least 1).
    pub fn positions(self, len: u32, t: u32, burn_in: u32) -> u32 {
        match self {
            Self::Inside if len >= t => len - t + 1,
            Self::Inside => 1,
            Self::EveryStep => len.saturating_sub(burn_in).max(1),
        }
    }
}

impl fmt::Display for CropStarts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for CropStarts {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "inside" => Ok(Self::Inside),
            "every_step" => Ok(Self::EveryStep),
            _ => Err("must be \"inside\" or \"every_step\"".to_string()),
        }
    }
}
