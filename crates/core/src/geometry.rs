//! Planar geometry for map preprocessing (paper section 2): orientation tests,
//! segment intersection, polygon area and simplicity, the convex hull and the
//! concave-vertex rule of section 2.3, and (in [`curve`]) the line/arc
//! boundaries of arc obstacles (section 2.2).
//!
//! All routines use plain `f64` arithmetic with exact zero tests; they are
//! exact up to floating-point rounding of the inputs' cross products.

pub mod curve;

use crate::Point;
use std::cmp::Ordering;

/// Twice the signed area of triangle (o, a, b): positive when o → a → b turns
/// counter-clockwise, negative clockwise, 0 when collinear.
#[inline]
pub fn cross(o: Point, a: Point, b: Point) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Signed area of a closed polygon (positive counter-clockwise), computed
/// relative to the first vertex to limit cancellation.
pub fn signed_area(poly: &[Point]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let o = poly[0];
    poly.windows(2).map(|w| cross(o, w[0], w[1])).sum::<f64>() / 2.0
}

/// Whether `p` lies on the closed segment a–b, given that the three are collinear.
#[inline]
fn within_box(a: Point, b: Point, p: Point) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Whether the closed segments a–b and c–d share at least one point
/// (crossing, touching at an endpoint, or overlapping collinearly).
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let d1 = cross(c, d, a);
    let d2 = cross(c, d, b);
    let d3 = cross(a, b, c);
    let d4 = cross(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && within_box(c, d, a))
        || (d2 == 0.0 && within_box(c, d, b))
        || (d3 == 0.0 && within_box(a, b, c))
        || (d4 == 0.0 && within_box(a, b, d))
}

/// Whether two edges a→b and b→c that share vertex `b` overlap beyond it:
/// collinear with c doubling back over a–b (a zero-width spike).
#[inline]
pub fn adjacent_edges_overlap(a: Point, b: Point, c: Point) -> bool {
    cross(a, b, c) == 0.0 && (b - a).dot(&(c - b)) < 0.0
}

/// The first pair of polygon edges `(k, l)`, `k < l`, that intersect although
/// they should not: non-adjacent edges sharing any point, or adjacent edges
/// overlapping beyond their common vertex. Edge k runs from vertex k to vertex
/// k + 1 (mod n). `None` when the polygon is simple (given distinct vertices).
///
/// Edges are swept in order of their left end, so only edges whose
/// x-ranges overlap are compared: near-linear for ordinary polygons, O(n²) only
/// in contrived ones.
pub fn first_self_intersection(poly: &[Point]) -> Option<(usize, usize)> {
    let n = poly.len();
    if n < 3 {
        return None;
    }
    let edge = |k: usize| (poly[k], poly[(k + 1) % n]);
    let mut order: Vec<usize> = (0..n).collect();
    let xmin = |k: usize| {
        let (a, b) = edge(k);
        a.x.min(b.x)
    };
    order.sort_by(|&a, &b| xmin(a).total_cmp(&xmin(b)));
    let mut best: Option<(usize, usize)> = None;
    for (pos, &k) in order.iter().enumerate() {
        let (a, b) = edge(k);
        let xmax = a.x.max(b.x);
        let (ylo, yhi) = (a.y.min(b.y), a.y.max(b.y));
        for &l in &order[pos + 1..] {
            let (c, d) = edge(l);
            if c.x.min(d.x) > xmax {
                break;
            }
            if c.y.max(d.y) < ylo || c.y.min(d.y) > yhi {
                continue;
            }
            let hit = if (k + 1) % n == l {
                adjacent_edges_overlap(a, b, d)
            } else if (l + 1) % n == k {
                adjacent_edges_overlap(c, d, b)
            } else {
                segments_intersect(a, b, c, d)
            };
            if hit {
                let pair = (k.min(l), k.max(l));
                if best.is_none_or(|p| pair < p) {
                    best = Some(pair);
                }
            }
        }
    }
    best
}

/// The first pair `(k, l)`, `k < l`, of exactly equal points, if any (O(n log n)).
pub fn first_repeated_point(points: &[Point]) -> Option<(usize, usize)> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| lex(points[a], points[b]).then(a.cmp(&b)));
    order
        .windows(2)
        .filter(|w| points[w[0]] == points[w[1]])
        .map(|w| (w[0].min(w[1]), w[0].max(w[1])))
        .min()
}

/// Whether all points lie on one line (or coincide), relative to their spread:
/// the polygon they form has zero area.
pub fn all_collinear(points: &[Point]) -> bool {
    let Some(&o) = points.first() else {
        return true;
    };
    let far = points
        .iter()
        .copied()
        .max_by(|a, b| (a - o).norm_squared().total_cmp(&(b - o).norm_squared()))
        .unwrap_or(o);
    let len2 = (far - o).norm_squared();
    if len2 == 0.0 {
        return true;
    }
    let tol = 1e-12 * len2;
    points.iter().all(|&p| cross(o, far, p).abs() <= tol)
}

#[inline]
fn lex(a: Point, b: Point) -> Ordering {
    a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y))
}

