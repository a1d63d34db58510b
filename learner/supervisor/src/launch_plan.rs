//! A launch's command line checked and resolved: what runs where, with which paths.

use std::path::{Path, PathBuf};
use std::time::Duration;

use sacnav_shared::RunDir;

use crate::{LaunchArgs, LearnerBudget, PolicyArg, Source};

/// The binaries a launch starts.
const BINARIES: [&str; 4] = [
    "sacnav-replay",
    "sacnav-learner",
    "sacnav-collector",
    "sacnav-bridge",
];

/// Which side of a run this machine is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Side {
    /// The replay's machine, with the bridge's import on `listen` when given.
    Replay {
        /// The import's endpoint.
        listen: Option<String>,
    },
    /// A collector machine: collectors and the bridge's export to the import at `connect`.
    Collectors {
        /// The import's endpoint.
        connect: String,
    },
}

/// A command line that cannot start a run.
#[derive(Debug, thiserror::Error)]
pub enum LaunchPlanError {
    /// Too few collectors.
    #[error(
        "--collectors must be at least {min}, got {got} (0 needs --listen or --external-collectors)"
    )]
    Collectors {
        /// The least allowed (0 with --listen or --external-collectors).
        min: u32,
        /// What was given.
        got: u32,
    },
    /// `--envs 0`.
    #[error("--envs must be a positive integer, got 0")]
    NoEnvs,
    /// Several environments without the simulator.
    #[error("--envs {0} needs --source sim")]
    EnvsNeedSim(u32),
    /// A learner asked for on a collector machine.
    #[error("--learner runs on the replay's machine, not with --remote-collectors")]
    LearnerOnCollectorMachine,
    /// Learned collectors without weights to act with.
    #[error(
        "--policy learned needs --learner (or --remote-collectors, to act with a remote learner's weights)"
    )]
    LearnedWithoutLearner,
    /// A rate below zero or not a number.
    #[error("--rate must be 0 or more steps per second, got {0}")]
    Rate(f64),
    /// Collector ids past the largest id.
    #[error("--first-id {first} with {count} collector ids passes the largest id")]
    Ids {
        /// The first id.
        first: u32,
        /// Ids asked for.
        count: u64,
    },
    /// The config file is not there.
    #[error("config file '{0}' does not exist")]
    NoConfig(PathBuf),
    /// A path could not be made absolute.
    #[error("resolving {path}: {source}")]
    Path {
        /// The path.
        path: PathBuf,
        /// What failed.
        source: std::io::Error,
    },
    /// A learner budget without the learner.
    #[error("{0} needs --learner")]
    BudgetWithoutLearner(&'static str),
    /// No directory of binaries could be found.
    #[error("cannot find this program's own directory ({0}); give --bin-dir or SACNAV_BIN")]
    NoBinDir(std::io::Error),
    /// A binary the launch needs is missing.
    #[error("{0} is missing (build with `cargo build --release --bins`, or set SACNAV_BIN)")]
    NoBinary(PathBuf),
    /// The config the bridge reads is not valid.
    #[error(transparent)]
    Config(#[from] sacnav_shared::ConfigError),
    /// The bridge's endpoint does not fit how its links are secured.
    #[error(transparent)]
    Bridge(#[from] sacnav_bridge::SessionError),
}

/// A launch, checked: every value valid, every path absolute.
#[derive(Debug, Clone)]
pub struct LaunchPlan {
    /// The run directory.
    pub run: RunDir,
    /// The config every process gets (absolute), if any.
    pub config: Option<PathBuf>,
    /// Where the sacnav binaries are.
    pub bin_dir: PathBuf,
    /// This machine's side of the run.
    pub side: Side,
    /// Collector processes.
    pub collectors: u32,
    /// Environments each collector steps.
    pub envs: u32,
    /// The collectors' frame source.
    pub source: Source,
    /// The sim collectors' policy (`None` with synthetic frames).
    pub policy: Option<PolicyArg>,
    /// Steps per second per collector (0: as fast as possible).
    pub rate: f64,
    /// Whether the learner runs.
    pub learner: bool,
    /// How long to run (`None`: until stopped).
    pub duration: Option<Duration>,
    /// Updates and environment steps after which the learner ends the run.
    pub budget: LearnerBudget,
    /// The run's name on the network.
    pub run_name: String,
    /// The bridge's links in plain TCP (`--plain-tcp`).
    pub plain_tcp: bool,
    /// The id of collector 0 of this machine.
    pub first_id: u32,
    /// Where the status line goes every second: standard output when `None` (as `sacnav
    /// launch` and `sacnav train` have it), else appended to this file (as `sacnav soak` has
    /// it, which prints its own progress).
    pub status_out: Option<PathBuf>,
    /// The form of the records of the processes it starts (`SACNAV_LOG_FORMAT`).
    pub log_format: sacnav_shared::LogFormat,
}

impl LaunchPlan {
    /// Checks `args` and resolves their paths (relative ones against the current directory).
    ///
    /// # Errors
    /// [`LaunchPlanError`] naming the option at fault, or the missing file.
    pub fn new(args: &LaunchArgs) -> Result<Self, LaunchPlanError> {
        let side = match (&args.listen, &args.remote_collectors) {
            (_, Some(connect)) => Side::Collectors {
                connect: connect.clone(),
            },
            (listen, None) => Side::Replay {
                listen: listen.clone(),
            },
        };
        let min = if args.listen.is_some() || args.external_collectors {
            0
        } else {
            1
        };
        if args.collectors < min {
            return Err(LaunchPlanError::Collectors {
                min,
                got: args.collectors,
            });
        }
        if args.envs == 0 {
            return Err(LaunchPlanError::NoEnvs);
        }
        if args.envs > 1 && args.source != Source::Sim {
            return Err(LaunchPlanError::EnvsNeedSim(args.envs));
        }
        let remote = matches!(side, Side::Collectors { .. });
        if remote && args.learner {
            return Err(LaunchPlanError::LearnerOnCollectorMachine);
        }
        let policy = args.policy.unwrap_or(if args.learner {
            PolicyArg::Learned
        } else {
            PolicyArg::Random
        });
        if policy == PolicyArg::Learned && !args.learner && !remote {
            return Err(LaunchPlanError::LearnedWithoutLearner);
        }
        if !(args.rate.is_finite() && args.rate >= 0.0) {
            return Err(LaunchPlanError::Rate(args.rate));
        }
        if !args.learner {
            if args.updates.is_some() {
                return Err(LaunchPlanError::BudgetWithoutLearner("--updates"));
            }
            if args.env_steps.is_some() {
                return Err(LaunchPlanError::BudgetWithoutLearner("--env-steps"));
            }
        }
        let first_id = if remote { args.first_id } else { 0 };
        let count = u64::from(args.collectors) * u64::from(args.envs);
        if u64::from(first_id) + count > u64::from(u32::MAX) {
            return Err(LaunchPlanError::Ids {
                first: first_id,
                count,
            });
        }
        let config = match &args.config {
            Some(path) if !path.is_file() => return Err(LaunchPlanError::NoConfig(path.clone())),
            Some(path) => Some(absolute(path)?),
            None => None,
        };
        let endpoint = match &side {
            Side::Replay { listen } => listen.as_ref(),
            Side::Collectors { connect } => Some(connect),
        };
        if let Some(endpoint) = endpoint {
            // The bridge reads the config the other processes read: --config, else the run
            // directory's, else the defaults.
            let path = RunDir::new(&args.dir).config_or(config.clone());
            let bridge = sacnav_shared::Config::load(path.as_deref())?.bridge;
            let security = sacnav_bridge::LinkSecurity::from_config(&bridge, args.plain_tcp);
            sacnav_bridge::check_endpoint(endpoint, &security)?;
        }
        let bin_dir = match args
            .bin_dir
            .clone()
            .or_else(|| std::env::var_os("SACNAV_BIN").map(PathBuf::from))
        {
            Some(dir) => absolute(&dir)?,
            None => std::env::current_exe()
                .map_err(LaunchPlanError::NoBinDir)?
                .parent()
                .map(Path::to_path_buf)
                .ok_or_else(|| {
                    LaunchPlanError::NoBinDir(std::io::Error::other("it has no parent"))
                })?,
        };
        for name in BINARIES {
            let path = bin_dir.join(name);
            if !path.is_file() {
                return Err(LaunchPlanError::NoBinary(path));
            }
        }
        Ok(Self {
            run: RunDir::new(absolute(&args.dir)?),
            config,
            bin_dir,
            side,
            collectors: args.collectors,
            envs: args.envs,
            source: args.source,
            policy: (args.source == Source::Sim).then_some(policy),
            rate: args.rate,
            learner: args.learner,
            duration: (args.seconds > 0).then(|| Duration::from_secs(args.seconds)),
            budget: LearnerBudget {
                updates: args.updates,
                env_steps: args.env_steps,
            },
            run_name: args.run_name.clone(),
            plain_tcp: args.plain_tcp,
            first_id,
            status_out: None,
            log_format: sacnav_shared::LogFormat::Text,
        })
    }

    /// The path of the sacnav binary `name`.
    pub fn binary(&self, name: &str) -> PathBuf {
        self.bin_dir.join(name)
    }

    /// The ids collector machine's collectors use: `first_id .. first_id + N × E`.
    pub fn id_range(&self) -> String {
        let end = u64::from(self.first_id) + u64::from(self.collectors) * u64::from(self.envs);
        format!("{}..{end}", self.first_id)
    }

    /// Whether this is a collector machine (collectors and the export, no replay).
    pub fn collector_machine(&self) -> bool {
        matches!(self.side, Side::Collectors { .. })
    }

    /// Whether a bridge runs on this side.
    pub fn bridged(&self) -> bool {
        matches!(
            self.side,
            Side::Collectors { .. } | Side::Replay { listen: Some(_) }
        )
    }
}

/// `path` made absolute against the current directory.
fn absolute(path: &Path) -> Result<PathBuf, LaunchPlanError> {
    std::path::absolute(path).map_err(|source| LaunchPlanError::Path {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        args: LaunchArgs,
    }

    /// A bin dir with the four binaries (empty files).
    fn bins() -> tempfile::TempDir {
        let dir = tempfile::tempdir().expect("tempdir");
        for name in BINARIES {
            std::fs::write(dir.path().join(name), b"").expect("write");
        }
        dir
    }

    fn plan(bins: &Path, line: &[&str]) -> Result<LaunchPlan, LaunchPlanError> {
        let bin = bins.to_str().expect("utf-8");
        let mut argv = vec!["launch", "--bin-dir", bin];
        argv.extend_from_slice(line);
        LaunchPlan::new(&Cli::try_parse_from(argv).expect("parses").args)
    }

    #[test]
    fn defaults_start_three_synthetic_collectors_on_the_replays_machine() {
        let bins = bins();
        let p = plan(bins.path(), &[]).expect("plan");
        assert_eq!(p.collectors, 3);
        assert_eq!(p.side, Side::Replay { listen: None });
        assert!(!p.bridged() && !p.learner && p.duration.is_none());
        assert_eq!(p.policy, None, "synthetic collectors take no policy");
        assert!(p.run.root().is_absolute() && p.run.root().ends_with("runs/latest"));
        let p = plan(bins.path(), &["--source", "sim", "--learner"]).expect("plan");
        assert_eq!(p.policy, Some(PolicyArg::Learned));
        let p = plan(bins.path(), &["--source", "sim"]).expect("plan");
        assert_eq!(p.policy, Some(PolicyArg::Random));
        assert!(!p.budget.is_set());
        let p = plan(
            bins.path(),
            &["--source", "sim", "--learner", "--updates", "50"],
        )
        .expect("plan");
        assert_eq!(p.budget.updates, Some(50));
        assert_eq!(p.budget.env_steps, None);
    }

    #[test]
    fn each_bad_combination_is_refused_with_its_option_named() {
        let bins = bins();
        let refused = |line: &[&str]| plan(bins.path(), line).expect_err("refused").to_string();
        assert!(refused(&["--collectors", "0"]).contains("--collectors must be at least 1"));
        assert!(refused(&["--envs", "0"]).contains("--envs"));
        assert!(refused(&["--envs", "4"]).contains("needs --source sim"));
        assert!(
            refused(&["--remote-collectors", "tcp/h:1", "--plain-tcp", "--learner"])
                .contains("--learner runs")
        );
        assert!(refused(&["--source", "sim", "--policy", "learned"]).contains("needs --learner"));
        assert!(refused(&["--rate=-1"]).contains("--rate"));
        assert!(refused(&["--updates", "100"]).contains("--updates needs --learner"));
        assert!(refused(&["--env-steps", "100"]).contains("--env-steps needs --learner"));
        assert!(refused(&["--config", "/no/such/file.toml"]).contains("does not exist"));
        let empty = tempfile::tempdir().expect("tempdir");
        assert!(
            plan(empty.path(), &[])
                .expect_err("no binaries")
                .to_string()
                .contains("sacnav-replay is missing")
        );
        // Allowed: no local collector next to an import; learned collectors on a collector
        // machine act with the remote learner's weights.
        assert!(
            plan(
                bins.path(),
                &[
                    "--collectors",
                    "0",
                    "--listen",
                    "tcp/0.0.0.0:1",
                    "--plain-tcp"
                ]
            )
            .is_ok()
        );
        // Plain TCP only when asked for by name, TLS only with the run's certificates.
        assert!(
            refused(&["--collectors", "0", "--listen", "tcp/0.0.0.0:1"]).contains("--plain-tcp")
        );
        assert!(
            refused(&["--collectors", "0", "--listen", "tls/0.0.0.0:1"])
                .contains("bridge.ca_certificate")
        );
        let p = plan(bins.path(), &["--collectors", "0", "--external-collectors"]).expect("plan");
        assert_eq!(
            (p.collectors, p.side.clone()),
            (0, Side::Replay { listen: None })
        );
        let p = plan(
            bins.path(),
            &[
                "--collectors",
                "0",
                "--external-collectors",
                "--learner",
                "--source",
                "sim",
            ],
        )
        .expect("plan");
        assert!(p.learner && !p.bridged());
        let p = plan(
            bins.path(),
            &[
                "--remote-collectors",
                "tcp/h:1",
                "--plain-tcp",
                "--source",
                "sim",
                "--policy",
                "learned",
                "--collectors",
                "2",
                "--envs",
                "4",
                "--first-id",
                "500",
            ],
        )
        .expect("plan");
        assert_eq!(p.id_range(), "500..508");
        assert!(p.bridged());
    }

    #[test]
    fn listen_and_remote_collectors_exclude_each_other() {
        let bins = bins();
        let bin = bins.path().to_str().expect("utf-8");
        let err = Cli::try_parse_from([
            "launch",
            "--bin-dir",
            bin,
            "--listen",
            "tcp/0.0.0.0:1",
            "--remote-collectors",
            "tcp/h:1",
        ])
        .expect_err("conflict");
        assert_eq!(err.exit_code(), 2);
    }
}
