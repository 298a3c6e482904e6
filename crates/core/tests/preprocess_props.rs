//! Property tests of preprocessing: the hull contains the polygon,
//! rasterization covers every obstacle (polygons, circles, curves with arcs,
//! boundary points included), polygon rasterization is exact, and the
//! run-length grid round-trips.

use proptest::prelude::*;
use skyplan_core::geometry::{convex_contains, convex_hull, cross, polygon_contains};
use skyplan_core::grid::OccupancyGrid;
use skyplan_core::map::{Bounds, Coord, CurveSegment, MapLimits, MapSpec, Obstacle};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use skyplan_core::Point;
use std::f64::consts::{PI, TAU};

fn c(p: Point) -> Coord {
    Coord::from(p)
}

fn u(t: f64) -> nalgebra::Vector2<f64> {
    nalgebra::Vector2::new(t.cos(), t.sin())
}

/// Whether world point `p` lies in an occupied cell, cells taken as closed
/// squares (a point on a cell edge is covered by either neighbour). Cells
/// outside the grid count as occupied, as in `OccupancyGrid::is_occupied`.
fn covered(g: &OccupancyGrid, p: Point) -> bool {
    let (gx, gy) = g.to_grid(p);
    let tol = 1e-7;
    if gx < -tol || gy < -tol || gx > g.width() as f64 + tol || gy > g.height() as f64 + tol {
        return true;
    }
    let around = |v: f64| {
        let f = v.floor();
        let mut out = vec![f as i64];
        if v - f < tol {
            out.push(f as i64 - 1);
        }
        if f + 1.0 - v < tol {
            out.push(f as i64 + 1);
        }
        out
    };
    around(gx)
        .iter()
        .any(|&i| around(gy).iter().any(|&j| g.is_occupied(i, j)))
}

fn spec(origin: Point, size: f64, resolution: f64, obstacles: Vec<Obstacle>) -> MapSpec {
    MapSpec {
        name: "prop".into(),
        bounds: Bounds {
            min: c(origin),
            max: c(origin + nalgebra::Vector2::new(size, size)),
        },
        resolution,
        obstacles,
    }
}

fn resolution() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(1.0),
        Just(0.5),
        Just(0.25),
        Just(0.1),
        Just(2.0),
        0.1f64..2.5
    ]
}

/// A random polygon star-shaped about `centre`: vertex k at angle
/// (k + jitter_k)·2π/n with jitter in [0, 0.45), so consecutive angles differ
/// by less than π and the centre sees every edge. Optionally with vertices on
/// a lattice (to hit edges lying exactly on grid lines).
fn star(
    centre: Point,
    jitter: &[f64],
    radii: &[f64],
    lattice: Option<f64>,
    cw: bool,
) -> Vec<Point> {
    let n = jitter.len() as f64;
    let mut v: Vec<Point> = jitter
        .iter()
        .enumerate()
        .map(|(k, j)| (k as f64 + j) * TAU / n)
        .zip(radii)
        .map(|(t, &r)| {
            let p = centre + u(t) * r;
            match lattice {
                Some(s) => Point::new((p.x / s).round() * s, (p.y / s).round() * s),
                None => p,
            }
        })
        .collect();
    if cw {
        v.reverse();
    }
    v
}

/// Samples of the closed region `inside` within `lo..hi` (rejection
/// sampling on a deterministic sequence) plus the given boundary points.
fn check_covered(
    m: &ProcessedMap,
    lo: Point,
    hi: Point,
    seed: u64,
    inside: impl Fn(Point) -> bool,
    boundary: &[Point],
) -> Result<(), TestCaseError> {
    let mut s = seed | 1;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut hits = 0;
    for _ in 0..4000 {
        let p = Point::new(lo.x + next() * (hi.x - lo.x), lo.y + next() * (hi.y - lo.y));
        if inside(p) {
            hits += 1;
            prop_assert!(
                covered(&m.grid, p),
                "interior point {:?} is in a free cell",
                p
            );
            if hits >= 300 {
                break;
            }
        }
    }
    for &p in boundary {
        prop_assert!(
            covered(&m.grid, p),
            "boundary point {:?} is in a free cell",
            p
        );
    }
    Ok(())
}

