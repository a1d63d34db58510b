//! How a supervised process ended.

use std::fmt;
use std::os::unix::process::ExitStatusExt;
use std::process::ExitStatus;

/// SIGKILL's number.
const SIGKILL: i32 = 9;
/// SIGTERM's number.
const SIGTERM: i32 = 15;

/// A process's end: the code it exited with, or the signal that killed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// It exited with this code.
    Code(i32),
    /// This signal killed it.
    Signal(i32),
}

impl Exit {
    /// The end that `status` records.
    pub fn of(status: ExitStatus) -> Self {
        match (status.code(), status.signal()) {
            (Some(code), _) => Self::Code(code),
            (None, Some(signal)) => Self::Signal(signal),
            // Neither: only a stopped or continued process, which `wait` does not report.
            (None, None) => Self::Code(-1),
        }
    }

    /// Whether it was killed from outside (SIGKILL or SIGTERM, or the codes 137 and 143 that a
    /// shell reports for them), which is not a crash.
    pub fn is_outside_kill(self) -> bool {
        matches!(
            self,
            Self::Signal(SIGKILL | SIGTERM) | Self::Code(137 | 143)
        )
    }

    /// Whether it exited with `code`.
    pub fn is_code(self, code: i32) -> bool {
        self == Self::Code(code)
    }
}

impl fmt::Display for Exit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Code(code) => write!(f, "exit code {code}"),
            Self::Signal(SIGKILL) => write!(f, "killed by SIGKILL"),
            Self::Signal(SIGTERM) => write!(f, "killed by SIGTERM"),
            Self::Signal(signal) => write!(f, "killed by signal {signal}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kills_from_outside_are_sigkill_and_sigterm_in_either_spelling() {
        for exit in [
            Exit::Signal(9),
            Exit::Signal(15),
            Exit::Code(137),
            Exit::Code(143),
        ] {
            assert!(exit.is_outside_kill(), "{exit:?}");
        }
        for exit in [
            Exit::Code(0),
            Exit::Code(1),
            Exit::Code(101),
            Exit::Signal(6),
            Exit::Signal(11),
        ] {
            assert!(!exit.is_outside_kill(), "{exit:?}");
        }
    }

    #[test]
    fn a_real_status_maps_to_its_code_or_signal() {
        let code = std::process::Command::new("sh")
            .args(["-c", "exit 3"])
            .status()
            .expect("sh");
        assert_eq!(Exit::of(code), Exit::Code(3));
        let killed = std::process::Command::new("sh")
            .args(["-c", "kill -KILL $$"])
            .status()
            .expect("sh");
        assert_eq!(Exit::of(killed), Exit::Signal(9));
        assert_eq!(Exit::of(killed).to_string(), "killed by SIGKILL");
    }
}
