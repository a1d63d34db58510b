//! What a sacnav process creates belongs to its user alone.

/// Sets the process's file-mode creation mask to `077`: every file and folder it creates from
/// then on (run directory, shards and index, logs, status files, checkpoints, metrics) is
/// readable and writable by its owner only (files `0600`, folders `0700`). Every sacnav binary
/// calls it first; returns the mask it replaced.
///
/// iceoryx2 sets its own modes: its files (shared memory, sockets, node records) are `0600`;
/// the folders it shares between all the runs on a host are its own.
pub fn owner_only() -> u32 {
    rustix::process::umask(rustix::fs::Mode::from_raw_mode(0o077)).as_raw_mode()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn files_and_folders_made_after_it_are_the_owners_alone() {
        owner_only();
        let dir = tempfile::tempdir().unwrap();
        let sub = dir.path().join("a/b");
        std::fs::create_dir_all(&sub).unwrap();
        let file = sub.join("f");
        std::fs::write(&file, b"x").unwrap();
        let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&dir.path().join("a")), 0o700);
        assert_eq!(mode(&sub), 0o700);
        assert_eq!(mode(&file), 0o600);
        assert_eq!(
            owner_only(),
            0o077,
            "the mask it set is the one it replaces next"
        );
    }
}
