//! The baseline a serializer-based pipeline would be: the same frames, serialized with postcard
//! and sent over a Unix domain socket to a process that deserializes and checks each one.

use std::io::{BufReader, BufWriter, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::process::Command as Process;
use std::time::{Duration, Instant};

use anyhow::ensure;
use sacnav_shared::{Config, FrameHeader, FrameLayout, SyntheticSource, frame_checksum};
use serde::{Deserialize, Serialize};

use super::report::SocketFigures;
use crate::Proc;

/// A frame as a serializer-based pipeline would ship it.
#[derive(Debug, Serialize, Deserialize)]
struct WireFrame {
    collector_id: u32,
    episode_id: u64,
    step: u32,
    flags: u16,
    goal_class: u32,
    action: [f32; 2],
    prev_action: [f32; 2],
    reward: f32,
    geodesic: f32,
    pose: [f32; 3],
    checksum: u64,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    mask: Vec<u8>,
    lidar: Vec<f32>,
}

/// What the socket sink measured.
#[derive(Debug, Serialize, Deserialize)]
pub struct SinkFigures {
    /// Frames received and checked.
    pub frames: u64,
    /// Frames per second.
    pub frames_per_s: f64,
}

/// Sends `frames` synthetic frames through the sink process and measures it.
pub fn socket_baseline(
    base: &Path,
    layout: &FrameLayout,
    frames: u64,
) -> anyhow::Result<SocketFigures> {
    let path = base.join("baseline.sock");
    let _ = std::fs::remove_file(&path);
    let exe = std::env::current_exe()?;
    let mut cmd = Process::new(exe);
    cmd.args(["socket-sink", "--socket"])
        .arg(&path)
        .args(["--frames", &frames.to_string()]);
    let mut sink = Proc::spawn("socket-sink", &mut cmd)?;
    let deadline = Instant::now() + Duration::from_secs(10);
    let stream = loop {
        match UnixStream::connect(&path) {
            Ok(s) => break s,
            Err(_) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(10)),
            Err(e) => return Err(e.into()),
        }
    };
    let mut out = BufWriter::with_capacity(1 << 20, stream);
    let mut source = SyntheticSource::new(layout, 0, 1, (5, 250));
    let mut storage = vec![0u64; layout.body_bytes() / 8];
    let body: &mut [u8] = bytemuck::cast_slice_mut(&mut storage);
    let mut h = FrameHeader::default();
    for _ in 0..frames {
        source.advance();
        source.write(&mut h, body);
        let v = layout.body(body);
        let wire = WireFrame {
            collector_id: h.collector_id,
            episode_id: h.episode_id,
            step: h.step,
            flags: h.flags,
            goal_class: h.goal_class,
            action: h.action,
            prev_action: h.prev_action,
            reward: h.reward,
            geodesic: h.geodesic,
            pose: h.pose,
            checksum: h.checksum,
            rgb: v.rgb().unwrap_or_default().to_vec(),
            depth: v.depth().unwrap_or_default().to_vec(),
            mask: v.mask().unwrap_or_default().to_vec(),
            lidar: v
                .lidar()
                .unwrap_or_default()
                .iter()
                .flatten()
                .copied()
                .collect(),
        };
        let bytes = postcard::to_stdvec(&wire)?;
        out.write_all(&(bytes.len() as u64).to_le_bytes())?;
        out.write_all(&bytes)?;
    }
    out.flush()?;
    drop(out);
    let text = sink.wait_success(Duration::from_secs(600))?;
    let sunk: SinkFigures = serde_json::from_str(text.trim())?;
    Ok(SocketFigures {
        frames_per_s: sunk.frames_per_s,
        gbps: sunk.frames_per_s * layout.frame_bytes() as f64 / 1e9,
        serializer: "postcard 1 (serde)".into(),
    })
}

/// The sink: receives `frames` frames on `path`, rebuilds and checks each.
pub fn socket_sink(path: &Path, frames: u64) -> anyhow::Result<SinkFigures> {
    let listener = UnixListener::bind(path)?;
    let (stream, _) = listener.accept()?;
    let mut input = BufReader::with_capacity(1 << 20, stream);
    let layout = Config::load(None)?.layout;
    let mut buf = Vec::new();
    let mut rebuilt = vec![0u64; layout.body_bytes() / 8];
    let mut start = None;
    let mut ok = 0u64;
    for _ in 0..frames {
        let mut len = [0u8; 8];
        input.read_exact(&mut len)?;
        buf.resize(u64::from_le_bytes(len) as usize, 0);
        input.read_exact(&mut buf)?;
        start.get_or_insert_with(Instant::now);
        let wire: WireFrame = postcard::from_bytes(&buf)?;
        // Check it as the replay checks a frame: rebuild the header and the body, compare the
        // checksum.
        let body: &mut [u8] = bytemuck::cast_slice_mut(&mut rebuilt);
        let mut views = layout.body_mut(body);
        if let Some(d) = views.rgb_mut() {
            d.copy_from_slice(&wire.rgb);
        }
        if let Some(d) = views.depth_mut() {
            d.copy_from_slice(&wire.depth);
        }
        if let Some(d) = views.mask_mut() {
            d.copy_from_slice(&wire.mask);
        }
        if let Some(d) = views.lidar_mut() {
            bytemuck::cast_slice_mut::<[f32; 3], f32>(d).copy_from_slice(&wire.lidar);
        }
        let mut h = FrameHeader::new(&layout);
        h.collector_id = wire.collector_id;
        h.episode_id = wire.episode_id;
        h.step = wire.step;
        h.flags = wire.flags;
        h.goal_class = wire.goal_class;
        h.action = wire.action;
        h.prev_action = wire.prev_action;
        h.reward = wire.reward;
        h.geodesic = wire.geodesic;
        h.pose = wire.pose;
        if frame_checksum(&h, body) == wire.checksum {
            ok += 1;
        }
    }
    let secs = start.map_or(0.0, |s| s.elapsed().as_secs_f64());
    ensure!(
        ok == frames,
        "{} of {frames} frames arrived corrupted",
        frames - ok
    );
    Ok(SinkFigures {
        frames,
        frames_per_s: frames as f64 / secs.max(1e-9),
    })
}
