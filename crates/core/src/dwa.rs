//! One step of the adaptive dynamic window approach (paper section 4,
//! eqs 7–15), allocation-free: [`DwaPlanner`] keeps every buffer it needs.
//!
//! ## The step
//! 1. Vr = Vs ∩ Vd ∩ Va (eqs 8–11, [`crate::window`]) is sampled at
//!    `n_v × n_omega` points; when the target is the final goal, speeds that
//!    could not stop at it (`v > √(v̇b·(d − tol/2))`, braking at half the
//!    maximum) are cut from the top of the window so the vehicle arrives slowly.
//! 2. Each sample is flown for the horizon with the unicycle of eq. 7
//!    ((v, ω) constant, so each Δt is an exact circular arc). For a fixed ω
//!    the predicted points are `p0 + v·A_k(ω)`: the unit-speed displacements
//!    `A_k` are built once per ω by rotating a heading vector by the
//!    precomputed (cos ωΔt, sin ωΔt), so no trigonometry runs per point.
//! 3. A sample is discarded when its predicted arc comes within `radius` of an
//!    obstacle anywhere (not only at the sampled points), or when it cannot
//!    stop before one (Va, eq. 9, with dist = trajectory length + end
//!    clearance − radius). Clearance is known
//!    map (the map's [`ClearanceField`](crate::clearance::ClearanceField),
//!    O(1), out of bounds = obstacle) and unknown obstacles (capsules from the
//!    detections, gap rule applied). The check sphere-traces along the arc:
//!    every distance is 1-Lipschitz and a point at arc length s with
//!    clearance c proves the arc within s ± (c − radius) safe, so the next
//!    point read is the last one already proven safe, and a point is
//!    accepted only if its own clearance reaches back over any gap left.
//!    Obstacles are sorted by distance from the vehicle so a lower bound
//!    (distance from the start − arc length flown) ends the scan early.
//! 4. G(v, ω) = α·heading + βr·vel + γ·dist_s + λ·dist_d (eq. 15), each term
//!    divided by its sum over the admissible samples; the largest G wins.
//!    * heading = (1 + cos Δ)/2 with Δ the angle between the predicted
//!      heading and the bearing to the target, taken at the predicted point
//!      that has covered the distance to the target (the end point when the
//!      target is beyond the horizon) so that a trajectory is not penalised
//!      for flying through its subgoal; the cosine form is a monotone
//!      version of the classic π − |Δ| without atan2.
//!    * vel = v.
//!    * dist_s, dist_d = the free distance along the trajectory to the known
//!      map and to unknown obstacles: trajectory length + clearance of its
//!      end point, capped at `dist_cap` so open space is neutral. The paper
//!      defines them as the end point's clearance alone; that rewards slowing
//!      down in front of an obstacle (a shorter trajectory ends farther from
//!      it), which with the heading term parks the vehicle facing the
//!      obstacle. Adding the length makes the term speed-neutral along a
//!      straight line (it is then the distance to the obstacle ahead) and
//!      larger for trajectories that veer away, as in Fox et al.'s DWA.
//!    * The standard DWA (the baseline) uses a fixed β = β0 and one distance
//!      term, the clearance to all obstacles, weighted `gamma_standard`.
//!
//! ## Adaptive speed weight (eqs 13–14)
//! The printed eq. 14, βr = β0 − η·e^{D_min/D_s} for D_min ≤ D_s, contradicts
//! the text around it: it is not β0 at D_s (so βr jumps there) and it
//! *decreases* as D_min grows, while the text wants the speed reduced near
//! obstacles. What the text means, continuous, non-decreasing in D_min, β0 at
//! D_s and reduced "according to the nature of the exponential function":
//!
//! ```text
//! βr = β0 · (1 − η · (e^{1 − D_min/D_s} − 1) / (e − 1))   for D_min ≤ D_s
//! βr = β0                                                 for D_min > D_s
//! ```
//!
//! so βr = β0·(1 − η) at contact, with D_s = n·v_max / v̇b (eq. 13) and D_min
//! the distance from the vehicle to the nearest obstacle, known or unknown.

use crate::detection::{Capsule, Pose, Velocity};
use crate::params::{DwaParams, VehicleParams};
use crate::preprocess::ProcessedMap;
use crate::window::{self, in_va, Window};
use crate::Point;
use serde::{Deserialize, Serialize};

