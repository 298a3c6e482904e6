//! Vehicle limits and local-planner parameters (paper section 4), with their
//! defaults documented in this one place.
//!
//! ## Units
//! Everything is in **map units and seconds**. The paper's map is 50 km × 50 km
//! at 1 km cells (section 6.1), so the defaults below are a fixed-wing/VTOL UAV
//! in **km and s**: cruising up to 40 m/s (0.04 km/s) — the paper's Table 1
//! implies an average of about 23–30 m/s (path length / time) — accelerating
//! at 4 m/s², braking at 6 m/s², turning at up to 0.1 rad/s (5.7°/s,
//! a 400 m radius at full speed). The yaw-rate limit keeps ω_max · horizon
//! (3 rad) below π: with longer arcs the predicted trajectories loop and the
//! heading term can no longer tell a loop from a straight line.
//! A map in metres needs these scaled by 1000 (speeds, accelerations and
//! distances; angular values stay).
//!
//! | field | default | meaning |
//! |---|---|---|
//! | `vehicle.v_min`, `v_max` | 0, 0.04 | linear speed range Vs (eq. 8); 0 = may hover |
//! | `vehicle.omega_min`, `omega_max` | −0.1, 0.1 | yaw-rate range Vs (eq. 8), rad/s: a 0.4 km turn radius at full speed |
//! | `vehicle.linear_accel`, `linear_decel` | 0.004, 0.006 | v̇a, v̇b (eqs 9, 10, 13) |
//! | `vehicle.angular_accel`, `angular_decel` | 0.1, 0.1 | ω̇a, ω̇b (eq. 10), rad/s² |
//! | `vehicle.radius` | 0.2 | collision envelope: trajectories closer are discarded |
//! | `dwa.dt` | 1.0 | control period Δt = trajectory integration step (eq. 7) |
//! | `dwa.horizon` | 30 | prediction time: 30 steps, 1.2 km at full speed |
//! | `dwa.n_v`, `n_omega` | 10, 20 | samples of the window Vr (eq. 11); 0.01 rad/s apart in ω |
//! | `dwa.alpha` | 0.05 | heading weight α (eq. 15); α, β0 and the distance weight are the classic MATLAB DWA's 0.05 / 0.1 / 0.2 |
//! | `dwa.beta0` | 0.1 | maximum speed weight β0 (eq. 14) |
//! | `dwa.eta` | 0.7 | adjustment η (eq. 14): βr = β0·(1 − η) at contact |
//! | `dwa.n` | 0.12 | n of eq. 13 (map units / s): D_s = n·v_max / v̇b = 0.8 km, the paper's safety threshold |
//! | `dwa.gamma` | 0.05 | weight γ of dist_s (known obstacles, eq. 15) |
//! | `dwa.lambda` | 0.2 | weight λ of dist_d (unknown obstacles, eq. 15) |
//! | `dwa.gamma_standard` | 0.2 | standard DWA: weight of its single distance term |
//! | `dwa.dist_cap` | 2.0 | distance terms above this score as this (so open space is neutral) |
//! | `dwa.expansion_distance` | 0.3 | eq. 12: obstacles with gap ≤ 2× this are merged |
//! | `dwa.sensor_range` | 3.0 | unknown obstacles are sensed within this range |
//! | `dwa.subgoal_radius` | 1.0 | a key node counts as reached within this distance |
//! | `dwa.goal_tolerance` | 0.3 | arrival: this close to the goal … |
//! | `dwa.arrival_speed` | 0.01 | … and slower than this |
//! | `dwa.replan_after` | 20 | seconds an unknown obstacle may block the way to the subgoal before a global replan |
//! | `dwa.memory_decay` | none | seconds an unseen unknown obstacle is remembered (none: forever) |

use serde::{Deserialize, Serialize};

/// Kinematic limits of the vehicle (eqs 8–10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Lowest linear speed (map units / s), ≥ 0.
    pub v_min: f64,
    /// Highest linear speed (map units / s), > v_min.
    pub v_max: f64,
    /// Lowest yaw rate (rad/s), < omega_max.
    pub omega_min: f64,
    /// Highest yaw rate (rad/s).
    pub omega_max: f64,
    /// Maximum linear acceleration v̇a (map units / s²), > 0.
    pub linear_accel: f64,
    /// Maximum linear deceleration v̇b (map units / s²), > 0.
    pub linear_decel: f64,
    /// Maximum angular acceleration ω̇a (rad/s²), > 0.
    pub angular_accel: f64,
    /// Maximum angular deceleration ω̇b (rad/s²), > 0.
    pub angular_decel: f64,
    /// Collision radius (map units), > 0.
    pub radius: f64,
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams {
            v_min: 0.0,
            v_max: 0.04,
            omega_min: -0.1,
            omega_max: 0.1,
            linear_accel: 0.004,
            linear_decel: 0.006,
            angular_accel: 0.1,
            angular_decel: 0.1,
            radius: 0.2,
        }
    }
}

