//! `sacnav-hostile`: a publisher that sends deliberately invalid frames on a collector
//! service, to check that the replay counts and drops every one of them, or (`--weights`) bad
//! policy-weight blobs, to check that collectors refuse them and act on.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use clap::Parser;
use sacnav_shared::{Config, FrameHeader, RunIpc, WeightsHeader, frame_checksum};
use sacnav_shared::{FramePublisher, SplitMix64, SyntheticSource};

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
/// corruption (or, with `--mutate`, valid frames each changed by one seeded random mutation),
/// and prints `{"sent": N, "by_kind": {...}}`.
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
    /// Send valid frames each changed by one random mutation (bit flips, overwritten bytes, a
    /// changed header byte, another frame's header): every one changes at least one byte.
    #[arg(long)]
    mutate: bool,
    /// Seed of the mutations.
    #[arg(long, default_value_t = 0xBAD)]
    seed: u64,
    /// Instead of frames, send `--count` bad policy-weight blobs to the run's collectors, one
    /// every 100 ms, once the run's own weights have been seen (their network hash is reused):
    /// in turn a changed copy of the real blob under its old checksum, a truncated copy sealed
    /// anew, and random bytes sealed anew.
    #[arg(long)]
    weights: bool,
}

/// Kinds of bad weight blobs, one per blob in turn.
const BAD_WEIGHTS: [&str; 3] = ["changed", "truncated_sealed", "random_sealed"];

