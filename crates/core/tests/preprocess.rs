//! Preprocessing behaviour (paper section 2): exact rasterization, convex
//! filling of concave polygons (2.3), gridding of arc obstacles (2.2), the
//! processed-map view and its run-length grid.

use skyplan_core::geometry::{convex_hull, signed_area};
use skyplan_core::grid::{Cell, OccupancyGrid, RleError, RleGrid};
use skyplan_core::map::{Bounds, Coord, CurveSegment, MapLimits, MapSpec, Obstacle};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use skyplan_core::Point;
use std::collections::BTreeSet;

fn c(x: f64, y: f64) -> Coord {
    Coord::new(x, y)
}

fn map(size: f64, resolution: f64, obstacles: Vec<Obstacle>) -> ProcessedMap {
    let spec = MapSpec {
        name: "t".into(),
        bounds: Bounds {
            min: c(0.0, 0.0),
            max: c(size, size),
        },
        resolution,
        obstacles,
    };
    preprocess(&spec, &MapLimits::default()).expect("valid map")
}

fn poly(v: &[[f64; 2]]) -> Obstacle {
    Obstacle::Polygon {
        vertices: v.iter().map(|p| c(p[0], p[1])).collect(),
    }
}

fn occupied(g: &OccupancyGrid) -> BTreeSet<(usize, usize)> {
    let mut s = BTreeSet::new();
    for j in 0..g.height() {
        for i in 0..g.width() {
            if g.cells()[g.index(i, j)] {
                s.insert((i, j));
            }
        }
    }
    s
}

fn cells(v: &[(usize, usize)]) -> BTreeSet<(usize, usize)> {
    v.iter().copied().collect()
}

#[test]
fn unit_square_aligned_with_cells_occupies_exactly_that_cell() {
    let m = map(
        5.0,
        1.0,
        vec![poly(&[[2., 3.], [3., 3.], [3., 4.], [2., 4.]])],
    );
    assert_eq!(occupied(&m.grid), cells(&[(2, 3)]));
    assert_eq!(m.occupied(), 1);
}

#[test]
fn aligned_square_at_fine_resolution_occupies_exactly_its_cells() {
    // 0.3 / 0.1 is 2.9999999999999996 in floating point: still exact.
    let m = map(
        1.0,
        0.1,
        vec![poly(&[[0.3, 0.3], [0.5, 0.3], [0.5, 0.5], [0.3, 0.5]])],
    );
    assert_eq!(occupied(&m.grid), cells(&[(3, 3), (4, 3), (3, 4), (4, 4)]));
}

#[test]
fn polygon_touching_a_cell_only_along_an_edge_does_not_occupy_it() {
    // The triangle's right edge lies on x = 2 and its top vertex touches the
    // corner (1, 3): neither cell column 2 nor row 3 is occupied.
    let m = map(
        5.0,
        1.0,
        vec![poly(&[[0., 0.], [2., 0.], [2., 1.], [1., 3.]])],
    );
    let occ = occupied(&m.grid);
    assert!(occ.iter().all(|&(i, j)| i < 2 && j < 3), "{occ:?}");
    assert!(occ.contains(&(0, 0)) && occ.contains(&(1, 0)) && occ.contains(&(1, 2)));
}

#[test]
fn thin_sliver_inside_one_cell_occupies_that_cell() {
    let m = map(4.0, 1.0, vec![poly(&[[1.2, 1.4], [1.8, 1.4], [1.5, 1.41]])]);
    assert_eq!(occupied(&m.grid), cells(&[(1, 1)]));
}

#[test]
fn concave_polygon_is_filled_to_its_hull() {
    // An arrow: vertex 3 is concave. The fill covers the notch.
    let m = map(
        10.0,
        1.0,
        vec![poly(&[[1., 1.], [7., 1.], [7., 7.], [4., 2.], [1., 7.]])],
    );
    let p = &m.polygons[0];
    assert!(p.was_concave && !p.from_arc);
    assert_eq!(p.concave_vertices, vec![3]);
    assert_eq!(p.vertices, vec![c(1., 1.), c(7., 1.), c(7., 7.), c(1., 7.)]);
    assert_eq!(occupied(&m.grid).len(), 36);
}

