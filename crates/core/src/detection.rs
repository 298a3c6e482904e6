//! Vehicle state and sensed (unknown) obstacles: [`Pose`], [`Velocity`],
//! [`Detection`] as the WebSocket session and the simulator receive them, the
//! world-frame obstacle shapes the DWA scores against ([`Capsule`]), and the
//! [`ObstacleMemory`] that remembers them and applies the gap rule of eq. 12.

use crate::grid::OccupancyGrid;
use crate::Point;
use nalgebra::{Isometry2, Vector2};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A planar pose in world coordinates; `theta` is the heading in radians
/// (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub theta: f64,
}

impl Pose {
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }
    #[inline]
    pub fn position(&self) -> Point {
        Point::new(self.x, self.y)
    }
    /// The body-to-world transform.
    pub fn isometry(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(self.x, self.y), self.theta)
    }
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

impl From<Pose> for Isometry2<f64> {
    fn from(p: Pose) -> Self {
        p.isometry()
    }
}

impl From<Isometry2<f64>> for Pose {
    fn from(iso: Isometry2<f64>) -> Self {
        Pose::new(
            iso.translation.vector.x,
            iso.translation.vector.y,
            iso.rotation.angle(),
        )
    }
}

/// Linear speed `v` (map units / s) and yaw rate `omega` (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct Velocity {
    pub v: f64,
    pub omega: f64,
}

impl Velocity {
    pub const fn new(v: f64, omega: f64) -> Self {
        Velocity { v, omega }
    }
}

/// What a detection describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum DetectionKind {
    /// A single obstacle point (e.g. a range return).
    Point,
    /// A disc of `radius`.
    Circle,
}

/// The frame a detection's coordinates are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// Map coordinates.
    #[default]
    World,
    /// Relative to the vehicle: +x ahead, +y to the left; transformed by the
    /// pose's [`Isometry2`].
    Body,
}

/// One sensed unknown obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Detection {
    pub kind: DetectionKind,
    pub x: f64,
    pub y: f64,
    /// Required for circles (> 0); must be absent or 0 for points.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(default)]
    pub frame: Frame,
}

/// A detection that cannot be used; `field` is relative to the detection
/// (`detections[3].radius`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct DetectionError {
    pub field: String,
    pub reason: String,
}

/// An obstacle in world coordinates: a disc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    pub center: Point,
    pub radius: f64,
}

impl Detection {
    /// A world-frame point detection.
    pub fn point(x: f64, y: f64) -> Self {
        Detection {
            kind: DetectionKind::Point,
            x,
            y,
            radius: None,
            frame: Frame::World,
        }
    }
    /// A world-frame circle detection.
    pub fn circle(x: f64, y: f64, radius: f64) -> Self {
        Detection {
            kind: DetectionKind::Circle,
            x,
            y,
            radius: Some(radius),
            frame: Frame::World,
        }
    }

    /// Validates the detection and puts it in world coordinates; body-frame
    /// detections are transformed by `pose`'s isometry. `index` names it in errors.
    pub fn to_world(&self, pose: &Pose, index: usize) -> Result<Disc, DetectionError> {
        let err = |f: &str, reason: String| DetectionError {
            field: format!("detections[{index}].{f}"),
            reason,
        };
        if !self.x.is_finite() {
            return Err(err("x", "must be a finite number".into()));
        }
        if !self.y.is_finite() {
            return Err(err("y", "must be a finite number".into()));
        }
        let radius = match (self.kind, self.radius) {
            (DetectionKind::Circle, Some(r)) if r.is_finite() && r > 0.0 => r,
            (DetectionKind::Circle, _) => {
                return Err(err("radius", "a circle needs a finite radius > 0".into()))
            }
            (DetectionKind::Point, None) => 0.0,
            (DetectionKind::Point, Some(0.0)) => 0.0,
            (DetectionKind::Point, Some(_)) => {
                return Err(err(
                    "radius",
                    "a point has no radius (use kind circle)".into(),
                ))
            }
        };
        let local = Point::new(self.x, self.y);
        let center = match self.frame {
            Frame::World => local,
            Frame::Body => pose.isometry() * local,
        };
        Ok(Disc { center, radius })
    }
}

