//! The `--split` argument of the evaluation binaries.

use sacnav_sim::home::Split;

/// A split named on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SplitArg {
    /// The fixed test homes.
    Test,
    /// Validation homes.
    Validation,
    /// Training homes.
    Train,
}

impl From<SplitArg> for Split {
    fn from(a: SplitArg) -> Split {
        match a {
            SplitArg::Test => Split::Test,
            SplitArg::Validation => Split::Validation,
            SplitArg::Train => Split::Train,
        }
    }
}
