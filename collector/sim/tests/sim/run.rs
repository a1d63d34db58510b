//! Running the `sacnav-sim` binary from the tests.

use std::process::{Command, Output};

/// A command for this crate's `sacnav-sim` binary.
pub fn sim_command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sacnav-sim"))
}

/// Fails the test with the command's error output unless it succeeded.
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
