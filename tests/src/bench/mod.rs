//! The throughput benchmark behind `sacnav-bench`: each hop of the pipeline measured in one
//! run beside the machine's memcpy and a socket + serializer baseline, as a typed
//! [`BenchReport`].

mod bridge;
mod ingest;
mod ingest_series;
mod learner;
mod machine;
mod measure;
mod peer;
mod python_figures;
mod render;
mod repeated_report;
mod replay_peers;
mod report;
mod sample;
mod sim_collector;
mod sim_figures;
mod socket;
mod spread;
mod table;

pub use bridge::bridge_run;
pub use ingest::{clean, fill_store, ingest_run};
pub use ingest_series::{IngestSeries, IngestSeriesFigures, ingest_series};
pub use measure::{BenchOptions, measure_all};
pub use peer::{
    PeerFigures, PeerRun, learner_against_peer, peer_bench, peer_python, peer_requirements,
    peer_script,
};
pub use python_figures::{
    PYTHON_RUNS, PythonEnvFigures, PythonFigures, PythonPublishFigures, PythonSampleFigures,
    python_bench, python_bench_script,
};
pub use render::render_worker;
pub use repeated_report::{RepeatedReport, merge_runs};
pub use replay_peers::{
    REPLAY_PEER_CAPACITIES, ReplayPeerInterpreters, ReplayPeerRatio, ReplayPeerRow,
    ReplayPeersFigures, replay_peers_bench,
};
pub use report::*;
pub use sample::sample_worker;
pub use socket::socket_sink;
