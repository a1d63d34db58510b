//! `sacnav-hostile`: a publisher that sends deliberately invalid frames on a collector
//! service, to check that the replay counts and drops every one of them.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use clap::Parser;
use sacnav_shared::{Config, FrameHeader, RunIpc, body_checksum};
use sacnav_shared::{FramePublisher, SyntheticSource};

/// Kinds of corruption, one per frame in turn.
const KINDS: [&str; 7] = [
    "random_bytes",
    "checksum",
    "layout",
    "collector_id",
    "goal_class",
    "nan_header",
    "nan_depth",
];

/// Sends `--count` invalid frames on collector service `--id`, cycling through every kind of
/// corruption, and prints `{"sent": N, "by_kind": {...}}`.
#[derive(Debug, Parser)]
#[command(name = "sacnav-hostile", version, about)]
struct Args {
    /// Run directory of the replay to attack.
    #[arg(long)]
    dir: PathBuf,
    /// Collector id (service) to publish on.
    #[arg(long, default_value_t = 99)]
    id: u32,
    /// Frames to send.
    #[arg(long, default_value_t = 70)]
    count: u64,
    /// Config file of the run.
    #[arg(long)]
    config: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = Config::load(args.config.as_deref())?;
    let run = RunIpc::for_dir(&args.dir)?;
    let mut publisher = FramePublisher::connect(&run, &config, args.id)?;
    let mut source = SyntheticSource::new(&config.layout, args.id, 1, (5, 50));
    let stop = AtomicBool::new(false);
    let mut by_kind = std::collections::BTreeMap::new();
    let mut noise = sacnav_shared::SplitMix64::new(0xBAD);
    for i in 0..args.count {
        let kind = KINDS[(i % KINDS.len() as u64) as usize];
        source.advance();
        let mut garbage = vec![0u8; FrameHeader::SIZE];
        garbage.iter_mut().for_each(|b| *b = noise.next_u64() as u8);
        let layout = config.layout.clone();
        publisher.publish(&stop, |h: &mut FrameHeader, body: &mut [u8]| {
            source.write(h, body);
            match kind {
                "random_bytes" => {
                    *h = bytemuck::pod_read_unaligned(&garbage);
                    body.iter_mut()
                        .zip(garbage.iter().cycle())
                        .for_each(|(b, g)| *b = *g);
                }
                "checksum" => body[body.len() / 2] ^= 0x5A,
                "layout" => h.layout_hash ^= 0xFFFF,
                "collector_id" => h.collector_id = args.id.wrapping_add(1),
                "goal_class" => h.goal_class = 42,
                "nan_header" => h.reward = f32::NAN,
                _ => {
                    let mut views = layout.body_mut(body);
                    if let Some(d) = views.depth_mut() {
                        d[0] = f32::NAN;
                    } else if let Some(p) = views.lidar_mut() {
                        p[0][0] = f32::NAN;
                    } else {
                        h.reward = f32::INFINITY;
                    }
                    h.body_checksum = body_checksum(body);
                }
            }
        })?;
        *by_kind.entry(kind).or_insert(0u64) += 1;
    }
    println!(
        "{}",
        serde_json::json!({ "sent": args.count, "by_kind": by_kind })
    );
    Ok(())
}