#[test]
fn concave_vertices_reported_for_both_windings() {
    let ccw = [
        [0., 0.],
        [6., 0.],
        [6., 6.],
        [4., 6.],
        [4., 2.],
        [2., 2.],
        [2., 6.],
        [0., 6.],
    ];
    let mut cw = ccw;
    cw.reverse();
    let a = map(8.0, 1.0, vec![poly(&ccw)]);
    let b = map(8.0, 1.0, vec![poly(&cw)]);
    assert_eq!(a.polygons[0].concave_vertices, vec![4, 5]);
    assert_eq!(b.polygons[0].concave_vertices, vec![2, 3]);
    // Same hull (counter-clockwise) and same grid either way.
    assert_eq!(a.polygons[0].vertices, b.polygons[0].vertices);
    assert!(signed_area(&pts(&a.polygons[0].vertices)) > 0.0);
    assert_eq!(a.grid, b.grid);
}

#[test]
fn convex_polygon_is_not_marked_concave() {
    let m = map(8.0, 1.0, vec![poly(&[[1., 1.], [5., 1.], [5., 5.]])]);
    assert!(!m.polygons[0].was_concave);
    assert!(m.polygons[0].concave_vertices.is_empty());
}

fn pts(v: &[Coord]) -> Vec<Point> {
    v.iter().map(|p| p.to_point()).collect()
}

/// Cells whose open interior the circle passes through, by brute force.
fn crossed_by_circle(w: usize, h: usize, cx: f64, cy: f64, r: f64) -> BTreeSet<(usize, usize)> {
    let mut s = BTreeSet::new();
    for j in 0..h {
        for i in 0..w {
            let (x0, y0, x1, y1) = (i as f64, j as f64, i as f64 + 1.0, j as f64 + 1.0);
            let dx = (x0 - cx).max(cx - x1).max(0.0);
            let dy = (y0 - cy).max(cy - y1).max(0.0);
            let near = (dx * dx + dy * dy).sqrt();
            let fx = (cx - x0).abs().max((cx - x1).abs());
            let fy = (cy - y0).abs().max((cy - y1).abs());
            let far = (fx * fx + fy * fy).sqrt();
            if near < r && r < far {
                s.insert((i, j));
            }
        }
    }
    s
}

#[test]
fn circle_gridding_yields_centres_of_marked_cells_in_boundary_order() {
    let (cx, cy, r) = (6.3, 5.7, 3.4);
    let m = map(
        13.0,
        1.0,
        vec![Obstacle::Circle {
            center: c(cx, cy),
            radius: r,
        }],
    );
    let p = &m.polygons[0];
    assert!(p.from_arc);
    let lp = pts(&p.locating_points);
    // Every locating point is the centre of a cell the circle passes through,
    // and every such cell contributes one.
    let mut seen = BTreeSet::new();
    for q in &lp {
        let cell = m.grid.cell_of(*q).unwrap();
        assert_eq!(m.grid.center(cell), *q);
        assert!(m.grid.is_occupied_cell(cell));
        seen.insert((cell.i as usize, cell.j as usize));
    }
    assert_eq!(seen, crossed_by_circle(13, 13, cx, cy, r));
    assert_eq!(seen.len(), lp.len(), "each marked cell appears once");
    // Boundary order: consecutive points are neighbouring cells and the
    // sequence winds once around the centre.
    let mut turning = 0.0;
    for k in 0..lp.len() {
        let (a, b) = (lp[k], lp[(k + 1) % lp.len()]);
        let cheb = (a.x - b.x).abs().max((a.y - b.y).abs());
        assert_eq!(cheb, 1.0, "points {k} and {} are not neighbours", k + 1);
        let ta = (a.y - cy).atan2(a.x - cx);
        let tb = (b.y - cy).atan2(b.x - cx);
        let mut d = tb - ta;
        while d > std::f64::consts::PI {
            d -= std::f64::consts::TAU;
        }
        while d < -std::f64::consts::PI {
            d += std::f64::consts::TAU;
        }
        turning += d;
    }
    assert!(
        (turning.abs() - std::f64::consts::TAU).abs() < 1e-9,
        "{turning}"
    );
    // The obstacle becomes polygon P1..Pn, convex-filled (section 2.3).
    assert!(p.was_concave);
    assert_eq!(pts(&p.vertices), convex_hull(&lp));
}

#[test]
fn circle_aligned_with_the_lattice_marks_four_cells() {
    // Radius 1 about a grid corner: the circle meets grid lines only where
    // it passes straight through them, so only the four cells around the
    // centre are entered.
    let m = map(
        6.0,
        1.0,
        vec![Obstacle::Circle {
            center: c(3.0, 3.0),
            radius: 1.0,
        }],
    );
    assert_eq!(occupied(&m.grid), cells(&[(2, 2), (3, 2), (2, 3), (3, 3)]));
    assert_eq!(m.polygons[0].locating_points.len(), 4);
}

