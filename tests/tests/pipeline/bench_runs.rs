//! The benchmark's runs combined: medians with their minimum and maximum beside them,
//! integers kept integers, targets by majority, samples pooled.

use sacnav_tests::bench::merge_runs;
use serde_json::{Value, json};

#[test]
fn bench_runs_merge_to_medians_with_min_max_and_targets_by_majority() {
    let runs = [
        json!({"gbps": 3.0, "lost": 0, "ok": true, "name": "a", "samples": [1.0],
               "ingest": [{"collectors": 1, "gbps": 5.0}], "opt": null, "vs_rust_min": 0.5}),
        json!({"gbps": 1.0, "lost": 2, "ok": false, "name": "b", "samples": [2.0],
               "ingest": [{"collectors": 1, "gbps": 7.0}], "opt": null, "vs_rust_min": 0.7}),
        json!({"gbps": 2.0, "lost": 0, "ok": true, "name": "c", "samples": [3.0],
               "ingest": [{"collectors": 1, "gbps": 6.0}], "opt": null, "vs_rust_min": 0.6}),
    ];
    let m = merge_runs(&runs);
    assert_eq!(m["gbps"], json!(2.0));
    assert_eq!((&m["gbps_min"], &m["gbps_max"]), (&json!(1.0), &json!(3.0)));
    assert_eq!(m["lost"], json!(0), "an integer stays one");
    assert!(m["lost"].is_u64());
    assert_eq!(m["ok"], json!(true));
    assert_eq!(m["name"], json!("a"));
    assert_eq!(m["samples"], json!([1.0, 2.0, 3.0]));
    assert_eq!(m["ingest"][0]["gbps"], json!(6.0));
    assert_eq!(m["ingest"][0]["gbps_max"], json!(7.0));
    assert_eq!(m["ingest"][0]["collectors"], json!(1));
    assert_eq!(m["opt"], Value::Null);
    assert_eq!(m["vs_rust_min"], json!(0.6));
    assert!(
        m.get("vs_rust_min_min").is_none(),
        "a bound gets no bounds of its own"
    );
    let tie = [json!({"ok": true}), json!({"ok": false})];
    assert_eq!(merge_runs(&tie)["ok"], json!(false));
    let one = [json!({"gbps": 4.0})];
    assert!(merge_runs(&one).get("gbps_min").is_none());
}
