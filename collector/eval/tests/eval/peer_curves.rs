//! The learners' side-by-side figure: both curve files read (a peer's results and a training
//! run's held-out evaluations, whose minutes start one interval before the first), bad files
//! and arguments named, and the figure drawn.

use sacnav_eval::{PEER_CURVES_SIZE, PeerCurve, PeerCurveError, write_peer_curves_png};

fn curve_in(dir: &std::path::Path, name: &str, text: &str) -> Result<PeerCurve, PeerCurveError> {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    PeerCurve::from_spec(&format!("{name}={}", path.display()))
}

#[test]
fn peer_curves_read_both_forms_and_draw_one_figure() {
    let dir = tempfile::tempdir().unwrap();
    let peer = curve_in(
        dir.path(),
        "peer",
        "{\"minutes\":6.0,\"env_steps\":1200,\"sr\":0.1,\"spl\":0.05,\"split\":\"validation\"}\n\
         {\"minutes\":12.0,\"inserted_frames\":2400,\"sr\":0.2,\"spl\":0.1}\n",
    )
    .unwrap();
    assert_eq!(peer.label, "peer");
    let steps: Vec<u64> = peer.points.iter().map(|p| p.env_steps).collect();
    assert_eq!(steps, [1200, 2400]);
    let run = curve_in(
        dir.path(),
        "run",
        "{\"sr\":0.5,\"spl\":0.4,\"updates\":10,\"frames\":1000,\"unix_s\":1360.0}\n\
         {\"sr\":0.8,\"spl\":0.6,\"updates\":20,\"frames\":2000000,\"unix_s\":1720.0}\n",
    )
    .unwrap();
    let minutes: Vec<f64> = run.points.iter().map(|p| p.minutes).collect();
    assert_eq!(minutes, [6.0, 12.0]);
    assert_eq!(run.points[1].sr.to_bits(), 0.8f64.to_bits());

    let png = dir.path().join("peers.png");
    write_peer_curves_png(&[run, peer], &png).unwrap();
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!((width, height), PEER_CURVES_SIZE);
}

#[test]
fn peer_curves_name_bad_files_and_arguments() {
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(
        PeerCurve::from_spec("no-equals-sign"),
        Err(PeerCurveError::Spec(_))
    ));
    assert!(matches!(
        PeerCurve::from_spec("=x.jsonl"),
        Err(PeerCurveError::Spec(_))
    ));
    let one = curve_in(
        dir.path(),
        "one",
        "{\"sr\":0.5,\"spl\":0.4,\"frames\":1000,\"unix_s\":1360.0}\n",
    );
    assert!(one.unwrap_err().to_string().contains("two evaluations"));
    let empty = curve_in(dir.path(), "empty", "");
    assert!(
        empty
            .unwrap_err()
            .to_string()
            .contains("no scored checkpoint")
    );
    let bad = curve_in(dir.path(), "bad", "{\"sr\":0.5}\n")
        .unwrap_err()
        .to_string();
    assert!(bad.contains("bad") && bad.contains("line 1"), "{bad}");
}
