//! Map validation: every rejection names its field; the wire format rejects
//! unknown fields.

use skyplan_core::map::{
    Bounds, Coord, CurveSegment, MapError, MapLimits, MapSpec, Obstacle, MAX_CELLS, MAX_NAME_CHARS,
};
use skyplan_core::preprocess::preprocess;
use std::f64::consts::{PI, TAU};

fn c(x: f64, y: f64) -> Coord {
    Coord::new(x, y)
}

fn map_with(obstacles: Vec<Obstacle>) -> MapSpec {
    MapSpec {
        name: "t".into(),
        bounds: Bounds {
            min: c(0.0, 0.0),
            max: c(10.0, 10.0),
        },
        resolution: 1.0,
        obstacles,
    }
}

fn square() -> Obstacle {
    poly(&[[1., 1.], [2., 1.], [2., 2.], [1., 2.]])
}

fn poly(v: &[[f64; 2]]) -> Obstacle {
    Obstacle::Polygon {
        vertices: v.iter().map(|p| c(p[0], p[1])).collect(),
    }
}

fn err(spec: &MapSpec) -> MapError {
    let e = spec
        .validate(&MapLimits::default())
        .expect_err("map should be rejected");
    // preprocess validates first and reports the same error.
    assert_eq!(
        preprocess(spec, &MapLimits::default()).err(),
        Some(e.clone())
    );
    e
}

fn err_of(o: Obstacle) -> MapError {
    // Put the bad obstacle at index 2 so the index in the error is checked.
    err(&map_with(vec![square(), square(), o]))
}

#[test]
fn accepts_a_valid_map() {
    let spec = map_with(vec![
        square(),
        Obstacle::Circle {
            center: c(5., 5.),
            radius: 1.5,
        },
    ]);
    assert_eq!(spec.validate(&MapLimits::default()), Ok(()));
}

#[test]
fn rejects_polygon_with_two_vertices() {
    let e = err_of(poly(&[[0., 0.], [1., 1.]]));
    assert_eq!(e, MapError::TooFewVertices { index: 2, count: 2 });
    assert_eq!(e.field(), "obstacles[2].vertices");
    assert_eq!(e.code(), "too_few_vertices");
}

#[test]
fn rejects_self_intersecting_bowtie() {
    let e = err_of(poly(&[[0., 0.], [2., 2.], [2., 0.], [0., 2.]]));
    assert!(
        matches!(
            e,
            MapError::SelfIntersecting {
                index: 2,
                edge_a: 0,
                edge_b: 2
            }
        ),
        "{e:?}"
    );
    assert_eq!(e.field(), "obstacles[2].vertices");
    assert!(e.to_string().contains("edges 0 and 2"), "{e}");
}

#[test]
fn rejects_polygon_whose_vertex_touches_another_edge() {
    let e = err_of(poly(&[[0., 0.], [4., 0.], [4., 4.], [2., 0.], [0., 4.]]));
    assert!(
        matches!(e, MapError::SelfIntersecting { index: 2, .. }),
        "{e:?}"
    );
}

#[test]
fn rejects_polygon_with_repeated_vertex() {
    let e = err_of(poly(&[[0., 0.], [3., 0.], [3., 3.], [0., 3.], [0., 0.]]));
    assert_eq!(
        e,
        MapError::RepeatedVertex {
            index: 2,
            first: 0,
            second: 4
        }
    );
    assert_eq!(e.field(), "obstacles[2].vertices[4]");
}

#[test]
fn rejects_collinear_polygon_as_zero_area() {
    let e = err_of(poly(&[[0., 0.], [1., 1.], [3., 3.]]));
    assert_eq!(e, MapError::ZeroArea { index: 2 });
    assert_eq!(e.field(), "obstacles[2]");
}

#[test]
fn rejects_non_positive_radius() {
    for r in [0.0, -1.0] {
        let e = err_of(Obstacle::Circle {
            center: c(1., 1.),
            radius: r,
        });
        assert_eq!(
            e,
            MapError::NonPositiveRadius {
                index: 2,
                radius: r
            }
        );
        assert_eq!(e.field(), "obstacles[2].radius");
    }
}

#[test]
fn rejects_non_finite_radius_naming_it() {
    let e = err_of(Obstacle::Circle {
        center: c(1., 1.),
        radius: f64::INFINITY,
    });
    assert_eq!(e.field(), "obstacles[2].radius");
    assert_eq!(e.code(), "non_finite");
}

