//! The checked-in contract: `openapi/openapi.json` must be exactly what the
//! code generates (`cargo run -- openapi > openapi/openapi.json`), and its
//! `info` must be set explicitly and agree with the package.

use serde_json::Value;

fn committed() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json");
    std::fs::read_to_string(path).expect("openapi/openapi.json is checked in")
}

#[test]
fn committed_spec_matches_what_the_code_generates() {
    let generated = skyplan::openapi::spec_pretty();
    assert!(
        committed() == generated,
        "openapi/openapi.json is stale: regenerate it with `cargo run -- openapi > openapi/openapi.json`"
    );
}

#[test]
fn spec_info_is_explicit_and_matches_the_package() {
    let spec: Value = serde_json::from_str(&committed()).unwrap();
    let info = &spec["info"];
    assert_eq!(info["title"], "skyplan");
    // utoipa would read CARGO_PKG_VERSION in an untracked macro; the code sets
    // it explicitly, and this keeps the two in step.
    assert_eq!(info["version"], env!("CARGO_PKG_VERSION"));
    assert!(info["description"].as_str().is_some_and(|d| !d.is_empty()));
    assert!(info["license"]["name"]
        .as_str()
        .is_some_and(|l| !l.is_empty()));
}
