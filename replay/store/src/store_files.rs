//! Opening and checking the files of a store: space reservation, mappings, header checks.

use std::fs::{File, OpenOptions};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

use memmap2::{Mmap, MmapMut, MmapOptions};

use crate::format::{
    FORMAT_VERSION, HEADER_BYTES, INDEX_MAGIC, IndexHeader, RECORD_BYTES, RECORD_SLOTS,
    ShardHeader, shard_file,
};
use crate::store_geometry::StoreGeometry;
use crate::store_open_error::{StoreOpenError, io_err};

pub(crate) fn reserve(file: &File, path: &Path, bytes: u64) -> Result<(), StoreOpenError> {
    file.set_len(bytes).map_err(io_err(path))?;
    // Reserve the blocks now so a full file system is an error here, not a SIGBUS later.
    let reserved = match rustix::fs::fallocate(file, rustix::fs::FallocateFlags::empty(), 0, bytes)
    {
        // A file system without fallocate(2): one written byte per page allocates it.
        Err(rustix::io::Errno::OPNOTSUPP) => write_every_page(file, bytes),
        other => other.map_err(std::io::Error::from),
    };
    reserved.map_err(|source| StoreOpenError::NoSpace {
        path: path.to_path_buf(),
        bytes,
        source,
    })
}

/// Allocates the blocks of a file of `bytes` (all zeros) by writing a zero into each page.
fn write_every_page(file: &File, bytes: u64) -> std::io::Result<()> {
    use std::os::unix::fs::FileExt;
    const PAGE: u64 = 4096;
    for offset in (0..bytes).step_by(PAGE as usize) {
        file.write_all_at(&[0], offset)?;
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
    let st = rustix::fs::statvfs(dir).map_err(|e| io_err(dir)(e.into()))?;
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
    if h.max_unroll == 0 || h.max_unroll as usize > RECORD_SLOTS {
        return Err(StoreOpenError::NotAStore {
            path: path.to_path_buf(),
            reason: format!("longest unroll {} outside 1..={RECORD_SLOTS}", h.max_unroll),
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
