//! The frame layout: which modalities a run carries, at which resolution, at which offsets.

use std::fmt;
use std::ops::Range;

use serde::{Deserialize, Serialize};

use crate::header::FrameHeader;
use crate::views::{BodyMut, BodyRef};

/// LiDAR rays per scan (220° field of view).
pub const LIDAR_RAYS: usize = 222;

/// Alignment of every modality inside the body, and of the body size.
const ALIGN: usize = 64;

/// Largest supported image side, in pixels.
const MAX_SIDE: u32 = 1024;

/// The modalities a frame body can carry, in body order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Modality {
    /// RGB image, `H × W × 3` u8, row-major, top row first.
    Rgb,
    /// Depth image, `H × W` f32 metres along the optical axis; 0.0 where nothing was hit.
    Depth,
    /// Goal mask (`Det`), `H × W` u8: 1 on pixels of the goal object, else 0.
    Mask,
    /// LiDAR, `222 × 3` f32: agent-relative (x, y, z) hit points, metres.
    Lidar,
    /// A low-dimensional state vector, `layout.state` f32 (control tasks such as the pendulum,
    /// or proprioception).
    State,
}

impl Modality {
    /// Every modality, in body order.
    pub const ALL: [Modality; 5] = [
        Modality::Rgb,
        Modality::Depth,
        Modality::Mask,
        Modality::Lidar,
        Modality::State,
    ];

    /// Short lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            Modality::Rgb => "rgb",
            Modality::Depth => "depth",
            Modality::Mask => "mask",
            Modality::Lidar => "lidar",
            Modality::State => "state",
        }
    }
}

/// Layout settings as written in the `[layout]` table of the config file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LayoutConfig {
    /// Image width in pixels (default 64).
    pub width: u32,
    /// Image height in pixels (default 64).
    pub height: u32,
    /// Carry the RGB image (default true).
    pub rgb: bool,
    /// Carry the depth image (default true).
    pub depth: bool,
    /// Carry the goal mask (default true).
    pub mask: bool,
    /// Carry the LiDAR scan (default true).
    pub lidar: bool,
    /// Floats of the state vector, 0 for none (default 0).
    pub state: u32,
}

impl Default for LayoutConfig {
    fn default() -> Self {
        Self {
            width: 64,
            height: 64,
            rgb: true,
            depth: true,
            mask: true,
            lidar: true,
            state: 0,
        }
    }
}

/// A layout setting that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LayoutError {
    /// Width or height is zero or too large.
    #[error("layout.{field} = {value}: image sides must be within 1..={MAX_SIDE} pixels")]
    BadSide {
        /// `width` or `height`.
        field: &'static str,
        /// The value given.
        value: u32,
    },
    /// The state vector is too long.
    #[error("layout.state = {0}: a state vector holds at most {MAX_STATE} floats")]
    BadState(u32),
}

/// Longest state vector, in floats.
const MAX_STATE: u32 = 4096;

/// The checked, computed layout of a run's frames: sizes and byte offsets of each modality.
///
/// Computed once at start-up from a [`LayoutConfig`]; every process compares
/// [`FrameLayout::VERSION`] and [`FrameLayout::hash`] and refuses frames or shards of another
/// layout.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameLayout {
    config: LayoutConfig,
    ranges: [Option<Range<usize>>; 5],
    body_bytes: usize,
    hash: u64,
}

impl FrameLayout {
    /// Version of the header and body rules; bumped whenever either changes meaning.
    pub const VERSION: u16 = 3;

    /// Computes the layout for `config`.
    pub fn new(config: &LayoutConfig) -> Result<Self, LayoutError> {
        for (field, value) in [("width", config.width), ("height", config.height)] {
            if value == 0 || value > MAX_SIDE {
                return Err(LayoutError::BadSide { field, value });
            }
        }
        if config.state > MAX_STATE {
            return Err(LayoutError::BadState(config.state));
        }
        let pixels = config.width as usize * config.height as usize;
        let mut offset = 0usize;
        let mut ranges: [Option<Range<usize>>; 5] = Default::default();
        for (i, modality) in Modality::ALL.into_iter().enumerate() {
            let (present, bytes) = match modality {
                Modality::Rgb => (config.rgb, pixels * 3),
                Modality::Depth => (config.depth, pixels * 4),
                Modality::Mask => (config.mask, pixels),
                Modality::Lidar => (config.lidar, LIDAR_RAYS * 3 * 4),
                Modality::State => (config.state > 0, config.state as usize * 4),
            };
            if present {
                ranges[i] = Some(offset..offset + bytes);
                offset = (offset + bytes).next_multiple_of(ALIGN);
            }
        }
        let body_bytes = offset.max(ALIGN);
        let mut layout = Self {
            config: config.clone(),
            ranges,
            body_bytes,
            hash: 0,
        };
        layout.hash = xxhash_rust::xxh3::xxh3_64(layout.describe().as_bytes());
        Ok(layout)
    }

