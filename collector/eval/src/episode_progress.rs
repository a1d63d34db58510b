//! A progress bar of an evaluation's episodes, on a terminal only.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

/// Episodes done out of a total, their rate and the time left, drawn on standard error while
/// it is a terminal; where it is not (a log file, a pipe, a test) nothing is written.
#[derive(Debug)]
pub struct EpisodeProgress {
    bar: ProgressBar,
}

impl EpisodeProgress {
    /// A bar for `episodes` episodes of the policy called `label`.
    pub fn new(label: &str, episodes: usize) -> Self {
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr_with_hz(4)
        } else {
            ProgressDrawTarget::hidden()
        };
        let bar = ProgressBar::with_draw_target(Some(episodes as u64), target);
        // Short enough for an 80-column terminal: a longer line wraps and is redrawn badly.
        if let Ok(style) = ProgressStyle::with_template(
            "{prefix:>12} [{bar:20}] {pos}/{len} episodes, {rate}, {eta} left",
        ) {
            let style = style
                .with_key(
                    "rate",
                    |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.1}/s", state.per_sec());
                    },
                )
                .progress_chars("=> ");
            bar.set_style(style);
        }
        bar.set_prefix(label.to_owned());
        if !bar.is_hidden() {
            // Redrawn between episodes too, so that the elapsed time moves.
            bar.enable_steady_tick(Duration::from_millis(500));
        }
        Self { bar }
    }

    /// One more episode done.
    pub fn episode_done(&self) {
        self.bar.inc(1);
    }
}

impl Drop for EpisodeProgress {
    /// The bar is cleared from the terminal when its evaluation ends (or fails): what follows
    /// on it is the evaluation's own report.
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
