//! The viewer in a real browser (issue 7): headless Chromium loads /viewer
//! from a running server, plans on the paper map with both algorithms and
//! replays a fused flight; the test reads the page's own DOM to check that
//! both paths were drawn and their figures shown, and writes a screenshot
//! (target/viewer-screenshot.png) for people to look at.
//!
//! Needs Debian's `chromium` (scripts/test.sh installs it). Set
//! `SKYPLAN_CHROMIUM` to use another binary.

mod common;

use common::TestServer;
use std::path::PathBuf;
use std::process::Command;

fn chromium() -> PathBuf {
    let path = std::env::var_os("SKYPLAN_CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    assert!(
        path.exists(),
        "{} not found: install Debian's chromium (scripts/install-browser.sh) or set SKYPLAN_CHROMIUM",
        path.display()
    );
    path
}

/// Runs headless Chromium on `url` with `extra` arguments and returns stdout.
fn run_chromium(url: &str, extra: &[&str]) -> String {
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(chromium())
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-quic",
            "--hide-scrollbars",
            "--window-size=1240,900",
            "--virtual-time-budget=15000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("chromium starts");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn viewer_plans_on_the_paper_map_and_shows_both_paths_with_figures() {
    let server = TestServer::start(|_| {}).await;
    let body: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/paper/map.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let res = server.post_json("/maps", &body).await;
    assert!(res.status().is_success(), "upload: {}", res.status());
    let id = res.json::<serde_json::Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let url = server.url(&format!(
        "/viewer?map={id}&start=0.5,0.5&goal=49.5,49.5&plan=1&simulate=1&unknown=1&replay=0"
    ));

    let addr = server.addr;
    let (dom, shot) = tokio::task::spawn_blocking(move || {
        let dom = run_chromium(&url, &["--dump-dom"]);
        let shot = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer-screenshot.png");
        let _ = std::fs::remove_file(&shot);
        run_chromium(&url, &[&format!("--screenshot={}", shot.display())]);
        let _ = addr;
        (dom, shot)
    })
    .await
    .unwrap();

    // From the page itself: the map list, both drawn paths, both figure rows.
    assert!(
        dom.contains(r#"data-planned="2""#),
        "both plans drawn; page: {dom}"
    );
    assert_eq!(
        dom.matches(r#"class="path""#).count(),
        2,
        "two path polylines"
    );
    assert!(
        dom.contains(r#"data-algorithm="standard""#)
            && dom.contains(r#"data-algorithm="improved""#)
    );
    assert_eq!(
        dom.matches(r#"class="figure-row""#).count(),
        2,
        "a figures row per algorithm"
    );
    assert!(
        dom.contains(r#"id="flight""#),
        "the fused flight is replayed"
    );
    assert!(dom.contains("fused flight:"), "flight figures shown");
    let png = std::fs::read(&shot).expect("screenshot written");
    assert!(png.starts_with(b"\x89PNG"), "screenshot is a PNG");
    let copy = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/viewer-screenshot.png");
    let _ = std::fs::copy(&shot, &copy);
}