#[test]
fn small_circle_inside_one_cell_occupies_it() {
    let m = map(
        4.0,
        1.0,
        vec![Obstacle::Circle {
            center: c(2.5, 1.5),
            radius: 0.2,
        }],
    );
    assert_eq!(occupied(&m.grid), cells(&[(2, 1)]));
    assert_eq!(m.polygons[0].locating_points, vec![c(2.5, 1.5)]);
}

#[test]
fn curve_with_sides_on_grid_lines_occupies_its_interior_only() {
    // A 4 × 2 box whose right side is a half-disc bulge: the straight sides
    // run along grid lines and enter no cell outside.
    let m = map(
        10.0,
        1.0,
        vec![Obstacle::Curve {
            start: c(1., 1.),
            segments: vec![
                CurveSegment::LineTo(c(5., 1.)),
                CurveSegment::Arc {
                    center: c(5., 2.),
                    sweep: std::f64::consts::PI,
                },
                CurveSegment::LineTo(c(1., 3.)),
            ],
        }],
    );
    let occ = occupied(&m.grid);
    assert!(
        occ.iter()
            .all(|&(i, j)| (1..6).contains(&i) && (1..3).contains(&j)),
        "{occ:?}"
    );
    assert_eq!(occ.len(), 10);
}

#[test]
fn obstacle_outside_the_bounds_is_clipped() {
    let m = map(
        5.0,
        1.0,
        vec![
            poly(&[[-10., -10.], [1.5, -10.], [1.5, 1.5], [-10., 1.5]]),
            Obstacle::Circle {
                center: c(100., 100.),
                radius: 3.0,
            },
            Obstacle::Circle {
                center: c(2.5, 2.5),
                radius: 1e6,
            },
        ],
    );
    assert_eq!(m.occupied(), 25);
    let m = map(
        5.0,
        1.0,
        vec![poly(&[[-10., -10.], [1.5, -10.], [1.5, 1.5], [-10., 1.5]])],
    );
    assert_eq!(occupied(&m.grid), cells(&[(0, 0), (1, 0), (0, 1), (1, 1)]));
}

#[test]
fn clearance_field_is_built_from_the_grid() {
    let m = map(
        6.0,
        1.0,
        vec![poly(&[[2., 2.], [3., 2.], [3., 3.], [2., 3.]])],
    );
    assert_eq!(m.clearance.at_cell(Cell::new(2, 2)), 0.0);
    assert_eq!(m.clearance.at_cell(Cell::new(4, 2)), 1.5);
}

#[test]
fn view_reports_counts_and_the_run_length_grid() {
    let m = map(
        4.0,
        1.0,
        vec![poly(&[[1., 1.], [3., 1.], [3., 2.], [1., 2.]])],
    );
    let v = m.view();
    assert_eq!((v.width, v.height, v.occupied), (4, 4, 2));
    assert_eq!(v.occupied_fraction, 2.0 / 16.0);
    assert_eq!(v.grid.encoding, "rle-free-first");
    assert_eq!(v.grid.runs, vec![5, 2, 9]);
    assert_eq!(v.polygons, m.polygons);
    let g = OccupancyGrid::from_rle(&v.grid).unwrap();
    assert_eq!(g.cells(), m.grid.cells());
    // The view serializes (polygons omit empty locating points).
    let json = serde_json::to_value(&v).unwrap();
    assert!(json["polygons"][0].get("locating_points").is_none());
}

#[test]
fn rle_of_a_grid_starting_occupied_begins_with_an_empty_free_run() {
    let g = OccupancyGrid::from_fn(3, 1, |i, _| i == 0);
    assert_eq!(g.to_rle().runs, vec![0, 1, 2]);
    let empty = OccupancyGrid::from_fn(2, 2, |_, _| false);
    assert_eq!(empty.to_rle().runs, vec![4]);
}

#[test]
fn rle_decoding_rejects_bad_input() {
    let bad = RleGrid {
        width: 2,
        height: 2,
        encoding: "rle-free-first".into(),
        runs: vec![1, 2],
    };
    assert_eq!(
        OccupancyGrid::from_rle(&bad),
        Err(RleError::LengthMismatch { sum: 3, cells: 4 })
    );
    let bad = RleGrid {
        encoding: "png".into(),
        runs: vec![4],
        ..bad
    };
    assert!(matches!(
        OccupancyGrid::from_rle(&bad),
        Err(RleError::UnknownEncoding(_))
    ));
}
