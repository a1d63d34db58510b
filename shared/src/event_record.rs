//! The records of a TensorBoard event file: TFRecord framing around `tensorflow.Event`
//! protocol buffers, encoded by hand (the few fields a scalar needs).
//!
//! A record is `length: u64 LE`, `masked_crc32c(length): u32 LE`, `data`,
//! `masked_crc32c(data): u32 LE`. The events written are
//!
//! ```text
//! Event   { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
//! Summary { repeated Value value = 1; }
//! Value   { string tag = 1; float simple_value = 2; }
//! ```

use crate::crc32c::masked_crc32c;

/// The version string of the first event of every file.
pub const EVENT_FILE_VERSION: &str = "brain.Event:2";

/// Bytes of a record's framing: the length, its checksum and the data's checksum.
const FRAMING: usize = 8 + 4 + 4;

/// One event: a time, a step and either the file's version or named scalars.
#[derive(Debug, Clone, PartialEq)]
pub struct EventRecord {
    /// Seconds since the Unix epoch.
    pub wall_time: f64,
    /// The step the scalars belong to (updates, environment steps).
    pub step: i64,
    /// The file's version (the first event of a file), or none.
    pub file_version: Option<String>,
    /// The scalars: a tag (`group/name`) and a value each.
    pub scalars: Vec<(String, f32)>,
}

impl EventRecord {
    /// The first event of a file: its version.
    pub fn version(wall_time: f64) -> Self {
        Self {
            wall_time,
            step: 0,
            file_version: Some(EVENT_FILE_VERSION.to_owned()),
            scalars: Vec::new(),
        }
    }

    /// The `tensorflow.Event` protocol buffer of this event.
    pub fn encode_proto(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(32 + 24 * self.scalars.len());
        key(&mut out, 1, WIRE_FIXED64);
        out.extend_from_slice(&self.wall_time.to_le_bytes());
        if self.step != 0 {
            key(&mut out, 2, WIRE_VARINT);
            // int64 is the two's complement as a 64-bit varint.
            varint(&mut out, self.step as u64);
        }
        if let Some(version) = &self.file_version {
            bytes_field(&mut out, 3, version.as_bytes());
        }
        if !self.scalars.is_empty() {
            let mut summary = Vec::new();
            for (tag, value) in &self.scalars {
                let mut v = Vec::with_capacity(tag.len() + 8);
                bytes_field(&mut v, 1, tag.as_bytes());
                key(&mut v, 2, WIRE_FIXED32);
                v.extend_from_slice(&value.to_le_bytes());
                bytes_field(&mut summary, 1, &v);
            }
            bytes_field(&mut out, 5, &summary);
        }
        out
    }

    /// This event framed as one TFRecord, ready to append to an event file.
    pub fn encode(&self) -> Vec<u8> {
        frame(&self.encode_proto())
    }

    /// The event of a `tensorflow.Event` protocol buffer, as far as this module writes them:
    /// unknown fields are skipped; `None` for bytes that are not a protocol buffer.
    pub fn decode_proto(mut data: &[u8]) -> Option<Self> {
        let mut event = Self {
            wall_time: 0.0,
            step: 0,
            file_version: None,
            scalars: Vec::new(),
        };
        while !data.is_empty() {
            let (field, wire) = read_key(&mut data)?;
            match (field, wire) {
                (1, WIRE_FIXED64) => event.wall_time = f64::from_le_bytes(take(&mut data)?),
                (2, WIRE_VARINT) => event.step = read_varint(&mut data)? as i64,
                (3, WIRE_BYTES) => {
                    let s = read_bytes(&mut data)?;
                    event.file_version = Some(String::from_utf8(s.to_vec()).ok()?);
                }
                (5, WIRE_BYTES) => {
                    let mut summary = read_bytes(&mut data)?;
                    while !summary.is_empty() {
                        let (field, wire) = read_key(&mut summary)?;
                        let value = read_value(&mut summary, wire)?;
                        if field == 1 && wire == WIRE_BYTES {
                            event.scalars.push(decode_value(value)?);
                        }
                    }
                }
                (_, wire) => {
                    read_value(&mut data, wire)?;
                }
            }
        }
        Some(event)
    }
}

/// `data` framed as one TFRecord.
pub fn frame(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(FRAMING + data.len());
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc32c(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc32c(data).to_le_bytes());
    out
}

/// The records of `bytes` up to the first that is cut short or fails its checksums, and the
/// length of that intact prefix.
pub fn intact_records(bytes: &[u8]) -> (Vec<&[u8]>, usize) {
    let mut records = Vec::new();
    let mut at = 0;
    while let Some(head) = bytes.get(at..at + 12) {
        let (len, len_crc) = head.split_at(8);
        let len_crc = u32::from_le_bytes([len_crc[0], len_crc[1], len_crc[2], len_crc[3]]);
        if masked_crc32c(len) != len_crc {
            break;
        }
        let mut n = [0u8; 8];
        n.copy_from_slice(len);
        let Ok(n) = usize::try_from(u64::from_le_bytes(n)) else {
            break;
        };
        let end = match at.checked_add(FRAMING).and_then(|e| e.checked_add(n)) {
            Some(end) if end <= bytes.len() => end,
            _ => break,
        };
        let data = &bytes[at + 12..end - 4];
        let c = &bytes[end - 4..end];
        if masked_crc32c(data) != u32::from_le_bytes([c[0], c[1], c[2], c[3]]) {
            break;
        }
        records.push(data);
        at = end;
    }
    (records, at)
}