/// A disc swept along a segment `a`–`b` (a disc when `a == b`): the shape of
/// every unknown obstacle the DWA scores against — detected discs, and the
/// bridges the gap rule (eq. 12) puts between obstacles too close to pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: Point,
    pub b: Point,
    pub radius: f64,
    /// `1 / |b − a|²`, 0 for a disc.
    inv_len2: f64,
}

impl Capsule {
    pub fn new(a: Point, b: Point, radius: f64) -> Self {
        let l2 = (b - a).norm_squared();
        Capsule {
            a,
            b,
            radius,
            inv_len2: if l2 > 0.0 { 1.0 / l2 } else { 0.0 },
        }
    }
    pub fn disc(d: Disc) -> Self {
        Capsule::new(d.center, d.center, d.radius)
    }

    /// Distance from `(x, y)` to the capsule's surface (negative inside).
    #[inline(always)]
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let (ax, ay) = (self.a.x, self.a.y);
        let (dx, dy) = (self.b.x - ax, self.b.y - ay);
        let (px, py) = (x - ax, y - ay);
        let t = ((px * dx + py * dy) * self.inv_len2).clamp(0.0, 1.0);
        let (ex, ey) = (px - t * dx, py - t * dy);
        (ex * ex + ey * ey).sqrt() - self.radius
    }
}

/// Eq. 12: the distance between obstacles i and j seen from the UAV at
/// ranges `d_i`, `d_j` with angle `theta` between their bearings (law of
/// cosines). It equals the Euclidean distance of the two points, which is how
/// [`ObstacleMemory`] evaluates it.
pub fn eq12_distance(d_i: f64, d_j: f64, theta: f64) -> f64 {
    (d_i * d_i + d_j * d_j - 2.0 * d_i * d_j * theta.cos())
        .max(0.0)
        .sqrt()
}

