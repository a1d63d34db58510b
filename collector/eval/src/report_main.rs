//! `sacnav-report`: the report of a training run (what `scripts/train.sh` leaves in
//! `DIR/report/`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use sacnav_eval::{
    HeldOutPoint, PeerCurve, ProgressSample, SplitArg, append_json_line, final_evaluation,
    register_plot_font, threads_or_every_core, write_peer_curves_png, write_report,
};
use sacnav_shared::{Config, EventFile, ProcessLog, RunDir};
use sacnav_sim::home::Split;

/// The report of a training run: progress samples and held-out evaluations while it trains,
/// the final evaluation of the learned policy next to the baselines, the learning curve and
/// a page that shows them. Every file goes to DIR/report/.
#[derive(Debug, Parser)]
#[command(name = "sacnav-report", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Append one sample of the run's progress (the replay's frames and the collectors'
    /// recent success and return, the learner's updates) to report/progress.jsonl, and the
    /// collectors' figures to the report's TensorBoard event file.
    Sample {
        /// Run directory.
        #[arg(long)]
        dir: PathBuf,
    },
    /// Evaluate the newest complete checkpoint on the held-out episode set and append the
    /// result to report/heldout.jsonl and the report's TensorBoard event file (the launcher's
    /// status line shows the newest); a checkpoint that scores better than every earlier one
    /// (SR, then SPL) is kept as report/best/ckpt-<updates>.
    Heldout(EvalArgs),
    /// Evaluate the learned policy (the best held-out checkpoint, report/best/, else the
    /// newest; the newest too as learned-last when it is another) and the baselines (random,
    /// roomba, tgt, oracle) on the same episodes: report/final.json, report/final.md and
    /// pictures and videos of the learned policy's episodes in report/episodes/.
    Final {
        #[command(flatten)]
        eval: EvalArgs,
        /// Episodes of the learned policy drawn.
        #[arg(long, default_value_t = 12)]
        pictures: usize,
        /// Videos of the learned policy's first N episodes (animated GIFs, see `sacnav-eval
        /// --video`).
        #[arg(long, value_name = "N", default_value_t = 4)]
        videos: usize,
    },
    /// Draw report/curve.png and write report/index.md from what is there.
    Build {
        /// Run directory.
        #[arg(long)]
        dir: PathBuf,
    },
    /// Draw learners side by side: held-out SR and SPL against training minutes and against
    /// environment steps, one curve per LABEL=FILE (a peer's results.jsonl from tests/peer/,
    /// or a training run's report/heldout.jsonl), and print each curve's best and last
    /// points as a Markdown table.
    Peers {
        /// The PNG to write.
        #[arg(long)]
        out: PathBuf,
        /// The curves, LABEL=FILE, in legend order.
        #[arg(required = true, value_name = "LABEL=FILE")]
        curves: Vec<String>,
    },
    /// Check that a font for the plots is found (the report needs one).
    CheckFont,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// Run directory.
    #[arg(long)]
    dir: PathBuf,
    /// Split of the episodes: validation (the held-out homes for choosing checkpoints),
    /// test (the fixed test homes) or train.
    #[arg(long, value_enum)]
    split: Option<SplitArg>,
    /// Episodes per floor of the split.
    #[arg(long, default_value_t = 10)]
    episodes_per_floor: usize,
    /// Worker threads (default: every core).
    #[arg(long)]
    threads: Option<usize>,
    /// Config file (default: the run's config.toml, which the replay writes).
    #[arg(long)]
    config: Option<PathBuf>,
}

impl EvalArgs {
    fn setup(&self, default_split: Split) -> anyhow::Result<(RunDir, Config, Split, usize)> {
        let run = RunDir::new(&self.dir);
        let path = run.config_or(self.config.clone());
        let config = Config::load(path.as_deref())?;
        let threads = threads_or_every_core(self.threads);
        let split = self.split.map_or(default_split, Split::from);
        Ok((run, config, split, threads))
    }
}

fn main() -> ExitCode {
    // Everything the process creates is its user's alone (files 0600, folders 0700).
    sacnav_shared::owner_only();
    let cli = Cli::parse();
    ProcessLog::new("report").run(|| command(cli))
}

fn command(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sample { dir } => {
            let run = RunDir::new(dir);
            let sample = ProgressSample::take(&run)?;
            append_json_line(&run.progress_file(), &sample)?;
            EventFile::open(&run.report_events())?
                .write_scalars(sample.updates, &sample.scalars())?;
        }
        Command::Heldout(a) => {
            let (run, config, split, threads) = a.setup(Split::Validation)?;
            let start = Instant::now();
            let mut point =
                HeldOutPoint::evaluate(&run, &config, split, a.episodes_per_floor, threads)?;
            let best = point.keep_if_best(&run)?;
            append_json_line(&run.heldout_file(), &point)?;
            EventFile::open(&run.report_events())?
                .write_scalars(point.updates, &point.scalars())?;
            println!(
                "held-out ({}): update {}, SR {:.3}, SPL {:.3} on {} episodes in {:.1} s{}",
                split.name(),
                point.updates,
                point.sr,
                point.spl,
                point.report.episodes,
                start.elapsed().as_secs_f64(),
                if best { "; the best so far, kept" } else { "" }
            );
        }
        Command::Final {
            eval,
            pictures,
            videos,
        } => {
            let (run, config, split, threads) = eval.setup(Split::Test)?;
            let start = Instant::now();
            let report = final_evaluation(
                &run,
                &config,
                split,
                eval.episodes_per_floor,
                threads,
                pictures,
                videos,
            )
            .context("the final evaluation")?;
            println!("{}", report.markdown());
            tracing::info!(
                "final evaluation: {} policies in {:.1} s; {}",
                report.reports.len(),
                start.elapsed().as_secs_f64(),
                run.final_json().display()
            );
        }
        Command::Build { dir } => {
            let run = RunDir::new(dir);
            let summary = write_report(&run)?;
            println!(
                "{}: {} progress samples, {} held-out evaluations, {} policies in the final table, {} episode pictures, {} video{}{}",
                run.report_index().display(),
                summary.progress_samples,
                summary.held_out_points,
                summary.final_policies,
                summary.pictures,
                summary.videos,
                if summary.videos == 1 { "" } else { "s" },
                match summary.raters {
                    0 => String::new(),
                    1 => ", 1 rater".to_string(),
                    n => format!(", {n} raters"),
                }
            );
        }
        Command::Peers { out, curves } => {
            let curves = curves
                .iter()
                .map(|spec| PeerCurve::from_spec(spec))
                .collect::<Result<Vec<_>, _>>()?;
            write_peer_curves_png(&curves, &out)?;
            println!(
                "| learner | points | best SR (minutes, steps) | last SR / SPL (minutes, steps) |"
            );
            println!("|---|---|---|---|");
            for c in &curves {
                let best = c
                    .points
                    .iter()
                    .copied()
                    .reduce(|a, b| if b.sr > a.sr { b } else { a });
                let last = c.points.last();
                if let (Some(b), Some(l)) = (best, last) {
                    println!(
                        "| {} | {} | {:.3} ({:.1}, {}) | {:.3} / {:.3} ({:.1}, {}) |",
                        c.label,
                        c.points.len(),
                        b.sr,
                        b.minutes,
                        b.env_steps,
                        l.sr,
                        l.spl,
                        l.minutes,
                        l.env_steps
                    );
                }
            }
            tracing::info!("wrote {}", out.display());
        }
        Command::CheckFont => {
            let font = register_plot_font()?;
            println!("plots are labelled with {}", font.display());
        }
    }
    Ok(())
}