/// When the boundary (sampled by `boundary`) lies inside the grid, the
/// locating points P1..Pn follow it: consecutive points (cyclically) are the
/// centres of the same-or-neighbouring cells, each one occupied.
fn check_locating_chain(m: &ProcessedMap, boundary: &[Point]) -> Result<(), TestCaseError> {
    let (w, h) = (m.grid.width() as f64, m.grid.height() as f64);
    let inside = boundary.iter().all(|&p| {
        let (gx, gy) = m.grid.to_grid(p);
        gx > 0.0 && gy > 0.0 && gx < w && gy < h
    });
    if !inside {
        return Ok(());
    }
    let lp: Vec<Point> = m.polygons[0]
        .locating_points
        .iter()
        .map(|q| q.to_point())
        .collect();
    prop_assert!(!lp.is_empty());
    let r = m.grid.resolution();
    for k in 0..lp.len() {
        let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
        let cell = m.grid.cell_of(a).unwrap();
        prop_assert!(m.grid.is_occupied_cell(cell));
        prop_assert!((m.grid.center(cell) - a).norm() < 1e-9 * r.max(1.0));
        let cheb = (a.x - b.x).abs().max((a.y - b.y).abs()) / r;
        prop_assert!(
            cheb < 1.0 + 1e-9,
            "locating points {} and {} are {} cells apart",
            k,
            k + 1,
            cheb
        );
    }
    Ok(())
}

/// Points along segment a–b, endpoints included.
fn along(a: Point, b: Point, n: usize) -> impl Iterator<Item = Point> {
    (0..=n).map(move |k| a + (b - a) * (k as f64 / n as f64))
}

