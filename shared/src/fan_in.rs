//! Frames from every collector of a run into one sink: discovery of the collectors' frame
//! services, a round-robin drain, a status tick, the wait for the collectors' wake-up event
//! and the departure of collectors that are gone. The replay's ingest and the bridge's export
//! are two sinks of it.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::prelude::*;

use crate::config::Config;
use crate::fan_in_sink::{Admit, FanInSink, Flow};
use crate::frame_subscriber::FrameSubscriber;
use crate::publisher_presence::PublisherPresence;
use crate::run::{RunIpc, RunIpcError, WakeService};

/// Frames taken from one collector before the others get a turn.
pub const BATCH_PER_STREAM: usize = 64;

/// Why a fan-in could not start.
#[derive(Debug, thiserror::Error)]
pub enum FanInError {
    /// iceoryx2 setup failed.
    #[error(transparent)]
    Ipc(#[from] RunIpcError),
    /// The wake-up listener could not be created.
    #[error("iceoryx2: creating the wake-up listener")]
    Listener(#[source] ListenerCreateError),
}

struct Lane {
    frames_in: FrameSubscriber,
    presence: PublisherPresence,
}

/// The collecting side of a run's frame services; see the [module](self) docs.
pub struct FanIn {
    name: &'static str,
    node: Node<ipc::Service>,
    run: RunIpc,
    config: Config,
    listener: Listener<ipc::Service>,
    _wake: WakeService,
    lanes: BTreeMap<u32, Lane>,
    cleaned_at_start: u64,
}

impl std::fmt::Debug for FanIn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FanIn")
            .field("name", &self.name)
            .field("collectors", &self.lanes.keys().collect::<Vec<_>>())
            .finish()
    }
}

impl FanIn {
    /// Joins `run`'s iceoryx2 domain as node `name` (cleaning the resources of dead
    /// processes) and listens for the collectors' wake-up event; `name` also heads its log
    /// lines.
    pub fn new(name: &'static str, run: RunIpc, config: Config) -> Result<Self, FanInError> {
        let node = run.node(name)?;
        let cleaned_at_start = RunIpc::cleanup_dead_nodes(&node);
        let wake = RunIpc::wake_service(&node, &config)?;
        let listener = wake
            .listener_builder()
            .create()
            .map_err(FanInError::Listener)?;
        Ok(Self {
            name,
            node,
            run,
            config,
            listener,
            _wake: wake,
            lanes: BTreeMap::new(),
            cleaned_at_start,
        })
    }

    /// Dead processes whose resources were removed when the fan-in started.
    pub fn cleaned_at_start(&self) -> u64 {
        self.cleaned_at_start
    }

    /// Removes the resources of the run's dead processes now (as [`FanIn::discover`] does
    /// each time); the number of processes cleaned.
    pub fn clean_dead_nodes(&self) -> u64 {
        RunIpc::cleanup_dead_nodes(&self.node)
    }

