//! The `skyplan` binary's offline subcommands: output shape and exit codes
//! (0 success, 2 bad map file or argument, 3 no path / mismatch).

use std::path::PathBuf;
use std::process::{Command, Output};

fn skyplan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skyplan"))
        .args(args)
        .output()
        .expect("run skyplan")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn paper_map() -> String {
    root().join("examples/paper/map.json").display().to_string()
}

fn movingai(name: &str) -> String {
    let dir = std::env::var_os("SKYPLAN_MOVINGAI_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("../shared/data/movingai"));
    let p = dir.join(name);
    assert!(p.is_file(), "Moving AI file {} is missing", p.display());
    p.display().to_string()
}

fn json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}, stderr {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

/// Exit code and the single stderr line.
fn failure(out: &Output) -> (i32, String) {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line on stderr, got {err:?}"
    );
    assert!(out.stdout.is_empty(), "nothing on stdout on failure");
    (out.status.code().unwrap(), err.trim_end().to_string())
}

fn temp_file(contents: &str, suffix: &str) -> tempfile::NamedTempFile {
    let f = tempfile::Builder::new().suffix(suffix).tempfile().unwrap();
    std::fs::write(f.path(), contents).unwrap();
    f
}

#[test]
fn plan_prints_the_improved_plan_with_paper_defaults() {
    let out = skyplan(&[
        "plan",
        "--map",
        &paper_map(),
        "--start",
        "0.5,0.5",
        "--goal",
        "49.5,49.5",
    ]);
    let p = json(&out);
    assert_eq!(p["algorithm"], "improved");
    let path = p["path"].as_array().unwrap();
    assert_eq!(path.first().unwrap(), &serde_json::json!([0.5, 0.5]));
    assert_eq!(path.last().unwrap(), &serde_json::json!([49.5, 49.5]));
    assert!(p["min_clearance"].as_f64().unwrap() > 0.8);
    assert!(p["max_turn_angle"].as_f64().unwrap() <= std::f64::consts::FRAC_PI_4 + 1e-9);
    for key in [
        "grid_path",
        "key_nodes",
        "length",
        "turns",
        "nodes_expanded",
        "planning_time_us",
        "obstacle_coefficient",
        "heuristic_weight",
    ] {
        assert!(p.get(key).is_some(), "missing {key}");
    }
}

#[test]
fn plan_from_the_goal_to_itself_is_one_point_of_length_zero() {
    for algorithm in ["standard", "improved"] {
        let out = skyplan(&[
            "plan",
            "--map",
            &paper_map(),
            "--start",
            "0.5,0.5",
            "--goal",
            "0.5,0.5",
            "--algorithm",
            algorithm,
        ]);
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        let p = json(&out);
        assert_eq!(p["path"], serde_json::json!([[0.5, 0.5]]), "{algorithm}");
        assert_eq!(
            p["key_nodes"],
            serde_json::json!([[0.5, 0.5]]),
            "{algorithm}"
        );
        assert_eq!(p["turns"], 0, "{algorithm}");
        // Exactly 0.0: not the −0.0 an empty f64 sum gives.
        assert!(stdout.contains("\"length\": 0.0"), "{algorithm}: {stdout}");
    }
}

#[test]
fn plan_standard_on_the_paper_map_is_longer_than_improved() {
    let args = |alg: &str| -> f64 {
        let out = skyplan(&[
            "plan",
            "--map",
            &paper_map(),
            "--start",
            "0.5,0.5",
            "--goal",
            "49.5,49.5",
            "--algorithm",
            alg,
        ]);
        json(&out)["length"].as_f64().unwrap()
    };
    assert!(args("improved") < args("standard"));
}

#[test]
fn plan_reads_movingai_maps_with_cell_centres_at_half_units() {
    // den312d: the cell in column 20, row 30 and the one in column 50, row 70 are free.
    let out = skyplan(&[
        "plan",
        "--map",
        &movingai("den312d.map"),
        "--start",
        "20.5,30.5",
        "--goal",
        "50.5,70.5",
        "--algorithm",
        "standard",
        "--safety-distance",
        "0",
    ]);
    let p = json(&out);
    assert_eq!(p["grid_path"][0], serde_json::json!([20, 30]));
    assert!(p.get("obstacle_coefficient").is_none());
}

#[test]
fn plan_options_override_the_defaults() {
    let out = skyplan(&[
        "plan",
        "--map",
        &paper_map(),
        "--start",
        "0.5,0.5",
        "--goal",
        "49.5,49.5",
        "--safety-distance",
        "0.3",
        "--max-turn-angle",
        "1.5",
        "--no-smoothing",
        "--max-expansions",
        "100000",
    ]);
    let p = json(&out);
    // Without smoothing the path is the raw grid path: one node per cell.
    assert_eq!(
        p["path"].as_array().unwrap().len(),
        p["grid_path"].as_array().unwrap().len()
    );
}

