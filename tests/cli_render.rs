//! `skyplan render`: the offline picture, its determinism and its errors.

use std::process::Command;

fn skyplan(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skyplan"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

const MISSION: &[&str] = &[
    "render",
    "--map",
    "examples/paper/map.json",
    "--start",
    "0.5,0.5",
    "--goal",
    "49.5,49.5",
    "--plan",
    "standard,improved",
    "--simulate",
    "fusion",
];

#[test]
fn draws_both_plans_and_the_flight_deterministically() {
    let a = skyplan(MISSION);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let svg = String::from_utf8(a.stdout.clone()).unwrap();
    assert!(svg.starts_with("<svg "));
    assert_eq!(svg.matches(r#"class="path""#).count(), 3);
    assert!(
        svg.contains("standard A*") && svg.contains("improved A*") && svg.contains("fused flight")
    );
    let b = skyplan(MISSION);
    assert_eq!(a.stdout, b.stdout, "same command, same bytes");
}

#[test]
fn writes_the_picture_to_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("map.svg");
    let o = skyplan(&[
        "render",
        "--map",
        "examples/paper/map.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains(r#"<g id="occupied""#));
}

#[test]
fn bad_arguments_exit_2() {
    let o = skyplan(&[
        "render",
        "--map",
        "examples/paper/map.json",
        "--plan",
        "standard",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
    let o = skyplan(&[
        "render",
        "--map",
        "examples/paper/map.json",
        "--start",
        "0.5,0.5",
        "--goal",
        "1,1",
        "--plan",
        "astar",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = skyplan(&[
        "render",
        "--map",
        "examples/paper/map.json",
        "--start",
        "-3,0.5",
        "--goal",
        "49.5,49.5",
        "--plan",
        "improved",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "out of bounds is a bad argument: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn simulate_writes_the_flight_picture_with_svg() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("flight.svg");
    let o = skyplan(&[
        "simulate",
        "--map",
        "examples/paper/map.json",
        "--start",
        "0.5,0.5",
        "--goal",
        "49.5,49.5",
        "--unknown",
        "examples/paper/unknown.json",
        "--no-trajectory",
        "--svg",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        svg.matches(r#"class="path""#).count(),
        2,
        "global path and flight"
    );
    assert!(svg.contains("fused flight") && svg.contains(r#"id="unknown""#));
}

#[test]
fn plan_writes_the_plan_picture_with_svg_and_still_prints_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plan.svg");
    let o = skyplan(&[
        "plan",
        "--map",
        "examples/paper/map.json",
        "--start",
        "0.5,0.5",
        "--goal",
        "49.5,49.5",
        "--svg",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(plan["algorithm"], "improved");
    let svg = std::fs::read_to_string(&out).unwrap();
    assert_eq!(svg.matches(r#"class="path""#).count(), 1);
    assert!(svg.contains("improved A*") && svg.contains(r#"stroke-opacity="0.15""#));
}
