//! Opening and checking the files of a store: space reservation, mappings, header checks.

use std::fs::{File, OpenOptions};
use std::path::Path;

use memmap2::{Mmap, MmapMut, MmapOptions};

use crate::format::{
    FORMAT_VERSION, HEADER_BYTES, INDEX_MAGIC, IndexHeader, RECORD_BYTES, ShardHeader,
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

pub(crate) fn map_rw(path: &Path, bytes: u64, create: bool) -> Result<MmapMut, StoreOpenError> {
    let file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(create)
        .truncate(false)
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
