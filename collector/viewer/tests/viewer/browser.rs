//! The page in a real browser: headless Chromium driven through WebDriver.

use std::path::PathBuf;

use sacnav_eval::{EvalPolicyName, EvalReport, run_eval};
use sacnav_shared::{Config, RunDir};

use crate::webdriver::Browser;
use crate::{ViewerProcess, drivable};

/// Where the screenshots are kept: `SACNAV_SCREENSHOTS` when set, else the test's target
/// folder.
fn screenshot_dir() -> PathBuf {
    let dir = std::env::var_os("SACNAV_SCREENSHOTS")
        .map_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")), PathBuf::from);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn a_person_plays_an_episode_and_watches_one_in_headless_chromium() {
    let dir = tempfile::tempdir().unwrap();
    let config = Config::load(None).unwrap();
    let viewer = ViewerProcess::start(dir.path(), &["--steps-per-second", "1000"]);
    let (episode, keys, expected) = drivable(&viewer, &config, 400).remove(0);
    let browser = Browser::start();
    browser.go(&viewer.url());
    browser.element("body[data-ready='yes']");

    // Play: the rater's name, the episode, then the keys that follow the oracle, pressed
    // one at a time on the page, each after the page shows the step before.
    browser.click("#tab-play");
    browser.type_into("#play-rater", "chromium");
    browser.script(&format!(
        "document.getElementById('play-episode').value = '{episode}'; return true;"
    ));
    browser.click("#play-start");
    let limit = config.sim.eval_steps;
    browser.wait_text("#play-stepno", 30, |t| t == format!("0 / {limit}"));
    let goal = browser.text("#play-goal");
    assert!(
        sacnav_shared::GOAL_CLASSES.contains(&goal.as_str()),
        "{goal}"
    );
    let shots = screenshot_dir();
    for (i, key) in keys.iter().enumerate() {
        browser.press(key.name());
        let want = format!("{} / {limit}", i + 1);
        browser.wait_text("#play-stepno", 30, |t| t == want);
    }
    browser.wait_text("#play-outcome", 10, |t| t == "success");
    let shown_spl = browser.text("#play-spl");
    let report_path = RunDir::new(dir.path()).human_report("test", "stuck", "chromium");
    browser.wait_text("#play-saved", 10, |t| {
        t == report_path.display().to_string()
    });
    let report: EvalReport = serde_json::from_slice(&std::fs::read(&report_path).unwrap()).unwrap();
    assert_eq!(report.policy, "human");
    assert_eq!(report.rater.as_deref(), Some("chromium"));
    assert_eq!(report.episodes, 1);
    assert_eq!(report.sr, 1.0);
    let spl = sacnav_eval::spl(true, expected.shortest_path, expected.path_length);
    assert_eq!(report.spl.to_bits(), f64::from(spl).to_bits());
    assert_eq!(shown_spl, format!("{:.3}", report.spl));
    // The list of the rater's episodes marks it done.
    browser.wait_text("#play-list", 10, |t| {
        t.contains(&format!("episode {episode} ✓"))
    });
    std::fs::write(shots.join("viewer-play.png"), browser.screenshot()).unwrap();

    // Watch: the oracle on the same episode, played to its end.
    browser.click("#tab-watch");
    browser.script(&format!(
        "document.getElementById('watch-policy').value = 'oracle'; \
         document.getElementById('watch-episode').value = '{episode}'; return true;"
    ));
    browser.click("#watch-start");
    browser.wait_text("#watch-stepno", 30, |t| t == format!("0 / {limit}"));
    browser.script("document.getElementById('watch-speed').value = '50'; return true;");
    browser.click("#watch-toggle");
    let outcome = browser.wait_text("#watch-outcome", 120, |t| t != "running" && t != "-");
    let spec = crate::test_set(&config)[episode];
    let oracle = run_eval(&config, EvalPolicyName::Oracle, &[spec], 1)
        .unwrap()
        .remove(0);
    assert_eq!(outcome, if oracle.success { "success" } else { "failure" });
    assert_eq!(
        browser.text("#watch-stepno"),
        format!("{} / {limit}", oracle.steps)
    );
    assert_eq!(browser.text("#watch-name"), "oracle");
    let size = browser.script(
        "const i = document.getElementById('frame'); return [i.complete, i.naturalWidth, i.naturalHeight];",
    );
    assert_eq!(size[0], true, "{size}");
    assert!(
        size[1].as_u64().unwrap() > 2 * size[2].as_u64().unwrap(),
        "{size}"
    );
    std::fs::write(shots.join("viewer-watch.png"), browser.screenshot()).unwrap();
    eprintln!("screenshots in {}", shots.display());
}
