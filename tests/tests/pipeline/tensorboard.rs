//! What TensorBoard reads from a run's event files, through `scripts/tensorboard_scalars.py`
//! (the `tensorboard` package's own reader).

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// The scalars TensorBoard reads in `dir`: tag → (step, value) in order.
pub type Scalars = BTreeMap<String, Vec<(i64, f32)>>;

/// The scalars of the event files in `dir`, read by TensorBoard's `EventAccumulator`.
pub fn tensorboard_scalars(dir: &Path) -> Scalars {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/tensorboard_scalars.py");
    let out = Command::new("python3")
        .arg(&script)
        .arg(dir)
        .output()
        .expect("python3 runs (scripts/test.sh installs the tensorboard package)");
    assert!(
        out.status.success(),
        "{} {}: {}",
        script.display(),
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let read: BTreeMap<String, Vec<(i64, f64)>> =
        serde_json::from_slice(&out.stdout).expect("the script prints JSON");
    read.into_iter()
        .map(|(tag, points)| {
            let points = points.into_iter().map(|(s, v)| (s, v as f32)).collect();
            (tag, points)
        })
        .collect()
}

/// Asserts that every tag of `expected` is in `scalars` with exactly its points (step, and
/// value as `f32` compared bit for bit).
pub fn assert_scalars(scalars: &Scalars, expected: &BTreeMap<String, Vec<(i64, f64)>>) {
    for (tag, points) in expected {
        let want: Vec<(i64, u32)> = points
            .iter()
            .map(|&(s, v)| (s, (v as f32).to_bits()))
            .collect();
        let got: Vec<(i64, u32)> = scalars
            .get(tag)
            .unwrap_or_else(|| panic!("TensorBoard shows no {tag}: {:?}", scalars.keys()))
            .iter()
            .map(|&(s, v)| (s, v.to_bits()))
            .collect();
        assert_eq!(got, want, "{tag}");
    }
}

/// What a run's JSON lines at `path` say each tag should hold: `group/<field>` at the line's
/// `step_field` for every other numeric field of every line, or only for `fields` when given.
pub fn expected_from_json_lines(
    path: &Path,
    group: &str,
    step_field: &str,
    fields: Option<&[&str]>,
) -> BTreeMap<String, Vec<(i64, f64)>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut expected: BTreeMap<String, Vec<(i64, f64)>> = BTreeMap::new();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect("a JSON line");
        let obj = v.as_object().expect("an object");
        let step = obj[step_field].as_i64().expect("a step");
        for (name, value) in obj {
            let wanted = fields.is_none_or(|f| f.contains(&name.as_str()));
            if name == step_field || !wanted {
                continue;
            }
            if let Some(x) = value.as_f64() {
                expected
                    .entry(format!("{group}/{name}"))
                    .or_default()
                    .push((step, x));
            }
        }
    }
    expected
}
