//! Opening and checking the files of a store: space reservation, mappings, header checks.

use std::fs::{File, OpenOptions};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

use memmap2::{Mmap, MmapMut, MmapOptions};

use crate::format::{
    FORMAT_VERSION, HEADER_BYTES, INDEX_MAGIC, IndexHeader, RECORD_BYTES, ShardHeader, shard_file,
};
use crate::store_geometry::StoreGeometry;
use crate::store_open_error::{StoreOpenError, io_err};

pub(crate) fn reserve(file: &File, path: &Path, bytes: u64) -> Result<(), StoreOpenError> {
    file.set_len(bytes).map_err(io_err(path))?;
    // Reserve the blocks now so a full file system is an error here, not a SIGBUS later.
    // SAFETY: `file` is an open descriptor; posix_fallocate only reads its arguments.
    let rc = unsafe {
        use std::os::fd::AsRawFd;
        libc::posix_fallocate(file.as_raw_fd(), 0, bytes as libc::off_t)
    };
    if rc != 0 {
        return Err(StoreOpenError::NoSpace {
            path: path.to_path_buf(),
            bytes,
            source: std::io::Error::from_raw_os_error(rc),
        });
    }
    Ok(())
}

/// Refuses to create a store of `geometry` (configured as `capacity_mib`) in `dir` when its
/// file system has less room than the index and the shards take. Shard files without an
/// index are what an interrupted creation left: they are removed first.
pub(crate) fn check_space(
    dir: &Path,
    geometry: &StoreGeometry,
    capacity_mib: u64,
) -> Result<(), StoreOpenError> {
    for i in 0..geometry.shard_count {
        let _ = std::fs::remove_file(dir.join(shard_file(i)));
    }
    let needed = geometry.index_bytes() + u64::from(geometry.shard_count) * geometry.shard_bytes();
    let free = free_bytes(dir)?;
    if needed > free {
        return Err(StoreOpenError::TooLarge {
            dir: dir.to_path_buf(),
            capacity_mib,
            needed_mib: needed.div_ceil(1 << 20),
            free_mib: free >> 20,
        });
    }
    Ok(())
}

/// Bytes free for an unprivileged user on the file system of `dir`.
fn free_bytes(dir: &Path) -> Result<u64, StoreOpenError> {
    use std::os::unix::ffi::OsStrExt;
    let c_path =
        std::ffi::CString::new(dir.as_os_str().as_bytes()).map_err(|_| StoreOpenError::Io {
            path: dir.to_path_buf(),
            source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
        })?;
    // SAFETY: all-zero bytes are a valid `statvfs` (plain integers).
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: `c_path` is a NUL-terminated path and `st` a writable statvfs; statvfs writes
    // only into `st`.
    if unsafe { libc::statvfs(c_path.as_ptr(), &mut st) } != 0 {
        return Err(io_err(dir)(std::io::Error::last_os_error()));
    }
    Ok(st.f_bavail.saturating_mul(st.f_frsize))
}

pub(crate) fn map_rw(path: &Path, bytes: u64, create: bool) -> Result<MmapMut, StoreOpenError> {
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(create)
        .truncate(false)
        .mode(0o600)
        .open(path)
        .map_err(io_err(path))?;
    if create {
        reserve(&file, path, bytes)?;
    }
    let len = file.metadata().map_err(io_err(path))?.len();
    if len != bytes {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: format!("size {len} bytes, expected {bytes}"),
        });
    }
    // SAFETY: the store files belong to this run; only the single replay writer maps them
    // writable (enforced by the replay's lock file), readers map them read-only.
    unsafe { MmapOptions::new().populate().map_mut(&file) }.map_err(io_err(path))
}

pub(crate) fn map_ro(path: &Path) -> Result<Mmap, StoreOpenError> {
    let file = File::open(path).map_err(io_err(path))?;
    // SAFETY: read-only mapping; the writer changes contents concurrently, which every reader
    // guards with the record seqlock and reads through raw pointers and atomics only.
    unsafe { MmapOptions::new().populate().map(&file) }.map_err(io_err(path))
}

pub(crate) fn read_index_header(path: &Path, bytes: &[u8]) -> Result<IndexHeader, StoreOpenError> {
    if bytes.len() < HEADER_BYTES {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "too short".into(),
        });
    }
    let h: IndexHeader = bytemuck::pod_read_unaligned(&bytes[..size_of::<IndexHeader>()]);
    if h.magic != INDEX_MAGIC {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "bad magic".into(),
        });
    }
    if h.format_version != FORMAT_VERSION || h.record_bytes as usize != RECORD_BYTES {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: format!(
                "format version {} (this build reads {FORMAT_VERSION})",
                h.format_version
            ),
        });
    }
    Ok(h)
}

pub(crate) fn check_shard_header(
    path: &Path,
    bytes: &[u8],
    g: &StoreGeometry,
    i: u32,
) -> Result<(), StoreOpenError> {
    let h: ShardHeader = bytemuck::pod_read_unaligned(&bytes[..size_of::<ShardHeader>()]);
    let expected = g.shard_header(i);
    if bytemuck::bytes_of(&h) != bytemuck::bytes_of(&expected) {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: "shard header does not match the index".into(),
        });
    }
    Ok(())
}
