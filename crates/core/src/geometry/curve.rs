//! Closed boundaries made of straight lines and circular arcs: the outer edge
//! line L of an arc obstacle B in section 2.2 of the paper (circle and curve
//! obstacles).
//!
//! A boundary is a list of [`Piece`]s, each starting where the previous one
//! ends, the last one ending at the first one's start. [`monotone_pieces`]
//! splits it into pieces monotone in both x and y (arcs are cut at the
//! quadrant points), which is what exact gridding needs: such a piece crosses
//! each horizontal band of the grid in one connected run.

mod intersect;

pub use intersect::first_intersection;

use super::cross;
use crate::Point;
use std::f64::consts::{FRAC_PI_2, TAU};

/// One step of a curve, as uploaded (in whatever frame the caller uses).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Straight line from the current point to this point.
    LineTo(Point),
    /// Rotate the current point about `center` by `sweep` radians
    /// (positive = counter-clockwise).
    Arc { center: Point, sweep: f64 },
}

/// A circular arc from `from` to `to` about `center`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    pub center: Point,
    pub radius: f64,
    /// Angle of `from` seen from `center`.
    pub start_angle: f64,
    /// Signed sweep, |sweep| ≤ 2π (positive = counter-clockwise).
    pub sweep: f64,
    pub from: Point,
    pub to: Point,
}

impl Arc {
    /// The arc that rotates `from` about `center` by `sweep`.
    pub fn new(from: Point, center: Point, sweep: f64) -> Self {
        let v = from - center;
        let (s, c) = sweep.sin_cos();
        let to = if sweep.abs() >= TAU {
            from
        } else {
            center + nalgebra::Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
        };
        Arc {
            center,
            radius: v.norm(),
            start_angle: v.y.atan2(v.x),
            sweep,
            from,
            to,
        }
    }

    /// The full circle about `center` of radius `r`, starting at its rightmost point.
    pub fn circle(center: Point, radius: f64) -> Self {
        let from = Point::new(center.x + radius, center.y);
        Arc {
            center,
            radius,
            start_angle: 0.0,
            sweep: TAU,
            from,
            to: from,
        }
    }

    /// Whether the direction of `p` from the centre lies within the arc's
    /// angular range, widened by `tol` radians at both ends.
    pub fn spans_direction_of(&self, p: Point, tol: f64) -> bool {
        let t = (p.y - self.center.y).atan2(p.x - self.center.x);
        let d = if self.sweep >= 0.0 {
            (t - self.start_angle).rem_euclid(TAU)
        } else {
            (self.start_angle - t).rem_euclid(TAU)
        };
        d <= self.sweep.abs() + tol || d >= TAU - tol
    }

    /// Counter-clockwise angular interval `(lo, len)` covered by the arc.
    pub(crate) fn ccw_interval(&self) -> (f64, f64) {
        if self.sweep >= 0.0 {
            (self.start_angle, self.sweep)
        } else {
            (self.start_angle + self.sweep, -self.sweep)
        }
    }

    /// The arc's endpoints with the quadrant points (where it is extreme in x
    /// or y) in between, in order along the arc.
    pub fn breakpoints(&self, out: &mut Vec<Point>) {
        out.push(self.from);
        let (c, r) = (self.center, self.radius);
        let axis = |k: f64| match (k as i64).rem_euclid(4) {
            0 => Point::new(c.x + r, c.y),
            1 => Point::new(c.x, c.y + r),
            2 => Point::new(c.x - r, c.y),
            _ => Point::new(c.x, c.y - r),
        };
        let t0 = self.start_angle;
        let t1 = t0 + self.sweep;
        let tiny = 1e-12;
        if self.sweep > 0.0 {
            let mut k = (t0 / FRAC_PI_2).floor() + 1.0;
            while k * FRAC_PI_2 < t1 - tiny {
                if k * FRAC_PI_2 > t0 + tiny {
                    out.push(axis(k));
                }
                k += 1.0;
            }
        } else {
            let mut k = (t0 / FRAC_PI_2).ceil() - 1.0;
            while k * FRAC_PI_2 > t1 + tiny {
                if k * FRAC_PI_2 < t0 - tiny {
                    out.push(axis(k));
                }
                k -= 1.0;
            }
        }
        out.push(self.to);
    }
}

/// One piece of a closed boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    Line { a: Point, b: Point },
    Arc(Arc),
}

