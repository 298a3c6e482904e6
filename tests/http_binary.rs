//! The real `skyplan serve` binary: JSON logs carrying the request id, the
//! open-service warning, the database created under ./data, and a clean exit
//! on SIGTERM.
#![cfg(unix)]

use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

fn next_json(lines: &mpsc::Receiver<String>, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
    loop {
        let line = lines
            .recv_timeout(Duration::from_secs(30))
            .unwrap_or_else(|_| panic!("no log line {what}"));
        let v: Value =
            serde_json::from_str(&line).unwrap_or_else(|e| panic!("not JSON ({e}): {line}"));
        if pred(&v) {
            return v;
        }
    }
}

#[tokio::test]
async fn serve_logs_json_with_request_ids_and_stops_cleanly_on_sigterm() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_skyplan"))
        .arg("serve")
        .current_dir(dir.path())
        .env_clear()
        .env("SKYPLAN_ADDR", "127.0.0.1:0")
        .env("SKYPLAN_LOG_FORMAT", "json")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, lines) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });

    let warn = next_json(&lines, "about the open service", |v| v["level"] == "WARN");
    assert!(
        warn["fields"]["message"].as_str().unwrap().contains("OPEN"),
        "{warn}"
    );
    let listening = next_json(&lines, "listening", |v| {
        v["fields"]["message"] == "skyplan listening"
    });
    let addr = listening["fields"]["addr"].as_str().unwrap().to_string();
    assert!(
        dir.path().join("data/skyplan.db").exists(),
        "default database created"
    );

    let res = reqwest::Client::new()
        .get(format!("http://{addr}/healthz"))
        .header("x-request-id", "log-me-7")
        .send()
        .await
        .unwrap();
    assert_eq!(res.status(), 200);
    let logged = next_json(&lines, "for the request", |v| {
        v["span"]["request_id"] == "log-me-7"
    });
    assert_eq!(logged["span"]["path"], "/healthz");

    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    next_json(&lines, "on SIGTERM", |v| {
        v["fields"]["message"] == "SIGTERM: shutting down"
    });
    next_json(&lines, "when stopped", |v| {
        v["fields"]["message"] == "stopped"
    });
    assert!(child.wait().unwrap().success(), "exit status 0");
}