#[test]
fn rejects_nan_vertex_naming_its_index() {
    let e = err_of(poly(&[[0., 0.], [1., f64::NAN], [1., 1.]]));
    assert_eq!(e.field(), "obstacles[2].vertices[1]");
    assert_eq!(e.code(), "non_finite");
}

#[test]
fn rejects_nan_arc_sweep_naming_the_field() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![
            CurveSegment::LineTo(c(2., 0.)),
            CurveSegment::Arc {
                center: c(0., 0.),
                sweep: f64::NAN,
            },
        ],
    });
    assert_eq!(e.field(), "obstacles[2].segments[1].arc.sweep");
    assert_eq!(e.code(), "non_finite");
}

#[test]
fn rejects_non_finite_arc_centre_and_line_to() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![CurveSegment::Arc {
            center: c(f64::NEG_INFINITY, 0.),
            sweep: 1.0,
        }],
    });
    assert_eq!(e.field(), "obstacles[2].segments[0].arc.center");
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![CurveSegment::LineTo(c(0., f64::NAN))],
    });
    assert_eq!(e.field(), "obstacles[2].segments[0].line_to");
    let e = err_of(Obstacle::Curve {
        start: c(f64::NAN, 0.),
        segments: vec![CurveSegment::LineTo(c(0., 1.))],
    });
    assert_eq!(e.field(), "obstacles[2].start");
}

#[test]
fn rejects_non_finite_resolution_and_bounds() {
    let mut s = map_with(vec![]);
    s.resolution = f64::NAN;
    assert_eq!(err(&s).field(), "resolution");
    let mut s = map_with(vec![]);
    s.bounds.max = c(f64::INFINITY, 3.0);
    assert_eq!(err(&s).field(), "bounds.max");
    let mut s = map_with(vec![]);
    s.bounds.min = c(0.0, f64::NAN);
    assert_eq!(err(&s).field(), "bounds.min");
}

#[test]
fn rejects_non_positive_resolution() {
    for r in [0.0, -0.5] {
        let mut s = map_with(vec![]);
        s.resolution = r;
        let e = err(&s);
        assert_eq!(e, MapError::NonPositiveResolution(r));
        assert_eq!(e.field(), "resolution");
    }
}

#[test]
fn rejects_inverted_bounds() {
    let mut s = map_with(vec![]);
    s.bounds = Bounds {
        min: c(10., 0.),
        max: c(0., 10.),
    };
    let e = err(&s);
    assert!(matches!(e, MapError::InvalidBounds { .. }));
    assert_eq!(e.field(), "bounds");
}

#[test]
fn rejects_empty_bounds() {
    let mut s = map_with(vec![]);
    s.bounds = Bounds {
        min: c(0., 5.),
        max: c(10., 5.),
    };
    assert!(matches!(err(&s), MapError::InvalidBounds { .. }));
}

#[test]
fn rejects_more_cells_than_limit() {
    let s = map_with(vec![]);
    let e = s.validate(&MapLimits { max_cells: 99 }).unwrap_err();
    assert_eq!(
        e,
        MapError::TooManyCells {
            cells: 100,
            limit: 99
        }
    );
    assert_eq!(e.field(), "bounds");
    assert_eq!(s.validate(&MapLimits { max_cells: 100 }), Ok(()));
    // Absurd sizes are rejected without overflow.
    let mut huge = map_with(vec![]);
    huge.bounds.max = c(1e12, 1e12);
    huge.resolution = 1e-12;
    assert!(matches!(err(&huge), MapError::TooManyCells { .. }));
}

#[test]
fn no_limit_admits_more_cells_than_a_search_can_index() {
    let mut s = map_with(vec![]);
    // 30 000 × 20 000 = 6e8 cells > MAX_CELLS.
    s.bounds.max = c(30_000., 20_000.);
    let e = s
        .validate(&MapLimits {
            max_cells: u64::MAX,
        })
        .unwrap_err();
    assert_eq!(
        e,
        MapError::TooManyCells {
            cells: 600_000_000,
            limit: MAX_CELLS
        }
    );
}

#[test]
fn rejects_coordinates_beyond_range() {
    let e = err_of(Obstacle::Circle {
        center: c(1e300, 0.0),
        radius: 1.0,
    });
    assert_eq!(e.field(), "obstacles[2].center");
    assert_eq!(e.code(), "out_of_range");
}