/// Convex hull of `points`, counter-clockwise, without collinear vertices,
/// starting at the lowest-x (then lowest-y) point (Andrew's monotone chain,
/// O(n log n)). Fewer than three distinct or all collinear points give the
/// distinct extreme points only.
///
/// This is the paper's convex filling (section 2.3, Figure 2): connecting the
/// convex vertices and repeating until no concave vertex remains ends at the
/// convex hull.
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut pts: Vec<Point> = points.to_vec();
    pts.sort_by(|a, b| lex(*a, *b));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<Point> = Vec::with_capacity(pts.len() + 1);
    for &p in pts.iter() {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    let lower = hull.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    hull
}

/// Indices of the concave vertices of a simple polygon, either winding
/// (section 2.3): vertex k is concave when the interior angle between its two
/// edges exceeds 180°, i.e. the turn at k is against the polygon's
/// orientation. Straight (180°) vertices are not concave. Turns smaller than
/// 1e-12 of the adjacent edge lengths' product count as straight.
pub fn concave_vertices(poly: &[Point]) -> Vec<usize> {
    let n = poly.len();
    let area = signed_area(poly);
    if n < 4 || area == 0.0 {
        return Vec::new();
    }
    let orient = area.signum();
    (0..n)
        .filter(|&k| {
            let a = poly[(k + n - 1) % n];
            let b = poly[k];
            let c = poly[(k + 1) % n];
            let turn = cross(a, b, c) * orient;
            let scale = (b - a).norm() * (c - b).norm();
            turn < -1e-12 * scale
        })
        .collect()
}

/// Whether `p` lies in the closed convex polygon `hull` (counter-clockwise).
pub fn convex_contains(hull: &[Point], p: Point, tol: f64) -> bool {
    let n = hull.len();
    match n {
        0 => false,
        1 => (hull[0] - p).norm() <= tol,
        _ => (0..n).all(|k| {
            let a = hull[k];
            let b = hull[(k + 1) % n];
            let len = (b - a).norm();
            len == 0.0 || cross(a, b, p) >= -tol * len
        }),
    }
}

/// Even-odd point-in-polygon test (points exactly on the boundary may go either way).
pub fn polygon_contains(poly: &[Point], p: Point) -> bool {
    let n = poly.len();
    let mut inside = false;
    for k in 0..n {
        let a = poly[k];
        let b = poly[(k + 1) % n];
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[[f64; 2]]) -> Vec<Point> {
        v.iter().map(|p| Point::new(p[0], p[1])).collect()
    }

    #[test]
    fn hull_of_square_with_inner_point_is_the_square_ccw() {
        let h = convex_hull(&pts(&[
            [0., 0.],
            [2., 2.],
            [1., 1.],
            [2., 0.],
            [0., 2.],
            [1., 0.],
        ]));
        assert_eq!(h, pts(&[[0., 0.], [2., 0.], [2., 2.], [0., 2.]]));
        assert!(signed_area(&h) > 0.0);
    }

    #[test]
    fn concave_vertex_found_for_both_windings() {
        // An L / arrow shape with one reflex vertex at index 3.
        let ccw = pts(&[[0., 0.], [4., 0.], [4., 4.], [2., 1.], [0., 4.]]);
        assert_eq!(concave_vertices(&ccw), vec![3]);
        let mut cw = ccw.clone();
        cw.reverse(); // index 3 becomes index 1
        assert_eq!(concave_vertices(&cw), vec![1]);
    }

    #[test]
    fn straight_vertex_is_not_concave() {
        let sq = pts(&[[0., 0.], [1., 0.], [2., 0.], [2., 2.], [0., 2.]]);
        assert!(concave_vertices(&sq).is_empty());
    }

    #[test]
    fn bowtie_edges_cross() {
        let bow = pts(&[[0., 0.], [1., 1.], [1., 0.], [0., 1.]]);
        assert_eq!(first_self_intersection(&bow), Some((0, 2)));
        let sq = pts(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]]);
        assert_eq!(first_self_intersection(&sq), None);
    }

    #[test]
    fn touching_non_adjacent_edges_count_as_intersection() {
        // Vertex 3 touches edge 0 in its middle.
        let p = pts(&[[0., 0.], [4., 0.], [4., 4.], [2., 0.], [0., 4.]]);
        assert!(first_self_intersection(&p).is_some());
    }

    #[test]
    fn spike_doubling_back_is_an_intersection() {
        let p = pts(&[[0., 0.], [4., 0.], [2., 0.], [2., 3.]]);
        assert!(first_self_intersection(&p).is_some());
    }

    #[test]
    fn repeated_point_found() {
        let p = pts(&[[0., 0.], [1., 0.], [1., 1.], [0., 0.]]);
        assert_eq!(first_repeated_point(&p), Some((0, 3)));
    }

    #[test]
    fn collinear_points_detected() {
        assert!(all_collinear(&pts(&[[0., 0.], [1., 1.], [3., 3.]])));
        assert!(!all_collinear(&pts(&[[0., 0.], [1., 1.], [3., 3.1]])));
    }
}