/// Parameters of the adaptive DWA and its fusion with the global path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct DwaParams {
    /// Control period and trajectory integration step Δt (s), > 0.
    pub dt: f64,
    /// Prediction horizon (s), ≥ dt; at most 1000 steps.
    pub horizon: f64,
    /// Linear-speed samples of the window, 1..=200.
    pub n_v: usize,
    /// Yaw-rate samples of the window, 1..=200.
    pub n_omega: usize,
    /// Heading weight α.
    pub alpha: f64,
    /// Maximum speed weight β0 (eq. 14); the standard DWA uses it fixed.
    pub beta0: f64,
    /// Adjustment parameter η of eq. 14, in [0, 1].
    pub eta: f64,
    /// The parameter n of eq. 13 (map units / s): D_s = n·v_max / v̇b.
    pub n: f64,
    /// Weight γ of dist_s, clearance to the known map (fusion).
    pub gamma: f64,
    /// Weight λ of dist_d, clearance to unknown obstacles (fusion).
    pub lambda: f64,
    /// Weight of the single distance term of the standard DWA.
    pub gamma_standard: f64,
    /// Distances are scored up to this value (map units), > 0.
    pub dist_cap: f64,
    /// Expansion distance of eq. 12 (map units), ≥ 0.
    pub expansion_distance: f64,
    /// Sensor range (map units), > 0.
    pub sensor_range: f64,
    /// Subgoal radius (map units), > 0.
    pub subgoal_radius: f64,
    /// Goal tolerance (map units), > 0.
    pub goal_tolerance: f64,
    /// Arrival speed threshold (map units / s), > 0.
    pub arrival_speed: f64,
    /// Seconds the way to the subgoal may stay blocked by an unknown obstacle
    /// before the fused planner replans globally, > 0.
    pub replan_after: f64,
    /// Seconds an unknown obstacle not seen again is remembered; `None`: forever.
    pub memory_decay: Option<f64>,
}

impl Default for DwaParams {
    fn default() -> Self {
        DwaParams {
            dt: 1.0,
            horizon: 30.0,
            n_v: 10,
            n_omega: 20,
            alpha: 0.05,
            beta0: 0.1,
            eta: 0.7,
            n: 0.12,
            gamma: 0.05,
            lambda: 0.2,
            gamma_standard: 0.2,
            dist_cap: 2.0,
            expansion_distance: 0.3,
            sensor_range: 3.0,
            subgoal_radius: 1.0,
            goal_tolerance: 0.3,
            arrival_speed: 0.01,
            replan_after: 20.0,
            memory_decay: None,
        }
    }
}

impl DwaParams {
    /// Number of integration steps of the prediction horizon.
    pub fn steps(&self) -> usize {
        ((self.horizon / self.dt) - 1e-9).ceil().max(1.0) as usize
    }

    /// The safety threshold D_s = n·v_max / v̇b of eq. 13.
    pub fn safety_threshold(&self, vehicle: &VehicleParams) -> f64 {
        self.n * vehicle.v_max / vehicle.linear_decel
    }
}

/// A rejected parameter; [`ParamError::field`] names it (`vehicle.v_max`, `params.dt`, …).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error("{field}: must be a finite number, got {value}")]
    NonFinite { field: String, value: f64 },
    #[error("{field}: {reason}")]
    OutOfRange { field: String, reason: String },
}

impl ParamError {
    /// The offending field, as a path into the request JSON.
    pub fn field(&self) -> &str {
        match self {
            ParamError::NonFinite { field, .. } | ParamError::OutOfRange { field, .. } => field,
        }
    }
    /// A stable machine-readable code.
    pub fn code(&self) -> &'static str {
        match self {
            ParamError::NonFinite { .. } => "non_finite",
            ParamError::OutOfRange { .. } => "out_of_range",
        }
    }
}

fn finite(prefix: &str, name: &str, v: f64) -> Result<f64, ParamError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParamError::NonFinite {
            field: format!("{prefix}.{name}"),
            value: v,
        })
    }
}

fn range(prefix: &str, name: &str, ok: bool, reason: impl Into<String>) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            field: format!("{prefix}.{name}"),
            reason: reason.into(),
        })
    }
}