/// The gap between two discs' surfaces.
pub fn gap(a: &Disc, b: &Disc) -> f64 {
    (a.center - b.center).norm() - a.radius - b.radius
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Remembered {
    disc: Disc,
    last_seen: f64,
}

/// Unknown obstacles seen so far, in world coordinates.
///
/// * Detections within `bucket` of each other (same bucket of a square
///   lattice) are merged into one disc that covers both, so a sensor that
///   reports the same obstacle every tick does not grow the memory.
/// * Gap rule (eq. 12): any two remembered obstacles whose gap is at most
///   twice the expansion distance are joined by a bridge capsule, so the
///   vehicle never tries to pass between them.
/// * With a decay, an obstacle not seen for longer is forgotten.
#[derive(Debug, Clone, Default)]
pub struct ObstacleMemory {
    expansion: f64,
    bucket: f64,
    decay: Option<f64>,
    entries: Vec<Remembered>,
    buckets: HashMap<(i64, i64), u32>,
    capsules: Vec<Capsule>,
    version: u64,
}

impl ObstacleMemory {
    /// `expansion`: the expansion distance of eq. 12; `decay`: seconds an
    /// unseen obstacle is kept (`None`: forever).
    pub fn new(expansion: f64, decay: Option<f64>) -> Self {
        ObstacleMemory {
            expansion,
            bucket: if expansion > 0.0 {
                expansion / 2.0
            } else {
                1e-3
            },
            decay,
            ..Default::default()
        }
    }

    /// Remembers one world-frame obstacle seen at `time`; returns whether the
    /// obstacle set changed.
    pub fn insert(&mut self, d: Disc, time: f64) -> bool {
        let key = (
            (d.center.x / self.bucket).floor() as i64,
            (d.center.y / self.bucket).floor() as i64,
        );
        if let Some(&k) = self.buckets.get(&key) {
            let e = &mut self.entries[k as usize];
            e.last_seen = time;
            let need = (d.center - e.disc.center).norm() + d.radius;
            if need > e.disc.radius {
                e.disc.radius = need;
                self.rebuild_capsules();
                return true;
            }
            return false;
        }
        self.buckets.insert(key, self.entries.len() as u32);
        self.entries.push(Remembered {
            disc: d,
            last_seen: time,
        });
        let limit = 2.0 * self.expansion;
        for e in &self.entries[..self.entries.len() - 1] {
            if gap(&e.disc, &d) <= limit {
                add_capsule(
                    &mut self.capsules,
                    e.disc.center,
                    d.center,
                    e.disc.radius.min(d.radius),
                );
            }
        }
        add_capsule(&mut self.capsules, d.center, d.center, d.radius);
        self.version += 1;
        true
    }

    /// Forgets what was last seen more than the decay time before `now`.
    pub fn expire(&mut self, now: f64) {
        let Some(decay) = self.decay else { return };
        let before = self.entries.len();
        self.entries.retain(|e| now - e.last_seen <= decay);
        if self.entries.len() != before {
            self.buckets.clear();
            for (k, e) in self.entries.iter().enumerate() {
                let key = (
                    (e.disc.center.x / self.bucket).floor() as i64,
                    (e.disc.center.y / self.bucket).floor() as i64,
                );
                self.buckets.insert(key, k as u32);
            }
            self.rebuild_capsules();
        }
    }

    fn rebuild_capsules(&mut self) {
        self.capsules.clear();
        let limit = 2.0 * self.expansion;
        for (k, e) in self.entries.iter().enumerate() {
            for o in &self.entries[..k] {
                if gap(&o.disc, &e.disc) <= limit {
                    add_capsule(
                        &mut self.capsules,
                        o.disc.center,
                        e.disc.center,
                        o.disc.radius.min(e.disc.radius),
                    );
                }
            }
            add_capsule(
                &mut self.capsules,
                e.disc.center,
                e.disc.center,
                e.disc.radius,
            );
        }
        self.version += 1;
    }

    /// The remembered obstacles and the gap-rule bridges between them.
    pub fn capsules(&self) -> &[Capsule] {
        &self.capsules
    }
    /// The remembered obstacles (merged detections).
    pub fn discs(&self) -> impl Iterator<Item = Disc> + '_ {
        self.entries.iter().map(|e| e.disc)
    }
    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
    /// Changes whenever the obstacle set changes.
    pub fn version(&self) -> u64 {
        self.version
    }
    /// Distance from `p` to the nearest remembered obstacle (∞ if none).
    pub fn distance(&self, p: Point) -> f64 {
        self.capsules
            .iter()
            .map(|c| c.distance(p.x, p.y))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Tolerance (map units) under which shapes count as covering each other.
const COVER_EPS: f64 = 1e-6;

/// Adds capsule `a`–`b` of radius `r` to `caps`, keeping the set small
/// without changing the union it covers (up to [`COVER_EPS`]): nothing is
/// added when an existing capsule already contains it, and a capsule of the
/// same radius ending where this one starts and collinear with it is
/// extended instead. Point samples along a straight wall thus become one
/// long capsule rather than one per pair of samples.
fn add_capsule(caps: &mut Vec<Capsule>, a: Point, b: Point, r: f64) {
    let covers = |c: &Capsule, a: Point, b: Point, r: f64| {
        c.radius >= r
            && c.distance(a.x, a.y) + r <= COVER_EPS
            && c.distance(b.x, b.y) + r <= COVER_EPS
    };
    if caps.iter().any(|c| covers(c, a, b, r)) {
        return;
    }
    let mut added = Capsule::new(a, b, r);
    // merge with collinear, overlapping capsules of the same radius, repeatedly
    loop {
        let mut merged_with = None;
        for (k, c) in caps.iter().enumerate() {
            if let Some(m) = collinear_union(c, &added) {
                merged_with = Some((k, m));
                break;
            }
        }
        match merged_with {
            Some((k, m)) => {
                caps.swap_remove(k);
                added = m;
            }
            None => break,
        }
    }
    caps.retain(|c| !covers(&added, c.a, c.b, c.radius));
    caps.push(added);
}

/// The union of two capsules of equal radius whose axes lie on one line and
/// overlap or touch, as one capsule; `None` otherwise.
fn collinear_union(c: &Capsule, d: &Capsule) -> Option<Capsule> {
    if (c.radius - d.radius).abs() > COVER_EPS {
        return None;
    }
    let (base, dir) = if c.a != c.b {
        (c.a, (c.b - c.a).normalize())
    } else if d.a != d.b {
        (d.a, (d.b - d.a).normalize())
    } else {
        return None;
    };
    let off_line = |p: Point| (p - base).perp(&dir).abs() > COVER_EPS;
    if off_line(c.a) || off_line(c.b) || off_line(d.a) || off_line(d.b) {
        return None;
    }
    let t = |p: Point| (p - base).dot(&dir);
    let (c0, c1) = (t(c.a).min(t(c.b)), t(c.a).max(t(c.b)));
    let (d0, d1) = (t(d.a).min(t(d.b)), t(d.a).max(t(d.b)));
    if d0 > c1 + COVER_EPS || c0 > d1 + COVER_EPS {
        return None;
    }
    let (lo, hi) = (c0.min(d0), c1.max(d1));
    Some(Capsule::new(base + dir * lo, base + dir * hi, c.radius))
}

/// Distance between segments `p0`–`p1` and `q0`–`q1`.
pub fn segment_distance(p0: Point, p1: Point, q0: Point, q1: Point) -> f64 {
    let cross = |o: Point, a: Point, b: Point| (a - o).perp(&(b - o));
    let d1 = cross(q0, q1, p0);
    let d2 = cross(q0, q1, p1);
    let d3 = cross(p0, p1, q0);
    let d4 = cross(p0, p1, q1);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return 0.0;
    }
    let ps = |p: Point, a: Point, b: Point| Capsule::new(a, b, 0.0).distance(p.x, p.y);
    ps(p0, q0, q1)
        .min(ps(p1, q0, q1))
        .min(ps(q0, p0, p1))
        .min(ps(q1, p0, p1))
}

/// Exact distance from capsule `c` to the closed axis-aligned square
/// `[x0, x0+s] × [y0, y0+s]` (0 when they overlap).
pub fn capsule_square_distance(c: &Capsule, x0: f64, y0: f64, s: f64) -> f64 {
    let inside = |p: Point| p.x >= x0 && p.x <= x0 + s && p.y >= y0 && p.y <= y0 + s;
    if inside(c.a) || inside(c.b) {
        return 0.0;
    }
    let corners = [
        Point::new(x0, y0),
        Point::new(x0 + s, y0),
        Point::new(x0 + s, y0 + s),
        Point::new(x0, y0 + s),
    ];
    let mut best = f64::INFINITY;
    for k in 0..4 {
        best = best.min(segment_distance(c.a, c.b, corners[k], corners[(k + 1) % 4]));
    }
    (best - c.radius).max(0.0)
}

/// Marks every cell of `grid` that a capsule touches (exact square–capsule
/// distance): how remembered unknown obstacles enter a global replan.
pub fn rasterize_capsules(grid: &mut OccupancyGrid, capsules: &[Capsule]) {
    let r = grid.resolution();
    let o = grid.origin();
    let (w, h) = (grid.width() as i64, grid.height() as i64);
    for c in capsules {
        let lo_x = c.a.x.min(c.b.x) - c.radius;
        let hi_x = c.a.x.max(c.b.x) + c.radius;
        let lo_y = c.a.y.min(c.b.y) - c.radius;
        let hi_y = c.a.y.max(c.b.y) + c.radius;
        let i0 = (((lo_x - o.x) / r).floor() as i64 - 1).max(0);
        let i1 = (((hi_x - o.x) / r).floor() as i64 + 1).min(w - 1);
        let j0 = (((lo_y - o.y) / r).floor() as i64 - 1).max(0);
        let j1 = (((hi_y - o.y) / r).floor() as i64 + 1).min(h - 1);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let (x0, y0) = (o.x + i as f64 * r, o.y + j as f64 * r);
                if capsule_square_distance(c, x0, y0, r) <= 0.0 {
                    grid.set(i as usize, j as usize, true);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn body_frame_detection_is_rotated_and_translated_by_the_pose() {
        let pose = Pose::new(10.0, 5.0, std::f64::consts::FRAC_PI_2);
        let d = Detection {
            frame: Frame::Body,
            ..Detection::point(2.0, 0.0)
        };
        let w = d.to_world(&pose, 0).unwrap();
        assert!((w.center - Point::new(10.0, 7.0)).norm() < 1e-12);
        let iso: Isometry2<f64> = pose.into();
        assert!((Pose::from(iso).theta - pose.theta).abs() < 1e-12);
    }

    #[test]
    fn rejects_circle_without_radius_naming_the_field() {
        let d = Detection {
            radius: None,
            ..Detection::circle(1.0, 1.0, 1.0)
        };
        let e = d.to_world(&Pose::default(), 4).unwrap_err();
        assert_eq!(e.field, "detections[4].radius");
        let e = Detection::point(f64::NAN, 0.0)
            .to_world(&Pose::default(), 0)
            .unwrap_err();
        assert_eq!(e.field, "detections[0].x");
    }

    #[test]
    fn detection_json_defaults_to_world_frame() {
        let d: Detection = serde_json::from_str(r#"{"kind":"point","x":1,"y":2}"#).unwrap();
        assert_eq!(d.frame, Frame::World);
        assert!(serde_json::from_str::<Detection>(r#"{"kind":"blob","x":1,"y":2}"#).is_err());
    }

    #[test]
    fn gap_rule_bridges_obstacles_closer_than_twice_the_expansion_distance() {
        let mut m = ObstacleMemory::new(0.3, None);
        m.insert(
            Disc {
                center: Point::new(0.0, 0.0),
                radius: 0.1,
            },
            0.0,
        );
        m.insert(
            Disc {
                center: Point::new(0.7, 0.0),
                radius: 0.1,
            },
            0.0,
        );
        // gap 0.5 ≤ 0.6: a bridge closes the middle
        assert!(m.distance(Point::new(0.35, 0.0)) <= 0.0);
        let mut far = ObstacleMemory::new(0.3, None);
        far.insert(
            Disc {
                center: Point::new(0.0, 0.0),
                radius: 0.1,
            },
            0.0,
        );
        far.insert(
            Disc {
                center: Point::new(0.9, 0.0),
                radius: 0.1,
            },
            0.0,
        );
        // gap 0.7 > 0.6: passable
        assert!(far.distance(Point::new(0.45, 0.0)) > 0.3);
    }

    #[test]
    fn points_along_a_wall_merge_into_one_capsule_covering_the_wall() {
        let mut m = ObstacleMemory::new(0.3, None);
        for k in 0..20 {
            m.insert(
                Disc {
                    center: Point::new(k as f64 * 0.3, 1.0),
                    radius: 0.0,
                },
                0.0,
            );
        }
        assert_eq!(m.capsules().len(), 1, "{:?}", m.capsules());
        for k in 0..=57 {
            assert!(m.distance(Point::new(k as f64 * 0.1, 1.0)) <= 1e-9);
        }
        assert!((m.distance(Point::new(2.0, 1.5)) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn repeated_detections_do_not_grow_the_memory_and_decay_forgets() {
        let mut m = ObstacleMemory::new(0.3, Some(5.0));
        for t in 0..10 {
            m.insert(
                Disc {
                    center: Point::new(1.0, 1.0),
                    radius: 0.0,
                },
                t as f64,
            );
        }
        assert_eq!(m.len(), 1);
        m.expire(14.0);
        assert_eq!(m.len(), 1);
        m.expire(14.5);
        assert!(m.is_empty());
        assert!(m.capsules().is_empty());
    }

    #[test]
    fn rasterizes_exactly_the_touched_cells() {
        let mut g = OccupancyGrid::from_fn(5, 5, |_, _| false);
        rasterize_capsules(
            &mut g,
            &[Capsule::new(
                Point::new(0.5, 2.5),
                Point::new(3.5, 2.5),
                0.2,
            )],
        );
        for i in 0..5 {
            assert_eq!(g.is_occupied(i, 2), i <= 3, "cell {i}");
            assert!(!g.is_occupied(i, 1) && !g.is_occupied(i, 3));
        }
    }

    proptest! {
        #[test]
        fn eq12_equals_the_euclidean_distance(
            ax in -10.0f64..10.0, ay in -10.0f64..10.0, bx in -10.0f64..10.0, by in -10.0f64..10.0
        ) {
            let (a, b) = (Vector2::new(ax, ay), Vector2::new(bx, by));
            let theta = a.angle(&b);
            let l = eq12_distance(a.norm(), b.norm(), theta);
            prop_assert!((l - (a - b).norm()).abs() < 1e-6);
        }

        #[test]
        fn capsule_square_distance_matches_sampling(
            ax in -3.0f64..3.0, ay in -3.0f64..3.0, bx in -3.0f64..3.0, by in -3.0f64..3.0, r in 0.0f64..0.5
        ) {
            let c = Capsule::new(Point::new(ax, ay), Point::new(bx, by), r);
            let d = capsule_square_distance(&c, 0.0, 0.0, 1.0);
            // dense sampling of the square never finds a closer point
            let mut best = f64::INFINITY;
            for i in 0..=40 { for j in 0..=40 {
                best = best.min(c.distance(i as f64 / 40.0, j as f64 / 40.0).max(0.0));
            }}
            prop_assert!(d <= best + 1e-9);
            prop_assert!(best - d <= 0.036);
        }
    }
}
