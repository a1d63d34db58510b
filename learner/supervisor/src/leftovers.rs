//! The processes a supervisor that was killed left running in a run directory, found and
//! stopped so that a run can start again in the same directory.

use std::path::Path;
use std::time::{Duration, Instant};

use rustix::process::{Pid, Signal, kill_process};
use sacnav_shared::RunDir;

/// How long a killed process may take to be gone.
const GONE_WITHIN: Duration = Duration::from_secs(10);

/// SIGKILLs every process that runs with `run`'s directory (made absolute) as one of its
/// arguments, as the launcher starts each of its processes, and waits until each is gone;
/// the pids killed. Every process is looked at, not only those of the pid files: a
/// supervisor killed between starting a process and writing its pid file leaves one that no
/// pid file names. A process with another argument list (a pid file's pid reused by another
/// program, say) is left alone, and so is this one.
pub fn kill_leftovers(run: &RunDir) -> Vec<u32> {
    // The launcher gives its processes the run directory as an absolute path.
    let root = std::path::absolute(run.root()).unwrap_or_else(|_| run.root().to_path_buf());
    let root = root.as_os_str().as_encoded_bytes().to_vec();
    let me = std::process::id();
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut killed = Vec::new();
    for entry in entries.flatten() {
        let Some(pid) = entry
            .file_name()
            .to_str()
            .and_then(|n| n.parse::<u32>().ok())
        else {
            continue;
        };
        if pid == me || !runs_in(pid, &root) {
            continue;
        }
        let Some(id) = i32::try_from(pid).ok().and_then(Pid::from_raw) else {
            continue;
        };
        if kill_process(id, Signal::KILL).is_ok() {
            tracing::warn!("killed pid {pid}, left running by an earlier supervisor");
            killed.push(pid);
        }
    }
    let deadline = Instant::now() + GONE_WITHIN;
    while killed.iter().any(|&pid| alive(pid)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    killed
}

/// Whether process `pid` runs (and is no zombie) with `root` among its arguments.
fn runs_in(pid: u32, root: &[u8]) -> bool {
    let Ok(cmdline) = std::fs::read(format!("/proc/{pid}/cmdline")) else {
        return false;
    };
    alive(pid) && cmdline.split(|&b| b == 0).any(|arg| arg == root)
}

/// Whether `pid` exists and is not a zombie.
fn alive(pid: u32) -> bool {
    let stat = Path::new("/proc").join(pid.to_string()).join("stat");
    let Ok(text) = std::fs::read_to_string(stat) else {
        return false;
    };
    // The state follows the command's closing parenthesis.
    text.rsplit_once(')')
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .is_some_and(|state| state != "Z" && state != "X")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::{Command, Stdio};

    #[test]
    fn a_process_of_the_run_is_killed_and_a_stranger_left_alone() {
        let dir = tempfile::tempdir().unwrap();
        let run = RunDir::new(dir.path().join("run"));
        std::fs::create_dir_all(run.pids()).unwrap();
        let root = run.root().to_str().unwrap().to_string();
        // Two shells waiting on their input: one with the run's directory among its
        // arguments, one without.
        let waiting = |args: &[&str]| {
            Command::new("sh")
                .args(["-c", "read line"])
                .args(args)
                .stdin(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let mut ours = waiting(&["sh", &root]);
        // One of the run's that no pid file names (started just before its supervisor was
        // killed).
        let mut unnamed = waiting(&["sh", "--dir", &root]);
        let mut stranger = waiting(&[]);
        std::fs::write(run.pid_file("collector-0"), format!("{}\n", ours.id())).unwrap();
        std::fs::write(run.pid_file("learner"), format!("{}\n", stranger.id())).unwrap();
        std::fs::write(run.pid_file("replay"), "not a pid\n").unwrap();
        let mut killed = kill_leftovers(&run);
        killed.sort_unstable();
        let mut expected = vec![ours.id(), unnamed.id()];
        expected.sort_unstable();
        assert_eq!(killed, expected);
        assert!(!ours.wait().unwrap().success());
        assert!(!unnamed.wait().unwrap().success());
        assert_eq!(
            stranger.try_wait().unwrap(),
            None,
            "the stranger still runs"
        );
        stranger.kill().unwrap();
        let _ = stranger.wait();
        assert!(kill_leftovers(&run).is_empty(), "nothing left to kill");
    }
}
