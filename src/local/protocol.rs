//! The frames of the `/plan/local` WebSocket protocol: JSON text frames with a
//! `"type"` field. [`ClientFrame`] is what a client sends, [`ServerFrame`]
//! what the server answers. Every type derives `ToSchema`, so the OpenAPI
//! document carries the message schemas as components.
//!
//! Parsing goes through [`parse_client_frame`], which turns every failure
//! into a [`FrameError`] with a stable code and the offending field, so the
//! session can answer it with an error frame and carry on.

use crate::error::{parse_json, ApiError};
use serde::{Deserialize, Serialize};
use skyplan_core::detection::{Detection, Pose, Velocity};
use skyplan_core::map::Coord;
use skyplan_core::params::{DwaParams, VehicleParams};
use utoipa::ToSchema;

/// `start`: open a planning session on a stored map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "type": "start",
    "map_id": "df01b61e1a264236aa7752ef45fa8590",
    "start": {"x": 0.5, "y": 0.5, "theta": 0.0},
    "goal": [19.5, 19.5]
}))]
pub struct StartFrame {
    /// The stored map (as returned by `POST /maps`) to fly on.
    #[schema(pattern = "^[0-9a-f]{32}$")]
    pub map_id: String,
    /// Initial pose of the vehicle.
    pub start: Pose,
    /// Goal `[x, y]`.
    pub goal: Coord,
    /// Vehicle limits; absent fields take the documented defaults.
    #[serde(default)]
    pub vehicle: VehicleParams,
    /// Local-planner parameters (`dt` is the control period the commands
    /// assume); absent fields take the documented defaults.
    #[serde(default)]
    pub params: DwaParams,
    /// A global path to follow instead of planning one (start to goal, at
    /// least two points). When absent the session plans the improved A* path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub global_path: Option<Vec<Coord>>,
}

/// `tick`: the vehicle's state and what its sensors see, once per control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({
    "type": "tick",
    "seq": 1,
    "pose": {"x": 2.5, "y": 2.5, "theta": 0.0},
    "velocity": {"v": 0.0, "omega": 0.0},
    "detections": [{"kind": "circle", "x": 4.0, "y": 0.0, "radius": 0.5, "frame": "body"}]
}))]
pub struct TickFrame {
    /// Strictly increasing sequence number, echoed in the command.
    pub seq: u64,
    /// Current pose.
    pub pose: Pose,
    /// Current velocity.
    #[serde(default)]
    pub velocity: Velocity,
    /// Unknown obstacles sensed this period (world or body frame).
    #[serde(default)]
    pub detections: Vec<Detection>,
}

/// A frame a client sends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientFrame {
    /// Open the session (once; a second `start` restarts it).
    Start(Box<StartFrame>),
    /// One control period: answered by a `command`.
    Tick(TickFrame),
    /// Re-plan globally from the last pose around the unknown obstacles seen
    /// so far: answered by a new `ready`.
    Replan,
    /// End the session: the server closes with code 1000.
    Stop,
}

/// `ready`: the session is planned and waits for ticks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ReadyFrame {
    /// Identifies the session in logs.
    pub session_id: String,
    /// The global path followed, start to goal.
    pub global_path: Vec<Coord>,
    /// The subgoals (key nodes of the global path, section 5), in order.
    pub key_nodes: Vec<Coord>,
    /// The control period Δt (s) the commands assume.
    pub dt: f64,
}

/// Status of the local planner after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum CommandStatus {
    /// Flying toward the current subgoal.
    Tracking,
    /// Within the goal tolerance and slower than the arrival speed.
    Arrived,
    /// No admissible velocity: the command is the hardest admissible deceleration.
    Blocked,
}

/// `command`: the velocity to hold for the next control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CommandFrame {
    /// The `seq` of the tick answered.
    pub seq: u64,
    /// Linear speed (map units / s).
    pub v: f64,
    /// Yaw rate (rad/s).
    pub omega: f64,
    /// The predicted trajectory of the chosen velocity over the horizon.
    pub trajectory: Vec<Pose>,
    /// Index of the current subgoal in `key_nodes`.
    pub subgoal_index: usize,
    /// The adaptive speed weight βr used (eq. 14).
    pub beta_r: f64,
    /// D_min: distance to the nearest obstacle (eq. 13).
    pub d_min: f64,
    pub status: CommandStatus,
}