/// Sends `count` bad weight blobs on run `run`'s weights service (see `--weights`).
fn attack_weights(
    run: &RunIpc,
    count: u64,
    seed: u64,
) -> anyhow::Result<std::collections::BTreeMap<&'static str, u64>> {
    use iceoryx2::port::update_connections::UpdateConnections;
    use iceoryx2::prelude::AllocationStrategy;
    let node = run.node("hostile-weights")?;
    let service = RunIpc::weights_service(&node)?;
    let subscriber = service.subscriber_builder().buffer_size(1).create()?;
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    let (real, blob) = loop {
        if let Some(sample) = subscriber.receive()? {
            break (*sample.user_header(), sample.payload().to_vec());
        }
        anyhow::ensure!(
            std::time::Instant::now() < deadline,
            "no weights were published within 60 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    anyhow::ensure!(
        blob.len() > 1,
        "the run's weights blob is too short to spoil"
    );
    let publisher = service
        .publisher_builder()
        .initial_max_slice_len(blob.len())
        .allocation_strategy(AllocationStrategy::PowerOfTwo)
        .max_loaned_samples(1)
        .create()?;
    let mut rng = SplitMix64::new(seed);
    let mut by_kind = std::collections::BTreeMap::new();
    for i in 0..count {
        let kind = BAD_WEIGHTS[(i % BAD_WEIGHTS.len() as u64) as usize];
        let version = real.version + 1 + i;
        let (header, payload) = match kind {
            "changed" => {
                let mut changed = blob.clone();
                let at = rng.below(changed.len() as u64) as usize;
                changed[at] ^= (rng.next_u64() as u8) | 1;
                (
                    WeightsHeader::new(version, &blob, real.config_hash),
                    changed,
                )
            }
            "truncated_sealed" => {
                let cut = blob[..1 + rng.below(blob.len() as u64 - 1) as usize].to_vec();
                (WeightsHeader::new(version, &cut, real.config_hash), cut)
            }
            _ => {
                let junk: Vec<u8> = (0..blob.len()).map(|_| rng.next_u64() as u8).collect();
                (WeightsHeader::new(version, &junk, real.config_hash), junk)
            }
        };
        let _ = publisher.update_connections();
        let mut sample = publisher.loan_slice_uninit(payload.len())?;
        *sample.user_header_mut() = header;
        sample.write_from_slice(&payload).send()?;
        *by_kind.entry(kind).or_insert(0u64) += 1;
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    Ok(by_kind)
}

/// Kinds of random mutation of a valid frame, one chosen per frame.
const MUTATIONS: [&str; 4] = [
    "bit_flips",
    "overwritten_bytes",
    "header_byte",
    "other_header",
];

/// One seeded mutation of a valid frame: XORs with non-zero values at distinct byte offsets of
/// header + body, or the header of another frame. Either changes at least one byte.
enum Mutation {
    Xor(Vec<(usize, u8)>),
    OtherHeader(FrameHeader),
}

impl Mutation {
    /// Draws mutation `kind` for frames of `frame_len` bytes from `rng`; `other` is another
    /// valid header.
    fn draw(kind: &str, rng: &mut SplitMix64, frame_len: usize, other: FrameHeader) -> Self {
        let len = frame_len as u64;
        let mut xors: Vec<(usize, u8)> = Vec::new();
        let xor = |xors: &mut Vec<(usize, u8)>, at: u64, value: u8| {
            if !xors.iter().any(|&(i, _)| i == at as usize) {
                xors.push((at as usize, value));
            }
        };
        match kind {
            "bit_flips" => {
                for _ in 0..1 + rng.below(8) {
                    let bit = rng.below(len * 8);
                    xor(&mut xors, bit / 8, 1 << (bit % 8));
                }
            }
            "overwritten_bytes" => {
                let run = 1 + rng.below(64);
                let start = rng.below(len - run);
                for at in start..start + run {
                    xor(&mut xors, at, (rng.next_u64() as u8) | 1);
                }
            }
            "header_byte" => {
                let at = rng.below(FrameHeader::SIZE as u64);
                xor(&mut xors, at, (rng.next_u64() as u8) | 1);
            }
            _ => return Self::OtherHeader(other),
        }
        Self::Xor(xors)
    }

    /// Applies the mutation to a frame.
    fn apply(&self, header: &mut FrameHeader, body: &mut [u8]) {
        match self {
            Self::Xor(xors) => {
                for &(at, value) in xors {
                    if at < FrameHeader::SIZE {
                        bytemuck::bytes_of_mut(header)[at] ^= value;
                    } else {
                        body[at - FrameHeader::SIZE] ^= value;
                    }
                }
            }
            Self::OtherHeader(other) => *header = *other,
        }
    }
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let config = Config::load(args.config.as_deref())?;
    let run = RunIpc::for_dir(&args.dir)?;
    if args.weights {
        let by_kind = attack_weights(&run, args.count, args.seed)?;
        println!(
            "{}",
            serde_json::json!({ "sent": args.count, "by_kind": by_kind })
        );
        return Ok(());
    }
    let mut publisher = FramePublisher::connect(&run, &config, args.id)?;
    let mut source = SyntheticSource::new(&config.layout, args.id, 1, (5, 50));
    let stop = AtomicBool::new(false);
    let mut by_kind = std::collections::BTreeMap::new();
    let mut noise = SplitMix64::new(0xBAD);
    let mut rng = SplitMix64::new(args.seed);
    let mut other = SyntheticSource::new(&config.layout, args.id, 2, (5, 50));
    let mut other_body = vec![0u8; config.layout.body_bytes()];
    for i in 0..args.count {
        if args.mutate {
            let kind = MUTATIONS[rng.below(MUTATIONS.len() as u64) as usize];
            source.advance();
            other.advance();
            let mut other_header = FrameHeader::default();
            other.write(&mut other_header, &mut other_body);
            let mutation =
                Mutation::draw(kind, &mut rng, config.layout.frame_bytes(), other_header);
            // A re-sent frame is written again the same way: the mutation is drawn once.
            publisher.publish(&stop, |h: &mut FrameHeader, body: &mut [u8]| {
                source.write(h, body);
                mutation.apply(h, body);
            })?;
            *by_kind.entry(kind).or_insert(0u64) += 1;
            continue;
        }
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
                    h.checksum = frame_checksum(h, body);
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
