//! The read-only map of a store, as readers (the sampler, `verify`) open it.

use std::path::{Path, PathBuf};

use memmap2::Mmap;
use sacnav_shared::FrameLayout;

use crate::format::{INDEX_FILE, shard_file};
use crate::store_files::{check_shard_header, map_ro, read_index_header};
use crate::store_geometry::StoreGeometry;
use crate::store_open_error::StoreOpenError;
use crate::store_read::StoreRead;

/// The files of a store mapped read-only: nothing is ever written through it.
pub(crate) struct StoreMap {
    geometry: StoreGeometry,
    layout: FrameLayout,
    dir: PathBuf,
    index: Mmap,
    shards: Vec<Mmap>,
}

impl std::fmt::Debug for StoreMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StoreMap")
            .field("dir", &self.dir)
            .field("geometry", &self.geometry)
            .finish()
    }
}

impl StoreMap {
    /// Opens the store in `dir` read-only, taking its geometry from the index.
    pub(crate) fn open(dir: &Path) -> Result<Self, StoreOpenError> {
        let index_path = dir.join(INDEX_FILE);
        let index_map = map_ro(&index_path)?;
        let h = read_index_header(&index_path, &index_map)?;
        let geometry = StoreGeometry::from_index_header(&h);
        let layout = FrameLayout::new(&geometry.layout).map_err(|e| StoreOpenError::NotAStore {
            path: index_path.clone(),
            reason: format!("stored layout is invalid: {e}"),
        })?;
        if layout.hash() != geometry.layout_hash
            || layout.frame_bytes() as u64 != geometry.slot_bytes
        {
            return Err(StoreOpenError::NotAStore {
                path: index_path,
                reason: format!(
                    "stored layout {} does not match its hash {:016x}",
                    layout.describe(),
                    geometry.layout_hash
                ),
            });
        }
        if index_map.len() as u64 != geometry.index_bytes() {
            return Err(StoreOpenError::NotAStore {
                path: index_path,
                reason: format!(
                    "size {} bytes, expected {}",
                    index_map.len(),
                    geometry.index_bytes()
                ),
            });
        }
        let mut shards = Vec::new();
        for i in 0..geometry.shard_count {
            let path = dir.join(shard_file(i));
            let map = map_ro(&path)?;
            if map.len() as u64 != geometry.shard_bytes() {
                return Err(StoreOpenError::NotAStore {
                    path,
                    reason: format!(
                        "size {} bytes, expected {}",
                        map.len(),
                        geometry.shard_bytes()
                    ),
                });
            }
            check_shard_header(&path, &map, &geometry, i)?;
            shards.push(map);
        }
        Ok(Self {
            geometry,
            layout,
            dir: dir.to_path_buf(),
            index: index_map,
            shards,
        })
    }
}

impl StoreRead for StoreMap {
    fn geometry(&self) -> &StoreGeometry {
        &self.geometry
    }

    fn layout(&self) -> &FrameLayout {
        &self.layout
    }

    fn index_base(&self) -> *const u8 {
        self.index.as_ptr()
    }

    fn shard_base(&self, i: usize) -> *const u8 {
        self.shards[i].as_ptr()
    }
}
