//! The benchmark's table on the terminal.

use super::python_figures::{PythonEnvFigures, PythonPublishFigures, PythonSampleFigures};
use super::report::BenchReport;

impl BenchReport {
    /// Prints the hops with their frames/s, GB/s and ratio to memcpy, then the other figures,
    /// the ratios and the targets.
    pub fn print_table(&self) {
        println!(
            "{:<44} {:>14} {:>10} {:>10}",
            "hop", "frames/s", "GB/s", "× memcpy"
        );
        let memcpy = self.memcpy_gbps;
        let row = |name: &str, fps: f64, gbps: f64| {
            println!(
                "{name:<44} {fps:>14.0} {gbps:>10.2} {:>10.2}",
                gbps / memcpy
            );
        };
        row("memcpy, frame-sized copies", f64::NAN, memcpy);
        row(
            "collector publish (1 collector)",
            self.publish.frames_per_s,
            self.publish.gbps,
        );
        for i in &self.ingest {
            row(
                &format!("replay ingest, {} collector(s), shm shards", i.collectors),
                i.frames_per_s,
                i.gbps,
            );
        }
        row(
            "replay ingest, 2 collectors, run-dir shards",
            self.ingest_disk.frames_per_s,
            self.ingest_disk.gbps,
        );
        row(
            "bridge: export, zenoh TCP, import (1 coll.)",
            self.bridge.frames_per_s,
            self.bridge.gbps,
        );
        let s = &self.sample;
        row(
            "sampler B=32 T=20 (crops/s), other process",
            s.crops_per_s,
            s.gbps,
        );
        row(
            "unix socket + postcard baseline",
            self.socket_baseline.frames_per_s,
            self.socket_baseline.gbps,
        );
        println!(
            "sampler ms/batch: {:.3} at {} frames, {:.3} at {} frames ({:.3} at {} frames, in cache)",
            s.ms_per_batch_small,
            s.frames_small,
            s.ms_per_batch_large,
            s.frames_large,
            s.cached.ms_per_batch,
            s.cached.frames
        );
        println!(
            "home generation + navigation grid + one distance field: {:.1} ms per floor (worst {:.1})",
            self.home_generation.ms_per_floor, self.home_generation.worst_ms_per_floor
        );
        println!(
            "simulator (physics + LiDAR + reward, no images): {:.0} steps/s, {:.0} LiDAR scans/s",
            self.sim.steps_per_s, self.sim.lidar_scans_per_s
        );
        let r = &self.render;
        println!(
            "render {}x{} RGB+depth+mask ({}): single views {:.0} steps/s on one lavapipe thread, {:.0} on all; tiled 16 to a target {:.0} steps/s on one thread",
            r.width,
            r.height,
            r.adapter,
            r.steps_per_s_one_thread,
            r.steps_per_s,
            r.batched_steps_per_s_one_thread,
        );
        let c = &self.collector;
        println!(
            "full sim collector step (physics, LiDAR, render, publish), one lavapipe thread: {:.0} steps/s with {} environments batched, {:.0} with one",
            c.steps_per_s, c.envs, c.single_env_steps_per_s,
        );
        for cl in [&self.collector_learned, &self.collector_learned_paper] {
            println!(
                "the same with the learned policy ({} preset, one batched forward pass per step): {:.0} steps/s with {} environments, {:.2} x the random policy",
                cl.preset, cl.steps_per_s, cl.envs, cl.vs_random,
            );
        }
        let l = &self.learner;
        println!(
            "learner, small preset, B={} T={} on {}: {:.0} ms per SAC update, {:.2} updates/s, {:.0} sampled steps/s, waiting for batches {:.1} % of the time",
            l.batch,
            l.crop_len,
            l.device,
            l.ms_per_update,
            l.updates_per_s,
            l.sampled_steps_per_s,
            100.0 * l.wait_fraction,
        );
        if let Some(p) = &self.learner_paper {
            println!(
                "learner, paper preset, B={} T={} on {}: {:.0} ms per SAC update, {:.0} sampled steps/s",
                p.batch, p.crop_len, p.device, p.ms_per_update, p.sampled_steps_per_s,
            );
        }
        if let Some(p) = &self.learner_peer {
            let runs: Vec<String> = p
                .runs
                .iter()
                .map(|r| format!("{:.0} ms at {} thread(s)", r.ms_per_update, r.threads))
                .collect();
            println!(
                "learner against PyTorch {} (same network, B={} T={}): burn {:.0} ms per update alone, PyTorch {}: burn {:.2} x PyTorch's fastest",
                p.runs.first().map_or("", |r| r.version.as_str()),
                l.batch,
                l.crop_len,
                p.burn_ms_per_update,
                runs.join(", "),
                p.burn_vs_peer,
            );
        }
        if let (Some(env), Some(publish), Some(sample)) =
            (&self.python_env, &self.python_publish, &self.python_sample)
        {
            print_python(env, publish, sample);
        }
        let json = |v: Result<String, serde_json::Error>| v.unwrap_or_default();
        println!("ratios: {}", json(serde_json::to_string(&self.ratios)));
        println!(
            "targets met: {}",
            json(serde_json::to_string(&self.targets_met))
        );
    }
}

/// The Python package's lines of the table.
pub fn print_python(
    env: &PythonEnvFigures,
    publish: &PythonPublishFigures,
    sample: &PythonSampleFigures,
) {
    println!(
        "python env, {} envs{}: NavVectorEnv {:.0} steps/s, the Rust collector {:.0}: {:.2} x [{:.2}, {:.2}] (medians of {} runs in pairs, min and max of the pairs' ratios)",
        env.envs,
        if env.pinned_to_one_core {
            " on one core"
        } else {
            ""
        },
        env.python_steps_per_s,
        env.rust_steps_per_s,
        env.vs_rust,
        env.vs_rust_min,
        env.vs_rust_max,
        env.python_runs.len(),
    );
    println!(
        "python publish, {} envs: a Python collector {:.0} frames/s into the replay, the Rust collector {:.0}: {:.2} x [{:.2}, {:.2}]",
        publish.envs,
        publish.python_frames_per_s,
        publish.rust_frames_per_s,
        publish.vs_rust,
        publish.vs_rust_min,
        publish.vs_rust_max,
    );
    println!(
        "python sample, B={} T={} from {} frames: sacnav.Replay {:.0} crops/s, the Rust sampler {:.0}: {:.2} x [{:.2}, {:.2}]",
        sample.batch,
        sample.crop_len,
        sample.store_frames,
        sample.python_crops_per_s,
        sample.rust_crops_per_s,
        sample.vs_rust,
        sample.vs_rust_min,
        sample.vs_rust_max,
    );
}
