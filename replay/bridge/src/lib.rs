//! Collectors on other machines: the sacnav bridge carries a run's frames and the learner's
//! weights between hosts over [zenoh](https://zenoh.io), so the replay, the store and the
//! learner do not change.
//!
//! On a collector machine, [`Export`] takes the frames of the local collectors from their
//! iceoryx2 services exactly as the replay would (the same discovery; a collector whose frames
//! cannot be sent blocks instead of losing them) and puts each frame, header and body bytes
//! unchanged, on the zenoh key `sacnav/<run>/frames/<id>`; it passes the learner's weights back
//! to the local collectors. On the replay's machine, [`Import`] admits each export's range of
//! collector ids (refusing one that overlaps another's, or the ids of the replay's own
//! collectors), publishes every frame it receives into the replay's iceoryx2 service of that
//! collector (one copy, into a loaned sample), and serves the newest weights. Frames keep
//! their checksums end to end; the replay validates them as it does any collector's.
//!
//! ```
//! use sacnav_bridge::{BridgeKeys, IdRange};
//!
//! // The machine with collectors 64..128 carries them for run "lab".
//! let ids: IdRange = "64..128".parse().unwrap();
//! let keys = BridgeKeys::new("lab").unwrap();
//! assert_eq!(keys.frames(70), "sacnav/lab/frames/70");
//! assert_eq!(keys.collector_id_of(&keys.frames(70)), Some(70));
//! assert!(ids.contains(70) && !ids.overlaps(&"0..64".parse().unwrap()));
//! ```

#![cfg_attr(test, allow(clippy::unwrap_used))]

mod bridge_keys;
mod bridge_session;
mod bridge_status;
mod export;
mod export_error;
mod export_sink;
mod id_range;
mod import;
mod registration;
mod registry;
mod run_certificates;
mod weights_counters;
mod wire;
mod worker;

pub use bridge_keys::{BridgeKeys, NameError, check_name};
pub use bridge_session::{LinkSecurity, Role, SessionError, check_endpoint, open_session};
pub use bridge_status::{ExportStatus, ImportStatus, write_status};
pub use export::{Export, ExportOptions};
pub use export_error::ExportError;
pub use id_range::{IdRange, IdRangeError};
pub use import::{Import, ImportError, ImportOptions};
pub use registration::{RegisterAnswer, RegisterError, Registration};
pub use registry::{ExportEntry, Registry};
pub use run_certificates::{CertificatesError, IssuedPair, RunCertificates, make_run_certificates};
pub use wire::{WireError, frame_message, split_frame, split_weights, weights_message};
pub use worker::Worker;