    /// The settings this layout was computed from.
    pub fn config(&self) -> &LayoutConfig {
        &self.config
    }

    /// Hash of [`FrameLayout::describe`], stamped in every frame header.
    pub fn hash(&self) -> u64 {
        self.hash
    }

    /// Body size in bytes (a multiple of 64).
    pub fn body_bytes(&self) -> usize {
        self.body_bytes
    }

    /// Header plus body, in bytes.
    pub fn frame_bytes(&self) -> usize {
        FrameHeader::SIZE + self.body_bytes
    }

    /// Floats of the state vector (0 when the layout has none).
    pub fn state_len(&self) -> usize {
        self.config.state as usize
    }

    /// Image width and height.
    pub fn image_size(&self) -> (usize, usize) {
        (self.config.width as usize, self.config.height as usize)
    }

    /// The byte range of `modality` inside the body, if the layout carries it.
    pub fn range(&self, modality: Modality) -> Option<Range<usize>> {
        self.ranges[modality as usize].clone()
    }

    /// A canonical, human-readable description: version, resolution and every modality's range.
    pub fn describe(&self) -> String {
        let mut text = format!(
            "v{} {}x{} body={}",
            Self::VERSION,
            self.config.width,
            self.config.height,
            self.body_bytes
        );
        for modality in Modality::ALL {
            if let Some(r) = self.range(modality) {
                text.push_str(&format!(" {}@{}+{}", modality.name(), r.start, r.len()));
            }
        }
        text
    }

    /// Typed read-only views of a body of this layout.
    ///
    /// # Panics
    /// If `body` is not exactly [`FrameLayout::body_bytes`] long or not 4-byte aligned; frames
    /// from iceoryx2 samples and shard slots always are.
    pub fn body<'a>(&'a self, body: &'a [u8]) -> BodyRef<'a> {
        BodyRef::new(self, body)
    }

    /// Typed mutable views of a body of this layout (same conditions as [`FrameLayout::body`]).
    pub fn body_mut<'a>(&'a self, body: &'a mut [u8]) -> BodyMut<'a> {
        BodyMut::new(self, body)
    }
}

impl fmt::Display for FrameLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (hash {:016x})", self.describe(), self.hash)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descriptions_read_as_the_store_format_documents_them() {
        let default = FrameLayout::new(&LayoutConfig::default()).unwrap();
        assert_eq!(
            default.describe(),
            "v3 64x64 body=35456 rgb@0+12288 depth@12288+16384 mask@28672+4096 lidar@32768+2664"
        );
        let state_only = LayoutConfig {
            rgb: false,
            depth: false,
            mask: false,
            lidar: false,
            state: 3,
            ..LayoutConfig::default()
        };
        let state_only = FrameLayout::new(&state_only).unwrap();
        assert_eq!(state_only.describe(), "v3 64x64 body=64 state@0+12");
    }

    #[test]
    fn default_layout_offsets_are_aligned_and_disjoint() {
        let layout = FrameLayout::new(&LayoutConfig::default()).unwrap();
        let rgb = layout.range(Modality::Rgb).unwrap();
        let depth = layout.range(Modality::Depth).unwrap();
        let mask = layout.range(Modality::Mask).unwrap();
        let lidar = layout.range(Modality::Lidar).unwrap();
        assert_eq!(rgb, 0..12288);
        assert_eq!(depth, 12288..28672);
        assert_eq!(mask, 28672..32768);
        assert_eq!(lidar, 32768..35432);
        assert_eq!(layout.body_bytes(), 35456);
        assert_eq!(layout.frame_bytes(), 35584);
    }

    #[test]
    fn resolution_and_modalities_change_the_hash() {
        let a = FrameLayout::new(&LayoutConfig::default()).unwrap();
        let b = FrameLayout::new(&LayoutConfig {
            width: 128,
            height: 128,
            ..Default::default()
        })
        .unwrap();
        let c = FrameLayout::new(&LayoutConfig {
            rgb: false,
            ..Default::default()
        })
        .unwrap();
        assert_ne!(a.hash(), b.hash());
        assert_ne!(a.hash(), c.hash());
        assert!(c.range(Modality::Rgb).is_none());
        assert_eq!(c.range(Modality::Depth).unwrap().start, 0);
    }

    #[test]
    fn zero_width_is_refused_with_the_field_name() {
        let err = FrameLayout::new(&LayoutConfig {
            width: 0,
            ..Default::default()
        })
        .unwrap_err();
        assert!(err.to_string().contains("layout.width"), "{err}");
    }
}