impl VehicleParams {
    /// Checks every field; `prefix` is the JSON path of this object (e.g. `"vehicle"`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = prefix;
        let fields = [
            ("v_min", self.v_min),
            ("v_max", self.v_max),
            ("omega_min", self.omega_min),
            ("omega_max", self.omega_max),
            ("linear_accel", self.linear_accel),
            ("linear_decel", self.linear_decel),
            ("angular_accel", self.angular_accel),
            ("angular_decel", self.angular_decel),
            ("radius", self.radius),
        ];
        for (name, v) in fields {
            finite(p, name, v)?;
        }
        range(
            p,
            "v_min",
            self.v_min >= 0.0,
            format!("must be ≥ 0, got {}", self.v_min),
        )?;
        range(
            p,
            "v_max",
            self.v_max > self.v_min,
            format!("must be > v_min ({}), got {}", self.v_min, self.v_max),
        )?;
        range(
            p,
            "omega_max",
            self.omega_max > self.omega_min,
            format!(
                "must be > omega_min ({}), got {}",
                self.omega_min, self.omega_max
            ),
        )?;
        for (name, v) in &fields[4..] {
            range(p, name, *v > 0.0, format!("must be > 0, got {v}"))?;
        }
        Ok(())
    }
}

impl DwaParams {
    /// Checks every field; `prefix` is the JSON path of this object (e.g. `"params"`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = prefix;
        let fields = [
            ("dt", self.dt),
            ("horizon", self.horizon),
            ("alpha", self.alpha),
            ("beta0", self.beta0),
            ("eta", self.eta),
            ("n", self.n),
            ("gamma", self.gamma),
            ("lambda", self.lambda),
            ("gamma_standard", self.gamma_standard),
            ("dist_cap", self.dist_cap),
            ("expansion_distance", self.expansion_distance),
            ("sensor_range", self.sensor_range),
            ("subgoal_radius", self.subgoal_radius),
            ("goal_tolerance", self.goal_tolerance),
            ("arrival_speed", self.arrival_speed),
            ("replan_after", self.replan_after),
        ];
        for (name, v) in fields {
            finite(p, name, v)?;
        }
        if let Some(d) = self.memory_decay {
            finite(p, "memory_decay", d)?;
            range(p, "memory_decay", d > 0.0, format!("must be > 0, got {d}"))?;
        }
        range(
            p,
            "dt",
            self.dt > 0.0,
            format!("must be > 0, got {}", self.dt),
        )?;
        range(
            p,
            "horizon",
            self.horizon >= self.dt && self.horizon / self.dt <= 1000.0,
            format!(
                "must be between dt and 1000·dt, got {} (dt {})",
                self.horizon, self.dt
            ),
        )?;
        for (name, n) in [("n_v", self.n_v), ("n_omega", self.n_omega)] {
            range(
                p,
                name,
                (1..=200).contains(&n),
                format!("must be 1..=200, got {n}"),
            )?;
        }
        for (name, v) in [
            ("alpha", self.alpha),
            ("beta0", self.beta0),
            ("gamma", self.gamma),
            ("lambda", self.lambda),
            ("gamma_standard", self.gamma_standard),
            ("expansion_distance", self.expansion_distance),
        ] {
            range(p, name, v >= 0.0, format!("must be ≥ 0, got {v}"))?;
        }
        range(
            p,
            "eta",
            (0.0..=1.0).contains(&self.eta),
            format!("must be in [0, 1], got {}", self.eta),
        )?;
        for (name, v) in [
            ("n", self.n),
            ("dist_cap", self.dist_cap),
            ("sensor_range", self.sensor_range),
            ("subgoal_radius", self.subgoal_radius),
            ("goal_tolerance", self.goal_tolerance),
            ("arrival_speed", self.arrival_speed),
            ("replan_after", self.replan_after),
        ] {
            range(p, name, v > 0.0, format!("must be > 0, got {v}"))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_give_the_papers_safety_threshold() {
        let v = VehicleParams::default();
        let d = DwaParams::default();
        v.validate("vehicle").unwrap();
        d.validate("params").unwrap();
        assert!((d.safety_threshold(&v) - 0.8).abs() < 1e-12);
        assert_eq!(d.steps(), 30);
    }

    #[test]
    fn rejects_v_max_below_v_min_naming_the_field() {
        let v = VehicleParams {
            v_max: -1.0,
            ..Default::default()
        };
        assert_eq!(v.validate("vehicle").unwrap_err().field(), "vehicle.v_max");
        let d = DwaParams {
            dt: f64::NAN,
            ..Default::default()
        };
        assert_eq!(d.validate("params").unwrap_err().field(), "params.dt");
    }

    #[test]
    fn partial_json_fills_defaults_and_unknown_fields_are_rejected() {
        let v: VehicleParams = serde_json::from_str(r#"{"v_max": 0.1}"#).unwrap();
        assert_eq!(v.v_max, 0.1);
        assert_eq!(v.radius, VehicleParams::default().radius);
        assert!(serde_json::from_str::<DwaParams>(r#"{"dtt": 1}"#).is_err());
    }
}
