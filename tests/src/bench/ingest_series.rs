//! Ingest alone, run after run (`sacnav-bench ingest`): memcpy, then the replay fed by 1, 2
//! and 4 synthetic collectors, repeated, every run's ratio to its own memcpy, and whether the
//! one-collector figure holds (median at least 0.6 × memcpy, its largest within 1.3 × its
//! smallest).

use std::path::Path;

use sacnav_shared::Config;
use serde::{Deserialize, Serialize};

use super::ingest::{clean, ingest_run};
use super::machine::memcpy_gbps;
use super::spread::median_min_max;

/// Collectors of each ingest in a run.
const COLLECTORS: [u32; 3] = [1, 2, 4];
/// The one-collector median must reach this fraction of memcpy ...
const STEADY_AT_LEAST: f64 = 0.6;
/// ... and its largest run be within this factor of its smallest.
const STEADY_SPREAD: f64 = 1.3;

/// One collector count over every run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IngestSeries {
    /// Collectors sending at once.
    pub collectors: u32,
    /// GB/s stored, one a run.
    pub gbps: Vec<f64>,
    /// Each run's GB/s over its own memcpy.
    pub vs_memcpy: Vec<f64>,
    /// The median of `vs_memcpy` (the upper middle one for an even count of runs).
    pub median_vs_memcpy: f64,
    /// The smallest.
    pub min_vs_memcpy: f64,
    /// The largest.
    pub max_vs_memcpy: f64,
}

/// Every run of `sacnav-bench ingest`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IngestSeriesFigures {
    /// Frames of each ingest, over all its collectors.
    pub frames: u64,
    /// memcpy GB/s, one a run (measured just before its ingests).
    pub memcpy_gbps: Vec<f64>,
    /// One series per collector count.
    pub series: Vec<IngestSeries>,
    /// One collector: median at least 0.6 × memcpy and max within 1.3 × min.
    pub one_collector_steady: bool,
}

/// `runs` runs of memcpy and ingest from 1, 2 and 4 collectors of `frames` frames each,
/// with run directories under `base`.
///
/// # Errors
/// When a replay or a collector fails.
pub fn ingest_series(base: &Path, frames: u64, runs: u32) -> anyhow::Result<IngestSeriesFigures> {
    let config = Config::load(None)?;
    let frame_bytes = config.layout.frame_bytes();
    let capacity = config.total_slots() as usize * frame_bytes;
    let mut memcpy = Vec::new();
    let mut per_run: Vec<Vec<f64>> = vec![Vec::new(); COLLECTORS.len()];
    for run in 1..=runs {
        let m = memcpy_gbps(frame_bytes, capacity);
        memcpy.push(m);
        let mut line = format!("run {run} of {runs}: memcpy {m:.2} GB/s");
        for (k, &n) in COLLECTORS.iter().enumerate() {
            let dir = base.join(format!("ingest-{run}-{n}"));
            let r = ingest_run(&dir, n, (frames / u64::from(n)).max(1), None);
            clean(&dir);
            let r = r?;
            anyhow::ensure!(
                r.lost == 0 && r.invalid == 0,
                "ingest with {n} collector(s) lost {} and refused {} frames",
                r.lost,
                r.invalid
            );
            per_run[k].push(r.gbps);
            line += &format!(", {n}: {:.2} GB/s ({:.2} x)", r.gbps, r.gbps / m);
        }
        eprintln!("{line}");
    }
    let series: Vec<IngestSeries> = COLLECTORS
        .iter()
        .zip(&per_run)
        .map(|(&collectors, gbps)| {
            let vs_memcpy: Vec<f64> = gbps.iter().zip(&memcpy).map(|(g, m)| g / m).collect();
            let (median_vs_memcpy, min_vs_memcpy, max_vs_memcpy) = median_min_max(&vs_memcpy);
            IngestSeries {
                collectors,
                gbps: gbps.clone(),
                vs_memcpy,
                median_vs_memcpy,
                min_vs_memcpy,
                max_vs_memcpy,
            }
        })
        .collect();
    let one_collector_steady = series.first().is_some_and(|s| {
        s.median_vs_memcpy >= STEADY_AT_LEAST && s.max_vs_memcpy <= STEADY_SPREAD * s.min_vs_memcpy
    });
    Ok(IngestSeriesFigures {
        frames,
        memcpy_gbps: memcpy,
        series,
        one_collector_steady,
    })
}

impl IngestSeriesFigures {
    /// Prints one line per collector count: median, min and max × memcpy, max / min.
    pub fn print_table(&self) {
        println!(
            "\ningest over {} runs of {} frames each (x memcpy of the same run):",
            self.memcpy_gbps.len(),
            self.frames
        );
        println!(
            "{:<11} {:>8} {:>8} {:>8} {:>8}",
            "collectors", "median", "min", "max", "max/min"
        );
        for s in &self.series {
            println!(
                "{:<11} {:>8.2} {:>8.2} {:>8.2} {:>8.2}",
                s.collectors,
                s.median_vs_memcpy,
                s.min_vs_memcpy,
                s.max_vs_memcpy,
                s.max_vs_memcpy / s.min_vs_memcpy
            );
        }
        println!(
            "one collector steady (median >= {STEADY_AT_LEAST} x memcpy, max <= {STEADY_SPREAD} x min): {}",
            self.one_collector_steady
        );
    }
}