const WIRE_VARINT: u8 = 0;
const WIRE_FIXED64: u8 = 1;
const WIRE_BYTES: u8 = 2;
const WIRE_FIXED32: u8 = 5;

fn key(out: &mut Vec<u8>, field: u32, wire: u8) {
    varint(out, (u64::from(field) << 3) | u64::from(wire));
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

fn bytes_field(out: &mut Vec<u8>, field: u32, bytes: &[u8]) {
    key(out, field, WIRE_BYTES);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

fn read_varint(data: &mut &[u8]) -> Option<u64> {
    let mut v = 0u64;
    for shift in (0..64).step_by(7) {
        let (&b, rest) = data.split_first()?;
        *data = rest;
        v |= u64::from(b & 0x7F) << shift;
        if b & 0x80 == 0 {
            return Some(v);
        }
    }
    None
}

fn read_key(data: &mut &[u8]) -> Option<(u64, u8)> {
    let k = read_varint(data)?;
    Some((k >> 3, (k & 7) as u8))
}

fn take<const N: usize>(data: &mut &[u8]) -> Option<[u8; N]> {
    let (head, rest) = data.split_at_checked(N)?;
    *data = rest;
    head.try_into().ok()
}

fn read_bytes<'a>(data: &mut &'a [u8]) -> Option<&'a [u8]> {
    let n = usize::try_from(read_varint(data)?).ok()?;
    let (head, rest) = data.split_at_checked(n)?;
    *data = rest;
    Some(head)
}

/// Skips (and returns, for bytes) one value of wire type `wire`.
fn read_value<'a>(data: &mut &'a [u8], wire: u8) -> Option<&'a [u8]> {
    match wire {
        WIRE_VARINT => read_varint(data).map(|_| &[][..]),
        WIRE_FIXED64 => take::<8>(data).map(|_| &[][..]),
        WIRE_BYTES => read_bytes(data),
        WIRE_FIXED32 => take::<4>(data).map(|_| &[][..]),
        _ => None,
    }
}

fn decode_value(mut v: &[u8]) -> Option<(String, f32)> {
    let (mut tag, mut value) = (String::new(), 0.0f32);
    while !v.is_empty() {
        match read_key(&mut v)? {
            (1, WIRE_BYTES) => tag = String::from_utf8(read_bytes(&mut v)?.to_vec()).ok()?,
            (2, WIRE_FIXED32) => value = f32::from_le_bytes(take(&mut v)?),
            (_, wire) => {
                read_value(&mut v, wire)?;
            }
        }
    }
    Some((tag, value))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalars() -> EventRecord {
        EventRecord {
            wall_time: 1_766_400_000.25,
            step: 300_000,
            file_version: None,
            scalars: vec![
                ("learner/alpha".into(), 0.125),
                ("learner/q_mean".into(), -3.5),
            ],
        }
    }

    #[test]
    fn an_event_reads_back_as_written() {
        for event in [EventRecord::version(12.5), scalars()] {
            let bytes = event.encode();
            let (records, len) = intact_records(&bytes);
            assert_eq!(len, bytes.len());
            assert_eq!(records.len(), 1);
            assert_eq!(EventRecord::decode_proto(records[0]), Some(event));
        }
    }

    #[test]
    fn the_proto_bytes_are_the_ones_protobuf_writes() {
        // Event { wall_time: 2.0, step: 300, summary { value { tag: "a" simple_value: 1.0 } } }
        // as the protobuf package serializes it (tensorboard.compat.proto.event_pb2).
        let event = EventRecord {
            wall_time: 2.0,
            step: 300,
            file_version: None,
            scalars: vec![("a".into(), 1.0)],
        };
        let expected = [
            0x09, 0, 0, 0, 0, 0, 0, 0, 0x40, // wall_time = 2.0
            0x10, 0xAC, 0x02, // step = 300
            0x2A, 0x0A, 0x0A, 0x08, // summary (10 bytes) { value (8 bytes) {
            0x0A, 0x01, b'a', // tag = "a"
            0x15, 0, 0, 0x80, 0x3F, // simple_value = 1.0
        ];
        assert_eq!(event.encode_proto(), expected);
    }

    #[test]
    fn a_torn_or_damaged_record_ends_the_intact_prefix() {
        let one = scalars().encode();
        let mut bytes = [one.clone(), one.clone()].concat();
        let (records, len) = intact_records(&bytes);
        assert_eq!((records.len(), len), (2, 2 * one.len()));
        // Cut short inside the second record.
        let (records, len) = intact_records(&bytes[..one.len() + 20]);
        assert_eq!((records.len(), len), (1, one.len()));
        // A flipped bit in the second record's data.
        bytes[one.len() + 14] ^= 1;
        let (records, len) = intact_records(&bytes);
        assert_eq!((records.len(), len), (1, one.len()));
        // A length whose checksum fails.
        bytes[0] ^= 1;
        assert_eq!(intact_records(&bytes).1, 0);
    }
}