/// Which local planner scores the samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlannerKind {
    /// The paper's fusion: key-node subgoals, adaptive βr, separate dist_s and dist_d.
    #[default]
    Fusion,
    /// The standard DWA baseline: final goal only, fixed β, one distance term.
    Dwa,
}

/// The status of one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum StepStatus {
    /// Following the target.
    Tracking,
    /// Within the goal tolerance and slower than the arrival speed: braking to a stop.
    Arrived,
    /// No admissible sample: the command is the hardest admissible deceleration.
    Blocked,
}

/// What one step needs besides the map.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    pub pose: Pose,
    pub velocity: Velocity,
    /// The point the heading term aims at (subgoal or goal).
    pub target: Point,
    /// The target is the final goal: arrival applies.
    pub target_is_goal: bool,
    /// Unknown obstacles in world coordinates (gap rule applied).
    pub obstacles: &'a [Capsule],
    pub kind: PlannerKind,
}

/// The result of one step; the chosen trajectory is [`DwaPlanner::trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    pub command: Velocity,
    pub status: StepStatus,
    /// The speed weight used (βr of eq. 14; β0 for the standard DWA).
    pub beta_r: f64,
    /// Distance from the vehicle to the nearest obstacle, known or unknown.
    pub d_min: f64,
    /// Samples evaluated and samples admissible.
    pub samples: usize,
    pub admissible: usize,
}

/// βr of eq. 14 as this crate reads it (see the module docs).
pub fn adaptive_beta(beta0: f64, eta: f64, d_min: f64, d_s: f64) -> f64 {
    // also when D_min is NaN
    if d_min.partial_cmp(&d_s) != Some(std::cmp::Ordering::Less) {
        return beta0;
    }
    let x = (d_min / d_s).max(0.0);
    let e = std::f64::consts::E;
    beta0 * (1.0 - eta * ((1.0 - x).exp() - 1.0) / (e - 1.0))
}

/// The unicycle of eq. 7 over one period with (v, ω) constant: an exact arc.
pub fn unicycle(pose: Pose, vel: Velocity, dt: f64) -> Pose {
    let (v, w) = (vel.v, vel.omega);
    let th1 = pose.theta + w * dt;
    if (w * dt).abs() < 1e-9 {
        let th = pose.theta + 0.5 * w * dt;
        Pose::new(pose.x + v * dt * th.cos(), pose.y + v * dt * th.sin(), th1)
    } else {
        let r = v / w;
        Pose::new(
            pose.x + r * (th1.sin() - pose.theta.sin()),
            pose.y + r * (pose.theta.cos() - th1.cos()),
            th1,
        )
    }
}

#[derive(Debug, Clone, Copy)]
struct Near {
    d0: f64,
    c: Capsule,
}

#[derive(Debug, Clone, Copy)]
struct Cand {
    v: f64,
    j: u32,
    heading: f64,
    ds: f64,
    dd: f64,
}

/// The adaptive DWA with its reusable buffers. One per vehicle/session.
#[derive(Debug, Clone)]
pub struct DwaPlanner {
    vehicle: VehicleParams,
    params: DwaParams,
    steps: usize,
    d_s: f64,
    omegas: Vec<f64>,
    /// Per ω sample, `steps + 1` unit-speed displacements.
    disp: Vec<[f64; 2]>,
    /// Per ω sample, `steps + 1` heading unit vectors.
    dir: Vec<[f64; 2]>,
    near: Vec<Near>,
    cands: Vec<Cand>,
    traj: Vec<Pose>,
}

impl DwaPlanner {
    /// A planner for validated parameters.
    pub fn new(vehicle: VehicleParams, params: DwaParams) -> Self {
        let steps = params.steps();
        let rows = params.n_omega * (steps + 1);
        DwaPlanner {
            vehicle,
            params,
            steps,
            d_s: params.safety_threshold(&vehicle),
            omegas: Vec::with_capacity(params.n_omega),
            disp: vec![[0.0; 2]; rows],
            dir: vec![[0.0; 2]; rows],
            near: Vec::new(),
            cands: Vec::with_capacity(params.n_v * params.n_omega),
            traj: Vec::with_capacity(steps + 1),
        }
    }

