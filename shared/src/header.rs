//! The fixed-size header at the start of every frame.

use bytemuck::{Pod, Zeroable};
use iceoryx2::prelude::ZeroCopySend;

use crate::layout::FrameLayout;

/// Number of goal classes.
pub const NUM_GOAL_CLASSES: u32 = 9;

/// Goal class names, indexed by [`FrameHeader::goal_class`].
pub const GOAL_CLASSES: [&str; NUM_GOAL_CLASSES as usize] = [
    "bed",
    "chair",
    "microwave",
    "refrigerator",
    "table",
    "toilet",
    "oven",
    "tv",
    "sofa",
];

/// Bits of [`FrameHeader::flags`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameFlags;

impl FrameFlags {
    /// First step of an episode (`step == 0`).
    pub const EPISODE_START: u16 = 1 << 0;
    /// The episode ended in a terminal state (success): no bootstrapping past it.
    pub const TERMINAL: u16 = 1 << 1;
    /// The episode was cut by the step limit: bootstrap past it.
    pub const TRUNCATED: u16 = 1 << 2;
    /// The commanded motion was blocked by an obstacle.
    pub const COLLISION: u16 = 1 << 3;
    /// The goal was reached at this step.
    pub const SUCCESS: u16 = 1 << 4;
    /// The previous step's motion was blocked: the bump sensor the policy observes at this
    /// step (never set at step 0).
    pub const BUMPED: u16 = 1 << 5;
    /// Every defined bit.
    pub const ALL: u16 = 0x3F;
}

/// The header of a frame: 128 bytes, `#[repr(C)]`, no implicit padding (checked at compile
/// time by `Pod`), shared verbatim through iceoryx2 and stored verbatim in the replay shards.
///
/// All numbers are little-endian (the host order of every supported platform). Byte offsets are
/// listed in `replay/store/FORMAT.md`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable, ZeroCopySend)]
#[type_name("sacnav::FrameHeader")]
pub struct FrameHeader {
    /// [`FrameHeader::MAGIC`].
    pub magic: u32,
    /// [`FrameLayout::VERSION`] of the writer.
    pub layout_version: u16,
    /// [`FrameFlags`] bits.
    pub flags: u16,
    /// [`FrameLayout::hash`] of the writer.
    pub layout_hash: u64,
    /// Id of the collector that produced the frame.
    pub collector_id: u32,
    /// Goal class, `0..9` (see [`GOAL_CLASSES`]).
    pub goal_class: u32,
    /// Episode id, unique per collector incarnation.
    pub episode_id: u64,
    /// Step index within the episode, from 0.
    pub step: u32,
    /// Reserved, zero.
    pub reserved0: u32,
    /// Action taken at this step: (linear m/s, angular rad/s).
    pub action: [f32; 2],
    /// Action taken at the previous step (zero at episode start).
    pub prev_action: [f32; 2],
    /// Reward received for `action`.
    pub reward: f32,
    /// Geodesic distance to the goal at this step, metres.
    pub geodesic: f32,
    /// Robot pose: x (m), y (m), yaw (rad).
    pub pose: [f32; 3],
    /// Reserved, zero.
    pub reserved1: u32,
    /// [`crate::frame_checksum`] of this header (this field read as zero) and the body that
    /// follows: written last.
    pub checksum: u64,
    /// Reserved for later fields, zero.
    pub reserved2: [u32; 10],
}

const _: () = assert!(size_of::<FrameHeader>() == FrameHeader::SIZE);
const _: () = assert!(core::mem::offset_of!(FrameHeader, episode_id) == 24);
const _: () = assert!(core::mem::offset_of!(FrameHeader, pose) == 64);
const _: () = assert!(core::mem::offset_of!(FrameHeader, checksum) == 80);

impl Default for FrameHeader {
    /// All zero (no magic): a header not yet written.
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

impl FrameHeader {
    /// Size in bytes.
    pub const SIZE: usize = 128;
    /// `b"SNVF"` read as a little-endian u32.
    pub const MAGIC: u32 = u32::from_le_bytes(*b"SNVF");

    /// A zeroed header stamped with the magic and `layout`'s version and hash.
    pub fn new(layout: &FrameLayout) -> Self {
        Self {
            magic: Self::MAGIC,
            layout_version: FrameLayout::VERSION,
            layout_hash: layout.hash(),
            ..Zeroable::zeroed()
        }
    }

    /// Whether `flag` (a [`FrameFlags`] constant) is set.
    pub fn has(&self, flag: u16) -> bool {
        self.flags & flag != 0
    }

    /// The header's floating-point fields.
    pub fn floats(&self) -> [f32; 9] {
        [
            self.action[0],
            self.action[1],
            self.prev_action[0],
            self.prev_action[1],
            self.reward,
            self.geodesic,
            self.pose[0],
            self.pose[1],
            self.pose[2],
        ]
    }
}
