//! Several whole benchmark runs made into one report: every figure the median of the runs,
//! with its minimum and maximum beside it (`KEY_min`, `KEY_max`), every ratio the median of
//! the runs' own ratios (each run's ratios are to the memcpy measured in that run), every
//! target met when a majority of runs met it.

use serde_json::{Map, Value};

use super::report::BenchReport;

/// The figures the spread table shows: (JSON pointer, what it is).
const SPREAD_ROWS: [(&str, &str); 15] = [
    ("/memcpy_gbps", "memcpy GB/s"),
    ("/publish/gbps", "publish, 1 collector, GB/s"),
    ("/ingest/0/gbps", "ingest, 1 collector, GB/s"),
    (
        "/ratios/ingest_1_vs_memcpy",
        "ingest, 1 collector, x memcpy",
    ),
    ("/ingest/1/gbps", "ingest, 2 collectors, GB/s"),
    ("/ingest/2/gbps", "ingest, 4 collectors, GB/s"),
    ("/ratios/ingest_vs_memcpy", "ingest (best of 2, 4) x memcpy"),
    ("/bridge/frames_per_s", "bridge frames/s"),
    ("/sample/crops_per_s", "sampler crops/s"),
    ("/ratios/sample_vs_memcpy", "sampler x memcpy"),
    ("/collector/steps_per_s", "collector steps/s, 16 envs"),
    ("/learner/ms_per_update", "small update, ms"),
    ("/python_env/vs_rust", "python env x Rust"),
    ("/python_publish/vs_rust", "python publish x Rust"),
    ("/python_sample/vs_rust", "python sample x Rust"),
];

/// The report of several runs.
#[derive(Debug, Clone)]
pub struct RepeatedReport {
    /// Runs combined.
    pub runs: usize,
    /// Every figure's median, as a report (what the table prints).
    pub median: BenchReport,
    /// The JSON `--json` writes: the medians with `KEY_min` / `KEY_max` beside each figure,
    /// `runs`, and every run's own report under `each_run`.
    pub json: Value,
}

impl RepeatedReport {
    /// Combines `reports` (one per run).
    ///
    /// # Errors
    /// When there is none, or a report does not survive the round trip through JSON.
    pub fn combine(reports: &[BenchReport]) -> anyhow::Result<Self> {
        anyhow::ensure!(!reports.is_empty(), "no benchmark run to combine");
        let values = reports
            .iter()
            .map(serde_json::to_value)
            .collect::<Result<Vec<_>, _>>()?;
        let merged = merge_runs(&values);
        let median: BenchReport = serde_json::from_value(merged.clone())?;
        let mut json = merged;
        if let Value::Object(map) = &mut json {
            map.insert("runs".into(), Value::from(reports.len()));
            map.insert("each_run".into(), Value::Array(values));
        }
        Ok(Self {
            runs: reports.len(),
            median,
            json,
        })
    }

    /// Prints the headline figures' medians with their minimum, maximum and max / min.
    pub fn print_spread(&self) {
        println!(
            "\nover {} runs: {:<34} {:>12} {:>12} {:>12} {:>9}",
            self.runs, "figure", "median", "min", "max", "max/min"
        );
        for (pointer, name) in SPREAD_ROWS {
            let Some(median) = self.json.pointer(pointer).and_then(Value::as_f64) else {
                continue;
            };
            let bound = |suffix: &str| {
                let (parent, key) = pointer.rsplit_once('/').unwrap_or(("", pointer));
                self.json
                    .pointer(&format!("{parent}/{key}_{suffix}"))
                    .and_then(Value::as_f64)
                    .unwrap_or(median)
            };
            let (min, max) = (bound("min"), bound("max"));
            println!(
                "{:>12} {name:<34} {median:>12.3} {min:>12.3} {max:>12.3} {:>9.2}",
                "",
                max / min
            );
        }
    }
}

/// The value at the middle of `values` in numeric order (the lower of the two middle ones
/// for an even count), itself, so that an integer stays an integer.
fn middle<'a>(values: &[&'a Value]) -> &'a Value {
    let mut sorted: Vec<&Value> = values.to_vec();
    sorted.sort_by(|a, b| {
        a.as_f64()
            .unwrap_or(f64::NAN)
            .total_cmp(&b.as_f64().unwrap_or(f64::NAN))
    });
    sorted[(sorted.len() - 1) / 2]
}

fn extreme(values: &[&Value], largest: bool) -> Value {
    let pick = values
        .iter()
        .copied()
        .filter(|v| v.as_f64().is_some_and(f64::is_finite))
        .reduce(|a, b| {
            let (x, y) = (a.as_f64().unwrap_or(0.0), b.as_f64().unwrap_or(0.0));
            if (y > x) == largest { b } else { a }
        });
    pick.cloned().unwrap_or(Value::Null)
}

/// Merges the JSON of every run's report into one (what [`RepeatedReport::combine`] does
/// before reading it back): see [`merge`].
pub fn merge_runs(values: &[Value]) -> Value {
    match values {
        [] => Value::Null,
        _ => merge(&values.iter().collect::<Vec<_>>()),
    }
}

/// Merges the same place of every run's report: numbers to their median (with `_min` and
/// `_max` added beside them by the enclosing object), booleans to the majority (a tie is
/// false), objects key by key, arrays of objects element by element, arrays of numbers (a
/// figure's own samples) into one array of every run's, anything else the first run's.
fn merge(values: &[&Value]) -> Value {
    let first = values[0];
    match first {
        Value::Number(_) => middle(values).clone(),
        Value::Bool(_) => {
            let yes = values.iter().filter(|v| v.as_bool() == Some(true)).count();
            Value::Bool(2 * yes > values.len())
        }
        Value::Object(map) => {
            let mut out = Map::new();
            for (key, v) in map {
                let same: Vec<&Value> = values.iter().filter_map(|o| o.get(key)).collect();
                if same.len() != values.len() {
                    out.insert(key.clone(), v.clone());
                    continue;
                }
                out.insert(key.clone(), merge(&same));
                let numeric = same.iter().all(|x| x.is_number());
                let already_a_bound = key.ends_with("_min") || key.ends_with("_max");
                if numeric && !already_a_bound && values.len() > 1 {
                    out.insert(format!("{key}_min"), extreme(&same, false));
                    out.insert(format!("{key}_max"), extreme(&same, true));
                }
            }
            Value::Object(out)
        }
        Value::Array(items) => {
            let arrays: Vec<&Vec<Value>> = values.iter().filter_map(|v| v.as_array()).collect();
            if items.iter().all(Value::is_number) {
                return Value::Array(arrays.iter().flat_map(|a| a.iter().cloned()).collect());
            }
            if arrays.len() != values.len() || arrays.iter().any(|a| a.len() != items.len()) {
                return first.clone();
            }
            Value::Array(
                (0..items.len())
                    .map(|i| merge(&arrays.iter().map(|a| &a[i]).collect::<Vec<_>>()))
                    .collect(),
            )
        }
        Value::Null | Value::String(_) => first.clone(),
    }
}