/// `error`: a frame was refused, or (code `replan_failed`, right after a
/// `command`) the automatic replan that tick triggered found no path; the
/// session goes on unless a close follows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "type": "error",
    "code": "seq_not_increasing",
    "message": "seq 4 is not greater than the last seq 7",
    "field": "seq"
}))]
pub struct ErrorFrame {
    /// Stable machine-readable code: `malformed_json`, `non_finite`,
    /// `invalid_frame`, `unknown_type`, `binary_frame`, `frame_too_large`,
    /// `not_started`, `seq_not_increasing`, `invalid_parameter`,
    /// `map_not_found`, planner codes (`out_of_bounds`, `blocked`,
    /// `too_close`, `unreachable`, …), `replan_failed` (not a refusal: the
    /// way has been blocked for `replan_after` seconds and no new path was
    /// found; the old one is kept and the planner retries after another
    /// `replan_after`), `overloaded`, `internal`, and `fatal` (the planner
    /// failed; the server then closes with 1011).
    pub code: String,
    /// What went wrong.
    pub message: String,
    /// The offending field, as a path into the frame, when there is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
}

/// A frame the server sends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ServerFrame {
    Ready(ReadyFrame),
    Command(CommandFrame),
    Error(ErrorFrame),
}

impl ServerFrame {
    pub fn error(
        code: impl Into<String>,
        message: impl Into<String>,
        field: Option<String>,
    ) -> Self {
        ServerFrame::Error(ErrorFrame {
            code: code.into(),
            message: message.into(),
            field,
        })
    }

    /// The JSON text of the frame.
    pub fn to_text(&self) -> String {
        // Serializing these plain structs cannot fail (no maps with non-string
        // keys); non-finite floats become null.
        serde_json::to_string(self).unwrap_or_else(|e| {
            format!(r#"{{"type":"error","code":"internal","message":"cannot encode frame: {e}"}}"#)
        })
    }
}

/// A refused client frame.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct FrameError {
    pub code: &'static str,
    pub message: String,
    pub field: Option<String>,
}

impl FrameError {
    pub fn new(code: &'static str, message: impl Into<String>, field: Option<String>) -> Self {
        FrameError {
            code,
            message: message.into(),
            field,
        }
    }

    pub fn to_frame(&self) -> ServerFrame {
        ServerFrame::error(self.code, self.message.clone(), self.field.clone())
    }
}

impl From<ApiError> for FrameError {
    fn from(e: ApiError) -> Self {
        let p = e.problem();
        let code = match e {
            ApiError::MalformedJson { .. } => "malformed_json",
            ApiError::InvalidBody { .. } => "invalid_frame",
            _ => e.code(),
        };
        FrameError {
            code,
            message: p.detail,
            field: p.field,
        }
    }
}

/// The frame types a client may send.
pub const CLIENT_TYPES: [&str; 4] = ["start", "tick", "replan", "stop"];

/// Parses one text frame. Distinguishes malformed JSON, numbers out of the
/// f64 range (`non_finite`), a missing or unknown `type`, and frames of a
/// known type with a bad shape (`invalid_frame`, naming the field).
pub fn parse_client_frame(text: &str) -> Result<ClientFrame, FrameError> {
    // Fast path for the frame sent every control period: a well-formed tick
    // parses in one pass. Anything else (and every error) takes the path
    // below, which names the offending field.
    if let Ok(f @ ClientFrame::Tick(_)) = serde_json::from_str::<ClientFrame>(text) {
        return Ok(f);
    }
    parse_client_frame_slow(text)
}