#[test]
fn missing_map_file_exits_2() {
    let (code, err) = failure(&skyplan(&[
        "plan",
        "--map",
        "/nonexistent/map.json",
        "--start",
        "1,1",
        "--goal",
        "2,2",
    ]));
    assert_eq!(code, 2);
    assert!(
        err.contains("/nonexistent/map.json") && err.contains("cannot read"),
        "{err}"
    );
}

#[test]
fn malformed_map_json_exits_2() {
    let f = temp_file("{\"name\": \"x\", \"bounds\": ", ".json");
    let (code, err) = failure(&skyplan(&[
        "preprocess",
        "--map",
        f.path().to_str().unwrap(),
    ]));
    assert_eq!(code, 2);
    assert!(err.contains("invalid map JSON"), "{err}");
}

#[test]
fn invalid_obstacle_exits_2_naming_the_field() {
    let f = temp_file(
        r#"{"name": "x", "bounds": {"min": [0, 0], "max": [10, 10]}, "resolution": 1,
            "obstacles": [{"type": "circle", "center": [5, 5], "radius": -1}]}"#,
        ".json",
    );
    let (code, err) = failure(&skyplan(&[
        "plan",
        "--map",
        f.path().to_str().unwrap(),
        "--start",
        "1,1",
        "--goal",
        "2,2",
    ]));
    assert_eq!(code, 2);
    assert!(err.contains("obstacles[0].radius"), "{err}");
}

#[test]
fn bad_arguments_exit_2() {
    let map = paper_map();
    for args in [
        vec!["plan", "--map", &map, "--start", "zero", "--goal", "2,2"],
        vec![
            "plan",
            "--map",
            &map,
            "--start",
            "0.5,0.5",
            "--goal",
            "49.5,49.5",
            "--safety-distance",
            "-1",
        ],
        vec![
            "plan",
            "--map",
            &map,
            "--start",
            "0.5,0.5",
            "--goal",
            "49.5,49.5",
            "--max-turn-angle",
            "4",
        ],
        vec![
            "plan",
            "--map",
            &map,
            "--start",
            "0.5,0.5",
            "--goal",
            "49.5,49.5",
            "--algorithm",
            "dijkstra",
        ],
        vec![
            "plan",
            "--map",
            &map,
            "--start",
            "-3,0.5",
            "--goal",
            "49.5,49.5",
        ],
    ] {
        let (code, err) = failure(&skyplan(&args));
        assert_eq!(code, 2, "{args:?}: {err}");
    }
    let (_, err) = failure(&skyplan(&[
        "plan",
        "--map",
        &map,
        "--start",
        "0.5,0.5",
        "--goal",
        "49.5,49.5",
        "--safety-distance",
        "-1",
    ]));
    assert!(err.contains("safety_distance"), "{err}");
}

#[test]
fn unreachable_goal_exits_3() {
    // A Moving AI map whose goal cell (3, 1) is walled in.
    let f = temp_file(
        "type octile\nheight 3\nwidth 5\nmap\n..@@@\n..@.@\n..@@@\n",
        ".map",
    );
    let (code, err) = failure(&skyplan(&[
        "plan",
        "--map",
        f.path().to_str().unwrap(),
        "--start",
        "0.5,0.5",
        "--goal",
        "3.5,1.5",
        "--safety-distance",
        "0",
    ]));
    assert_eq!(code, 3);
    assert!(err.contains("no path"), "{err}");
}

#[test]
fn preprocess_prints_the_processed_map() {
    let v = json(&skyplan(&["preprocess", "--map", &paper_map()]));
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(50), Some(50))
    );
    assert!(v["occupied"].as_u64().unwrap() > 0);
    let runs: u64 = v["grid"]["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_u64().unwrap())
        .sum();
    assert_eq!(runs, 2500);
    assert!(!v["polygons"].as_array().unwrap().is_empty());
}

#[test]
fn movingai_subcommand_matches_listed_optima() {
    let v = json(&skyplan(&[
        "movingai",
        "--map",
        &movingai("den312d.map"),
        "--scen",
        &movingai("den312d.map.scen"),
        "--limit",
        "40",
    ]));
    assert_eq!(
        (v["total"].as_u64(), v["matched"].as_u64()),
        (Some(40), Some(40))
    );
    assert!(v["worst_rel_error"].as_f64().unwrap() < 1e-5);
}

#[test]
fn movingai_subcommand_exits_3_on_a_wrong_reference() {
    let scen = std::fs::read_to_string(movingai("den312d.map.scen")).unwrap();
    let mut lines = scen.lines();
    let header = lines.next().unwrap();
    let first: Vec<&str> = lines.next().unwrap().split('\t').collect();
    let wrong = format!(
        "{}\t{}\n",
        first[..8].join("\t"),
        first[8].parse::<f64>().unwrap() + 1.0
    );
    let f = temp_file(&format!("{header}\n{wrong}"), ".scen");
    let out = skyplan(&[
        "movingai",
        "--map",
        &movingai("den312d.map"),
        "--scen",
        f.path().to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        (v["total"].as_u64(), v["matched"].as_u64()),
        (Some(1), Some(0))
    );
}
