//! A study's figures: SPL by start distance per arm, and each arm's learning curve (the mean
//! over seeds of the collectors' recent success, with the seeds' spread as its band).

use sacnav_eval::{
    BandChart, BandPoint, BandSeries, CurvePngError, EvalReport, ProgressSample, read_json_lines,
};

use crate::run_result::RunResult;
use crate::study_layout::StudyLayout;
use crate::study_plan::StudyPlan;
use crate::study_table::StudyTable;

/// Points of each learning curve.
const CURVE_POINTS: usize = 40;

impl StudyTable {
    /// Draws `spl-by-distance.png` and `learning-curves.png` into the results of `layout`.
    ///
    /// # Errors
    /// [`CurvePngError`] when a figure cannot be drawn or written.
    pub fn write_figures(
        &self,
        plan: &StudyPlan,
        layout: &StudyLayout,
    ) -> Result<(), CurvePngError> {
        let ranges = EvalReport::distance_ranges();
        let mut policies: Vec<&str> = Vec::new();
        for row in &self.by_distance {
            if !policies.contains(&row.policy.as_str()) {
                policies.push(&row.policy);
            }
        }
        let series = policies
            .iter()
            .map(|&policy| BandSeries {
                name: policy.to_string(),
                points: ranges
                    .iter()
                    .enumerate()
                    .filter_map(|(i, range)| {
                        let row = self
                            .by_distance
                            .iter()
                            .find(|r| r.policy == policy && r.group == *range)?;
                        let spl = row.spl?;
                        Some(BandPoint {
                            x: i as f64,
                            y: spl.mean,
                            lo: spl.lo,
                            hi: spl.hi,
                        })
                    })
                    .collect(),
            })
            .collect();
        let mode = plan.eval.collisions.first().map_or("stuck", |m| m.name());
        BandChart {
            title: format!("SPL by start distance ({mode} collisions; 95 % intervals)"),
            x_label: "geodesic start distance (m)".into(),
            y_label: "SPL".into(),
            x_categories: ranges.iter().map(ToString::to_string).collect(),
            series,
        }
        .write_png(&layout.by_distance_png())?;
        BandChart {
            title: "learning curves: the collectors' success over their last 100 episodes (mean and range over seeds)".into(),
            x_label: "environment steps (millions)".into(),
            y_label: "success rate".into(),
            x_categories: Vec::new(),
            series: plan
                .arms
                .iter()
                .filter_map(|(arm, _)| curve(plan, layout, arm))
                .collect(),
        }
        .write_png(&layout.curves_png())
    }
}

/// The learning curve of `arm`: its finished runs' progress on one grid of environment
/// steps up to the shortest run's last sample.
fn curve(plan: &StudyPlan, layout: &StudyLayout, arm: &str) -> Option<BandSeries> {
    let runs: Vec<Vec<(f64, f64)>> = plan
        .runs
        .iter()
        .filter(|r| r.arm == arm && RunResult::read(&layout.result_json(&r.name)).is_some())
        .filter_map(|r| read_json_lines::<ProgressSample>(&layout.result_progress(&r.name)).ok())
        .map(|samples| {
            samples
                .iter()
                .filter(|s| s.episodes > 0)
                .map(|s| (s.frames as f64 / 1e6, s.recent_success_rate))
                .collect::<Vec<_>>()
        })
        .filter(|points| !points.is_empty())
        .collect();
    let end = runs
        .iter()
        .filter_map(|p| p.last().map(|l| l.0))
        .fold(f64::INFINITY, f64::min);
    let start = runs
        .iter()
        .filter_map(|p| p.first().map(|f| f.0))
        .fold(0.0, f64::max);
    if runs.is_empty() || end.partial_cmp(&start) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let points = (0..CURVE_POINTS)
        .map(|k| {
            let x = start + (end - start) * k as f64 / (CURVE_POINTS - 1) as f64;
            let ys: Vec<f64> = runs.iter().map(|p| at(p, x)).collect();
            BandPoint {
                x,
                y: ys.iter().sum::<f64>() / ys.len() as f64,
                lo: ys.iter().copied().fold(f64::INFINITY, f64::min),
                hi: ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect();
    Some(BandSeries {
        name: format!("{arm} ({} seeds)", runs.len()),
        points,
    })
}

/// `points` (in x order) read at `x`, linearly between neighbours, flat past the ends.
fn at(points: &[(f64, f64)], x: f64) -> f64 {
    let i = points.partition_point(|p| p.0 < x);
    match (i.checked_sub(1).and_then(|j| points.get(j)), points.get(i)) {
        (Some(&(x0, y0)), Some(&(x1, y1))) if x1 > x0 => y0 + (y1 - y0) * (x - x0) / (x1 - x0),
        (_, Some(&(_, y))) | (Some(&(_, y)), None) => y,
        (None, None) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::at;

    #[test]
    fn a_curve_is_read_between_its_samples_and_flat_past_its_ends() {
        let p = [(1.0, 0.0), (2.0, 1.0), (4.0, 0.0)];
        assert_eq!(at(&p, 0.0), 0.0);
        assert_eq!(at(&p, 1.5), 0.5);
        assert_eq!(at(&p, 2.0), 1.0);
        assert_eq!(at(&p, 3.0), 0.5);
        assert_eq!(at(&p, 9.0), 0.0);
    }
}