impl Piece {
    pub fn from(&self) -> Point {
        match self {
            Piece::Line { a, .. } => *a,
            Piece::Arc(arc) => arc.from,
        }
    }
    pub fn to(&self) -> Point {
        match self {
            Piece::Line { b, .. } => *b,
            Piece::Arc(arc) => arc.to,
        }
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bbox(&self) -> (Point, Point) {
        let mut pts = Vec::with_capacity(6);
        match self {
            Piece::Line { a, b } => pts.extend([*a, *b]),
            Piece::Arc(arc) => arc.breakpoints(&mut pts),
        }
        let mut lo = pts[0];
        let mut hi = pts[0];
        for p in &pts[1..] {
            lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        (lo, hi)
    }
}

/// The closed boundary that starts at `start`, follows `steps`, and closes
/// back to `start` with a straight line. When the last step already ends at
/// `start` (within 1e-12 of the boundary's size) no closing line is added and
/// the last piece is made to end exactly at `start`.
pub fn closed_boundary(start: Point, steps: &[Step]) -> Vec<Piece> {
    let mut pieces = Vec::with_capacity(steps.len() + 1);
    let mut cur = start;
    for step in steps {
        let piece = match *step {
            Step::LineTo(p) => Piece::Line { a: cur, b: p },
            Step::Arc { center, sweep } => Piece::Arc(Arc::new(cur, center, sweep)),
        };
        cur = piece.to();
        pieces.push(piece);
    }
    let scale = extent(&pieces).max(f64::MIN_POSITIVE);
    if (cur - start).norm() <= 1e-12 * scale {
        if let Some(last) = pieces.last_mut() {
            match last {
                Piece::Line { b, .. } => *b = start,
                Piece::Arc(arc) => arc.to = start,
            }
        }
    } else {
        pieces.push(Piece::Line { a: cur, b: start });
    }
    pieces
}

/// The diagonal of the boundary's bounding box: the length scale for tolerances.
pub fn extent(pieces: &[Piece]) -> f64 {
    let mut lo = Point::new(f64::INFINITY, f64::INFINITY);
    let mut hi = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in pieces {
        let (a, b) = p.bbox();
        lo = Point::new(lo.x.min(a.x), lo.y.min(a.y));
        hi = Point::new(hi.x.max(b.x), hi.y.max(b.y));
    }
    if pieces.is_empty() {
        0.0
    } else {
        (hi - lo).norm()
    }
}

/// Signed area enclosed by a closed boundary (positive counter-clockwise), by
/// Green's theorem: ½∮(x dy − y dx), exact for both lines and arcs.
pub fn enclosed_area(pieces: &[Piece]) -> f64 {
    let Some(first) = pieces.first() else {
        return 0.0;
    };
    let o = first.from();
    let twice: f64 = pieces
        .iter()
        .map(|p| match p {
            Piece::Line { a, b } => cross(o, *a, *b),
            Piece::Arc(arc) => {
                let c = arc.center - o;
                let d = arc.to - arc.from;
                arc.radius * arc.radius * arc.sweep + (c.x * d.y - c.y * d.x)
            }
        })
        .sum();
    twice / 2.0
}

/// A piece of boundary monotone in both x and y, from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mono {
    pub a: Point,
    pub b: Point,
    /// For an arc piece: centre, radius, and the sign of x − centre.x along it.
    arc: Option<(Point, f64, f64)>,
}

impl Mono {
    /// A straight monotone piece.
    pub fn line(a: Point, b: Point) -> Self {
        Mono { a, b, arc: None }
    }

    /// The x coordinate of the piece at height `y` (within its y-range);
    /// exact at the endpoints, clamped to the piece's x-range.
    pub fn x_at(&self, y: f64) -> f64 {
        let (a, b) = (self.a, self.b);
        if y == a.y || a.y == b.y {
            return a.x;
        }
        if y == b.y {
            return b.x;
        }
        let x = match self.arc {
            None => a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y),
            Some((c, r, sx)) => {
                let dy = y - c.y;
                c.x + sx * ((r - dy) * (r + dy)).max(0.0).sqrt()
            }
        };
        x.clamp(a.x.min(b.x), a.x.max(b.x))
    }
}