fn arc_points(centre: Point, r: f64, t0: f64, sweep: f64, n: usize) -> Vec<Point> {
    (0..=n)
        .map(|k| centre + u(t0 + sweep * k as f64 / n as f64) * r)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn hull_contains_the_polygon(
        cx in -50.0f64..50.0, cy in -50.0f64..50.0,
        angles in prop::collection::vec(0.0f64..0.45, 3..24),
        radii in prop::collection::vec(0.1f64..30.0, 24),
        cw in any::<bool>(), seed in any::<u64>(),
    ) {
        let centre = Point::new(cx, cy);
        let poly = star(centre, &angles, &radii, None, cw);
        let hull = convex_hull(&poly);
        prop_assume!(hull.len() >= 3);
        // Counter-clockwise and convex.
        for k in 0..hull.len() {
            let n = hull.len();
            prop_assert!(cross(hull[k], hull[(k + 1) % n], hull[(k + 2) % n]) > 0.0);
        }
        // Every vertex, and every point of the polygon (fan triangles from
        // the centre it is star-shaped about), lies in the hull.
        let tol = 1e-9;
        for &v in &poly {
            prop_assert!(convex_contains(&hull, v, tol));
        }
        let mut s = seed | 1;
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            for _ in 0..8 {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let (mut p, mut q) = ((s >> 40) as f64 / (1u64 << 24) as f64, (s & 0xffffff) as f64 / (1u64 << 24) as f64);
                if p + q > 1.0 { p = 1.0 - p; q = 1.0 - q; }
                let x = centre + (a - centre) * p + (b - centre) * q;
                prop_assert!(convex_contains(&hull, x, tol), "{:?} outside hull", x);
            }
        }
    }

    #[test]
    fn rasterization_covers_random_polygons(
        ox in -20.0f64..20.0, oy in -20.0f64..20.0, res in resolution(),
        fx in 0.1f64..0.9, fy in 0.1f64..0.9,
        angles in prop::collection::vec(0.0f64..0.45, 3..14),
        radii in prop::collection::vec(0.05f64..12.0, 14),
        lattice in any::<bool>(), cw in any::<bool>(), seed in any::<u64>(),
    ) {
        let size = 40.0;
        let centre = Point::new(ox + fx * size, oy + fy * size);
        let poly = star(centre, &angles, &radii, lattice.then_some(res * 0.5), cw);
        let sp = spec(Point::new(ox, oy), size, res, vec![Obstacle::Polygon { vertices: poly.iter().copied().map(c).collect() }]);
        // Lattice snapping may make the polygon invalid; those maps are
        // rejected by validation, which is tested elsewhere.
        let Ok(m) = preprocess(&sp, &MapLimits::default()) else { return Ok(()); };
        let (lo, hi) = bbox(&poly);
        let mut boundary: Vec<Point> = vec![];
        for k in 0..poly.len() {
            boundary.extend(along(poly[k], poly[(k + 1) % poly.len()], 16));
        }
        check_covered(&m, lo, hi, seed, |p| polygon_contains(&poly, p), &boundary)?;
    }

    #[test]
    fn rasterization_covers_random_circles(
        ox in -20.0f64..20.0, oy in -20.0f64..20.0, res in resolution(),
        fx in -0.1f64..1.1, fy in -0.1f64..1.1, r in 0.02f64..15.0,
        lattice in any::<bool>(), seed in any::<u64>(),
    ) {
        let size = 30.0;
        let mut centre = Point::new(ox + fx * size, oy + fy * size);
        let mut r = r;
        if lattice {
            centre = Point::new((centre.x / res).round() * res + ox.rem_euclid(res), (centre.y / res).round() * res + oy.rem_euclid(res));
            r = ((r / res).round().max(1.0)) * res;
        }
        let sp = spec(Point::new(ox, oy), size, res, vec![Obstacle::Circle { center: c(centre), radius: r }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        let d = nalgebra::Vector2::new(r, r);
        check_covered(&m, centre - d, centre + d, seed, |p| (p - centre).norm() <= r,
            &arc_points(centre, r, 0.0, TAU, 256))?;
    }

    #[test]
    fn rasterization_covers_random_sectors(
        ox in -5.0f64..5.0, oy in -5.0f64..5.0, res in resolution(),
        fx in 0.0f64..1.0, fy in 0.0f64..1.0, r in 0.1f64..12.0,
        t0 in 0.0f64..TAU, sweep in 0.05f64..(TAU - 0.05), ccw in any::<bool>(), seed in any::<u64>(),
    ) {
        let size = 30.0;
        let centre = Point::new(ox + fx * size, oy + fy * size);
        let sweep = if ccw { sweep } else { -sweep };
        let start = centre + u(t0) * r;
        let sp = spec(Point::new(ox, oy), size, res, vec![Obstacle::Curve {
            start: c(start),
            segments: vec![CurveSegment::Arc { center: c(centre), sweep }, CurveSegment::LineTo(c(centre))],
        }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        let inside = |p: Point| {
            let v = p - centre;
            if v.norm() > r { return false; }
            let t = v.y.atan2(v.x);
            let d = if sweep > 0.0 { (t - t0).rem_euclid(TAU) } else { (t0 - t).rem_euclid(TAU) };
            d <= sweep.abs()
        };
        let mut boundary = arc_points(centre, r, t0, sweep, 128);
        boundary.extend(along(*boundary.last().unwrap(), centre, 32));
        boundary.extend(along(centre, start, 32));
        let d = nalgebra::Vector2::new(r, r);
        check_covered(&m, centre - d, centre + d, seed, inside, &boundary)?;
        check_locating_chain(&m, &boundary)?;
    }

    #[test]
    fn rasterization_covers_random_circular_segments(
        res in resolution(), fx in 0.2f64..0.8, fy in 0.2f64..0.8, r in 0.1f64..10.0,
        t0 in 0.0f64..TAU, sweep in 0.1f64..(TAU - 0.1), seed in any::<u64>(),
    ) {
        // An arc closed by its chord (the closing line).
        let size = 30.0;
        let centre = Point::new(fx * size, fy * size);
        let start = centre + u(t0) * r;
        let end = centre + u(t0 + sweep) * r;
        let mid = centre + u(t0 + sweep / 2.0) * r;
        let sp = spec(Point::new(0.0, 0.0), size, res, vec![Obstacle::Curve {
            start: c(start),
            segments: vec![CurveSegment::Arc { center: c(centre), sweep }],
        }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        let side = cross(end, start, mid).signum();
        let inside = |p: Point| (p - centre).norm() <= r && cross(end, start, p) * side >= 0.0;
        let mut boundary = arc_points(centre, r, t0, sweep, 128);
        boundary.extend(along(end, start, 32));
        let d = nalgebra::Vector2::new(r, r);
        check_covered(&m, centre - d, centre + d, seed, inside, &boundary)?;
        check_locating_chain(&m, &boundary)?;
    }

    #[test]
    fn rasterization_covers_random_stadiums(
        res in resolution(), ax in 5.0f64..25.0, ay in 5.0f64..25.0,
        len in 0.1f64..10.0, dir in 0.0f64..TAU, rr in 0.05f64..4.0, seed in any::<u64>(),
    ) {
        // Two straight sides joined tangentially by two half circles.
        let a = Point::new(ax, ay);
        let d = u(dir);
        let b = a + d * len;
        let n = nalgebra::Vector2::new(-d.y, d.x);
        let sp = spec(Point::new(0.0, 0.0), 30.0, res, vec![Obstacle::Curve {
            start: c(a - n * rr),
            segments: vec![
                CurveSegment::LineTo(c(b - n * rr)),
                CurveSegment::Arc { center: c(b), sweep: PI },
                CurveSegment::LineTo(c(a + n * rr)),
                CurveSegment::Arc { center: c(a), sweep: PI },
            ],
        }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        let inside = |p: Point| {
            let t = ((p - a).dot(&d)).clamp(0.0, len);
            (p - (a + d * t)).norm() <= rr
        };
        let mut boundary = arc_points(b, rr, dir - PI / 2.0, PI, 64);
        boundary.extend(arc_points(a, rr, dir + PI / 2.0, PI, 64));
        boundary.extend(along(a - n * rr, b - n * rr, 32));
        boundary.extend(along(a + n * rr, b + n * rr, 32));
        let e = nalgebra::Vector2::new(len + rr, len + rr);
        check_covered(&m, a - e, a + e, seed, inside, &boundary)?;
        check_locating_chain(&m, &boundary)?;
    }

    #[test]
    fn rasterization_covers_random_crescents(
        res in resolution(), fx in 0.3f64..0.7, fy in 0.3f64..0.7, big in 1.0f64..10.0,
        small_frac in 0.3f64..1.2, off_frac in 0.2f64..0.9, rot in 0.0f64..TAU, seed in any::<u64>(),
    ) {
        // Disc 1 minus disc 2: an outer arc about c1 and an inner arc about c2
        // (concave, so the convex fill applies too).
        let size = 30.0;
        let c1 = Point::new(fx * size, fy * size);
        let r1 = big;
        let r2 = big * small_frac;
        let dist = (r1 + r2) * off_frac;
        prop_assume!(dist > (r1 - r2).abs() + 1e-3 && dist < r1 + r2 - 1e-3);
        let ax = u(rot);
        let c2 = c1 + ax * dist;
        let x = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist);
        let y = (r1 * r1 - x * x).max(0.0).sqrt();
        prop_assume!(y > 1e-3);
        let perp = nalgebra::Vector2::new(-ax.y, ax.x);
        let pa = c1 + ax * x + perp * y;
        let pb = c1 + ax * x - perp * y;
        let ang = |o: Point, p: Point| (p.y - o.y).atan2(p.x - o.x);
        let outer = (ang(c1, pb) - ang(c1, pa)).rem_euclid(TAU);
        let inner = -(ang(c2, pb) - ang(c2, pa)).rem_euclid(TAU);
        let sp = spec(Point::new(0.0, 0.0), size, res, vec![Obstacle::Curve {
            start: c(pa),
            segments: vec![
                CurveSegment::Arc { center: c(c1), sweep: outer },
                CurveSegment::Arc { center: c(c2), sweep: inner },
            ],
        }]);
        let m = match preprocess(&sp, &MapLimits::default()) {
            Ok(m) => m,
            Err(e) => return Err(TestCaseError::fail(format!("crescent rejected: {e}"))),
        };
        prop_assert!(m.polygons[0].from_arc);
        let inside = |p: Point| (p - c1).norm() <= r1 && (p - c2).norm() >= r2;
        let mut boundary = arc_points(c1, r1, ang(c1, pa), outer, 128);
        boundary.extend(arc_points(c2, r2, ang(c2, pb), inner, 128));
        let d = nalgebra::Vector2::new(r1, r1);
        check_covered(&m, c1 - d, c1 + d, seed, inside, &boundary)?;
        check_locating_chain(&m, &boundary)?;
    }

    #[test]
    fn polygon_rasterization_is_exact(
        pts in prop::collection::vec((0.0f64..16.0, 0.0f64..16.0), 3..9),
        lattice in any::<bool>(),
    ) {
        // Cell (i, j) is occupied iff the hull overlaps its interior with
        // positive area, computed independently by clipping the hull to the cell.
        let pts: Vec<Point> = pts.iter().map(|&(x, y)| if lattice {
            Point::new((x * 2.0).round() / 2.0, (y * 2.0).round() / 2.0)
        } else { Point::new(x, y) }).collect();
        let hull = convex_hull(&pts);
        prop_assume!(hull.len() >= 3);
        let sp = spec(Point::new(0.0, 0.0), 16.0, 1.0, vec![Obstacle::Polygon { vertices: hull.iter().copied().map(c).collect() }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        for j in 0..16 {
            for i in 0..16 {
                let area = clipped_area(&hull, i as f64, j as f64);
                let occ = m.grid.is_occupied(i, j);
                if area > 1e-9 {
                    prop_assert!(occ, "cell ({}, {}) overlaps by {} but is free", i, j, area);
                } else if area == 0.0 {
                    prop_assert!(!occ, "cell ({}, {}) does not overlap but is occupied", i, j);
                }
            }
        }
    }

    #[test]
    fn rle_round_trips(w in 1usize..40, h in 1usize..40, seed in any::<u64>(), density in 0.0f64..1.0) {
        let mut s = seed;
        let g = OccupancyGrid::from_fn(w, h, |_, _| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) < density
        });
        let rle = g.to_rle();
        prop_assert_eq!(rle.runs.iter().sum::<u64>(), (w * h) as u64);
        prop_assert!(rle.runs.iter().skip(1).all(|&r| r > 0));
        let back = OccupancyGrid::from_rle(&rle).unwrap();
        prop_assert_eq!(back.cells(), g.cells());
        prop_assert_eq!(back.occupied_count(), g.occupied_count());
    }
}

fn bbox(v: &[Point]) -> (Point, Point) {
    let mut lo = v[0];
    let mut hi = v[0];
    for p in v {
        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    (lo, hi)
}

/// Area of convex polygon ∩ unit square at (i, j), by Sutherland–Hodgman clipping.
fn clipped_area(poly: &[Point], i: f64, j: f64) -> f64 {
    let mut cur: Vec<Point> = poly.to_vec();
    // Each half-plane as (inside test, intersection along the boundary line).
    let planes: [(usize, f64, f64); 4] = [
        (0, i, 1.0),
        (0, i + 1.0, -1.0),
        (1, j, 1.0),
        (1, j + 1.0, -1.0),
    ];
    for (axis, v, sign) in planes {
        let coord = |p: &Point| if axis == 0 { p.x } else { p.y };
        let inside = |p: &Point| (coord(p) - v) * sign >= 0.0;
        let mut out = vec![];
        for k in 0..cur.len() {
            let (a, b) = (cur[k], cur[(k + 1) % cur.len()]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia {
                out.push(a);
            }
            if ia != ib {
                let t = (v - coord(&a)) / (coord(&b) - coord(&a));
                out.push(a + (b - a) * t);
            }
        }
        cur = out;
        if cur.is_empty() {
            return 0.0;
        }
    }
    skyplan_core::geometry::signed_area(&cur).abs()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// What a circle occupies, exactly: the cells its disc overlaps with
    /// positive area, plus the cells the convex-filled polygon of its
    /// locating points overlaps (section 2.2's polygon P1..Pn) — nothing else.
    #[test]
    fn circle_occupies_its_disc_and_its_locating_polygon_only(
        cx in 2.0f64..14.0, cy in 2.0f64..14.0, r in 0.05f64..7.0,
    ) {
        let sp = spec(Point::new(0.0, 0.0), 16.0, 1.0, vec![Obstacle::Circle { center: c(Point::new(cx, cy)), radius: r }]);
        let m = preprocess(&sp, &MapLimits::default()).unwrap();
        let hull: Vec<Point> = m.polygons[0].vertices.iter().map(|v| v.to_point()).collect();
        for j in 0..16 {
            for i in 0..16 {
                let (x0, y0) = (i as f64, j as f64);
                let dx = (x0 - cx).max(cx - x0 - 1.0).max(0.0);
                let dy = (y0 - cy).max(cy - y0 - 1.0).max(0.0);
                let disc = (dx * dx + dy * dy).sqrt() < r;
                let poly = hull.len() >= 3 && clipped_area(&hull, x0, y0) > 0.0;
                prop_assert_eq!(m.grid.is_occupied(i, j), disc || poly, "cell ({}, {})", i, j);
            }
        }
    }
}

/// All-pairs reference for the polygon simplicity check.
fn brute_self_intersects(p: &[Point]) -> bool {
    use skyplan_core::geometry::{adjacent_edges_overlap, segments_intersect};
    let n = p.len();
    for k in 0..n {
        for l in k + 1..n {
            let (a, b, cc, d) = (p[k], p[(k + 1) % n], p[l], p[(l + 1) % n]);
            let hit = if l == k + 1 {
                adjacent_edges_overlap(a, b, d)
            } else if k == 0 && l == n - 1 {
                adjacent_edges_overlap(cc, d, b)
            } else {
                segments_intersect(a, b, cc, d)
            };
            if hit {
                return true;
            }
        }
    }
    false
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn swept_self_intersection_check_matches_all_pairs(
        pts in prop::collection::vec((0i32..12, 0i32..12), 3..14),
    ) {
        // Small integer coordinates: many touching and collinear cases.
        let p: Vec<Point> = pts.iter().map(|&(x, y)| Point::new(x as f64, y as f64)).collect();
        prop_assert_eq!(
            skyplan_core::geometry::first_self_intersection(&p).is_some(),
            brute_self_intersects(&p)
        );
    }

    #[test]
    fn star_polygons_are_accepted(
        angles in prop::collection::vec(0.0f64..0.45, 3..40),
        radii in prop::collection::vec(0.5f64..20.0, 40),
        cw in any::<bool>(),
    ) {
        let poly = star(Point::new(25.0, 25.0), &angles, &radii, None, cw);
        let sp = spec(Point::new(0.0, 0.0), 50.0, 1.0, vec![Obstacle::Polygon { vertices: poly.iter().copied().map(c).collect() }]);
        prop_assert_eq!(sp.validate(&MapLimits::default()), Ok(()));
    }
}
