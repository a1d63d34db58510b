//! `sacnav-viewer`: watch and drive a run's episodes in the browser.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Parser;
use sacnav_eval::SplitArg;
use sacnav_shared::{CollisionMode, Config, ProcessLog, RunDir};
use sacnav_viewer::{Viewer, ViewerOptions, serve};

/// Watch a policy drive an episode step by step, or drive it yourself, in the browser.
///
/// Serves one page on 127.0.0.1 (its address is printed on standard output). Watch: pick a
/// baseline or one of the run's checkpoints and an episode of the split's set, then play,
/// pause or step it, with the camera view, goal mask, LiDAR scan and map of the episode
/// videos. Play: the paper's human rater setup — W forward, A turn left, D turn right, on the
/// camera view alone, through one episode a home with the policies' starts and step limit.
/// Each finished episode is scored by the rule and metrics of every policy and appended to
/// DIR/report/human/SPLIT-MODE/RATER.jsonl, with a report in `sacnav-eval --json`'s schema
/// (policy `human`) next to it; an unfinished one is not scored.
#[derive(Debug, Parser)]
#[command(name = "sacnav-viewer", version, about, long_about)]
struct Args {
    /// The run directory: its config.toml and checkpoints are read, people's episodes are
    /// kept in its report/human/.
    #[arg(long)]
    dir: PathBuf,
    /// Config file (TOML); default the run's config.toml, else the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Port on 127.0.0.1; 0 takes any free one.
    #[arg(long, default_value_t = 8765)]
    port: u16,
    /// Split the episodes come from: test, validation or train.
    #[arg(long, default_value = "test")]
    split: SplitArg,
    /// Collision mode: stuck or slide.
    #[arg(long, default_value = "stuck", value_parser = parse_mode)]
    mode: CollisionMode,
    /// Episodes a floor in the set (as `sacnav-eval`'s, so the indices are the same).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u16).range(1..=1000))]
    episodes_per_floor: u16,
    /// Episodes a home the raters drive (the first ones of each home).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=1000))]
    per_home: u16,
    /// Seconds a session waits for its next request before it closes (a closed tab's
    /// episode is free again after this).
    #[arg(long, default_value_t = 120, value_parser = clap::value_parser!(u64).range(1..=86_400))]
    idle_s: u64,
    /// Steps a second a session takes at most; faster keys are refused.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u16).range(1..=1000))]
    steps_per_second: u16,
    /// Sessions open at once at most (each has its own renderer).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u16).range(1..=256))]
    max_sessions: u16,
}

fn parse_mode(value: &str) -> Result<CollisionMode, String> {
    match value {
        "stuck" => Ok(CollisionMode::Stuck),
        "slide" => Ok(CollisionMode::Slide),
        _ => Err(format!("unknown mode {value:?}; known: stuck, slide")),
    }
}

fn main() -> ExitCode {
    sacnav_shared::owner_only();
    let args = Args::parse();
    ProcessLog::new("viewer").run(|| view(args))
}

fn view(a: Args) -> anyhow::Result<()> {
    if !a.dir.is_dir() {
        bail!(
            "run directory {} does not exist (name a training run, or make an empty folder for \
             people's episodes alone)",
            a.dir.display()
        );
    }
    let run = RunDir::new(&a.dir);
    let config = Config::load(run.config_or(a.config.clone()).as_deref())?;
    let options = ViewerOptions {
        split: a.split,
        mode: a.mode,
        episodes_per_floor: usize::from(a.episodes_per_floor),
        per_home: usize::from(a.per_home),
        idle: Duration::from_secs(a.idle_s),
        steps_per_second: f64::from(a.steps_per_second),
        max_sessions: usize::from(a.max_sessions),
    };
    let viewer = Arc::new(Viewer::new(run, config, options)?);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the server's runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind(("127.0.0.1", a.port))
            .await
            .with_context(|| format!("listening on 127.0.0.1:{}", a.port))?;
        let address = listener.local_addr().context("reading the bound address")?;
        println!("http://{address}/");
        tracing::info!(
            "serving {} on http://{address}/ ({} episodes, {} for raters)",
            a.dir.display(),
            viewer.episodes().len(),
            viewer.info().rater_episodes.len()
        );
        serve(listener, viewer, stop_signal())
            .await
            .context("serving the page")
    })?;
    tracing::info!("stopped");
    Ok(())
}

/// Completes at the first SIGINT or SIGTERM.
async fn stop_signal() {
    let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
        Ok(s) => s,
        Err(e) => {
            tracing::warn!("cannot watch for SIGTERM ({e}); stop with Ctrl-C");
            let _ = tokio::signal::ctrl_c().await;
            return;
        }
    };
    tokio::select! {
        _ = tokio::signal::ctrl_c() => {}
        _ = term.recv() => {}
    }
}