/// Splits a closed boundary into x- and y-monotone pieces, in boundary order
/// (consecutive pieces share their endpoints exactly).
pub fn monotone_pieces(pieces: &[Piece], out: &mut Vec<Mono>) {
    let mut pts = Vec::new();
    for piece in pieces {
        match piece {
            Piece::Line { a, b } => out.push(Mono::line(*a, *b)),
            Piece::Arc(arc) => {
                pts.clear();
                arc.breakpoints(&mut pts);
                for w in pts.windows(2) {
                    let mid = (w[0].x - arc.center.x) + (w[1].x - arc.center.x);
                    out.push(Mono {
                        a: w[0],
                        b: w[1],
                        arc: Some((arc.center, arc.radius, mid.signum())),
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
    }

    #[test]
    fn full_circle_area_is_pi_r_squared() {
        let b = vec![Piece::Arc(Arc::circle(p(3.0, 4.0), 2.0))];
        assert!((enclosed_area(&b) - 4.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn half_disc_closes_with_a_chord() {
        let b = closed_boundary(
            p(1.0, 0.0),
            &[Step::Arc {
                center: p(0.0, 0.0),
                sweep: PI,
            }],
        );
        assert_eq!(b.len(), 2);
        assert!((enclosed_area(&b) - PI / 2.0).abs() < 1e-12);
        assert_eq!(first_intersection(&b), None);
    }

    #[test]
    fn arc_breakpoints_are_the_quadrant_points() {
        let mut pts = vec![];
        Arc::circle(p(0.0, 0.0), 1.0).breakpoints(&mut pts);
        assert_eq!(
            pts,
            vec![p(1., 0.), p(0., 1.), p(-1., 0.), p(0., -1.), p(1., 0.)]
        );
        pts.clear();
        Arc::new(p(0.0, 1.0), p(0.0, 0.0), -PI).breakpoints(&mut pts);
        assert_eq!(pts.len(), 3);
        assert_eq!(pts[1], p(1.0, 0.0));
    }

    #[test]
    fn figure_eight_of_arcs_intersects_itself() {
        // Two lines crossing each other.
        let b = closed_boundary(
            p(0.0, 0.0),
            &[
                Step::LineTo(p(2.0, 2.0)),
                Step::LineTo(p(2.0, 0.0)),
                Step::LineTo(p(0.0, 2.0)),
            ],
        );
        assert!(first_intersection(&b).is_some());
    }

    #[test]
    fn chord_crossing_an_arc_is_an_intersection() {
        // A 3/4 circle from (1,0) to (0,-1), then a line through the disc
        // to (-2, 0.5) that crosses the arc, then closing back.
        let b = closed_boundary(
            p(1.0, 0.0),
            &[
                Step::Arc {
                    center: p(0.0, 0.0),
                    sweep: 1.5 * PI,
                },
                Step::LineTo(p(-2.0, 0.5)),
            ],
        );
        assert!(first_intersection(&b).is_some());
    }

    #[test]
    fn arc_retracing_previous_arc_is_an_intersection() {
        let b = closed_boundary(
            p(1.0, 0.0),
            &[
                Step::Arc {
                    center: p(0.0, 0.0),
                    sweep: PI,
                },
                Step::Arc {
                    center: p(0.0, 0.0),
                    sweep: -PI / 2.0,
                },
                Step::LineTo(p(0.0, -3.0)),
            ],
        );
        assert!(first_intersection(&b).is_some());
    }

    #[test]
    fn two_full_circles_through_one_point_intersect() {
        let b = closed_boundary(
            p(0.0, 0.0),
            &[
                Step::Arc {
                    center: p(1.0, 0.0),
                    sweep: TAU,
                },
                Step::Arc {
                    center: p(-1.0, 0.0),
                    sweep: TAU,
                },
            ],
        );
        assert_eq!(b.len(), 2);
        assert_eq!(first_intersection(&b), Some((0, 1)));
    }

    #[test]
    fn stadium_with_tangent_joins_is_simple() {
        let b = closed_boundary(
            p(0.0, -1.0),
            &[
                Step::LineTo(p(4.0, -1.0)),
                Step::Arc {
                    center: p(4.0, 0.0),
                    sweep: PI,
                },
                Step::LineTo(p(0.0, 1.0)),
                Step::Arc {
                    center: p(0.0, 0.0),
                    sweep: PI,
                },
            ],
        );
        assert_eq!(b.len(), 4);
        assert_eq!(first_intersection(&b), None);
        assert!((enclosed_area(&b) - (8.0 + PI)).abs() < 1e-9);
    }

    #[test]
    fn mono_x_at_follows_the_circle() {
        let mut m = vec![];
        monotone_pieces(&[Piece::Arc(Arc::circle(p(0.0, 0.0), 2.0))], &mut m);
        assert_eq!(m.len(), 4);
        assert!((m[0].x_at(1.0) - 3f64.sqrt()).abs() < 1e-12);
        assert!((m[1].x_at(1.0) + 3f64.sqrt()).abs() < 1e-12);
    }
}
