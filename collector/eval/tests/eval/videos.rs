//! Episode videos: the episode the evaluation scored, frame by frame, and the binary's
//! `--video`.

use sacnav_eval::{
    EpisodeSpec, EvalPolicyName, VIDEO_VIEW_SIDE, episode_set, run_eval, video_name,
    write_episode_videos,
};
use sacnav_shared::Config;
use sacnav_sim::home::Split;

use crate::gif_files::decode;
use crate::{assert_success, eval_command};

/// Whether the RGBA picture holds the colour.
fn has_rgb(rgba: &[u8], color: [u8; 3]) -> bool {
    rgba.chunks(4).any(|p| p[..3] == color)
}

#[test]
fn a_video_shows_the_episode_the_evaluation_scored() {
    let config = Config::load(None).unwrap();
    let specs: Vec<EpisodeSpec> = episode_set(Split::Test, 1, &config.home)
        .into_iter()
        .take(2)
        .collect();
    let scored = run_eval(&config, EvalPolicyName::Oracle, &specs, 2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let videos =
        write_episode_videos(&config, EvalPolicyName::Oracle, None, &specs, dir.path(), 2).unwrap();
    assert_eq!(videos.len(), 2);
    // The outcome's colour as the palette gives it back: SUCCESS is written in green.
    let success_green = [102, 255, 102];
    for ((result, path), want) in videos.iter().zip(&scored) {
        assert_eq!(*path, dir.path().join(video_name(&want.spec)));
        // The same episode, step for step.
        assert_eq!(result.spec, want.spec);
        assert_eq!((result.success, result.steps), (want.success, want.steps));
        let bits = |r: &sacnav_eval::EpisodeResult| -> Vec<[u32; 2]> {
            r.path.iter().map(|p| p.map(f32::to_bits)).collect()
        };
        assert_eq!(bits(result), bits(want));
        assert!(want.success, "the oracle reaches every test goal");

        let bytes = std::fs::read(path).unwrap();
        let frames = decode(&bytes);
        // The start and then every step.
        assert_eq!(frames.len(), want.steps as usize + 1);
        let delays: Vec<u16> = frames.iter().map(|f| f.0).collect();
        assert_eq!(delays[0], 80);
        assert!(delays[1..delays.len() - 1].iter().all(|&d| d == 10));
        assert_eq!(delays.last(), Some(&250));
        let (first, last) = (&frames[0].1, &frames[frames.len() - 1].1);
        let info = gif::DecodeOptions::new().read_info(&bytes[..]).unwrap();
        let (width, height) = (usize::from(info.width()), usize::from(info.height()));
        // The strip of numbers along the bottom.
        let numbers = |rgba: &[u8]| rgba[(height - 34) * width * 4..].to_vec();
        assert!(
            has_rgb(&numbers(last), success_green),
            "no SUCCESS on the last frame"
        );
        assert!(!has_rgb(&numbers(first), success_green));
        // The camera panel (top left, below the titles) is a rendered view, not a flat fill.
        assert!(width > 3 * VIDEO_VIEW_SIDE as usize, "{width}");
        let mut colours = std::collections::HashSet::new();
        for y in 20..170 {
            for x in 8..160 {
                let i = (y * width + x) * 4;
                colours.insert([first[i], first[i + 1], first[i + 2]]);
            }
        }
        assert!(
            colours.len() >= 4,
            "a camera view of {} colours",
            colours.len()
        );
    }
    // Nothing half-written is left.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert!(names.iter().all(|n| n.ends_with(".gif")), "{names:?}");
}

#[test]
fn the_binary_writes_videos_and_links_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = eval_command()
        .args([
            "--policy",
            "oracle",
            "--episodes-per-floor",
            "1",
            "--video",
            "1",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("--video 1 needs --out"), "{said}");

    let pages = dir.path().join("pages");
    let out = eval_command()
        .args([
            "--policy",
            "oracle",
            "--episodes-per-floor",
            "1",
            "--video",
            "1",
            "--pictures",
            "0",
            "--out",
        ])
        .arg(&pages)
        .output()
        .unwrap();
    assert_success(&out);
    assert!(pages.join("episode-000.gif").is_file());
    assert!(!pages.join("episode-001.gif").exists());
    let index = std::fs::read_to_string(pages.join("index.md")).unwrap();
    assert!(
        index.contains("(episode-000.gif)") && index.contains("(episode-000.png)"),
        "{index}"
    );
}