    pub fn vehicle(&self) -> &VehicleParams {
        &self.vehicle
    }
    pub fn params(&self) -> &DwaParams {
        &self.params
    }
    /// The safety threshold D_s of eq. 13.
    pub fn safety_threshold(&self) -> f64 {
        self.d_s
    }

    /// The trajectory predicted for the last command: `steps + 1` poses from the current one.
    pub fn trajectory(&self) -> &[Pose] {
        &self.traj
    }

    /// Clearance of a point to the known map, the map edge counting as an obstacle.
    #[inline]
    pub fn known_clearance(map: &ProcessedMap, x: f64, y: f64) -> f64 {
        let b = &map.spec.bounds;
        let edge = (x - b.min.x())
            .min(b.max.x() - x)
            .min(y - b.min.y())
            .min(b.max.y() - y);
        if edge <= 0.0 {
            return 0.0;
        }
        Self::field_distance(map, x, y).min(edge)
    }

    /// [`ClearanceField::distance_at`](crate::clearance::ClearanceField::distance_at)
    /// for a point known to be inside the map, without its `floor` calls
    /// (truncation is the same for the non-negative coordinates here).
    #[inline]
    fn field_distance(map: &ProcessedMap, x: f64, y: f64) -> f64 {
        let g = &map.grid;
        let f = &map.clearance;
        let r = g.resolution();
        let o = g.origin();
        let (gx, gy) = ((x - o.x) / r, (y - o.y) / r);
        let (w, h) = (g.width(), g.height());
        let ci = (gx as usize).min(w - 1);
        let cj = (gy as usize).min(h - 1);
        if f.dist2_quarter_cells(ci, cj) == 0 {
            return 0.0;
        }
        let i0 = (((gx - 0.5).max(0.0)) as usize).min(w - 1);
        let j0 = (((gy - 0.5).max(0.0)) as usize).min(h - 1);
        let mut best = f64::INFINITY;
        for j in j0..=(j0 + 1).min(h - 1) {
            for i in i0..=(i0 + 1).min(w - 1) {
                if let Some(c) = f.nearest_occupied(j * w + i) {
                    best = best.min(crate::clearance::point_square_distance_cells(gx, gy, c));
                }
            }
        }
        best * r
    }

    /// A lower bound of [`Self::known_clearance`] from one read of the field:
    /// the exact clearance of the cell's centre minus the distance to it.
    #[inline]
    fn known_lower_bound(map: &ProcessedMap, x: f64, y: f64) -> f64 {
        let b = &map.spec.bounds;
        let edge = (x - b.min.x())
            .min(b.max.x() - x)
            .min(y - b.min.y())
            .min(b.max.y() - y);
        let g = &map.grid;
        let r = g.resolution();
        let o = g.origin();
        let (fx, fy) = ((x - o.x) / r, (y - o.y) / r);
        if edge <= 0.0 || !(fx >= 0.0 && fy >= 0.0) {
            return 0.0;
        }
        let i = (fx as usize).min(g.width() - 1);
        let j = (fy as usize).min(g.height() - 1);
        let (dx, dy) = (fx - (i as f64 + 0.5), fy - (j as f64 + 0.5));
        let c = map.clearance.at_index(j * g.width() + i) - (dx * dx + dy * dy).sqrt() * r;
        c.min(edge)
    }

    fn predict(&mut self, pose: Pose, cmd: Velocity) {
        self.traj.clear();
        let mut p = pose;
        self.traj.push(p);
        for _ in 0..self.steps {
            p = unicycle(p, cmd, self.params.dt);
            self.traj.push(p);
        }
    }

