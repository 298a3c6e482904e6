//! The dynamic window (paper section 4.2, eqs 8–11).
//!
//! * Vs (eq. 8): `v_min ≤ v ≤ v_max`, `ω_min ≤ ω ≤ ω_max`.
//! * Vd (eq. 10): `v_c − v̇b·Δt ≤ v ≤ v_c + v̇a·Δt`, `ω_c − ω̇b·Δt ≤ ω ≤ ω_c + ω̇a·Δt`
//!   (as printed; the upper ω bound is read as `ω_c + ω̇a·Δt`, the printed
//!   `≤ ω̇a·Δt` having lost its `ω_c`).
//! * Va (eq. 9): `v ≤ √(2·dist(v, ω)·v̇b)`, dist being how far the vehicle can
//!   still fly along the trajectory before it touches an obstacle. The ω part
//!   of eq. 9, `ω ≤ √(2·dist·ω̇b)`, mixes a length with an angular
//!   deceleration; for the unicycle of eq. 7 turning never moves the vehicle
//!   (at v = 0 it hovers in place whatever ω), so stopping before the obstacle
//!   is decided by v alone and that part is not applied.
//! * Vr = Vs ∩ Va ∩ Vd (eq. 11). Vs ∩ Vd is a rectangle, [`Window`]; Va
//!   depends on each sample's trajectory and is tested per sample
//!   ([`in_va`]) by the DWA step.

use crate::detection::Velocity;
use crate::params::VehicleParams;

/// Vs ∩ Vd: the rectangle of velocities reachable within one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub v_lo: f64,
    pub v_hi: f64,
    pub omega_lo: f64,
    pub omega_hi: f64,
}

/// Whether (v, ω) is in Vs (eq. 8).
pub fn in_vs(vehicle: &VehicleParams, v: f64, omega: f64) -> bool {
    (vehicle.v_min..=vehicle.v_max).contains(&v)
        && (vehicle.omega_min..=vehicle.omega_max).contains(&omega)
}

/// Whether (v, ω) is in Vd (eq. 10) from the current velocity `c`.
pub fn in_vd(vehicle: &VehicleParams, c: Velocity, dt: f64, v: f64, omega: f64) -> bool {
    let (lo, hi) = vd_bounds(vehicle, c, dt);
    (lo.v..=hi.v).contains(&v) && (lo.omega..=hi.omega).contains(&omega)
}

/// Whether speed `v` can still stop within `dist` at the maximum deceleration (eq. 9).
#[inline]
pub fn in_va(vehicle: &VehicleParams, v: f64, dist: f64) -> bool {
    v * v <= 2.0 * dist.max(0.0) * vehicle.linear_decel
}

fn vd_bounds(vehicle: &VehicleParams, c: Velocity, dt: f64) -> (Velocity, Velocity) {
    (
        Velocity::new(
            c.v - vehicle.linear_decel * dt,
            c.omega - vehicle.angular_decel * dt,
        ),
        Velocity::new(
            c.v + vehicle.linear_accel * dt,
            c.omega + vehicle.angular_accel * dt,
        ),
    )
}

impl Window {
    /// Vs ∩ Vd, or `None` when they do not meet (the current velocity is
    /// outside the limits by more than one period's acceleration).
    pub fn new(vehicle: &VehicleParams, current: Velocity, dt: f64) -> Option<Window> {
        let (lo, hi) = vd_bounds(vehicle, current, dt);
        let w = Window {
            v_lo: lo.v.max(vehicle.v_min),
            v_hi: hi.v.min(vehicle.v_max),
            omega_lo: lo.omega.max(vehicle.omega_min),
            omega_hi: hi.omega.min(vehicle.omega_max),
        };
        (w.v_lo <= w.v_hi && w.omega_lo <= w.omega_hi).then_some(w)
    }

    /// The `k`-th of `n` evenly spaced linear-speed samples (both ends included).
    #[inline]
    pub fn v_sample(&self, k: usize, n: usize) -> f64 {
        sample(self.v_lo, self.v_hi, k, n)
    }

    /// The `k`-th of `n` evenly spaced yaw-rate samples (both ends included).
    #[inline]
    pub fn omega_sample(&self, k: usize, n: usize) -> f64 {
        sample(self.omega_lo, self.omega_hi, k, n)
    }

    /// The velocity of the window closest to a stop: the lowest speed and the
    /// yaw rate nearest 0 — the hardest admissible deceleration.
    pub fn brake(&self) -> Velocity {
        Velocity::new(self.v_lo, 0f64.clamp(self.omega_lo, self.omega_hi))
    }
}

#[inline]
fn sample(lo: f64, hi: f64, k: usize, n: usize) -> f64 {
    if n <= 1 || hi <= lo {
        if n <= 1 {
            0.5 * (lo + hi)
        } else {
            lo
        }
    } else if k + 1 == n {
        hi
    } else {
        lo + (hi - lo) * (k as f64 / (n - 1) as f64)
    }
}

/// The command when Vs ∩ Vd is empty (the reported velocity breaks the
/// limits): move toward Vs as fast as the accelerations allow, then clamp to Vs.
pub fn recover(vehicle: &VehicleParams, current: Velocity, dt: f64) -> Velocity {
    let (lo, hi) = vd_bounds(vehicle, current, dt);
    let v = if current.v > vehicle.v_max {
        lo.v
    } else if current.v < vehicle.v_min {
        hi.v
    } else {
        lo.v.max(vehicle.v_min)
    };
    let w = if current.omega > vehicle.omega_max {
        lo.omega
    } else if current.omega < vehicle.omega_min {
        hi.omega
    } else {
        0f64.clamp(lo.omega, hi.omega)
    };
    Velocity::new(
        v.clamp(vehicle.v_min, vehicle.v_max),
        w.clamp(vehicle.omega_min, vehicle.omega_max),
    )
}