#[test]
fn rejects_curve_without_segments() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 1.),
        segments: vec![],
    });
    assert_eq!(e, MapError::EmptyCurve { index: 2 });
    assert_eq!(e.field(), "obstacles[2].segments");
}

#[test]
fn rejects_zero_sweep() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![
            CurveSegment::LineTo(c(2., 1.)),
            CurveSegment::Arc {
                center: c(0., 0.),
                sweep: 0.0,
            },
        ],
    });
    assert!(matches!(
        e,
        MapError::InvalidSweep {
            index: 2,
            segment: 1,
            ..
        }
    ));
    assert_eq!(e.field(), "obstacles[2].segments[1].arc.sweep");
}

#[test]
fn rejects_sweep_beyond_a_full_turn() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![CurveSegment::Arc {
            center: c(0., 0.),
            sweep: -7.0,
        }],
    });
    assert!(matches!(e, MapError::InvalidSweep { sweep, .. } if sweep == -7.0));
}

#[test]
fn accepts_a_full_turn_as_a_circle() {
    let s = map_with(vec![Obstacle::Curve {
        start: c(6., 5.),
        segments: vec![CurveSegment::Arc {
            center: c(5., 5.),
            sweep: TAU,
        }],
    }]);
    assert_eq!(s.validate(&MapLimits::default()), Ok(()));
}

#[test]
fn rejects_arc_centred_on_the_current_point() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![
            CurveSegment::LineTo(c(2., 2.)),
            CurveSegment::Arc {
                center: c(2., 2.),
                sweep: 1.0,
            },
        ],
    });
    assert!(matches!(
        e,
        MapError::DegenerateSegment {
            index: 2,
            segment: 1,
            ..
        }
    ));
    assert_eq!(e.field(), "obstacles[2].segments[1]");
}

#[test]
fn rejects_line_to_the_current_point() {
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![CurveSegment::LineTo(c(1., 0.))],
    });
    assert!(matches!(e, MapError::DegenerateSegment { segment: 0, .. }));
}

#[test]
fn rejects_curve_enclosing_no_area() {
    let e = err_of(Obstacle::Curve {
        start: c(0., 0.),
        segments: vec![
            CurveSegment::LineTo(c(1., 1.)),
            CurveSegment::LineTo(c(3., 3.)),
        ],
    });
    assert_eq!(e, MapError::ZeroArea { index: 2 });
}

#[test]
fn rejects_self_intersecting_curve() {
    // A half circle whose closing line is preceded by a line crossing the arc.
    let e = err_of(Obstacle::Curve {
        start: c(1., 0.),
        segments: vec![
            CurveSegment::Arc {
                center: c(0., 0.),
                sweep: PI,
            },
            CurveSegment::LineTo(c(0.5, 2.0)),
        ],
    });
    assert!(
        matches!(e, MapError::CurveSelfIntersecting { index: 2, .. }),
        "{e:?}"
    );
    assert_eq!(e.field(), "obstacles[2].segments");
    assert_eq!(e.code(), "self_intersecting");
}

#[test]
fn rejects_empty_name() {
    let mut s = map_with(vec![]);
    s.name = "  ".into();
    let e = err(&s);
    assert!(matches!(e, MapError::InvalidName(_)));
    assert_eq!(e.field(), "name");
}

#[test]
fn rejects_overlong_name() {
    let mut s = map_with(vec![]);
    s.name = "x".repeat(MAX_NAME_CHARS + 1);
    assert!(matches!(err(&s), MapError::InvalidName(_)));
    s.name = "é".repeat(MAX_NAME_CHARS);
    assert_eq!(s.validate(&MapLimits::default()), Ok(()));
}

// ---- wire format ----

const ISSUE_EXAMPLE: &str = r#"{ "name": "paper-fig9",
  "bounds": {"min": [0, 0], "max": [50, 50]},
  "resolution": 1.0,
  "obstacles": [
    {"type": "polygon", "vertices": [[10, 10], [20, 10], [15, 14], [20, 20], [10, 20]]},
    {"type": "circle", "center": [35, 35], "radius": 4},
    {"type": "curve", "start": [30, 5],
     "segments": [{"line_to": [40, 5]}, {"arc": {"center": [40, 10], "sweep": 1.57}}]}
  ] }"#;

