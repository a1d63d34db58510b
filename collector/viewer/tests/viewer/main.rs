//! The viewer as people use it: its server over HTTP (watch, play, refusals, key storms,
//! closed tabs, a SIGKILL) and its page in headless Chromium through WebDriver.

#![allow(clippy::unwrap_used)]

mod api;
mod browser;
mod http;
mod webdriver;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

use sacnav_eval::{EpisodeRun, EpisodeSpec, EvalPolicy, OraclePolicy, episode_set};
use sacnav_shared::Config;
use sacnav_sim::home::Split;
use sacnav_sim::{Env, EpisodeMode};
use sacnav_viewer::Key;

/// A `sacnav-viewer` process on a free port, killed when dropped.
#[derive(Debug)]
pub struct ViewerProcess {
    child: Child,
    /// `127.0.0.1:PORT`.
    pub address: String,
}

impl ViewerProcess {
    /// Starts the viewer on `dir` with `args` after `--dir DIR --port 0`.
    pub fn start(dir: &Path, args: &[&str]) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sacnav-viewer"))
            .arg("--dir")
            .arg(dir)
            .args(["--port", "0"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let address = line
            .trim()
            .strip_prefix("http://")
            .and_then(|a| a.strip_suffix('/'))
            .unwrap_or_else(|| panic!("the viewer printed {line:?}, not its address"))
            .to_string();
        Self { child, address }
    }

    /// Its page's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.address)
    }

    /// `method path` with a JSON body.
    pub fn call(&self, method: &str, path: &str, body: Option<serde_json::Value>) -> http::Reply {
        http::request(&self.address, method, path, body.as_ref()).unwrap()
    }

    /// SIGKILL, and waits for it.
    pub fn kill(mut self) {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
    }
}

impl Drop for ViewerProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The episode set the viewer serves with its defaults (test split, 10 a floor).
pub fn test_set(config: &Config) -> Vec<EpisodeSpec> {
    episode_set(Split::Test, 10, &config.home)
}

/// The keys that drive episode `spec` by following the oracle ([`Key::following`]), with
/// what they lead to, as the viewer's own episode would run them.
pub fn oracle_keys(config: &Config, spec: &EpisodeSpec) -> (Vec<Key>, sacnav_eval::EpisodeResult) {
    let mut env = Env::new(config, EpisodeMode::Eval);
    let mut run = EpisodeRun::start(&mut env, spec).unwrap();
    let mut oracle = OraclePolicy::new(&config.sim);
    oracle.begin(&mut env);
    let mut keys = Vec::new();
    while env.running() {
        let key = Key::following(oracle.act(&mut env), &config.sim);
        keys.push(key);
        run.step(&mut env, key.action(&config.sim)).unwrap();
    }
    (keys, run.result(&env))
}

/// The raters' episodes (`/api/run`'s) that the oracle's keys drive to success in at most
/// `max_steps` keys, shortest first, with their keys and results.
pub fn drivable(
    viewer: &ViewerProcess,
    config: &Config,
    max_steps: usize,
) -> Vec<(usize, Vec<Key>, sacnav_eval::EpisodeResult)> {
    let info = viewer.call("GET", "/api/run", None).json();
    let specs = test_set(config);
    let mut found: Vec<_> = info["rater_episodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["index"].as_u64().unwrap() as usize)
        .map(|i| {
            let (keys, result) = oracle_keys(config, &specs[i]);
            (i, keys, result)
        })
        .filter(|(_, keys, r)| r.success && keys.len() <= max_steps)
        .collect();
    found.sort_by_key(|(_, keys, _)| keys.len());
    found
}