    /// One DWA step (eqs 7–15).
    pub fn step(&mut self, map: &ProcessedMap, inp: &StepInput) -> StepOutput {
        let vp = self.vehicle;
        let pp = self.params;
        let dt = pp.dt;
        let k_end = self.steps;
        let horizon = k_end as f64 * dt;
        let pos = inp.pose.position();
        let known0 = Self::known_clearance(map, pos.x, pos.y);

        let window = Window::new(&vp, inp.velocity, dt);
        let reach = window.map_or(0.0, |w| w.v_hi) * horizon;
        let cap = pp.dist_cap.max(vp.radius + 0.5 * vp.v_max * dt);
        let relevant = reach + cap;
        self.near.clear();
        let mut unk0 = f64::INFINITY;
        for c in inp.obstacles {
            let d0 = c.distance(pos.x, pos.y);
            unk0 = unk0.min(d0);
            if d0 < relevant {
                self.near.push(Near { d0, c: *c });
            }
        }
        self.near.sort_unstable_by(|a, b| a.d0.total_cmp(&b.d0));
        let d_min = known0.min(unk0).max(0.0);
        let beta_r = match inp.kind {
            PlannerKind::Fusion => adaptive_beta(pp.beta0, pp.eta, d_min, self.d_s),
            PlannerKind::Dwa => pp.beta0,
        };
        let mut out = StepOutput {
            command: Velocity::default(),
            status: StepStatus::Tracking,
            beta_r,
            d_min,
            samples: 0,
            admissible: 0,
        };

        let Some(mut win) = window else {
            out.command = window::recover(&vp, inp.velocity, dt);
            out.status = StepStatus::Blocked;
            self.predict(inp.pose, out.command);
            return out;
        };
        let to_target = (inp.target - pos).norm();
        if inp.target_is_goal {
            if to_target <= pp.goal_tolerance && inp.velocity.v.abs() <= pp.arrival_speed {
                out.command = win.brake();
                out.status = StepStatus::Arrived;
                self.predict(inp.pose, out.command);
                return out;
            }
            let room = (to_target - 0.5 * pp.goal_tolerance).max(0.0);
            let v_cap = (vp.linear_decel * room).sqrt();
            win.v_hi = win.v_hi.min(v_cap).max(win.v_lo);
        }

        // Unit-speed displacement and heading tables, one row per ω sample.
        let (n_v, n_w) = (pp.n_v, pp.n_omega);
        let row = k_end + 1;
        self.omegas.clear();
        let (s0, c0) = inp.pose.theta.sin_cos();
        for j in 0..n_w {
            let w = win.omega_sample(j, n_w);
            self.omegas.push(w);
            let (sr, cr) = (w * dt).sin_cos();
            let (sh, ch) = (0.5 * w * dt).sin_cos();
            let chord = if (w * dt).abs() < 1e-9 {
                dt
            } else {
                2.0 * sh / w
            };
            // mid-step heading, rotated by ωΔt per step
            let (mut mx, mut my) = (c0 * ch - s0 * sh, s0 * ch + c0 * sh);
            let (mut hx, mut hy) = (c0, s0);
            let (mut ax, mut ay) = (0.0, 0.0);
            let base = j * row;
            self.disp[base] = [0.0, 0.0];
            self.dir[base] = [hx, hy];
            for k in 1..row {
                ax += chord * mx;
                ay += chord * my;
                (mx, my) = (mx * cr - my * sr, my * cr + mx * sr);
                (hx, hy) = (hx * cr - hy * sr, hy * cr + hx * sr);
                self.disp[base + k] = [ax, ay];
                self.dir[base + k] = [hx, hy];
            }
        }

        self.cands.clear();
        let radius = vp.radius;
        for i in 0..n_v {
            let v = win.v_sample(i, n_v);
            let step_len = v * dt;
            let m = self.near.partition_point(|n| n.d0 < v * horizon + cap);
            let near = &self.near[..m];
            // where the heading is read: the point that has covered the distance to the target
            let k_head = if step_len > 0.0 {
                ((to_target / step_len).floor() as usize).clamp(1, k_end)
            } else {
                k_end
            };
            for j in 0..n_w {
                let base = j * row;
                let disp = &self.disp[base..base + row];
                let mut k = 0usize;
                let mut end = None;
                // arc length from the start proven to keep clearance > radius
                let mut covered = 0.0f64;
                loop {
                    let [ax, ay] = disp[k];
                    let (x, y) = (pos.x + v * ax, pos.y + v * ay);
                    let s_k = k as f64 * step_len;
                    let (ke, ue, c);
                    if k == 0 {
                        (ke, ue) = (known0.min(cap), unk0.min(cap));
                        c = ke.min(ue);
                    } else {
                        // At the end point the scores need clearances only up to
                        // cap − length (free distance = length + clearance, capped),
                        // and admissibility up to the gap still to cover.
                        let exact = k == k_end;
                        let lim = if exact {
                            (cap - s_k)
                                .max(radius + (s_k - covered).max(0.0) + 1e-9)
                                .min(cap)
                        } else {
                            cap
                        };
                        let mut kk = lim;
                        if known0 - s_k < lim {
                            // a cheap lower bound first (cell-centre clearance −
                            // offset from the centre); the exact read only when
                            // the bound is too weak for what this point must prove
                            let lb = Self::known_lower_bound(map, x, y);
                            let need = if exact {
                                lim
                            } else {
                                radius + (s_k - covered).max(0.0)
                            };
                            kk = if lb > need {
                                kk.min(lb)
                            } else {
                                kk.min(Self::known_clearance(map, x, y))
                            };
                        }
                        // exact capped ue at the end point; elsewhere only the minimum matters
                        let mut uu = lim;
                        for n in near {
                            let bound = if exact { uu } else { uu.min(kk) };
                            if n.d0 - s_k >= bound {
                                break;
                            }
                            uu = uu.min(n.c.distance(x, y));
                        }
                        (ke, ue) = (kk, uu);
                        c = ke.min(ue);
                    }
                    // the arc between `covered` and this point is safe when
                    // this point's clearance reaches back over the gap
                    if c <= radius + (s_k - covered).max(0.0) {
                        break;
                    }
                    covered = covered.max(s_k + c - radius);
                    if k == k_end {
                        end = Some((ke, ue));
                        break;
                    }
                    // next: the last point already proven safe, at least one further
                    let next = if step_len > 0.0 {
                        (covered / step_len).floor().min(k_end as f64) as usize
                    } else {
                        k_end
                    };
                    k = next.max(k + 1).min(k_end);
                }
                let Some((ke, ue)) = end else { continue };
                let c_end = ke.min(ue);
                if !in_va(&vp, v, v * horizon + c_end - radius) {
                    continue;
                }
                let [hx, hy] = self.dir[base + k_head];
                let [ax, ay] = disp[k_head];
                let (dx, dy) = (
                    inp.target.x - (pos.x + v * ax),
                    inp.target.y - (pos.y + v * ay),
                );
                let dn = (dx * dx + dy * dy).sqrt();
                let heading = if dn < 1e-12 {
                    1.0
                } else {
                    0.5 * (1.0 + (hx * dx + hy * dy) / dn)
                };
                // free distance along the trajectory: length flown + end clearance
                let length = v * horizon;
                let free = |c: f64| (length + c).min(cap);
                let (ds, dd) = match inp.kind {
                    PlannerKind::Fusion => (free(ke), free(ue)),
                    PlannerKind::Dwa => (free(c_end), 0.0),
                };
                self.cands.push(Cand {
                    v,
                    j: j as u32,
                    heading,
                    ds,
                    dd,
                });
            }
        }
        out.samples = n_v * n_w;
        out.admissible = self.cands.len();
        if self.cands.is_empty() {
            out.command = win.brake();
            out.status = StepStatus::Blocked;
            self.predict(inp.pose, out.command);
            return out;
        }
        let (mut sh, mut sv, mut ss, mut sd) = (0.0, 0.0, 0.0, 0.0);
        for c in &self.cands {
            sh += c.heading;
            sv += c.v;
            ss += c.ds;
            sd += c.dd;
        }
        let inv = |s: f64| if s > 0.0 { 1.0 / s } else { 0.0 };
        let (gamma, lambda) = match inp.kind {
            PlannerKind::Fusion => (pp.gamma, pp.lambda),
            PlannerKind::Dwa => (pp.gamma_standard, 0.0),
        };
        let (wh, wv, ws, wd) = (
            pp.alpha * inv(sh),
            beta_r * inv(sv),
            gamma * inv(ss),
            lambda * inv(sd),
        );
        let mut best = 0usize;
        let mut best_g = f64::NEG_INFINITY;
        for (k, c) in self.cands.iter().enumerate() {
            let g = wh * c.heading + wv * c.v + ws * c.ds + wd * c.dd;
            if g > best_g {
                best_g = g;
                best = k;
            }
        }
        let c = self.cands[best];
        let omega = self.omegas[c.j as usize];
        out.command = Velocity::new(c.v, omega);
        // the chosen trajectory straight from the tables (no trigonometry)
        self.traj.clear();
        let base = c.j as usize * row;
        for (k, [ax, ay]) in self.disp[base..base + row].iter().enumerate() {
            self.traj.push(Pose::new(
                pos.x + c.v * ax,
                pos.y + c.v * ay,
                inp.pose.theta + omega * dt * k as f64,
            ));
        }
        out
    }
}