#[test]
fn issue_example_json_parses_and_preprocesses() {
    let spec: MapSpec = serde_json::from_str(ISSUE_EXAMPLE).unwrap();
    assert_eq!(spec.obstacles.len(), 3);
    assert_eq!(
        spec.obstacles[2],
        Obstacle::Curve {
            start: c(30., 5.),
            segments: vec![
                CurveSegment::LineTo(c(40., 5.)),
                CurveSegment::Arc {
                    center: c(40., 10.),
                    sweep: 1.57
                }
            ],
        }
    );
    let m = preprocess(&spec, &MapLimits::default()).unwrap();
    assert_eq!((m.width(), m.height()), (50, 50));
    assert_eq!(m.polygons.len(), 3);
    assert!(m.polygons[0].was_concave);
    assert_eq!(m.polygons[0].concave_vertices, vec![2]);
    assert!(m.polygons[1].from_arc && m.polygons[2].from_arc);
    // Round trip through JSON.
    let back: MapSpec = serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
    assert_eq!(back, spec);
}

fn parse(json: &str) -> Result<MapSpec, String> {
    serde_json::from_str::<MapSpec>(json).map_err(|e| e.to_string())
}

fn with_obstacle(o: &str) -> String {
    format!(
        r#"{{"name":"t","bounds":{{"min":[0,0],"max":[5,5]}},"resolution":1,"obstacles":[{o}]}}"#
    )
}

#[test]
fn rejects_unknown_top_level_field() {
    let e = parse(r#"{"name":"t","bounds":{"min":[0,0],"max":[5,5]},"resolution":1,"colour":1}"#)
        .unwrap_err();
    assert!(e.contains("colour"), "{e}");
}

#[test]
fn rejects_unknown_field_in_bounds() {
    let e = parse(r#"{"name":"t","bounds":{"min":[0,0],"max":[5,5],"z":1},"resolution":1}"#)
        .unwrap_err();
    assert!(e.contains('z'), "{e}");
}

#[test]
fn rejects_unknown_field_in_tagged_obstacle() {
    for o in [
        r#"{"type":"circle","center":[1,1],"radius":1,"height":3}"#,
        r#"{"type":"polygon","vertices":[[0,0],[1,0],[1,1]],"height":3}"#,
        r#"{"type":"curve","start":[0,0],"segments":[{"line_to":[1,0]}],"height":3}"#,
    ] {
        let e = parse(&with_obstacle(o)).unwrap_err();
        assert!(e.contains("height"), "{o}: {e}");
    }
}

#[test]
fn rejects_unknown_field_in_arc_segment() {
    let o =
        r#"{"type":"curve","start":[1,0],"segments":[{"arc":{"center":[0,0],"sweep":1,"r":2}}]}"#;
    assert!(parse(&with_obstacle(o)).unwrap_err().contains('r'));
}

#[test]
fn rejects_segment_with_two_kinds() {
    let o = r#"{"type":"curve","start":[1,0],"segments":[{"line_to":[2,2],"arc":{"center":[0,0],"sweep":1}}]}"#;
    assert!(parse(&with_obstacle(o)).is_err());
}

#[test]
fn rejects_unknown_obstacle_type() {
    let e = parse(&with_obstacle(r#"{"type":"ellipse","center":[1,1]}"#)).unwrap_err();
    assert!(e.contains("ellipse"), "{e}");
}

#[test]
fn rejects_polygon_with_too_many_vertices() {
    let n = skyplan_core::map::MAX_OBSTACLE_VERTICES + 1;
    let v: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let t = k as f64 * TAU / n as f64;
            [5.0 + 4.0 * t.cos(), 5.0 + 4.0 * t.sin()]
        })
        .collect();
    let e = err_of(poly(&v));
    assert_eq!(e.field(), "obstacles[2].vertices");
    assert_eq!(e.code(), "too_many_vertices");
}

#[test]
fn accepts_spiky_star_at_the_vertex_cap() {
    // Every edge runs from near the centre to the rim: the contrived case for
    // the edge sweep, still accepted (and simple).
    let n = skyplan_core::map::MAX_OBSTACLE_VERTICES;
    let v: Vec<[f64; 2]> = (0..n)
        .map(|k| {
            let t = k as f64 * TAU / n as f64;
            let r = if k % 2 == 0 { 4.0 } else { 0.01 };
            [5.0 + r * t.cos(), 5.0 + r * t.sin()]
        })
        .collect();
    assert_eq!(
        map_with(vec![poly(&v)]).validate(&MapLimits::default()),
        Ok(())
    );
}