    /// The collectors subscribed to now, in order.
    pub fn collectors(&self) -> impl Iterator<Item = u32> + '_ {
        self.lanes.keys().copied()
    }

    /// Runs until `stop` is set: every `replay.status_interval` discovers collectors, then
    /// calls `tick`; between ticks drains, and sleeps on the wake-up event while every queue
    /// is empty (no spinning). Once stopped, hands over what is still queued.
    pub fn run<S: FanInSink>(
        &mut self,
        sink: &mut S,
        stop: &AtomicBool,
        mut tick: impl FnMut(&mut S, &Self) -> Result<(), S::Error>,
    ) -> Result<(), S::Error> {
        let interval = self.config.replay.status_interval();
        let mut next_tick = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let now = Instant::now();
            if now >= next_tick {
                self.discover(sink, now)?;
                tick(sink, self)?;
                next_tick = now + interval;
            }
            if self.drain(sink)? == 0 {
                self.wait(next_tick, interval);
            }
        }
        self.drain(sink)?;
        Ok(())
    }

    /// Sleeps until a collector signals a frame, `next_tick` or `interval`, whichever comes
    /// first.
    fn wait(&self, next_tick: Instant, interval: Duration) {
        let wait = RunIpc::wake_wait(next_tick, interval);
        let _ = self.listener.timed_wait(|_| {}, wait);
    }

    /// Hands every queued frame of every ready collector to `sink`, [`BATCH_PER_STREAM`] of
    /// one collector at a time, until all those queues are empty; returns how many.
    pub fn drain<S: FanInSink>(&mut self, sink: &mut S) -> Result<usize, S::Error> {
        let mut total = 0;
        loop {
            let mut round = 0;
            for (&id, lane) in &self.lanes {
                if !sink.ready(id) {
                    continue;
                }
                for _ in 0..BATCH_PER_STREAM {
                    let frame = match lane.frames_in.receive() {
                        Ok(Some(f)) => f,
                        Ok(None) => break,
                        Err(e) => {
                            tracing::warn!(fan_in = %self.name, "receive from collector {id} failed: {e}");
                            break;
                        }
                    };
                    round += 1;
                    if sink.frame(id, frame)? == Flow::NextStream {
                        break;
                    }
                }
            }
            total += round;
            if round == 0 {
                if total > 0 {
                    sink.drained(total);
                }
                return Ok(total);
            }
        }
    }

    /// Cleans dead processes' resources, subscribes to the new collectors the sink admits
    /// and, once their last frames are handed over, lets go of those that are gone.
    pub fn discover<S: FanInSink>(&mut self, sink: &mut S, now: Instant) -> Result<(), S::Error> {
        RunIpc::cleanup_dead_nodes(&self.node);
        for id in self.run.collector_ids() {
            if self.lanes.contains_key(&id) || sink.admit(id, self.lanes.len()) == Admit::Refuse {
                continue;
            }
            match FrameSubscriber::open(&self.node, id, &self.config) {
                Ok(frames_in) => {
                    sink.joined(id)?;
                    let presence = PublisherPresence::new(now);
                    self.lanes.insert(
                        id,
                        Lane {
                            frames_in,
                            presence,
                        },
                    );
                }
                Err(e) => {
                    tracing::warn!(fan_in = %self.name, "cannot subscribe to collector {id}: {e}")
                }
            }
        }
        let gone: Vec<u32> = self
            .lanes
            .iter_mut()
            .filter_map(|(&id, lane)| {
                lane.presence
                    .is_gone(lane.frames_in.publishers(), now)
                    .then_some(id)
            })
            .collect();
        if !gone.is_empty() {
            // What the departed publishers left in the queues is taken first.
            self.drain(sink)?;
            for id in gone {
                self.lanes.remove(&id);
                sink.departed(id)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame_publisher::FramePublisher;
    use crate::frame_subscriber::FrameReceived;

    /// A sink that writes down what the fan-in hands it.
    #[derive(Default)]
    struct Recorder {
        refused: Vec<u32>,
        held: Vec<u32>,
        asked: Vec<u32>,
        joined: Vec<u32>,
        /// (collector, step) of each frame, in the order handed over.
        frames: Vec<(u32, u32)>,
        departed: Vec<u32>,
        drains: Vec<usize>,
    }

    impl FanInSink for Recorder {
        type Error = std::convert::Infallible;

        fn admit(&mut self, id: u32, _connected: usize) -> Admit {
            self.asked.push(id);
            if self.refused.contains(&id) {
                Admit::Refuse
            } else {
                Admit::Take
            }
        }

        fn joined(&mut self, id: u32) -> Result<(), Self::Error> {
            self.joined.push(id);
            Ok(())
        }

        fn ready(&mut self, id: u32) -> bool {
            !self.held.contains(&id)
        }

        fn frame(&mut self, id: u32, frame: FrameReceived) -> Result<Flow, Self::Error> {
            self.frames.push((id, frame.user_header().step));
            Ok(Flow::Continue)
        }

        fn drained(&mut self, frames: usize) {
            self.drains.push(frames);
        }

        fn departed(&mut self, id: u32) -> Result<(), Self::Error> {
            self.departed.push(id);
            Ok(())
        }
    }

    fn publish(publisher: &mut FramePublisher, steps: std::ops::Range<u32>) {
        let stop = AtomicBool::new(false);
        for step in steps {
            let sent = publisher.publish(&stop, |h, _body| h.step = step).unwrap();
            assert!(sent);
        }
    }

    fn steps(id: u32, steps: std::ops::Range<u32>) -> Vec<(u32, u32)> {
        steps.map(|s| (id, s)).collect()
    }

    #[test]
    fn frames_come_round_robin_held_streams_wait_and_a_departed_collector_is_drained_first() {
        let dir = tempfile::tempdir().unwrap();
        let config = Config::from_toml("[replay]\nsubscriber_buffer = 256\n", "test").unwrap();
        let run = RunIpc::for_dir(dir.path()).unwrap();
        let mut one = FramePublisher::connect(&run, &config, 1).unwrap();
        let mut two = FramePublisher::connect(&run, &config, 2).unwrap();
        let _three = FramePublisher::connect(&run, &config, 3).unwrap();
        let mut fan_in = FanIn::new("fan-in-test", run.clone(), config).unwrap();
        let mut sink = Recorder {
            refused: vec![3],
            ..Recorder::default()
        };

        fan_in.discover(&mut sink, Instant::now()).unwrap();
        // Services are found in the order of their files.
        sink.asked.sort_unstable();
        sink.joined.sort_unstable();
        assert_eq!(sink.asked, [1, 2, 3]);
        assert_eq!(
            sink.joined,
            [1, 2],
            "the refused collector is not subscribed to"
        );
        assert_eq!(fan_in.collectors().collect::<Vec<_>>(), [1, 2]);

        // Two full batches and the rest of each queue, taken in turns.
        publish(&mut one, 0..100);
        publish(&mut two, 0..100);
        assert_eq!(fan_in.drain(&mut sink).unwrap(), 200);
        let n = BATCH_PER_STREAM as u32;
        let expected: Vec<(u32, u32)> = [
            steps(1, 0..n),
            steps(2, 0..n),
            steps(1, n..100),
            steps(2, n..100),
        ]
        .concat();
        assert_eq!(sink.frames, expected);
        assert_eq!(sink.drains, [200]);
        assert_eq!(fan_in.drain(&mut sink).unwrap(), 0, "nothing queued");
        assert_eq!(sink.drains, [200], "an empty drain is not reported");

        // A stream that is not ready keeps its frames queued until it is.
        sink.frames.clear();
        sink.held = vec![2];
        publish(&mut one, 100..110);
        publish(&mut two, 100..110);
        assert_eq!(fan_in.drain(&mut sink).unwrap(), 10);
        assert_eq!(sink.frames, steps(1, 100..110));
        sink.held.clear();
        assert_eq!(fan_in.drain(&mut sink).unwrap(), 10);
        assert_eq!(sink.frames[10..], steps(2, 100..110)[..]);

        // A collector that leaves: what it queued is handed over, then it departs.
        sink.frames.clear();
        publish(&mut one, 110..115);
        drop(one);
        fan_in.discover(&mut sink, Instant::now()).unwrap();
        assert_eq!(sink.frames, steps(1, 110..115));
        assert_eq!(sink.departed, [1]);
        assert_eq!(fan_in.collectors().collect::<Vec<_>>(), [2]);
        assert_eq!(sink.joined, [1, 2], "nothing is subscribed to twice");

        // Every node gone, what outlives them (iceoryx2's node counter) goes with the run.
        drop((fan_in, two, _three));
        for path in run.leftover_files() {
            let _ = std::fs::remove_file(&path).or_else(|_| std::fs::remove_dir_all(&path));
        }
        assert_eq!(run.leftover_files(), Vec::<std::path::PathBuf>::new());
    }
}
