//! Whether a closed boundary of lines and arcs is a simple closed curve:
//! every pair of pieces is tested exactly (segment–segment orientation tests,
//! segment–circle roots, circle–circle intersection points), pruned by
//! bounding boxes swept in x order.

use super::{extent, Arc, Piece};
use crate::geometry::{adjacent_edges_overlap, segments_intersect};
use crate::Point;
use std::f64::consts::TAU;

/// The first pair `(k, l)`, `k < l`, of boundary pieces that meet where they
/// should not: non-adjacent pieces sharing any point, or adjacent pieces
/// sharing a point other than their common endpoint (e.g. a line doubling
/// back, an arc retracing the previous one, a line re-crossing an arc).
/// `None` when the boundary is a simple closed curve. Points closer than
/// 1e-9 of the boundary's size to a shared endpoint count as that endpoint.
pub fn first_intersection(pieces: &[Piece]) -> Option<(usize, usize)> {
    let n = pieces.len();
    if n < 2 {
        return None;
    }
    // A closed piece (a full-turn arc) among others: the boundary passes its
    // start point twice.
    if let Some(k) = pieces.iter().position(|p| p.from() == p.to()) {
        let l = (k + 1) % n;
        return Some((k.min(l), k.max(l)));
    }
    let eps = 1e-9 * extent(pieces);
    let boxes: Vec<(Point, Point)> = pieces.iter().map(Piece::bbox).collect();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| boxes[a].0.x.total_cmp(&boxes[b].0.x));
    let mut best: Option<(usize, usize)> = None;
    for (pos, &k) in order.iter().enumerate() {
        let (lo, hi) = boxes[k];
        for &l in &order[pos + 1..] {
            let (lo2, hi2) = boxes[l];
            if lo2.x > hi.x + eps {
                break;
            }
            if lo2.y > hi.y + eps || hi2.y < lo.y - eps {
                continue;
            }
            let mut shared: Vec<Point> = Vec::with_capacity(2);
            if (k + 1) % n == l {
                shared.push(pieces[k].to());
            }
            if (l + 1) % n == k {
                shared.push(pieces[l].to());
            }
            if pieces_meet(&pieces[k], &pieces[l], &shared, eps) {
                let pair = (k.min(l), k.max(l));
                if best.is_none_or(|p| pair < p) {
                    best = Some(pair);
                }
            }
        }
    }
    best
}

/// Whether pieces `p` and `q` share a point farther than `eps` from every
/// point of `shared` (their common endpoints when adjacent).
fn pieces_meet(p: &Piece, q: &Piece, shared: &[Point], eps: f64) -> bool {
    let away = |x: Point| shared.iter().all(|s| (x - s).norm() > eps);
    match (p, q) {
        (Piece::Line { a, b }, Piece::Line { a: c, b: d }) => {
            if shared.is_empty() {
                segments_intersect(*a, *b, *c, *d)
            } else if *b == *c {
                adjacent_edges_overlap(*a, *b, *d)
                    || (shared.len() == 2 && adjacent_edges_overlap(*c, *d, *b))
            } else {
                adjacent_edges_overlap(*c, *d, *b)
            }
        }
        (Piece::Line { a, b }, Piece::Arc(arc)) | (Piece::Arc(arc), Piece::Line { a, b }) => {
            line_arc_points(*a, *b, arc, shared)
                .into_iter()
                .flatten()
                .any(|x| away(x) && arc.spans_direction_of(x, eps / arc.radius))
        }
        (Piece::Arc(u), Piece::Arc(v)) => arcs_meet(u, v, shared, eps),
    }
}

/// Points where segment a–b meets the circle of `arc` (not yet checked
/// against the arc's angular range). When an endpoint of the segment is one
/// of the `shared` endpoints it lies on the circle by construction, and the
/// other intersection follows from the sum of the roots, without a square root.
fn line_arc_points(a: Point, b: Point, arc: &Arc, shared: &[Point]) -> [Option<Point>; 2] {
    let d = b - a;
    let f = a - arc.center;
    let aa = d.norm_squared();
    let bb = d.dot(&f);
    let on_seg = |t: f64| (-1e-12..=1.0 + 1e-12).contains(&t).then(|| a + d * t);
    let known = if shared.contains(&a) {
        Some(0.0)
    } else if shared.contains(&b) {
        Some(1.0)
    } else {
        None
    };
    if let Some(t0) = known {
        return [on_seg(-2.0 * bb / aa - t0), None];
    }
    let cc = f.norm_squared() - arc.radius * arc.radius;
    let disc = bb * bb - aa * cc;
    if disc < 0.0 {
        return [None, None];
    }
    let s = disc.sqrt();
    [on_seg((-bb - s) / aa), on_seg((-bb + s) / aa)]
}

/// Whether two arcs share a point away from `shared`.
fn arcs_meet(u: &Arc, v: &Arc, shared: &[Point], eps: f64) -> bool {
    let away = |x: Point| shared.iter().all(|s| (x - s).norm() > eps);
    let on_both = |x: Point| {
        u.spans_direction_of(x, eps / u.radius) && v.spans_direction_of(x, eps / v.radius)
    };
    let dc = v.center - u.center;
    let dist = dc.norm();
    if dist <= eps && (u.radius - v.radius).abs() <= eps {
        // Same circle: compare the angular intervals.
        let (lo1, len1) = u.ccw_interval();
        let (lo2, len2) = v.ccw_interval();
        let d = (lo2 - lo1).rem_euclid(TAU);
        let overlap = (len1.min(d + len2) - d).max(0.0) + (len1.min(d + len2 - TAU)).max(0.0);
        let tol = eps / u.radius;
        return if shared.is_empty() {
            d <= len1 + tol || d + len2 >= TAU - tol
        } else {
            overlap > tol
        };
    }
    if dist <= eps {
        return false; // concentric circles of different radii never meet
    }
    if let Some(&s) = shared.first() {
        // Both circles pass through s; the other common point is its mirror
        // image across the line of centres.
        let axis = dc / dist;
        let rel = s - u.center;
        let other = u.center + axis * (2.0 * rel.dot(&axis)) - rel;
        return away(other) && on_both(other);
    }
    if dist > u.radius + v.radius || dist < (u.radius - v.radius).abs() {
        return false;
    }
    let along = (u.radius * u.radius - v.radius * v.radius + dist * dist) / (2.0 * dist);
    let h = (u.radius * u.radius - along * along).max(0.0).sqrt();
    let axis = dc / dist;
    let base = u.center + axis * along;
    let perp = nalgebra::Vector2::new(-axis.y, axis.x) * h;
    on_both(base + perp) || on_both(base - perp)
}