fn parse_client_frame_slow(text: &str) -> Result<ClientFrame, FrameError> {
    let value: serde_json::Value = match parse_json(text.as_bytes()) {
        Ok(v) => v,
        Err(e) => {
            let msg = e.to_string();
            if msg.contains("number out of range") {
                return Err(FrameError::new(
                    "non_finite",
                    format!("numbers must be finite: {msg}"),
                    None,
                ));
            }
            return Err(e.into());
        }
    };
    let Some(obj) = value.as_object() else {
        return Err(FrameError::new(
            "invalid_frame",
            "a frame must be a JSON object with a \"type\" field",
            None,
        ));
    };
    match obj.get("type") {
        None => {
            return Err(FrameError::new(
                "invalid_frame",
                "missing field `type`",
                Some("type".into()),
            ))
        }
        Some(serde_json::Value::String(t)) if CLIENT_TYPES.contains(&t.as_str()) => {}
        Some(t) => {
            return Err(FrameError::new(
                "unknown_type",
                format!("unknown frame type {t}; expected one of start, tick, replan, stop"),
                Some("type".into()),
            ))
        }
    }
    // Parse the variant's own struct from the object without its tag:
    // serde buffers internally tagged enums, which would lose the path of
    // the offending field.
    let t = obj["type"].as_str().unwrap_or_default().to_string();
    let mut obj = obj.clone();
    obj.remove("type");
    let bytes =
        serde_json::to_vec(&obj).map_err(|e| FrameError::new("internal", e.to_string(), None))?;
    let named = |e: ApiError| FrameError::from(e);
    match t.as_str() {
        "start" => parse_json::<StartFrame>(&bytes)
            .map(|s| ClientFrame::Start(Box::new(s)))
            .map_err(named),
        "tick" => parse_json::<TickFrame>(&bytes)
            .map(ClientFrame::Tick)
            .map_err(named),
        _ => match obj.keys().next() {
            // replan and stop carry nothing else
            Some(extra) => Err(FrameError::new(
                "invalid_frame",
                format!("unknown field `{extra}` in a {t} frame"),
                Some(extra.clone()),
            )),
            None if t == "replan" => Ok(ClientFrame::Replan),
            None => Ok(ClientFrame::Stop),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_start_frame_with_defaults() {
        let f = parse_client_frame(
            r#"{"type":"start","map_id":"m","start":{"x":1,"y":2},"goal":[3,4]}"#,
        )
        .unwrap();
        let ClientFrame::Start(s) = f else {
            panic!("{f:?}")
        };
        assert_eq!(s.start, Pose::new(1.0, 2.0, 0.0));
        assert_eq!(s.goal, Coord::new(3.0, 4.0));
        assert_eq!(s.params, DwaParams::default());
        assert!(s.global_path.is_none());
    }

    #[test]
    fn parses_tick_replan_and_stop() {
        let f = parse_client_frame(
            r#"{"type":"tick","seq":3,"pose":{"x":1,"y":2,"theta":0.5},"velocity":{"v":0.1,"omega":0},
               "detections":[{"kind":"point","x":1,"y":1},{"kind":"circle","x":0,"y":2,"radius":0.5,"frame":"body"}]}"#,
        )
        .unwrap();
        assert_eq!(
            Ok(f.clone()),
            parse_client_frame_slow(
                r#"{"type":"tick","seq":3,"pose":{"x":1,"y":2,"theta":0.5},"velocity":{"v":0.1,"omega":0},
               "detections":[{"kind":"point","x":1,"y":1},{"kind":"circle","x":0,"y":2,"radius":0.5,"frame":"body"}]}"#
            ),
            "the fast path parses ticks as the slow one does"
        );
        let ClientFrame::Tick(t) = f else {
            panic!("{f:?}")
        };
        assert_eq!(t.seq, 3);
        assert_eq!(t.detections.len(), 2);
        assert_eq!(
            parse_client_frame(r#"{"type":"replan"}"#).unwrap(),
            ClientFrame::Replan
        );
        assert_eq!(
            parse_client_frame(r#"{"type":"stop"}"#).unwrap(),
            ClientFrame::Stop
        );
    }

    #[test]
    fn malformed_json_is_its_own_code() {
        assert_eq!(
            parse_client_frame(r#"{"type":"tick","#).unwrap_err().code,
            "malformed_json"
        );
        assert_eq!(
            parse_client_frame("[1, 2]").unwrap_err().code,
            "invalid_frame"
        );
    }

    #[test]
    fn number_out_of_range_is_non_finite() {
        let e =
            parse_client_frame(r#"{"type":"tick","seq":1,"pose":{"x":1e400,"y":0}}"#).unwrap_err();
        assert_eq!(e.code, "non_finite");
    }

    #[test]
    fn unknown_or_missing_type_is_named() {
        let e = parse_client_frame(r#"{"type":"fly"}"#).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), ("unknown_type", Some("type")));
        let e = parse_client_frame(r#"{"type":7}"#).unwrap_err();
        assert_eq!(e.code, "unknown_type");
        let e = parse_client_frame(r#"{"seq":1}"#).unwrap_err();
        assert_eq!(
            (e.code, e.field.as_deref()),
            ("invalid_frame", Some("type"))
        );
    }

    #[test]
    fn bad_fields_are_named_with_their_path() {
        let e = parse_client_frame(r#"{"type":"tick","seq":1,"pose":{"x":1,"y":0},"speed":2}"#)
            .unwrap_err();
        assert_eq!(
            (e.code, e.field.as_deref()),
            ("invalid_frame", Some("speed"))
        );
        let e = parse_client_frame(r#"{"type":"tick","seq":-1,"pose":{"x":1,"y":0}}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("seq"));
        let e = parse_client_frame(
            r#"{"type":"tick","seq":1,"pose":{"x":1,"y":0},"detections":[{"kind":"blob","x":0,"y":0}]}"#,
        )
        .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("detections[0].kind"));
        let e = parse_client_frame(r#"{"type":"stop","now":true}"#).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("now"));
        let e = parse_client_frame(r#"{"type":"start","map_id":"m","start":{"x":1,"y":2},"goal":[3,4],"params":{"dtt":1}}"#)
            .unwrap_err();
        assert_eq!(e.field.as_deref(), Some("params.dtt"));
    }

    #[test]
    fn server_frames_carry_their_type() {
        let t = ServerFrame::error("not_started", "send start first", None).to_text();
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert_eq!(v["type"], "error");
        assert_eq!(v["code"], "not_started");
        assert!(v.get("field").is_none());
    }

    use proptest::prelude::*;
    use skyplan_core::detection::{DetectionKind, Frame};

    fn finite() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6f64..1e6,
            Just(0.0),
            Just(-0.0),
            Just(f64::MIN_POSITIVE),
            Just(1e300)
        ]
    }

    proptest! {
        #[test]
        fn any_text_is_parsed_or_refused_never_a_panic(text in "\\PC{0,200}") {
            let _ = parse_client_frame(&text);
        }

        #[test]
        fn json_like_garbage_is_refused_with_a_code(
            t in prop_oneof![Just("tick"), Just("start"), Just("stop"), Just("replan"), Just("x")],
            body in "[{}\\[\\]:,\"a-z0-9.e-]{0,60}"
        ) {
            let text = format!(r#"{{"type":"{t}",{body}"#);
            if let Err(e) = parse_client_frame(&text) {
                prop_assert!(!e.code.is_empty() && !e.message.is_empty());
            }
        }

        #[test]
        fn a_tick_survives_the_wire_exactly(
            seq in 0u64..u64::MAX, x in finite(), y in finite(), th in finite(),
            v in finite(), w in finite(),
            dets in proptest::collection::vec((finite(), finite(), proptest::option::of(0.001f64..100.0), any::<bool>()), 0..8)
        ) {
            let tick = TickFrame {
                seq,
                pose: Pose::new(x, y, th),
                velocity: Velocity::new(v, w),
                detections: dets.into_iter().map(|(x, y, r, body)| Detection {
                    kind: if r.is_some() { DetectionKind::Circle } else { DetectionKind::Point },
                    x, y, radius: r,
                    frame: if body { Frame::Body } else { Frame::World },
                }).collect(),
            };
            let text = serde_json::to_string(&ClientFrame::Tick(tick.clone())).unwrap();
            prop_assert_eq!(parse_client_frame(&text), Ok(ClientFrame::Tick(tick)));
        }
    }
}
